//! Atlas layout: integer rectangles, disjoint, inside the atlas, proportional to weights (Eq. 6).

use crate::math::plan::atlas::AtlasRect;

/// Splits `total` texels into `weights.len()` runs separated by `gutter` texels, each run at
/// least one texel and otherwise proportional to its weight (largest-remainder rounding).
/// Returns `(start, length)` pairs. Non-finite or non-positive weights count as tiny.
pub fn split(total: u32, gutter: u32, weights: &[f64]) -> Vec<(u32, u32)> {
    let n = weights.len() as u32;
    if n == 0 {
        return Vec::new();
    }
    // Drop the gutter where it would not leave a texel per run.
    let gutter = if total >= n + gutter * (n - 1) {
        gutter
    } else {
        0
    };
    let avail = total.saturating_sub(gutter * (n - 1)).max(n);
    let w: Vec<f64> = weights
        .iter()
        .map(|&x| if x.is_finite() && x > 0.0 { x } else { 0.0 })
        .collect();
    let sum: f64 = w.iter().sum();
    let ideal: Vec<f64> = if sum > 0.0 && sum.is_finite() {
        w.iter().map(|x| f64::from(avail) * x / sum).collect()
    } else {
        vec![f64::from(avail) / f64::from(n); n as usize]
    };
    let mut len: Vec<u32> = ideal.iter().map(|x| (x.floor() as u32).max(1)).collect();
    let mut used: u32 = len.iter().sum();
    // Hand out what is left by largest fractional part; take back from the largest runs.
    let mut order: Vec<usize> = (0..len.len()).collect();
    order.sort_by(|&a, &b| (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor())));
    let mut i = 0;
    while used < avail {
        len[order[i % order.len()]] += 1;
        used += 1;
        i += 1;
    }
    while used > avail {
        let Some(big) = (0..len.len()).max_by_key(|&j| len[j]) else {
            break;
        };
        if len[big] <= 1 {
            break;
        }
        len[big] -= 1;
        used -= 1;
    }
    let mut start = 0;
    len.iter()
        .map(|&l| {
            let r = (start, l);
            start += l + gutter;
            r
        })
        .collect()
}

/// Columns across the atlas (widths by `column_weights`), each split down into rows by its own
/// weights. Returns the rectangles column by column.
pub fn columns(
    atlas: u32,
    gutter: u32,
    column_weights: &[f64],
    rows: &[Vec<f64>],
) -> Vec<Vec<AtlasRect>> {
    split(atlas, gutter, column_weights)
        .into_iter()
        .zip(rows)
        .map(|((x, w), row_weights)| {
            split(atlas, gutter, row_weights)
                .into_iter()
                .map(|(y, h)| AtlasRect { x, y, w, h })
                .collect()
        })
        .collect()
}

/// Packs one rectangle per subdivision at the smallest common error it can find.
///
/// `demands[i] = (e_t, e_s)` are subdivision `i`'s errors at unit resolution along its `t` and
/// `s` axes (the error times the rectangle's side along that axis). At error `m` it needs
/// `ceil(e_t / m) x ceil(e_s / m)` texels, `t` across and `s` down, or the same turned by a
/// quarter (`transposed`: `s` across, `t` down). The area bound `m >= sqrt(sum e_t e_s) / atlas`
/// is where a perfect packing would be; the smallest feasible `m` is found by bisection, each
/// try packing the rectangles (in three orders: largest side, area or smallest side first;
/// in three orientation policies: as given, all lying, all standing) with the guillotine allocator of `guillotiere` (WebRender's atlas
/// allocator). Rectangles are `gutter` texels apart. Returns `(rect, transposed)` per demand,
/// or `None` if nothing fits (more rectangles than texels).
pub fn pack(atlas: u32, gutter: u32, demands: &[(f64, f64)]) -> Option<Vec<(AtlasRect, bool)>> {
    pack_from(atlas, gutter, demands, None).map(|(p, _)| p)
}

