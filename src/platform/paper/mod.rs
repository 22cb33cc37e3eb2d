//! `ssm paper`: the paper's figures and tables reproduced on our scenes. Writes `paper.md`,
//! a self-contained `paper.html` (images as `data:` URIs), the PNGs `paper.md` shows and
//! `paper.json` (every figure the text quotes, each claim with its verdict) into `--out`.
//!
//! One section per figure and table of the TR (Fig. 1, 3 and 8, 4, 7, 9, 10, Table 2, the
//! claims of Sec. 5.2), one for EGSR 2006's comparison at equal memory and one placing pages
//! (SSM's and virtual shadow maps') against the paper's SSM, each with the
//! paper's figure, ours, the ratio and a verdict by the rule of [`claim::verdict`]; a closing
//! table lists every claim. Measurements are the bench's (`bench::measure_one`:
//! GPU error statistics, ray-cast ground truth, timestamps) and the teaching pages are
//! `ssm render`'s.

mod claim;
mod curves;
mod figures;
mod measure;
mod more;
mod pages;
mod section;
mod write;

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

pub use claim::{Claim, Rule, Verdict, verdict};
use measure::Ctx;
pub use section::{Section, Table, num};

/// The default output directory, under the repository root: what `ssm serve` serves at
/// `/paper/`.
pub const DEFAULT_OUT: &str = "paper-out";

/// The file of the report in `dir` that `ssm serve` sends for `rest`, the request path after
/// `/paper` (`""` or `/`: `paper.html`): one of the files `paper.json` lists, by its bare
/// name (no directory, nothing hidden), and only where it exists.
pub fn served_file(dir: &Path, rest: &str) -> Option<PathBuf> {
    let name = match rest.strip_prefix('/').unwrap_or(rest) {
        "" => "paper.html",
        n => n,
    };
    if !rest.is_empty() && !rest.starts_with('/')
        || name.contains(['/', '\\'])
        || name.starts_with('.')
    {
        return None;
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("paper.json")).ok()?).ok()?;
    let listed = json["files"]
        .as_array()?
        .iter()
        .any(|f| f.as_str() == Some(name));
    let file = dir.join(name);
    (listed && file.is_file()).then_some(file)
}

/// Options of `ssm paper`.
#[derive(Args, Debug, Clone)]
pub struct PaperArgs {
    /// Output directory (`ssm serve` serves the default one at /paper/).
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
    /// Smaller images, fewer frames and settings, no 4M-triangle scenes: a few minutes.
    #[arg(long)]
    pub quick: bool,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// A section's maker: measures what it needs and returns the section.
type MakeSection = fn(&mut Ctx) -> Result<Section, String>;

/// The sections, in the report's order, each a function of the measuring context.
const SECTIONS: [(&str, MakeSection); 10] = [
    ("Fig. 1", figures::fig1),
    ("Fig. 3 and 8", figures::steps),
    ("Fig. 4", curves::fig4),
    ("Fig. 7", curves::fig7),
    ("Fig. 9", curves::fig9),
    ("Table 2", more::table2),
    ("Fig. 10", more::fig10),
    ("Sec. 5.2", more::sec52),
    ("EGSR 2006", more::egsr),
    ("Pages", pages::pages),
];

/// Runs `ssm paper`. Returns a one-line summary.
pub fn run(args: &PaperArgs) -> Result<String, String> {
    let start = Instant::now();
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    write::check_writable(&args.out)?;
    let style = super::progress::Style::for_stderr(args.quiet);
    let mut ctx = Ctx::new(args.quick, &args.out, style, SECTIONS.len())?;
    let mut sections = Vec::new();
    for (name, f) in SECTIONS {
        ctx.progress.start(name);
        sections.push(f(&mut ctx)?);
        ctx.progress.finish_one();
    }
    ctx.progress.finish();
    ctx.finish()?;
    let secs = start.elapsed().as_secs_f64();
    let meta = write::Meta {
        quick: args.quick,
        adapter: ctx.adapter(),
        seconds: secs,
        image: ctx.size,
    };
    let claims = write::all(&args.out, &sections, &meta)?;
    let reproduced = claims
        .iter()
        .filter(|c| c.verdict == Verdict::Reproduced)
        .count();
    Ok(format!(
        "{} sections, {} claims ({reproduced} reproduced) in {secs:.1} s; wrote {}",
        sections.len(),
        claims.len(),
        args.out.join("paper.html").display()
    ))
}
