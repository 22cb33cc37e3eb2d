//! Atlas layout: integer rectangles, disjoint, inside the atlas, proportional to weights (Eq. 6).

use serde::{Deserialize, Serialize};

/// A rectangle of the atlas in texels; `y` grows downwards (texture rows).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct AtlasRect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width in texels (>= 1).
    pub w: u32,
    /// Height in texels (>= 1).
    pub h: u32,
}

impl AtlasRect {
    /// Whether two rectangles share any texel.
    pub fn overlaps(&self, o: &AtlasRect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    /// Number of texels.
    pub fn area(&self) -> u64 {
        u64::from(self.w) * u64::from(self.h)
    }
}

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

    #[test]
    fn grid_cells_are_disjoint() {
        let g = grid(64, 2, 3);
        assert_eq!(g.len(), 3);
        assert!(!g[0].overlaps(&g[1]) && !g[1].overlaps(&g[2]) && !g[0].overlaps(&g[2]));
    }
}