/// [`pack`], starting from the error `start` (the last frame's for the same rectangles), and
/// the error it packed at. From a start the search brackets the smallest feasible error by
/// steps out of `start` that grow fourfold in log space (the first `1.002`, the bisection's
/// tolerance), then bisects as [`pack`] does: where the demands did not change, two tries
/// (`start` packs, `start / 1.002` does not) instead of about eight. The result is as good to
/// the bisection's tolerance; the guillotine packer's feasibility is not monotone in the error,
/// so the two searches may settle on different errors a little apart (each a packing with a
/// failing error at most 0.2% below it).
pub fn pack_from(
    atlas: u32,
    gutter: u32,
    demands: &[(f64, f64)],
    start: Option<f64>,
) -> Option<(Vec<(AtlasRect, bool)>, f64)> {
    if demands.is_empty() || atlas == 0 {
        return Some((Vec::new(), 0.0));
    }
    let clean = |x: f64| if x.is_finite() && x > 0.0 { x } else { 1e-12 };
    let d: Vec<(f64, f64)> = demands.iter().map(|e| (clean(e.0), clean(e.1))).collect();
    let r = f64::from(atlas);
    let area: f64 = d.iter().map(|e| e.0 * e.1).sum();
    let lower = (area.sqrt() / r).max(d.iter().map(|e| e.0.max(e.1)).fold(0.0, f64::max) / r);
    let side = i32::try_from(atlas + gutter).ok()?;
    // One allocator, cleared for each try.
    let alloc = std::cell::RefCell::new(guillotiere::SimpleAtlasAllocator::new(
        guillotiere::size2(side, side),
    ));
    let try_m = |m: f64| -> Option<Vec<(AtlasRect, bool)>> {
        let sizes: Vec<(u32, u32)> = d
            .iter()
            .map(|e| {
                let side = |x: f64| (x / m).ceil().clamp(1.0, r) as u32;
                (side(e.0), side(e.1))
            })
            .collect();
        // The three orders: largest side, area or smallest side first (none depends on the
        // orientation policy).
        let orders: [Vec<usize>; 3] = std::array::from_fn(|sort| {
            let key = |i: usize| {
                let (w, h) = sizes[i];
                match sort {
                    0 => w.max(h),
                    1 => w * h,
                    _ => w.min(h),
                }
            };
            let mut order: Vec<usize> = (0..d.len()).collect();
            order.sort_by_key(|&i| std::cmp::Reverse(key(i)));
            order
        });
        let mut alloc = alloc.borrow_mut();
        for combo in 0..9 {
            let (policy, sort) = (combo / 3, combo % 3);
            alloc.clear();
            let mut out = vec![None; d.len()];
            let placed = orders[sort].iter().all(|&i| {
                let (w, h) = sizes[i];
                let turn = match policy {
                    0 => false,
                    1 => h > w,
                    _ => w > h,
                };
                let (aw, ah) = if turn { (h, w) } else { (w, h) };
                let size = guillotiere::size2((aw + gutter) as i32, (ah + gutter) as i32);
                match alloc.allocate(size) {
                    Some(rect) => {
                        out[i] = Some((
                            AtlasRect {
                                x: rect.min.x as u32,
                                y: rect.min.y as u32,
                                w: aw,
                                h: ah,
                            },
                            turn,
                        ));
                        true
                    }
                    None => false,
                }
            });
            if placed {
                return out.into_iter().collect();
            }
        }
        None
    };
    let (mut lo, mut hi, mut best) = match start.filter(|m| m.is_finite() && *m > lower) {
        Some(m) => bracket_from(m, lower, &try_m)?,
        None => {
            // Grow the upper end until it packs.
            let mut hi = lower * 1.25;
            let mut best = None;
            for _ in 0..40 {
                if let Some(p) = try_m(hi) {
                    best = Some(p);
                    break;
                }
                hi *= 1.5;
            }
            (lower, hi, best?)
        }
    };
    // Bisect in log space.
    for _ in 0..16 {
        let mid = (lo * hi).sqrt();
        match try_m(mid) {
            Some(p) => {
                best = p;
                hi = mid;
            }
            None => lo = mid,
        }
        if hi <= lo * BISECTION_TOLERANCE {
            break;
        }
    }
    Some((best, hi))
}

/// The relative width at which [`pack`]'s bisection stops.
const BISECTION_TOLERANCE: f64 = 1.002;

/// A packing result of one try.
type Packing = Vec<(AtlasRect, bool)>;

/// `(lo, hi, packing at hi)` with `lo` failing (or the area bound `lower`) and `hi` packing,
/// found by steps out of `start` (see [`pack_from`]); `None` where nothing packs.
fn bracket_from(
    start: f64,
    lower: f64,
    try_m: &dyn Fn(f64) -> Option<Packing>,
) -> Option<(f64, f64, Packing)> {
    let mut step = BISECTION_TOLERANCE;
    if let Some(p) = try_m(start) {
        // Down until one fails or the bound is reached.
        let (mut hi, mut best) = (start, p);
        for _ in 0..40 {
            let m = (hi / step).max(lower);
            if m <= lower {
                return Some((lower, hi, best));
            }
            match try_m(m) {
                Some(p) => (hi, best) = (m, p),
                None => return Some((m, hi, best)),
            }
            step = step.powi(4).min(1.5);
        }
        Some((lower, hi, best))
    } else {
        // Up until one packs.
        let mut lo = start;
        for _ in 0..40 {
            let m = lo * step;
            if let Some(p) = try_m(m) {
                return Some((lo, m, p));
            }
            lo = m;
            step = step.powi(4).min(1.5);
        }
        None
    }
}

