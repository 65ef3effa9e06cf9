//! Pi-Long-like reconstruction of a synthetic world: per-frame pointmaps by ray casting at the
//! model resolution, with smooth pose drift, relative depth noise, an optional systematic depth
//! scale bias, floaters, a confidence per point, Pi-Long's confidence filter and random thinning.
//!
//! Points are produced in the drifted ENU frame; the caller maps them (and the poses) into the
//! reconstruction's random similarity frame.

use super::noise::{normal, rng_for, smooth_walk, Stream};
use super::raycast::{cast, hit_color};
use super::truth::PointStats;
use super::world::Label;
use super::world::World;
use super::ReconstructionConfig;
use crate::method::align::Sim3;
use crate::method::camera::Camera;
use nalgebra::{Rotation3, Vector3};
use rand::Rng;

/// Smooth drift for `n` frames: per frame a small similarity about `target` (ENU metres),
/// `x ↦ target + scale · rotation · (x − target) + translation`, applied alike to the frame's
/// points and to its pose (the pose stays rigid: the scale moves its centre only). Each of the
/// three rotation angles, three translations and the log-scale is an independent
/// [`smooth_walk`] with the configured RMS (translation as a fraction of `distance_m`).
///
/// ```
/// use atoll::synth::cloud::plan_drift;
/// use atoll::synth::ReconstructionConfig;
/// use nalgebra::Vector3;
/// let d = plan_drift(30, &ReconstructionConfig::default(), 500.0, Vector3::zeros(), 1);
/// assert_eq!(d.len(), 30);
/// assert!(d.iter().all(|f| f.translation.norm() < 10.0)); // metres: RMS 0.2% of 500 m per axis
/// assert!(d.iter().all(|f| (f.scale - 1.0).abs() < 0.01));
/// ```
pub fn plan_drift(
    n: usize,
    cfg: &ReconstructionConfig,
    distance_m: f64,
    target: Vector3<f64>,
    seed: u64,
) -> Vec<Sim3> {
    let mut rng = rng_for(seed, Stream::Drift, 0);
    let s = cfg.drift_smoothing_frames;
    let rot = cfg.drift_rotation_deg.to_radians();
    let tr = cfg.drift_translation_frac * distance_m;
    let mut walk = |rms: f64| smooth_walk(&mut rng, n, s, rms);
    let (rx, ry, rz) = (walk(rot), walk(rot), walk(rot));
    let (tx, ty, tz) = (walk(tr), walk(tr), walk(tr));
    let ls = walk(cfg.drift_scale_frac);
    // One log-scale step per chunk, drawn after the walks so that scenes without chunk errors
    // keep their drift.
    let chunk_ls: Vec<f64> = match cfg.chunk_frames {
        0 => Vec::new(),
        c => (0..n.div_ceil(c))
            .map(|_| cfg.chunk_scale_frac * normal(&mut rng))
            .collect(),
    };
    (0..n)
        .map(|i| {
            let rotation = Rotation3::new(Vector3::new(rx[i], ry[i], rz[i])).into_inner();
            let chunk = chunk_ls
                .get(i / cfg.chunk_frames.max(1))
                .copied()
                .unwrap_or(0.0);
            let scale = (ls[i] + chunk).exp();
            let translation =
                target - scale * (rotation * target) + Vector3::new(tx[i], ty[i], tz[i]);
            Sim3 {
                scale,
                rotation,
                translation,
            }
        })
        .collect()
}

/// One frame's reconstructed points, in the drifted ENU frame (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FramePoints {
    /// Positions.
    pub positions: Vec<Vector3<f64>>,
    /// Colours.
    pub colors: Vec<[u8; 3]>,
    /// Counts.
    pub stats: PointStats,
}

/// What every frame of one scene's reconstruction shares.
#[derive(Debug, Clone, Copy)]
pub struct PointmapSetup<'a> {
    /// The scene.
    pub world: &'a World,
    /// The model's input size, pixels.
    pub model_size: [u32; 2],
    /// Noise, filtering and thinning.
    pub cfg: &'a ReconstructionConfig,
    /// The farthest hit that gives a point, metres.
    pub max_range_m: f64,
    /// Seed of the scene's random streams.
    pub seed: u64,
}

