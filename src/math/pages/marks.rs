//! The pages' marks on the CPU: what the marking pass (`cs_mark`, `wgsl/sample_bounds.wgsl`)
//! records, from the pixels' surface points in f64 and by the error analysis's own formulas
//! (not the shader's). The tests compare the GPU's marks with it; the plan benchmark pages
//! from it (no GPU there).

use glam::{DVec2, DVec3};

use crate::math::error::texel::{texel_extent, texel_widths};
use crate::math::geometry::view::Camera;
use crate::math::plan::output::{FALLBACK_TEXELS, ShadowPlan};
use crate::math::plan::pages::{CELLS, PageNeeds, tile_of};

/// The pages' marks of `points` (the pixels' surface points) for `plan`, on the CPU in f64 and
/// by the error analysis's own formulas (not the shader's): each point in the tile of the
/// subdivision `ShadowPlan::select` gives it (`tile_of`), with the need `texel_widths / pixel
/// footprint x (largest extent / larger width)` of `src/math/pages`'s docs; the largest per
/// tile; and the cell of the tile it lies in (`PageNeeds::cells`, its column's and row's bits;
/// no reach beyond the point, as the GPU's `MARK_TEXELS`). Points on the fallback map mark
/// nothing.
pub fn cpu_marks(plan: &ShadowPlan, cam: &Camera, points: &[DVec3]) -> PageNeeds {
    let grid = plan.page_grid();
    let g = grid as usize;
    let mut need = vec![[0f32; 2]; plan.subdivisions.len() * g * g];
    let mut cells = vec![[0u32; 2]; need.len()];
    let footprint = 2.0 * cam.tan_half_fov_y() / cam.height_px;
    for &p in points {
        let Some(i) = plan.select(p) else { continue };
        if plan.fallback == Some(i) {
            continue;
        }
        let sub = &plan.subdivisions[i];
        let (t, _) = plan.atlas_coords(i, p);
        let Some((a, b)) = tile_of(&sub.rect, grid, t, FALLBACK_TEXELS) else {
            continue;
        };
        let widths = texel_widths(sub, plan.atlas_size, p);
        let shear = texel_extent(sub, plan.atlas_size, p) / widths.x.max(widths.y);
        let n = widths / (cam.view_depth(p) * footprint) * shear;
        if !(n.x > 0.0 && n.y > 0.0 && n.is_finite()) {
            continue;
        }
        let at = (i * g + b as usize) * g + a as usize;
        let e = &mut need[at];
        *e = [e[0].max(n.x as f32), e[1].max(n.y as f32)];
        let r = &sub.rect;
        let uv = (t - DVec2::new(f64::from(r.x), f64::from(r.y)))
            / DVec2::new(f64::from(r.w.max(1)), f64::from(r.h.max(1)))
            * f64::from(grid)
            - DVec2::new(f64::from(a), f64::from(b));
        let top = f64::from(CELLS - 1);
        let cell = (uv * f64::from(CELLS))
            .floor()
            .clamp(DVec2::ZERO, DVec2::splat(top));
        cells[at][0] |= 1 << cell.x as u32;
        cells[at][1] |= 1 << cell.y as u32;
    }
    PageNeeds { grid, need, cells }
}
