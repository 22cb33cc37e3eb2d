//! The command line: `ssm analyze`, `ssm plan`.
//!
//! Every failure is one line on stderr and a non-zero exit code; nothing panics on user input.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use super::args::{MethodArgs, ViewArgs, light_from_angles};
use crate::math::build_plan;
use crate::math::error::analysis::Analysis;

/// Subdivided shadow maps: analysis, plans, rendering.
#[derive(Parser, Debug)]
#[command(name = "ssm", version, about, allow_negative_numbers = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the section 3 quantities for a frustum of far/near ratio ALPHA as one JSON object.
    #[command(allow_negative_numbers = true)]
    Analyze {
        /// Far/near ratio of the view frustum (> 1).
        #[arg(long)]
        alpha: f64,
        /// Warp parameter in [-1, 1] (Eq. 4).
        #[arg(long, default_value_t = 0.0)]
        xi: f64,
        /// Number of face subdivisions (>= 1).
        #[arg(long, default_value_t = 1)]
        k: i64,
    },
    /// Build the shadow plan of one method for one camera and light, and print it.
    #[command(allow_negative_numbers = true)]
    Plan {
        #[command(flatten)]
        view: ViewArgs,
        /// Print the whole plan as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Build the browser bundle if it is missing or stale, and serve the demo page.
    Serve {
        /// Port to listen on.
        #[arg(long, default_value_t = 8080)]
        port: u16,
        /// Address to bind (127.0.0.1 unless you mean to expose it).
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
        /// Rebuild the bundle even if it is up to date.
        #[arg(long)]
        rebuild: bool,
    },
    /// Sweep methods, atlas sizes, light angles and scenes: error against run time, with a
    /// ray-cast ground truth; writes bench.json, bench.md and plots.
    Bench(super::bench::BenchArgs),
    /// Render one frame headless (lavapipe or any adapter) and write a PNG.
    #[command(allow_negative_numbers = true)]
    Render(super::args::RenderArgs),
    /// Reproduce the paper's figures and tables on our scenes: paper.md, paper.html, paper.json.
    Paper(super::paper::PaperArgs),
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // One line: clap's first line, without its usage block.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("error: bad arguments");
            eprintln!("{first}");
            return ExitCode::from(2);
        }
    };
    match run(cli.command) {
        Ok(out) => {
            if !out.is_empty() {
                // Not println!: a closed pipe (`ssm plan | head -1`) is not an error to panic on.
                use std::io::Write;
                let _ = writeln!(std::io::stdout(), "{out}");
            }
            ExitCode::SUCCESS
        }
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<String, String> {
    match command {
        Command::Render(args) => super::render_cmd::run(&args),
        Command::Bench(args) => super::bench::run(&args),
        Command::Paper(args) => super::paper::run(&args),
        Command::Serve {
            port,
            host,
            rebuild,
        } => super::serve::serve(&super::serve::repo_root(), &host, port, rebuild),
        Command::Analyze { alpha, xi, k } => {
            let a = Analysis::new(alpha, xi, k).map_err(|e| e.to_string())?;
            serde_json::to_string(&a).map_err(|e| e.to_string())
        }
        Command::Plan { view, json } => {
            let settings = view.method.settings()?;
            let camera = view.camera()?;
            let light = view.light(&camera)?;
            let bounds = view.bounds()?;
            let plan = build_plan(&camera, &light, bounds.as_ref(), &settings)
                .map_err(|e| e.to_string())?;
            if json {
                return serde_json::to_string_pretty(&plan).map_err(|e| e.to_string());
            }
            let mut out = format!(
                "{} at light-view angle {:.2} deg, near {:.4}, far {:.4}: {} subdivisions, predicted max m {:.4} (paper's per-axis {:.4}), atlas used {:.1}%\n",
                settings.method.name(),
                plan.light_view_angle_deg,
                plan.near,
                plan.far,
                plan.subdivisions.len(),
                plan.predicted_max_m,
                plan.predicted_max_m_paper,
                100.0 * plan.atlas_used
            );
            if !plan.choice.why.is_empty() {
                out += &format!(
                    "  kept k = {} of {}: {}\n",
                    plan.choice.kept_k, plan.choice.asked_k, plan.choice.why
                );
            }
            for s in &plan.subdivisions {
                out += &format!(
                    "  {:<10} rect {:>5},{:>5} {:>5}x{:<5} m {:>9.4}  m_x {:>9.4} m_y {:>9.4}{}\n",
                    s.region.label(),
                    s.rect.x,
                    s.rect.y,
                    s.rect.w,
                    s.rect.h,
                    s.predicted.m_max,
                    s.predicted.m_x,
                    s.predicted.m_y,
                    if s.predicted.analytic {
                        ""
                    } else {
                        " (sampled)"
                    }
                );
            }
            Ok(out.trim_end().to_string())
        }
    }
}
