//! The guided tour of the teaching window: five steps from a uniform shadow map to the packed
//! SSM atlas, one click each, every step setting the method, the view and the teaching page
//! that show what it adds, with a caption in our words naming the paper's sections; a sixth
//! pages the rectangles (texels only where pixels need them, beyond the paper); a seventh
//! opens the compare view, SSM beside the other method predicted best for the view.

use super::settings::AppSettings;
use super::teach_data::Page;
use crate::math::{Method, MethodSettings};
use crate::render::ViewMode;

/// One step of the tour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// One orthographic map over the whole view.
    Uniform,
    /// One perspective warp (LiSPSM).
    Lispsm,
    /// Frustum subdivision: a map per side face that faces the light.
    Frustum,
    /// Face subdivision: each face split along its depth.
    Faces,
    /// The rectangles packed at the smallest common error.
    Packed,
    /// Each rectangle a grid of pages, allocated where pixels need them.
    Pages,
    /// The compare view: SSM at its defaults beside the best other method at its own.
    Compare,
}

impl Step {
    /// The tour, in order.
    pub const ALL: [Step; 7] = [
        Step::Uniform,
        Step::Lispsm,
        Step::Frustum,
        Step::Faces,
        Step::Packed,
        Step::Pages,
        Step::Compare,
    ];

    /// Its title.
    pub fn title(self) -> &'static str {
        match self {
            Step::Uniform => "1. a uniform shadow map",
            Step::Lispsm => "2. one perspective warp (LiSPSM)",
            Step::Frustum => "3. frustum subdivision",
            Step::Faces => "4. face subdivision",
            Step::Packed => "5. the packed atlas",
            Step::Pages => "6. pages: texels only where pixels are",
            Step::Compare => "7. SSM beside the best other method",
        }
    }

    /// Two or three sentences on what the step changes and why.
    pub fn caption(self) -> &'static str {
        match self {
            Step::Uniform => {
                "One orthographic map covers the whole view. Its texels have one size everywhere, so near the eye, where pixels are small, one texel covers many pixels: the error view is hot there (m = texel size over pixel size, Eq. 2 with n infinite)."
            }
            Step::Lispsm => {
                "A perspective warp along the view spends more texels near the eye (Sec. 3: the centre of projection at z = 1 - n, n from xi by Eq. 4). With the light across the view it evens the error out; with the light along the view one warp cannot, since the view's depth runs along the light."
            }
            Step::Frustum => {
                "Seen along the light, the side faces of the view frustum that face the light tile its silhouette, and over each face the texel spacing grows steadily with depth (Sec. 4). Each face gets its own warp and atlas rectangle, sized by its maximum error (Eq. 6)."
            }
            Step::Faces => {
                "Each face is split along its depth into k parts, each with its own warp: its far/near ratio falls to alpha^(1/k), and the maximum error with it (Eq. 7), toward the limit ln(alpha) as k grows."
            }
            Step::Packed => {
                "The paper lays the rectangles out a column per pair of opposite faces; we pack them at the smallest common error instead (turning them where that fits better), which lowers the maximum a little more at the same atlas size."
            }
            Step::Pages => {
                "Beyond the paper: each rectangle becomes a grid of tiles, and only the tiles some pixel selects get texels, each a page of the atlas holding just the part of its tile its pixels cover, at the resolution they need (the tints alternate page by page). Texels on ground no pixel sees, and the near split's excess, go to where pixels are. Needs the fit to the samples (WebGPU)."
            }
            Step::Compare => {
                "SSM at its defaults (left) beside the other method predicted lowest for this view, at its own defaults and the same atlas (right; pick another under Method, 'compare with'). Each half is labelled with its atlas, max m and frame time; the README's bench tables compare every method over many views."
            }
        }
    }

    /// The method settings of the step (the rest of `base` kept): exact (no adaptive choice),
    /// so the step shows what it adds.
    pub fn method(self, base: MethodSettings) -> MethodSettings {
        let exact = MethodSettings {
            adaptive: false,
            stable: false,
            xi: 0.0,
            pages: false,
            ..base
        };
        match self {
            Step::Uniform => MethodSettings {
                method: Method::Uniform,
                k: 1,
                ..exact
            },
            Step::Lispsm => MethodSettings {
                method: Method::Lispsm,
                k: 1,
                ..exact
            },
            Step::Frustum => MethodSettings {
                method: Method::Ssm,
                k: 1,
                packed_layout: false,
                ..exact
            },
            Step::Faces => MethodSettings {
                method: Method::Ssm,
                k: 3,
                packed_layout: false,
                ..exact
            },
            Step::Packed => MethodSettings {
                method: Method::Ssm,
                k: 3,
                packed_layout: true,
                ..exact
            },
            Step::Pages => MethodSettings {
                method: Method::Ssm,
                k: 3,
                packed_layout: true,
                pages: true,
                ..exact
            },
            Step::Compare => MethodSettings {
                atlas_size: base.atlas_size,
                ..MethodSettings::default_for(Method::Ssm)
            },
        }
    }

    /// The view and teaching page that show the step.
    pub fn shows(self) -> (ViewMode, Page) {
        match self {
            Step::Uniform | Step::Lispsm => (ViewMode::Error, Page::Curves),
            Step::Frustum => (ViewMode::Subdivisions, Page::LightView),
            Step::Faces => (ViewMode::Subdivisions, Page::Warped),
            Step::Packed => (ViewMode::Atlas, Page::LightView),
            Step::Pages => (ViewMode::Subdivisions, Page::LightView),
            Step::Compare => (ViewMode::Error, Page::Curves),
        }
    }

    /// Sets `s` to the step: its method, view and page, the teaching window open; the
    /// compare view on (beside `best`, the other method predicted lowest, or `zpw` before one
    /// is predicted) at the last step and off at the others.
    pub fn apply(self, s: &mut AppSettings, best: Option<Method>) {
        s.method = self.method(s.method);
        (s.render.view, s.teach_page) = self.shows();
        s.teach_window = true;
        (s.compare, s.compare_atlas) = match self {
            Step::Compare => (Some(best.unwrap_or(Method::Zpw)), None),
            _ => (None, None),
        };
    }

    /// The step `s` is at: the one whose method and view it has, with the compare view on at
    /// the last step only (none once changed by hand).
    pub fn current(s: &AppSettings) -> Option<Step> {
        Step::ALL.into_iter().find(|step| {
            step.method(s.method) == s.method
                && step.shows().0 == s.render.view
                && s.compare.is_some() == (*step == Step::Compare)
        })
    }

    /// The step after this one, if any.
    pub fn next(self) -> Option<Step> {
        let i = Step::ALL.iter().position(|s| *s == self)?;
        Step::ALL.get(i + 1).copied()
    }

    /// The step before this one, if any.
    pub fn previous(self) -> Option<Step> {
        let i = Step::ALL.iter().position(|s| *s == self)?;
        i.checked_sub(1).map(|j| Step::ALL[j])
    }
}