/// The error a rectangle gives a subdivision of unit errors `(e_t, e_s)`: the worse axis.
pub fn rect_error(demand: (f64, f64), rect: &AtlasRect, transposed: bool) -> f64 {
    let (across, along) = if transposed {
        (rect.h, rect.w)
    } else {
        (rect.w, rect.h)
    };
    (demand.0 / f64::from(across)).max(demand.1 / f64::from(along))
}

/// `count` equal cells in a near-square grid, row by row.
pub fn grid(atlas: u32, gutter: u32, count: usize) -> Vec<AtlasRect> {
    let cols = (count as f64).sqrt().ceil().max(1.0) as usize;
    let rows = count.div_ceil(cols);
    let xs = split(atlas, gutter, &vec![1.0; cols]);
    let ys = split(atlas, gutter, &vec![1.0; rows]);
    (0..count)
        .map(|i| {
            let (x, w) = xs[i % cols];
            let (y, h) = ys[i / cols];
            AtlasRect { x, y, w, h }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_is_proportional_and_fills() {
        let s = split(100, 0, &[1.0, 3.0]);
        assert_eq!(s, vec![(0, 25), (25, 75)]);
        let s = split(100, 2, &[1.0, 1.0, 1.0]);
        let total: u32 = s.iter().map(|r| r.1).sum();
        assert_eq!(total + 4, 100);
        assert_eq!(s[2].0 + s[2].1, 100);
    }

    #[test]
    fn split_gives_every_run_a_texel() {
        let s = split(64, 2, &[1e-12, 1.0, 0.0, f64::NAN]);
        assert!(s.iter().all(|r| r.1 >= 1));
        assert!(s.last().map(|r| r.0 + r.1 <= 64).unwrap_or(false));
    }

    fn disjoint_inside(rects: &[AtlasRect], atlas: u32, gutter: u32) {
        for (i, a) in rects.iter().enumerate() {
            assert!(
                a.w >= 1 && a.h >= 1 && a.x + a.w <= atlas && a.y + a.h <= atlas,
                "{a:?}"
            );
            for b in &rects[i + 1..] {
                // Apart by the gutter: grown by it, they still do not overlap.
                let grown = AtlasRect {
                    w: a.w + gutter,
                    h: a.h + gutter,
                    ..*a
                };
                let other = AtlasRect {
                    w: b.w + gutter,
                    h: b.h + gutter,
                    ..*b
                };
                assert!(!grown.overlaps(b) && !other.overlaps(a), "{a:?} {b:?}");
            }
        }
    }

    fn worst(demands: &[(f64, f64)], packed: &[(AtlasRect, bool)]) -> f64 {
        demands
            .iter()
            .zip(packed)
            .map(|(d, (r, t))| rect_error(*d, r, *t))
            .fold(0.0, f64::max)
    }

    #[test]
    fn pack_beats_the_papers_columns_on_a_wide_image() {
        // Light near the view axis of a 4:3 image, k = 4: bottom and top are wide in t and
        // short in s, left and right the other way round (the first subdivision of each, with
        // the near tip, is the longest in s). The paper's columns (opposite faces together, t
        // across) leave the left/right column much worse than the other.
        let wide = [
            (1433.0, 560.0),
            (1433.0, 245.0),
            (1433.0, 242.0),
            (1433.0, 242.0),
        ];
        let long = [
            (1146.0, 900.0),
            (1146.0, 400.0),
            (1100.0, 400.0),
            (600.0, 400.0),
        ];
        let d: Vec<(f64, f64)> = [wide, long, wide, long].concat();
        let r = 1024;
        let col = |face: &[(f64, f64)]| face.iter().map(|e| e.1).collect::<Vec<_>>();
        let heights = vec![
            [col(&wide), col(&wide)].concat(),
            [col(&long), col(&long)].concat(),
        ];
        let paper = columns(r, 2, &[1433.0, 1146.0], &heights);
        let order = [
            (0, 0),
            (0, 1),
            (0, 2),
            (0, 3),
            (1, 0),
            (1, 1),
            (1, 2),
            (1, 3),
        ];
        let paper_worst = order
            .iter()
            .enumerate()
            .map(|(i, &(c, j))| {
                let e = if c == 0 { wide[i % 4] } else { long[i % 4] };
                rect_error(e, &paper[c][j], false)
            })
            .fold(0.0, f64::max);
        let packed = pack(r, 2, &d).expect("packs");
        disjoint_inside(&packed.iter().map(|p| p.0).collect::<Vec<_>>(), r, 2);
        let m = worst(&d, &packed);
        assert!(m < 0.8 * paper_worst, "{m} vs the paper's {paper_worst}");
        // Within 25% of the area bound.
        let ideal = d.iter().map(|e| e.0 * e.1).sum::<f64>().sqrt() / f64::from(r);
        eprintln!("packed {m:.3}, paper {paper_worst:.3}, area bound {ideal:.3}");
        assert!(m <= 1.25 * ideal, "{m} vs ideal {ideal}: {packed:?}");
    }

    #[test]
    fn pack_handles_many_uneven_and_bad_demands() {
        // 32 subdivisions of very different shapes (the most a plan has).
        let d: Vec<(f64, f64)> = (0..32)
            .map(|i| (1.0 + (i % 5) as f64 * 3.0, 1.0 + (i % 7) as f64 * 0.5))
            .collect();
        for (atlas, gutter) in [(64, 2), (512, 2), (4096, 0), (16384, 3)] {
            let packed = pack(atlas, gutter, &d).expect("packs");
            assert_eq!(packed.len(), d.len());
            disjoint_inside(
                &packed.iter().map(|p| p.0).collect::<Vec<_>>(),
                atlas,
                gutter,
            );
            let area: f64 = d.iter().map(|e| e.0 * e.1).sum();
            let ideal = area.sqrt() / f64::from(atlas);
            let m = worst(&d, &packed);
            assert!(
                m <= 1.6 * ideal || atlas == 64,
                "atlas {atlas}: {m} vs {ideal}"
            );
        }
        let bad = [(f64::NAN, f64::INFINITY), (0.0, -1.0), (1.0, 1.0)];
        let packed = pack(64, 2, &bad).expect("packs");
        disjoint_inside(&packed.iter().map(|p| p.0).collect::<Vec<_>>(), 64, 2);
        assert_eq!(pack(64, 2, &[]), Some(Vec::new()));
        // More rectangles than fit.
        assert_eq!(pack(2, 2, &[(1.0, 1.0); 9]), None);
    }

    /// Random demand sets of 1 to 32 rectangles, up to 30 to 1 in shape and 300 to 1 in size.
    fn random_demands(seed: u64) -> Vec<(f64, f64)> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 1 + (next() * 32.0) as usize;
        (0..n)
            .map(|_| {
                let size = 10.0 * 300f64.powf(next());
                let shape = 30f64.powf(next() - 0.5);
                (size * shape.sqrt(), size / shape.sqrt())
            })
            .collect()
    }

    /// Started from an earlier error (the last frame's), the pack finds a packing as good to
    /// the bisection's tolerance as a search from nothing; from its own result it stays at that
    /// error or below (a still camera's plan does not creep).
    #[test]
    fn a_pack_started_from_an_earlier_error_is_as_good() {
        let (mut worse, mut cases, mut most) = (0, 0, 0.0f64);
        for seed in 0..300 {
            let d = random_demands(seed);
            let (atlas, gutter) = (1024, 2);
            let (cold, m) = pack_from(atlas, gutter, &d, None).expect("packs");
            let m_cold = worst(&d, &cold);
            assert!(m_cold <= m * (1.0 + 1e-12), "{seed}: {m_cold} above {m}");
            let (again, m_again) = pack_from(atlas, gutter, &d, Some(m)).expect("packs");
            assert!(m_again <= m, "{seed}: from its own result {m} to {m_again}");
            disjoint_inside(
                &again.iter().map(|p| p.0).collect::<Vec<_>>(),
                atlas,
                gutter,
            );
            for start in [0.3, 0.9, 0.999, 1.001, 1.1, 4.0].map(|f| f * m) {
                let (warm, _) = pack_from(atlas, gutter, &d, Some(start)).expect("packs");
                disjoint_inside(&warm.iter().map(|p| p.0).collect::<Vec<_>>(), atlas, gutter);
                let m_warm = worst(&d, &warm);
                cases += 1;
                worse += usize::from(m_warm > m_cold * 1.002);
                most = most.max(m_warm / m_cold);
                assert!(
                    m_warm <= m_cold * 1.05,
                    "{seed} from {start}: {m_warm} vs {m_cold}"
                );
            }
        }
        eprintln!(
            "{worse} of {cases} warm starts above the cold search by over 0.2%, at most {most}"
        );
        assert!(worse * 100 <= cases, "{worse} of {cases}");
    }

    #[test]
    fn grid_cells_are_disjoint() {
        let g = grid(64, 2, 3);
        assert_eq!(g.len(), 3);
        assert!(!g[0].overlaps(&g[1]) && !g[1].overlaps(&g[2]) && !g[0].overlaps(&g[2]));
    }
}
