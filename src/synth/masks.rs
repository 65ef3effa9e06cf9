//! Full-resolution renders of a synthetic world by ray casting (labels and shaded RGB) and the
//! SAM3-like errors of its island masks.
//!
//! Mask error model: the clean mask's signed distance to its boundary (pixels, positive inside)
//! is compared with a smooth random threshold field, so the boundary moves along its normal by
//! `bias + jitter(u, v)`: a per-frame dilation (bias > 0) or erosion, plus a smooth jitter of a few
//! pixels. False blobs are discs painted at random water pixels.

use super::edt::squared_distance_to;
use super::noise::{normal, rng_for, Stream, ValueNoise};
use super::raycast::{cast, hit_color};
use super::world::{Label, World};
use super::MaskNoiseConfig;
use crate::method::camera::Camera;
use crate::method::mask::Mask;
use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, Poisson};
use rayon::prelude::*;

/// What a pixel's ray meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum PixelClass {
    /// Nothing (above the horizon).
    Sky = 0,
    /// The sea surface.
    Water = 1,
    /// Land, buildings or piers.
    Island = 2,
    /// A neighbouring island or the mainland: island in the mask too.
    Surroundings = 3,
}

/// A ray-cast frame at the camera's image size.
#[derive(Debug, Clone)]
pub struct FrameRender {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Row-major class of each pixel (its centre's ray).
    pub classes: Vec<PixelClass>,
    /// Row-major shaded colours, when asked for.
    pub rgb: Option<Vec<[u8; 3]>>,
}

impl FrameRender {
    /// The clean island mask (the island and its surroundings).
    pub fn clean_mask(&self) -> Mask {
        let bits = self
            .classes
            .iter()
            .map(|c| matches!(c, PixelClass::Island | PixelClass::Surroundings))
            .collect();
        Mask::new(self.width, self.height, bits)
            .unwrap_or_else(|| Mask::empty(self.width, self.height))
    }

    /// Fraction of the pixels that show a neighbouring island or the mainland.
    pub fn surroundings_coverage(&self) -> f64 {
        let n = self
            .classes
            .iter()
            .filter(|c| **c == PixelClass::Surroundings)
            .count();
        n as f64 / self.classes.len().max(1) as f64
    }
}

/// Casts one ray per pixel centre of `camera` (ENU), rows in parallel. Island pixels are those
/// whose ray meets land, a building, a pier, a neighbouring island or the mainland.
///
/// ```
/// use atoll::synth::{build_world, plan_orbit, OrbitConfig, WorldConfig};
/// use atoll::synth::masks::render_frame;
/// use geo::{polygon, MultiPolygon};
/// let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
///                   (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
/// let world = build_world(&MultiPolygon(vec![sq]), &WorldConfig::default(), 1).unwrap();
/// let cfg = OrbitConfig { frames: 4, width: 160, height: 90, ..OrbitConfig::default() };
/// let orbit = plan_orbit(&world, &cfg).unwrap();
/// let frame = render_frame(&world, &orbit.cameras[0], false);
/// let cover = frame.clean_mask().coverage();
/// assert!(cover > 0.1 && cover < 0.9); // the island fills part of the view
/// ```
pub fn render_frame(world: &World, camera: &Camera, with_rgb: bool) -> FrameRender {
    let k = camera.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let hf = &world.heightfield;
    let r = camera.pose.rotation;
    let o = camera.pose.centre;
    let mut classes = vec![PixelClass::Sky; w * h];
    let mut rgb = if with_rgb {
        vec![[0u8; 3]; w * h]
    } else {
        Vec::new()
    };
    let sky = |v: usize| {
        let t = v as f64 / h.max(1) as f64;
        [(150.0 + 60.0 * t) as u8, (185.0 + 40.0 * t) as u8, 230]
    };
    let row_work = |v: usize, crow: &mut [PixelClass], mut prow: Option<&mut [[u8; 3]]>| {
        for (u, c) in crow.iter_mut().enumerate() {
            let dc = Vector3::new(
                (u as f64 + 0.5 - k.cx) / k.fx,
                (v as f64 + 0.5 - k.cy) / k.fy,
                1.0,
            );
            let ray = r * dc;
            let hit = cast(hf, &o, &ray);
            *c = match hit.map(|h| h.label) {
                None => PixelClass::Sky,
                Some(Label::Neighbour | Label::Mainland) => PixelClass::Surroundings,
                Some(l) if l.is_island() => PixelClass::Island,
                Some(_) => PixelClass::Water,
            };
            if let Some(p) = prow.as_deref_mut() {
                p[u] = match hit {
                    None => sky(v),
                    Some(hit) => hit_color(hf, &hit, &o, &ray, world.peak_height_m),
                };
            }
        }
    };
    if with_rgb {
        classes
            .par_chunks_mut(w)
            .zip(rgb.par_chunks_mut(w))
            .enumerate()
            .for_each(|(v, (crow, prow))| row_work(v, crow, Some(prow)));
    } else {
        classes
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(v, crow)| row_work(v, crow, None));
    }
    FrameRender {
        width: k.width,
        height: k.height,
        classes,
        rgb: with_rgb.then_some(rgb),
    }
}

