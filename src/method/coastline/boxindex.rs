//! A uniform bucket grid over bounding boxes, for "which boxes hold this point" queries.

/// Bounding boxes `[min_x, min_y, max_x, max_y]` bucketed on a uniform grid of about as many
/// buckets as boxes (at most 1024 × 1024).
pub(crate) struct BoxIndex {
    lo: [f64; 2],
    bucket: f64,
    nx: usize,
    ny: usize,
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl BoxIndex {
    /// Index of `boxes` (boxes with non-finite corners are never returned).
    pub(crate) fn new(boxes: &[[f64; 4]]) -> BoxIndex {
        let finite = |b: &[f64; 4]| b.iter().all(|v| v.is_finite()) && b[0] <= b[2] && b[1] <= b[3];
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for b in boxes.iter().filter(|b| finite(b)) {
            lo = [lo[0].min(b[0]), lo[1].min(b[1])];
            hi = [hi[0].max(b[2]), hi[1].max(b[3])];
        }
        if !(lo[0].is_finite() && hi[0].is_finite()) {
            return BoxIndex {
                lo: [0.0; 2],
                bucket: 1.0,
                nx: 1,
                ny: 1,
                starts: vec![0, 0],
                items: Vec::new(),
            };
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
        let per_side = ((boxes.len() as f64).sqrt().ceil() as usize).clamp(1, 1024);
        let bucket = span / per_side as f64;
        let nx = (((hi[0] - lo[0]) / bucket) as usize + 1).min(per_side + 1);
        let ny = (((hi[1] - lo[1]) / bucket) as usize + 1).min(per_side + 1);
        let mut index = BoxIndex {
            lo,
            bucket,
            nx,
            ny,
            starts: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        let ranges: Vec<Option<[usize; 4]>> = boxes
            .iter()
            .map(|b| {
                finite(b).then(|| {
                    let (x0, y0) = index.cell([b[0], b[1]]);
                    let (x1, y1) = index.cell([b[2], b[3]]);
                    [x0, y0, x1, y1]
                })
            })
            .collect();
        for r in ranges.iter().flatten() {
            for y in r[1]..=r[3] {
                for x in r[0]..=r[2] {
                    index.starts[y * nx + x + 1] += 1;
                }
            }
        }
        for k in 0..nx * ny {
            index.starts[k + 1] += index.starts[k];
        }
        let mut fill = index.starts.clone();
        index.items = vec![0; index.starts[nx * ny] as usize];
        for (i, r) in ranges.iter().enumerate() {
            let Some(r) = r else { continue };
            for y in r[1]..=r[3] {
                for x in r[0]..=r[2] {
                    let slot = &mut fill[y * nx + x];
                    index.items[*slot as usize] = i as u32;
                    *slot += 1;
                }
            }
        }
        index
    }

    fn cell(&self, p: [f64; 2]) -> (usize, usize) {
        let f = |v: f64, lo: f64, n: usize| (((v - lo) / self.bucket).max(0.0) as usize).min(n - 1);
        (f(p[0], self.lo[0], self.nx), f(p[1], self.lo[1], self.ny))
    }

    /// Boxes whose bucket holds `p` (a superset of the boxes containing it).
    pub(crate) fn candidates(&self, p: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let outside = !(p[0].is_finite() && p[1].is_finite());
        let (x, y) = self.cell(if outside { self.lo } else { p });
        let k = y * self.nx + x;
        let range = if outside {
            0..0
        } else {
            self.starts[k] as usize..self.starts[k + 1] as usize
        };
        self.items[range].iter().map(|&i| i as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn candidates_hold_every_containing_box() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let boxes: Vec<[f64; 4]> = (0..300)
            .map(|_| {
                let (x, y) = (rng.gen_range(-100.0..100.0), rng.gen_range(-100.0..100.0));
                let (w, h) = (rng.gen_range(0.0..30.0), rng.gen_range(0.0..5.0));
                [x, y, x + w, y + h]
            })
            .collect();
        let index = BoxIndex::new(&boxes);
        for _ in 0..2000 {
            let p = [rng.gen_range(-120.0..140.0), rng.gen_range(-120.0..120.0)];
            let got: std::collections::BTreeSet<usize> = index.candidates(p).collect();
            for (i, b) in boxes.iter().enumerate() {
                if p[0] >= b[0] && p[0] <= b[2] && p[1] >= b[1] && p[1] <= b[3] {
                    assert!(got.contains(&i), "{p:?} in box {i}");
                }
            }
        }
    }
}
