//! Exact Euclidean distance transform of a binary raster (Felzenszwalb & Huttenlocher, 2012),
//! linear in the number of cells. Used for the distance from the shore inland and for the
//! signed distance to a mask's boundary.

use rayon::prelude::*;

/// Squared distance standing in for "no feature yet" (finite, so the lower envelope's
/// arithmetic never meets ∞ − ∞).
const FAR: f64 = 1e20;

/// Squared Euclidean distance, in cells², from each cell centre of a `width` × `height`
/// row-major raster to the nearest cell whose flag is `true` (0 on such cells; about 1e20 when
/// there is none).
///
/// ```
/// use atoll::synth::edt::squared_distance_to;
/// // One feature cell at the left end of a 4 × 1 row: distances 0, 1, 2, 3 cells.
/// let d = squared_distance_to(&[true, false, false, false], 4, 1);
/// assert_eq!(d, vec![0.0, 1.0, 4.0, 9.0]);
/// ```
pub fn squared_distance_to(features: &[bool], width: usize, height: usize) -> Vec<f32> {
    let n = width * height;
    if n == 0 || features.len() != n {
        return Vec::new();
    }
    // Pass 1: columns, stored transposed (one column per chunk).
    let mut columns = vec![0.0f64; n];
    columns.par_chunks_mut(height).enumerate().for_each_init(
        || Scratch::new(height),
        |s, (x, col)| {
            for (y, f) in s.f.iter_mut().enumerate() {
                *f = if features[y * width + x] { 0.0 } else { FAR };
            }
            s.run(col);
        },
    );
    // Pass 2: rows.
    let mut out = vec![0.0f32; n];
    out.par_chunks_mut(width).enumerate().for_each_init(
        || (Scratch::new(width), vec![0.0f64; width]),
        |(s, d), (y, row)| {
            for (x, f) in s.f.iter_mut().enumerate() {
                *f = columns[x * height + y];
            }
            s.run(d);
            for (o, v) in row.iter_mut().zip(d.iter()) {
                *o = *v as f32;
            }
        },
    );
    out
}

/// Working storage of the 1-D transform (lower envelope of parabolas).
struct Scratch {
    f: Vec<f64>,
    v: Vec<usize>,
    z: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Scratch {
        Scratch {
            f: vec![0.0; n],
            v: vec![0; n],
            z: vec![0.0; n + 1],
        }
    }

    /// 1-D squared distance transform of `self.f` into `d` (same length).
    fn run(&mut self, d: &mut [f64]) {
        let n = self.f.len();
        if n == 0 {
            return;
        }
        let (f, v, z) = (&self.f, &mut self.v, &mut self.z);
        let mut k = 0usize;
        v[0] = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        for q in 1..n {
            let qf = q as f64;
            // z[0] = -inf, so the search stops at k = 0 at the latest (s > z[0]).
            let mut s;
            loop {
                let p = v[k];
                let pf = p as f64;
                s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
                if s > z[k] || k == 0 {
                    break;
                }
                k -= 1;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        k = 0;
        for (q, out) in d.iter_mut().enumerate().take(n) {
            let qf = q as f64;
            while z[k + 1] < qf {
                k += 1;
            }
            let p = v[k] as f64;
            *out = ((qf - p) * (qf - p) + f[v[k]]).min(FAR);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (w, h, p) in [
            (17, 9, 0.05),
            (31, 23, 0.2),
            (5, 40, 0.5),
            (1, 12, 0.3),
            (12, 1, 0.3),
        ] {
            let feats: Vec<bool> = (0..w * h).map(|_| rng.gen_bool(p)).collect();
            let d = squared_distance_to(&feats, w, h);
            for y in 0..h {
                for x in 0..w {
                    let mut best = FAR;
                    for yy in 0..h {
                        for xx in 0..w {
                            if feats[yy * w + xx] {
                                let dx = x as f64 - xx as f64;
                                let dy = y as f64 - yy as f64;
                                best = best.min(dx * dx + dy * dy);
                            }
                        }
                    }
                    let got = f64::from(d[y * w + x]);
                    assert!(
                        (got - best).abs() <= 1e-6 * best.max(1.0),
                        "{w}x{h} at {x},{y}: {got} vs {best}"
                    );
                }
            }
        }
    }

    #[test]
    fn no_features_is_far_and_bad_input_is_empty() {
        let d = squared_distance_to(&[false; 6], 3, 2);
        assert!(d.iter().all(|v| *v > 1e19));
        assert!(squared_distance_to(&[true; 5], 3, 2).is_empty());
    }
}
