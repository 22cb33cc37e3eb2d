//! The compare view's figures and labels: two methods side by side on one frame's camera,
//! light and (unless asked otherwise) atlas texels, the split down the middle of the window,
//! each half labelled with its method, atlas, max m and frame time. The browser draws the
//! labels with egui ([`labels`]); headless images burn in the same lines
//! (`platform::label::label_compare`).

use crate::math::Method;

/// What one half of the compare view shows about its method's frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SideFigures {
    /// The method's name.
    pub method: &'static str,
    /// Its atlas side, texels.
    pub atlas: u32,
    /// Subdivisions in its plan.
    pub subdivisions: usize,
    /// The plan's predicted maximum error.
    pub predicted_max_m: f64,
    /// The measured maximum error over the whole frame, where the error is measured.
    pub measured_max_m: Option<f64>,
    /// GPU shadow + main pass time, ms, where the device has timestamps.
    pub gpu_ms: Option<f64>,
    /// CPU time of the frame (natively with the wait for the GPU), ms.
    pub cpu_ms: f64,
    /// CPU time of the plan, microseconds.
    pub plan_us: f64,
}

impl SideFigures {
    /// The label's lines: method and atlas, max m (measured, else the prediction, said so),
    /// and, with `times`, the frame time (GPU where measured, else CPU).
    pub fn lines(&self, times: bool) -> Vec<String> {
        let m = match self.measured_max_m {
            Some(m) => format!("max m {}", short(m)),
            None => format!("pred max m {}", short(self.predicted_max_m)),
        };
        let mut lines = vec![format!("{} {}", self.method, self.atlas), m];
        if times {
            lines.push(match self.gpu_ms {
                Some(t) => format!("gpu {t:.1} ms"),
                None => format!("cpu {:.1} ms", self.cpu_ms),
            });
        }
        lines
    }
}

/// `v` with three significant digits (no exponent below 1e5).
fn short(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let digits = (2 - v.abs().max(1e-3).log10().floor() as i32).clamp(0, 3) as usize;
    format!("{v:.digits$}")
}

/// Draws the two halves' labels and the split line over `rect`, the picture of the frame:
/// `a` (the settings' method) on the left, `b` on the right.
pub fn labels(painter: &egui::Painter, rect: egui::Rect, a: &SideFigures, b: &SideFigures) {
    let mid = rect.center().x;
    painter.line_segment(
        [egui::pos2(mid, rect.top()), egui::pos2(mid, rect.bottom())],
        egui::Stroke::new(2.0, egui::Color32::WHITE),
    );
    for (side, x) in [(a, rect.left() + 6.0), (b, mid + 6.0)] {
        let text = side.lines(true).join("\n");
        let galley =
            painter.layout_no_wrap(text, egui::FontId::monospace(13.0), egui::Color32::WHITE);
        let pos = egui::pos2(x, rect.top() + 6.0);
        let back = egui::Rect::from_min_size(pos, galley.size()).expand(3.0);
        painter.rect_filled(back, 3.0, egui::Color32::from_black_alpha(170));
        painter.galley(pos, galley, egui::Color32::WHITE);
    }
}

/// The panel's "compare with" picker and the compared atlas; `best`: the method the app
/// predicts lowest for this frame, offered first.
pub fn picker(ui: &mut egui::Ui, s: &mut super::AppSettings, best: Option<Method>) {
    let name = s.compare.map_or("none", Method::name);
    egui::ComboBox::from_label("compare with")
        .selected_text(name)
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut s.compare, None, "none");
            // The compared half is not paged (yet): the methods of rectangles only.
            for m in Method::RECTANGLES {
                let text = if Some(m) == best {
                    format!("{} (predicted best other)", m.name())
                } else {
                    m.name().to_string()
                };
                ui.selectable_value(&mut s.compare, Some(m), text);
            }
        })
        .response
        .on_hover_text(
            "Two methods side by side on the same camera and light: the settings' method on \
             the left, this one (at its defaults) on the right, each labelled with its atlas, \
             max m and frame time.",
        );
    if s.compare.is_some() {
        let own = s.method.atlas_size;
        let label = s
            .compare_atlas
            .map_or("same".to_string(), |a| a.to_string());
        egui::ComboBox::from_label("its atlas")
            .selected_text(label)
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut s.compare_atlas, None, format!("same ({own})"));
                for size in [256, 512, 1024, 2048, 4096, 8192] {
                    ui.selectable_value(&mut s.compare_atlas, Some(size), format!("{size}"));
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_say_what_was_measured_and_what_was_predicted() {
        let mut f = SideFigures {
            method: "tsm",
            atlas: 4096,
            predicted_max_m: 12.345,
            cpu_ms: 3.24,
            ..Default::default()
        };
        assert_eq!(f.lines(true), ["tsm 4096", "pred max m 12.3", "cpu 3.2 ms"]);
        f.measured_max_m = Some(0.98765);
        f.gpu_ms = Some(1.04);
        assert_eq!(f.lines(true), ["tsm 4096", "max m 0.988", "gpu 1.0 ms"]);
        assert_eq!(f.lines(false).len(), 2);
        assert_eq!(short(f64::NAN), "-");
        assert_eq!(short(1234.4), "1234");
    }
}
