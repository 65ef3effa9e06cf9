//! Seeded random streams and smooth random fields shared by the synthetic stages.
//!
//! Every stage and frame draws from its own ChaCha8 stream, so parallel code gives the same
//! numbers whatever the thread schedule: same seed, same scene, byte for byte.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// The random streams of a scene; each stage has a fixed number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Terrain bumps, buildings, piers.
    World = 1,
    /// Pose drift of the reconstruction.
    Drift = 2,
    /// The similarity from ENU to the reconstruction frame.
    Similarity = 3,
    /// Per-frame pointmap noise, confidence and thinning.
    Pointmap = 4,
    /// Per-frame mask error.
    Mask = 5,
}

/// The ChaCha8 generator of stream `stream`, item `index` (a frame number, or 0), for `seed`.
///
/// ```
/// use atoll::synth::noise::{rng_for, Stream};
/// use rand::Rng;
/// let a: u64 = rng_for(7, Stream::Mask, 3).gen();
/// let b: u64 = rng_for(7, Stream::Mask, 3).gen();
/// let c: u64 = rng_for(7, Stream::Mask, 4).gen();
/// assert_eq!(a, b);
/// assert_ne!(a, c);
/// ```
pub fn rng_for(seed: u64, stream: Stream, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((stream as u64) << 40) | (index & ((1 << 40) - 1)));
    rng
}

/// A standard normal draw.
pub fn normal(rng: &mut impl Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// Smooth 2-D value noise in [−1, 1]: uniform random values on a square lattice of spacing
/// `wavelength`, blended with a smoothstep. Coordinates are in the caller's unit (metres or
/// pixels) measured from the field's origin.
#[derive(Debug, Clone)]
pub struct ValueNoise {
    nx: usize,
    ny: usize,
    inv_wavelength: f64,
    values: Vec<f32>,
}

impl ValueNoise {
    /// A field covering `[0, extent_x] × [0, extent_y]` (beyond it the edge values repeat).
    ///
    /// ```
    /// use atoll::synth::noise::{rng_for, Stream, ValueNoise};
    /// let f = ValueNoise::new(&mut rng_for(1, Stream::World, 0), 100.0, 50.0, 10.0);
    /// let v = f.sample(12.5, 40.0); // metres from the field's origin
    /// assert!((-1.0..=1.0).contains(&v));
    /// ```
    pub fn new(rng: &mut impl Rng, extent_x: f64, extent_y: f64, wavelength: f64) -> ValueNoise {
        let wavelength = if wavelength > 0.0 { wavelength } else { 1.0 };
        let cells = |e: f64| ((e.max(0.0) / wavelength).ceil() as usize).clamp(1, 1 << 14) + 2;
        let (nx, ny) = (cells(extent_x), cells(extent_y));
        let values = (0..nx * ny).map(|_| rng.gen_range(-1.0f32..=1.0)).collect();
        ValueNoise {
            nx,
            ny,
            inv_wavelength: 1.0 / wavelength,
            values,
        }
    }

    /// The field's value at (x, y).
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        let gx = (x * self.inv_wavelength).clamp(0.0, (self.nx - 2) as f64);
        let gy = (y * self.inv_wavelength).clamp(0.0, (self.ny - 2) as f64);
        let (i, j) = (gx.floor() as usize, gy.floor() as usize);
        let (i, j) = (i.min(self.nx - 2), j.min(self.ny - 2));
        let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
        let (fx, fy) = (smooth(gx - i as f64), smooth(gy - j as f64));
        let at = |a: usize, b: usize| f64::from(self.values[b * self.nx + a]);
        let top = at(i, j) + (at(i + 1, j) - at(i, j)) * fx;
        let bottom = at(i, j + 1) + (at(i + 1, j + 1) - at(i, j + 1)) * fx;
        top + (bottom - top) * fy
    }
}

/// A smooth zero-mean random walk over `n` frames with the given RMS: Gaussian increments,
/// cumulated, smoothed by a Gaussian kernel of `smoothing_frames` (standard deviation), mean
/// removed and rescaled. All zeros when `rms` is 0 or `n < 2`.
///
/// ```
/// use atoll::synth::noise::{rng_for, smooth_walk, Stream};
/// let w = smooth_walk(&mut rng_for(3, Stream::Drift, 0), 50, 5.0, 0.1);
/// let rms = (w.iter().map(|v| v * v).sum::<f64>() / 50.0).sqrt();
/// assert!((rms - 0.1).abs() < 1e-9);
/// ```
pub fn smooth_walk(rng: &mut impl Rng, n: usize, smoothing_frames: f64, rms: f64) -> Vec<f64> {
    let steps: Vec<f64> = (0..n).map(|_| normal(rng)).collect();
    if rms == 0.0 || n < 2 {
        return vec![0.0; n];
    }
    let mut walk = Vec::with_capacity(n);
    let mut acc = 0.0;
    for s in steps {
        acc += s;
        walk.push(acc);
    }
    let smoothed: Vec<f64> = if smoothing_frames > 0.0 {
        let half = (3.0 * smoothing_frames).ceil() as isize;
        (0..n as isize)
            .map(|i| {
                let (mut sum, mut wsum) = (0.0, 0.0);
                for k in -half..=half {
                    let j = (i + k).clamp(0, n as isize - 1) as usize;
                    let w = (-0.5 * (k as f64 / smoothing_frames).powi(2)).exp();
                    sum += w * walk[j];
                    wsum += w;
                }
                sum / wsum
            })
            .collect()
    } else {
        walk
    };
    let mean = smoothed.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = smoothed.iter().map(|v| v - mean).collect();
    let r = (centred.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    if r <= 0.0 {
        return vec![0.0; n];
    }
    centred.iter().map(|v| v / r * rms).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_noise_is_smooth_and_bounded() {
        let f = ValueNoise::new(&mut rng_for(5, Stream::World, 0), 200.0, 200.0, 20.0);
        let mut max_step: f64 = 0.0;
        for i in 0..2000 {
            let x = i as f64 * 0.1;
            let (a, b) = (f.sample(x, 37.0), f.sample(x + 0.1, 37.0));
            assert!((-1.0..=1.0).contains(&a));
            max_step = max_step.max((a - b).abs());
        }
        // Lipschitz bound: slope ≤ 1.5 · 2 / wavelength per unit, per coordinate.
        assert!(max_step <= 0.1 * 3.0 / 20.0 + 1e-12, "{max_step}");
        // Far outside the extent the edge values are reused, never out of range.
        assert!((-1.0..=1.0).contains(&f.sample(-1e9, 1e9)));
    }

    #[test]
    fn smooth_walk_is_smooth() {
        let w = smooth_walk(&mut rng_for(9, Stream::Drift, 1), 120, 8.0, 1.0);
        let mean = w.iter().sum::<f64>() / 120.0;
        assert!(mean.abs() < 1e-9);
        let max_jump = w
            .windows(2)
            .map(|p| (p[1] - p[0]).abs())
            .fold(0.0, f64::max);
        assert!(max_jump < 0.5, "{max_jump}");
        assert_eq!(
            smooth_walk(&mut rng_for(9, Stream::Drift, 1), 1, 8.0, 1.0),
            vec![0.0]
        );
        assert!(smooth_walk(&mut rng_for(9, Stream::Drift, 1), 10, 8.0, 0.0)
            .iter()
            .all(|v| *v == 0.0));
    }
}