/// The tour's controls and caption, at the top of the teaching window.
/// `best`: the other method predicted lowest for the frame, for the last step.
pub fn tour(ui: &mut egui::Ui, settings: &mut AppSettings, best: Option<Method>) {
    let current = Step::current(settings);
    ui.horizontal(|ui| {
        ui.label("Guided tour:");
        let back = current.and_then(Step::previous);
        if ui
            .add_enabled(back.is_some(), egui::Button::new("<"))
            .clicked()
            && let Some(step) = back
        {
            step.apply(settings, best);
        }
        let ahead = current.map_or(Some(Step::Uniform), Step::next);
        let label = current.map_or("start", Step::title);
        if ui
            .add_enabled(ahead.is_some(), egui::Button::new(">"))
            .clicked()
            && let Some(step) = ahead
        {
            step.apply(settings, best);
        }
        ui.label(label);
    });
    if let Some(step) = Step::current(settings) {
        ui.add(egui::Label::new(step.caption()).wrap());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Camera, Light, build_plan};
    use glam::DVec3;

    #[test]
    fn the_tour_walks_from_one_map_to_the_packed_atlas() {
        let mut s = AppSettings::default();
        assert_eq!(Step::current(&s), None, "the defaults are no step");
        let mut cam = Camera::look_at(DVec3::ZERO, DVec3::NEG_Z, DVec3::Y);
        cam.far = 200.0;
        // Light 10 degrees off the view: four faces lit.
        let light = Light::from_view_angle(&cam, 10f64.to_radians(), 0.3);
        let mut counts = Vec::new();
        let mut step = Some(Step::Uniform);
        while let Some(st) = step {
            st.apply(&mut s, Some(Method::Cascades));
            assert_eq!(Step::current(&s), Some(st), "{st:?}");
            assert!(s.teach_window);
            let plan = build_plan(&cam, &light, None, &s.method).expect("plan");
            counts.push(plan.subdivisions.len());
            assert!(!st.caption().is_empty() && st.caption().len() < 400);
            step = st.next();
            if let Some(n) = step {
                assert_eq!(n.previous(), Some(st));
            }
        }
        // One map, one warped map, a map per lit face, three per face, the same packed, and
        // SSM at its defaults (what pays of up to eight per face: more than the paper's three
        // here) beside the best other.
        // (The pages step builds the packed plan; its pages come from the pixels.)
        assert_eq!(counts[..6], [1, 1, 4, 12, 12, 12]);
        assert!((13..=32).contains(&counts[6]), "{counts:?}");
        assert_eq!(s.compare, Some(Method::Cascades));
        // Back one step: the compare view is off again.
        Step::Packed.apply(&mut s, None);
        assert_eq!((Step::current(&s), s.compare), (Some(Step::Packed), None));
        assert_eq!(Step::Compare.next(), None);
        assert_eq!(Step::Uniform.previous(), None);
        // Changed by hand: no longer a step.
        s.method.k = 5;
        assert_eq!(Step::current(&s), None);
    }
}