/// The noisy mask of frame `index` and what was drawn: (mask, bias in pixels, false blobs).
///
/// ```
/// use atoll::synth::masks::{noisy_mask, FrameRender, PixelClass};
/// use atoll::synth::MaskNoiseConfig;
/// // A 40 × 20 frame: island on the left half, water on the right.
/// let classes = (0..800).map(|i| if i % 40 < 20 { PixelClass::Island } else { PixelClass::Water }).collect();
/// let f = FrameRender { width: 40, height: 20, classes, rgb: None };
/// let (m, _, _) = noisy_mask(&f, &MaskNoiseConfig::none(), 1, 0);
/// assert_eq!(m, f.clean_mask()); // no error configured: the clean mask, pixel for pixel
/// ```
pub fn noisy_mask(
    frame: &FrameRender,
    cfg: &MaskNoiseConfig,
    seed: u64,
    index: usize,
) -> (Mask, f64, usize) {
    let clean = frame.clean_mask();
    if cfg.is_none() {
        return (clean, 0.0, 0);
    }
    let mut rng = rng_for(seed, Stream::Mask, index as u64);
    let (w, h) = (frame.width as usize, frame.height as usize);
    let bias = cfg.bias_sd_px * normal(&mut rng);
    let jitter = ValueNoise::new(&mut rng, w as f64, h as f64, cfg.jitter_wavelength_px);
    let inside = clean.bits();
    let outside: Vec<bool> = inside.iter().map(|b| !b).collect();
    let d_in = squared_distance_to(&outside, w, h);
    let d_out = squared_distance_to(inside, w, h);
    let mut bits = vec![false; w * h];
    let reach = (cfg.jitter_px + bias.abs() + 1.0) as f32;
    bits.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
        for (u, b) in row.iter_mut().enumerate() {
            let k = v * w + u;
            // Signed distance to the boundary between pixel centres, positive inside.
            let sd = if inside[k] {
                d_in[k].sqrt() - 0.5
            } else {
                0.5 - d_out[k].sqrt()
            };
            *b = if sd.abs() > reach {
                inside[k]
            } else {
                let j = cfg.jitter_px * jitter.sample(u as f64 + 0.5, v as f64 + 0.5);
                f64::from(sd) + bias + j > 0.0
            };
        }
    });
    // False blobs: discs centred on random water pixels.
    let count = if cfg.blob_rate > 0.0 {
        Poisson::new(cfg.blob_rate)
            .map(|p| p.sample(&mut rng) as usize)
            .unwrap_or(0)
            .min(100)
    } else {
        0
    };
    let mut drawn = 0;
    for _ in 0..count {
        let radius: f64 = rng.gen_range(cfg.blob_radius_px[0]..=cfg.blob_radius_px[1]);
        let centre = (0..200)
            .map(|_| rng.gen_range(0..w * h))
            .find(|k| frame.classes[*k] == PixelClass::Water);
        let Some(c) = centre else { continue };
        let (cu, cv) = ((c % w) as f64 + 0.5, (c / w) as f64 + 0.5);
        let (u0, u1) = (
            (cu - radius).floor().max(0.0) as usize,
            ((cu + radius).ceil() as usize).min(w),
        );
        let (v0, v1) = (
            (cv - radius).floor().max(0.0) as usize,
            ((cv + radius).ceil() as usize).min(h),
        );
        for v in v0..v1 {
            for u in u0..u1 {
                let (du, dv) = (u as f64 + 0.5 - cu, v as f64 + 0.5 - cv);
                if du * du + dv * dv <= radius * radius {
                    bits[v * w + u] = true;
                }
            }
        }
        drawn += 1;
    }
    let mask = Mask::new(frame.width, frame.height, bits).unwrap_or(clean);
    (mask, bias, drawn)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc_frame(w: usize, h: usize, r: f64) -> FrameRender {
        let classes = (0..w * h)
            .map(|k| {
                let (u, v) = (
                    (k % w) as f64 + 0.5 - w as f64 / 2.0,
                    (k / w) as f64 + 0.5 - h as f64 / 2.0,
                );
                if u * u + v * v <= r * r {
                    PixelClass::Island
                } else {
                    PixelClass::Water
                }
            })
            .collect();
        FrameRender {
            width: w as u32,
            height: h as u32,
            classes,
            rgb: None,
        }
    }

    #[test]
    fn bias_dilates_and_erodes() {
        let f = disc_frame(200, 200, 50.0);
        let clean = f.clean_mask().coverage();
        let cfg = MaskNoiseConfig {
            jitter_px: 0.0,
            bias_sd_px: 3.0,
            blob_rate: 0.0,
            ..MaskNoiseConfig::default()
        };
        let (mut grew, mut shrank) = (false, false);
        for i in 0..20 {
            let (m, bias, _) = noisy_mask(&f, &cfg, 5, i);
            // Area of a disc of radius 50 + bias, within a pixel ring.
            let expected = std::f64::consts::PI * (50.0 + bias).powi(2) / 40_000.0;
            let got = m.coverage();
            assert!(
                (got - expected).abs() < 2.0 * std::f64::consts::PI * 51.0 / 40_000.0,
                "{bias}: {got} vs {expected}"
            );
            grew |= bias > 1.0 && got > clean;
            shrank |= bias < -1.0 && got < clean;
        }
        assert!(grew && shrank);
    }

    #[test]
    fn jitter_moves_the_boundary_by_at_most_its_amplitude() {
        let f = disc_frame(160, 120, 40.0);
        let cfg = MaskNoiseConfig {
            jitter_px: 3.0,
            bias_sd_px: 0.0,
            blob_rate: 0.0,
            ..MaskNoiseConfig::default()
        };
        let (m, _, _) = noisy_mask(&f, &cfg, 2, 0);
        let clean = f.clean_mask();
        assert_ne!(m, clean);
        for v in 0..120u32 {
            for u in 0..160u32 {
                let r = ((f64::from(u) + 0.5 - 80.0).powi(2) + (f64::from(v) + 0.5 - 60.0).powi(2))
                    .sqrt();
                if (r - 40.0).abs() > 4.5 {
                    assert_eq!(m.get(u, v), clean.get(u, v), "{u},{v}");
                }
            }
        }
    }

    #[test]
    fn blobs_fall_on_water_only() {
        let f = disc_frame(120, 80, 20.0);
        let cfg = MaskNoiseConfig {
            jitter_px: 0.0,
            bias_sd_px: 0.0,
            blob_rate: 5.0,
            ..MaskNoiseConfig::default()
        };
        let (m, _, blobs) = noisy_mask(&f, &cfg, 8, 1);
        assert!(blobs > 0);
        assert!(m.coverage() > f.clean_mask().coverage());
        // Never removes island.
        assert!(f
            .clean_mask()
            .bits()
            .iter()
            .zip(m.bits())
            .all(|(c, n)| !c || *n));
    }
}
