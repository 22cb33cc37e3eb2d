//! The demo's input in plain units, and egui's turned into it (the app's camera rig reads it;
//! no egui past this module).

/// One frame of input, in the shell's units (pixels of drag and scroll, seconds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigInput {
    /// Drag since the last frame, pixels (x right, y down).
    pub drag: (f64, f64),
    /// Scroll since the last frame, pixels (positive: toward the scene).
    pub scroll: f64,
    /// Seconds since the last frame.
    pub dt: f64,
    /// Fly mode: movement along the view (W minus S), the right (D minus A) and up (E minus Q),
    /// each in -1..=1.
    pub motion: (f64, f64, f64),
}

/// This frame's egui input as the camera rig reads it: drag, scroll over the view, time, and
/// W/A/S/D/Q/E.
pub fn rig_input(ui: &egui::Ui, response: &egui::Response) -> RigInput {
    let drag = response.drag_delta();
    let scroll = if response.hovered() {
        ui.input(|i| i.smooth_scroll_delta.y)
    } else {
        0.0
    };
    let key = |k| {
        if ui.input(|i| i.key_down(k)) {
            1.0
        } else {
            0.0
        }
    };
    use egui::Key;
    RigInput {
        drag: (f64::from(drag.x), f64::from(drag.y)),
        scroll: f64::from(scroll),
        dt: f64::from(ui.input(|i| i.stable_dt)).min(0.1),
        motion: (
            key(Key::W) - key(Key::S),
            key(Key::D) - key(Key::A),
            key(Key::E) - key(Key::Q),
        ),
    }
}