/// The pointmap of frame `index`: one ray per model-size pixel centre through the true camera
/// `camera` (ENU), the depth bias (depth × `1 + depth_bias`), depth noise and floaters along each
/// ray, the drift `drift` applied, then the
/// confidence filter (below `conf_filter_factor` × the frame's mean confidence is dropped) and
/// thinning to `keep`. `model_size` is the model's input size in pixels; `max_range_m` the
/// farthest hit that gives a point. Random draws come from the frame's own stream of `seed`.
///
/// ```
/// use atoll::synth::{build_world, plan_orbit, OrbitConfig, ReconstructionConfig, WorldConfig};
/// use atoll::synth::cloud::{reconstruct_frame, PointmapSetup};
/// use atoll::method::align::Sim3;
/// use geo::{polygon, MultiPolygon};
/// let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
///                   (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
/// let world = build_world(&MultiPolygon(vec![sq]), &WorldConfig::default(), 1).unwrap();
/// let orbit = plan_orbit(&world, &OrbitConfig { frames: 4, ..OrbitConfig::default() }).unwrap();
/// let cfg = ReconstructionConfig { keep: 1.0, ..ReconstructionConfig::default() };
/// let pts = reconstruct_frame(&PointmapSetup { world: &world, model_size: [126, 70], cfg: &cfg, max_range_m: 1e4, seed: 1 }, &orbit.cameras[0], &Sim3::identity(), 0);
/// assert_eq!(pts.stats.rays, 126 * 70);
/// assert!(pts.stats.kept_island > 1000); // the island fills much of the frame
/// ```
pub fn reconstruct_frame(
    setup: &PointmapSetup<'_>,
    camera: &Camera,
    drift: &Sim3,
    index: usize,
) -> FramePoints {
    let PointmapSetup {
        world,
        model_size,
        cfg,
        max_range_m,
        seed,
    } = *setup;
    let mut rng = rng_for(seed, Stream::Pointmap, index as u64);
    let k = camera.intrinsics.scaled_to(model_size[0], model_size[1]);
    let hf = &world.heightfield;
    let r = camera.pose.rotation;
    let o = camera.pose.centre;
    struct Raw {
        p: Vector3<f64>,
        conf: f64,
        color: [u8; 3],
        island: bool,
        other_land: bool,
        floater: bool,
    }
    let bias = 1.0 + cfg.depth_bias;
    let mut raw = Vec::new();
    let mut stats = PointStats {
        rays: u64::from(model_size[0]) * u64::from(model_size[1]),
        ..PointStats::default()
    };
    for v in 0..model_size[1] {
        for u in 0..model_size[0] {
            // Ray through the pixel centre; with z = 1 in camera axes, t is the depth.
            let dc = Vector3::new(
                (f64::from(u) + 0.5 - k.cx) / k.fx,
                (f64::from(v) + 0.5 - k.cy) / k.fy,
                1.0,
            );
            let Some(hit) = cast(hf, &o, &(r * dc)) else {
                continue;
            };
            if hit.t * dc.norm() > max_range_m {
                continue;
            }
            stats.hits += 1;
            let island = hit.label.is_island();
            let (sigma, [cm, cs]) = if island {
                (cfg.depth_noise_land, cfg.conf_land)
            } else {
                (cfg.depth_noise_sea, cfg.conf_sea)
            };
            let floater = cfg.floater_fraction > 0.0 && rng.gen_bool(cfg.floater_fraction);
            // The biased depth: exactly the true one when there is no bias.
            let biased = hit.t * bias;
            let depth = if floater {
                biased * rng.gen_range(0.2..0.95)
            } else {
                biased * (1.0 + sigma * normal(&mut rng))
            };
            let conf = (cm + cs * normal(&mut rng)).clamp(0.0, 1.0);
            let p = drift.apply(&camera.pose.camera_to_world(&(dc * depth)));
            let color = hit_color(hf, &hit, &o, &(r * dc), world.peak_height_m);
            raw.push(Raw {
                p,
                conf,
                color,
                island,
                other_land: matches!(hit.label, Label::Neighbour | Label::Mainland),
                floater,
            });
        }
    }
    let mean = if raw.is_empty() {
        0.0
    } else {
        raw.iter().map(|p| p.conf).sum::<f64>() / raw.len() as f64
    };
    let threshold = cfg.conf_filter_factor * mean;
    let mut out = FramePoints::default();
    for p in raw {
        if p.conf < threshold {
            continue;
        }
        stats.confident += 1;
        if cfg.keep < 1.0 && !rng.gen_bool(cfg.keep) {
            continue;
        }
        stats.kept += 1;
        stats.kept_island += u64::from(p.island && !p.floater);
        stats.kept_sea += u64::from(!p.island && !p.floater);
        stats.kept_floaters += u64::from(p.floater);
        stats.kept_other_land += u64::from(p.other_land && !p.floater);
        out.positions.push(p.p);
        out.colors.push(p.color);
    }
    out.stats = stats;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{build_world, plan_orbit, OrbitConfig, SynthConfig, WorldConfig};
    use geo::{polygon, MultiPolygon};

    fn scene() -> (World, Vec<Camera>) {
        let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
                          (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
        let world = build_world(&MultiPolygon(vec![sq]), &WorldConfig::default(), 1).unwrap();
        let orbit = plan_orbit(
            &world,
            &OrbitConfig {
                frames: 6,
                ..OrbitConfig::default()
            },
        )
        .unwrap();
        (world, orbit.cameras)
    }

    /// The pointmap settings of these tests: no range limit to speak of (100 km).
    fn setup<'a>(
        world: &'a World,
        cfg: &'a ReconstructionConfig,
        model_size: [u32; 2],
        seed: u64,
    ) -> PointmapSetup<'a> {
        PointmapSetup {
            world,
            model_size,
            cfg,
            max_range_m: 1e5,
            seed,
        }
    }

    /// The clean reconstruction settings with every point kept (no filter, no thinning).
    fn clean_keep_all() -> ReconstructionConfig {
        let cfg = SynthConfig {
            clean: true,
            ..SynthConfig::default()
        }
        .effective()
        .reconstruction;
        ReconstructionConfig {
            keep: 1.0,
            conf_filter_factor: 0.0,
            ..cfg
        }
    }

    #[test]
    fn clean_points_lie_on_the_surface() {
        let (world, cams) = scene();
        let cfg = clean_keep_all();
        let pts = reconstruct_frame(
            &setup(&world, &cfg, [126, 70], 3),
            &cams[2],
            &Sim3::identity(),
            2,
        );
        assert_eq!(pts.stats.kept, pts.stats.hits);
        assert_eq!(pts.stats.kept_floaters, 0);
        let hf = &world.heightfield;
        for p in &pts.positions {
            // Every point is on the sea plane, a column top or a column wall.
            if p.z.abs() < 1e-6 {
                continue;
            }
            let k = hf.cell_at(p.x, p.y);
            let on_top = k.is_some_and(|k| (f64::from(hf.heights[k]) - p.z).abs() < 1e-6);
            let near_wall = [(-1e-6, 0.0), (1e-6, 0.0), (0.0, -1e-6), (0.0, 1e-6)]
                .iter()
                .any(|(dx, dy)| {
                    hf.cell_at(p.x + dx, p.y + dy)
                        .is_some_and(|k| f64::from(hf.heights[k]) + 1e-6 >= p.z)
                });
            assert!(on_top || near_wall, "{p}");
        }
    }

    #[test]
    fn noise_filter_and_thinning() {
        let (world, cams) = scene();
        let cfg = ReconstructionConfig {
            floater_fraction: 0.05,
            keep: 0.5,
            ..ReconstructionConfig::default()
        };
        let a = reconstruct_frame(
            &setup(&world, &cfg, [126, 70], 3),
            &cams[0],
            &Sim3::identity(),
            0,
        );
        let b = reconstruct_frame(
            &setup(&world, &cfg, [126, 70], 3),
            &cams[0],
            &Sim3::identity(),
            0,
        );
        assert_eq!(a, b, "deterministic per frame");
        let s = a.stats;
        assert!(s.confident < s.hits && s.kept < s.confident);
        let ratio = s.kept as f64 / s.confident as f64;
        assert!((ratio - 0.5).abs() < 0.05, "{ratio}");
        assert!(s.kept_floaters > 0);
        // Sea points are less confident, so a larger share of them is dropped.
        assert!(s.kept_sea as f64 / (s.kept as f64) < 0.9);
    }

    #[test]
    fn drift_is_consistent_between_points_and_poses() {
        let (world, cams) = scene();
        let drifts = plan_drift(
            6,
            &ReconstructionConfig {
                drift_rotation_deg: 1.0,
                ..ReconstructionConfig::default()
            },
            500.0,
            Vector3::new(0.0, 0.0, 5.0),
            9,
        );
        let cfg = clean_keep_all();
        let d = &drifts[3];
        let pts = reconstruct_frame(&setup(&world, &cfg, [64, 36], 1), &cams[3], d, 3);
        let pose = d.apply_pose(&cams[3].pose);
        // Re-projecting the drifted points with the drifted pose (scaled about the drifted
        // centre) gives the original ray directions: points and pose moved together.
        let k = cams[3].intrinsics.scaled_to(64, 36);
        for (p, _) in pts.positions.iter().zip(0..50) {
            let c = pose.world_to_camera(p) / d.scale;
            assert!(c.z > 0.0);
            let u = k.fx * c.x / c.z + k.cx;
            let v = k.fy * c.y / c.z + k.cy;
            assert!(
                ((u - 0.5).fract().abs() < 1e-6 || (u - 0.5).fract() > 1.0 - 1e-6),
                "{u}"
            );
            assert!(
                ((v - 0.5).fract().abs() < 1e-6 || (v - 0.5).fract() > 1.0 - 1e-6),
                "{v}"
            );
        }
    }
}
