//! Distance from points to the nearest of many segments, through a uniform bucket grid searched
//! in growing square rings (exact: a ring search stops only once no unsearched bucket can hold
//! a closer segment).

/// Segments `[ax, ay, bx, by]` (metres) bucketed on a uniform grid.
pub(crate) struct SegmentIndex {
    segments: Vec<[f64; 4]>,
    lo: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    buckets: Vec<Vec<u32>>,
}

/// Distance from `p` to the segment `s`.
pub(crate) fn point_segment_distance(p: [f64; 2], s: &[f64; 4]) -> f64 {
    let d = [s[2] - s[0], s[3] - s[1]];
    let f = [p[0] - s[0], p[1] - s[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        ((f[0] * d[0] + f[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (f[0] - t * d[0]).hypot(f[1] - t * d[1])
}

impl SegmentIndex {
    /// Index of finite `segments` (at least one). About 2 segments per bucket, at most
    /// 2048 × 2048 buckets.
    pub(crate) fn new(segments: Vec<[f64; 4]>) -> SegmentIndex {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for s in &segments {
            lo = [lo[0].min(s[0]).min(s[2]), lo[1].min(s[1]).min(s[3])];
            hi = [hi[0].max(s[0]).max(s[2]), hi[1].max(s[1]).max(s[3])];
        }
        if !(lo[0].is_finite() && hi[0].is_finite() && lo[1].is_finite() && hi[1].is_finite()) {
            lo = [0.0; 2];
            hi = [1.0; 2];
        }
        let total: f64 = segments
            .iter()
            .map(|s| (s[2] - s[0]).hypot(s[3] - s[1]))
            .sum();
        let mean = total / segments.len().max(1) as f64;
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
        let cell_m = (2.0 * mean).max(span / 2048.0).max(1e-9);
        let nx = ((hi[0] - lo[0]) / cell_m) as usize + 1;
        let ny = ((hi[1] - lo[1]) / cell_m) as usize + 1;
        let mut buckets = vec![Vec::new(); nx * ny];
        for (i, s) in segments.iter().enumerate() {
            let (x0, y0) = cell_of(lo, cell_m, nx, ny, [s[0].min(s[2]), s[1].min(s[3])]);
            let (x1, y1) = cell_of(lo, cell_m, nx, ny, [s[0].max(s[2]), s[1].max(s[3])]);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    buckets[y * nx + x].push(i as u32);
                }
            }
        }
        SegmentIndex {
            segments,
            lo,
            cell_m,
            nx,
            ny,
            buckets,
        }
    }

    /// Distance from `p` to the nearest segment (infinite when there are none).
    pub(crate) fn distance(&self, p: [f64; 2]) -> f64 {
        if self.segments.is_empty() || !(p[0].is_finite() && p[1].is_finite()) {
            return f64::INFINITY;
        }
        let (cx, cy) = cell_of(self.lo, self.cell_m, self.nx, self.ny, p);
        // Every bucket in ring k of the (clamped) home cell lies at least (k - 1) cells away from
        // p, and at least p's distance to the grid.
        let outside = {
            let dx = (self.lo[0] - p[0])
                .max(p[0] - (self.lo[0] + self.nx as f64 * self.cell_m))
                .max(0.0);
            let dy = (self.lo[1] - p[1])
                .max(p[1] - (self.lo[1] + self.ny as f64 * self.cell_m))
                .max(0.0);
            dx.hypot(dy)
        };
        let mut best = f64::INFINITY;
        let max_ring = self.nx.max(self.ny);
        for k in 0..=max_ring {
            let reach = outside.max((k as f64 - 1.0).max(0.0) * self.cell_m);
            if best <= reach {
                break;
            }
            let (x0, x1) = (cx.saturating_sub(k), (cx + k).min(self.nx - 1));
            let (y0, y1) = (cy.saturating_sub(k), (cy + k).min(self.ny - 1));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let on_ring = x + k == cx || x == cx + k || y + k == cy || y == cy + k;
                    if !on_ring {
                        continue;
                    }
                    for &i in &self.buckets[y * self.nx + x] {
                        if let Some(s) = self.segments.get(i as usize) {
                            best = best.min(point_segment_distance(p, s));
                        }
                    }
                }
            }
        }
        best
    }
}

fn cell_of(lo: [f64; 2], cell_m: f64, nx: usize, ny: usize, p: [f64; 2]) -> (usize, usize) {
    let i = ((p[0] - lo[0]) / cell_m)
        .floor()
        .clamp(0.0, (nx - 1) as f64) as usize;
    let j = ((p[1] - lo[1]) / cell_m)
        .floor()
        .clamp(0.0, (ny - 1) as f64) as usize;
    (i, j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn grid_search_equals_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut segs = Vec::new();
        let mut p = [0.0, 0.0];
        for _ in 0..500 {
            let q = [
                p[0] + rng.gen_range(-5.0..5.0),
                p[1] + rng.gen_range(-5.0..5.0),
            ];
            segs.push([p[0], p[1], q[0], q[1]]);
            p = q;
        }
        let index = SegmentIndex::new(segs.clone());
        for _ in 0..2000 {
            let q = [rng.gen_range(-150.0..150.0), rng.gen_range(-150.0..150.0)];
            let brute = segs
                .iter()
                .map(|s| point_segment_distance(q, s))
                .fold(f64::INFINITY, f64::min);
            assert!((index.distance(q) - brute).abs() < 1e-12, "{q:?}");
        }
    }
}
