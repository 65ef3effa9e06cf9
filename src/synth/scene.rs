//! Whole synthetic scenes: the stages wired together, in memory ([`generate`]) or streamed to a
//! scene folder ([`write_scene`]) one frame at a time.
//!
//! Folder layout (what `atoll run` reads):
//! ```text
//! footage/tracking.json              GES 3D camera tracking export
//! footage/frames/frame_0000.png ...  shaded RGB renders (optional)
//! reconstruction/camera_poses.txt    Pi-Long poses, random similarity frame
//! reconstruction/intrinsic.txt       fx fy cx cy per frame at the model size
//! reconstruction/pcd/combined_pcd.ply
//! masks/frame_0000.png ...           island masks at the image size
//! truth.json                         the ground truth
//! synth.json                         the command line and the configuration
//! ```

use super::cloud::{plan_drift, reconstruct_frame, PointmapSetup};
use super::masks::{noisy_mask, render_frame};
use super::noise::{rng_for, Stream};
use super::truth::{random_similarity, Areas, NeighbourTruth, PointStats, Truth};
use super::{build_world, model_height, plan_orbit, Orbit, SynthConfig, SynthError, World};
use crate::io::ges::{matrix_to_euler_xyz_deg, write_tracking, TrackedFrame, Tracking};
use crate::io::pilong::{write_reconstruction_dir, Reconstruction};
use crate::method::align::Sim3;
use crate::method::cloud::PointCloud;
use crate::method::mask::Mask;
use geo::orient::{Direction, Orient};
use geo::{GeodesicArea, MultiPolygon};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A stage reported to the progress callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Building the world.
    World,
    /// Pointmaps, per frame.
    Reconstruction,
    /// Masks (and RGB frames), per frame.
    Masks,
}

/// A progress callback: `(stage, done, total)`; called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(Stage, usize, usize) + Sync);

/// A scene in memory (for tests and small sizes).
#[derive(Debug, Clone)]
pub struct SynthScene {
    /// The world.
    pub world: World,
    /// The true cameras (ENU) and orbit geometry.
    pub orbit: Orbit,
    /// The GES tracking export.
    pub tracking: Tracking,
    /// The Pi-Long reconstruction.
    pub reconstruction: Reconstruction,
    /// One mask per frame, image size.
    pub masks: Vec<Mask>,
    /// The ground truth.
    pub truth: Truth,
}

/// Everything decided before any frame is rendered.
struct Plan {
    given: SynthConfig,
    cfg: SynthConfig,
    world: World,
    orbit: Orbit,
    tracking: Tracking,
    drifts: Vec<Sim3>,
    similarity: Sim3,
    model_size: [u32; 2],
    max_range_m: f64,
}

/// What receives the scene's parts as they are made.
trait Sink {
    fn frame(
        &mut self,
        index: usize,
        mask: &Mask,
        rgb: Option<&[[u8; 3]]>,
    ) -> Result<(), SynthError>;
}

fn plan(outline: &MultiPolygon<f64>, given: &SynthConfig) -> Result<Plan, SynthError> {
    given.validate()?;
    let cfg = given.effective();
    let world = build_world(outline, &cfg.world, cfg.seed)?;
    let orbit = plan_orbit(&world, &cfg.orbit)?;
    let tracking = to_tracking(&world, &orbit, &cfg);
    let target = Vector3::from(orbit.geometry.target_enu);
    let distance = orbit.geometry.distance_m;
    let drifts = plan_drift(
        orbit.cameras.len(),
        &cfg.reconstruction,
        distance,
        target,
        cfg.seed,
    );
    let similarity = random_similarity(
        &mut rng_for(cfg.seed, Stream::Similarity, 0),
        cfg.reconstruction.scale_range,
        world.island_radius_m.max(1.0),
    );
    let r = &cfg.reconstruction;
    let model_size = [
        r.model_width,
        model_height(r.model_width, cfg.orbit.width, cfg.orbit.height),
    ];
    let max_range_m = r.max_range_factor * distance;
    Ok(Plan {
        given: given.clone(),
        cfg,
        world,
        orbit,
        tracking,
        drifts,
        similarity,
        model_size,
        max_range_m,
    })
}

/// The GES export of the orbit: centres through geodetic coordinates (exact), rotations as
/// intrinsic XYZ Euler angles of camera-to-ECEF = ENU-to-ECEF · camera-to-ENU.
fn to_tracking(world: &World, orbit: &Orbit, cfg: &SynthConfig) -> Tracking {
    let enu_to_ecef = world.frame.ecef_to_enu_rotation().transpose();
    let frames = orbit
        .cameras
        .iter()
        .map(|c| TrackedFrame {
            coordinate: world.frame.enu_to_geodetic(&c.pose.centre),
            rotation_deg: matrix_to_euler_xyz_deg(&(enu_to_ecef * c.pose.rotation)),
            fov_vertical_deg: cfg.orbit.fov_vertical_deg,
        })
        .collect();
    Tracking {
        name: "atoll synth".to_string(),
        width: cfg.orbit.width,
        height: cfg.orbit.height,
        frame_rate: cfg.orbit.frame_rate,
        frames,
    }
}

/// Pointmaps of every frame (frames in parallel), mapped into the similarity frame.
fn reconstruct(p: &Plan, progress: Progress) -> (Reconstruction, PointStats) {
    let n = p.orbit.cameras.len();
    let done = AtomicUsize::new(0);
    let frames: Vec<_> = (0..n)
        .into_par_iter()
        .map(|i| {
            let f = reconstruct_frame(
                &PointmapSetup {
                    world: &p.world,
                    model_size: p.model_size,
                    cfg: &p.cfg.reconstruction,
                    max_range_m: p.max_range_m,
                    seed: p.cfg.seed,
                },
                &p.orbit.cameras[i],
                &p.drifts[i],
                i,
            );
            progress(
                Stage::Reconstruction,
                done.fetch_add(1, Ordering::Relaxed) + 1,
                n,
            );
            f
        })
        .collect();
    let mut stats = PointStats::default();
    let total: usize = frames.iter().map(|f| f.positions.len()).sum();
    let (mut positions, mut colors) = (Vec::with_capacity(total), Vec::with_capacity(total));
    let s = &p.similarity;
    for f in frames {
        stats.add(&f.stats);
        positions.extend(f.positions.iter().map(|q| {
            let y = s.apply(q);
            [y.x as f32, y.y as f32, y.z as f32]
        }));
        colors.extend(f.colors);
    }
    let poses = p
        .orbit
        .cameras
        .iter()
        .zip(&p.drifts)
        .map(|(c, d)| s.apply_pose(&d.apply_pose(&c.pose)))
        .collect();
    let k = p
        .orbit
        .cameras
        .first()
        .map(|c| c.intrinsics.scaled_to(p.model_size[0], p.model_size[1]));
    let intrinsics = k.map(|k| vec![[k.fx, k.fy, k.cx, k.cy]; n]);
    let rec = Reconstruction {
        poses,
        cloud: PointCloud {
            positions,
            colors: Some(colors),
        },
        intrinsics,
    };
    (rec, stats)
}

/// Renders every frame's mask (rows in parallel), one at a time, into `sink`.
fn render_masks(
    p: &Plan,
    sink: &mut dyn Sink,
    progress: Progress,
) -> Result<MaskRecord, SynthError> {
    let n = p.orbit.cameras.len();
    let mut rec = MaskRecord::default();
    for (i, cam) in p.orbit.cameras.iter().enumerate() {
        let frame = render_frame(&p.world, cam, p.cfg.render_rgb);
        rec.coverage.push(frame.clean_mask().coverage());
        if p.world.neighbour.is_some() || p.world.heightfield.mainland.is_some() {
            rec.surroundings.push(frame.surroundings_coverage());
        }
        let (mask, bias, b) = noisy_mask(&frame, &p.cfg.masks, p.cfg.seed, i);
        sink.frame(i, &mask, frame.rgb.as_deref())?;
        rec.bias_px.push(bias);
        rec.blobs.push(b);
        progress(Stage::Masks, i + 1, n);
    }
    Ok(rec)
}

/// Per-frame facts about the masks, for the truth.
#[derive(Debug, Default)]
struct MaskRecord {
    bias_px: Vec<f64>,
    blobs: Vec<usize>,
    coverage: Vec<f64>,
    surroundings: Vec<f64>,
}

fn truth(
    p: &Plan,
    outline: &MultiPolygon<f64>,
    stats: PointStats,
    masks: MaskRecord,
    command_line: Option<&str>,
) -> Truth {
    let w = &p.world;
    let hf = &w.heightfield;
    // Counter-clockwise exteriors, clockwise holes: the geodesic area of the enclosed region.
    let (geo_perimeter, geo_area) = outline
        .orient(Direction::Default)
        .geodesic_perimeter_area_unsigned();
    let planar_perimeter = w
        .outline_enu
        .iter()
        .flat_map(|poly| std::iter::once(poly.exterior()).chain(poly.interiors()))
        .flat_map(|ring| ring.lines())
        .map(|l| (l.end.x - l.start.x).hypot(l.end.y - l.start.y))
        .sum();
    Truth {
        command_line: command_line.map(str::to_string),
        atoll_version: env!("CARGO_PKG_VERSION").to_string(),
        seed: p.cfg.seed,
        origin: w.frame.origin,
        areas: Areas {
            land_area_cells_m2: w.land_area_m2(),
            pier_area_cells_m2: hf.area_m2(super::Label::Pier),
            outline_planar_area_m2: w.outline_area_m2(),
            outline_planar_perimeter_m: planar_perimeter,
            outline_geodesic_area_m2: geo_area,
            outline_geodesic_perimeter_m: geo_perimeter,
        },
        cell_size_m: hf.cell_size_m,
        grid_cells: [hf.nx, hf.ny],
        heights_m: [w.shore_height_m, w.peak_height_m, hf.max_height_m],
        boxes: [w.buildings, w.piers],
        neighbours: w
            .neighbour
            .iter()
            .map(|n| NeighbourTruth {
                area_m2: n.area_m2,
                cells_area_m2: hf.area_m2(super::Label::Neighbour),
                centroid_enu_m: n.centroid_enu_m,
                centroid: w.frame.enu_to_geodetic(&Vector3::new(
                    n.centroid_enu_m[0],
                    n.centroid_enu_m[1],
                    0.0,
                )),
                distance_m: n.gap_m,
                centre_distance_m: n.centre_distance_m,
                bearing_deg: n.bearing_deg,
            })
            .collect(),
        mainland: hf.mainland.as_ref().map(Into::into),
        depth_bias_sea_shift_m: (p.cfg.reconstruction.depth_bias != 0.0).then(|| {
            let cams = &p.orbit.cameras;
            let mean_altitude =
                cams.iter().map(|c| c.pose.centre.z).sum::<f64>() / cams.len().max(1) as f64;
            -p.cfg.reconstruction.depth_bias * mean_altitude
        }),
        orbit: p.orbit.geometry,
        frames: p.orbit.cameras.len(),
        image_size: [p.cfg.orbit.width, p.cfg.orbit.height],
        model_size: p.model_size,
        enu_to_reconstruction: (&p.similarity).into(),
        points: stats,
        mask_bias_px: masks.bias_px,
        mask_false_blobs: masks.blobs,
        mask_coverage: masks.coverage,
        mask_surroundings_coverage: masks.surroundings,
        config: p.given.clone(),
        effective_config: p.cfg.clone(),
    }
}

/// Makes a whole scene in memory. Keep sizes small: every mask is held.
///
/// ```
/// use atoll::synth::{generate, SynthConfig, OrbitConfig};
/// use geo::{polygon, MultiPolygon};
/// let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
///                   (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
/// let mut cfg = SynthConfig::default();
/// cfg.orbit = OrbitConfig { frames: 6, width: 160, height: 90, ..OrbitConfig::default() };
/// cfg.reconstruction.model_width = 56;
/// let scene = generate(&MultiPolygon(vec![sq]), &cfg).unwrap();
/// assert_eq!(scene.masks.len(), 6);
/// assert_eq!(scene.truth.model_size, [56, 28]); // pixels
/// assert!(scene.truth.areas.land_area_cells_m2 > 40_000.0); // m², about 220 m × 220 m
/// ```
pub fn generate(
    outline_lonlat: &MultiPolygon<f64>,
    cfg: &SynthConfig,
) -> Result<SynthScene, SynthError> {
    struct Memory(Vec<Mask>);
    impl Sink for Memory {
        fn frame(
            &mut self,
            _: usize,
            mask: &Mask,
            _: Option<&[[u8; 3]]>,
        ) -> Result<(), SynthError> {
            self.0.push(mask.clone());
            Ok(())
        }
    }
    let quiet: Progress = &|_, _, _| {};
    let p = plan(outline_lonlat, cfg)?;
    let (reconstruction, stats) = reconstruct(&p, quiet);
    let mut sink = Memory(Vec::new());
    let m = render_masks(&p, &mut sink, quiet)?;
    let truth = truth(&p, outline_lonlat, stats, m, None);
    Ok(SynthScene {
        world: p.world,
        orbit: p.orbit,
        tracking: p.tracking,
        reconstruction,
        masks: sink.0,
        truth,
    })
}

/// Writes a scene folder (layout in the module docs), one mask at a time, and returns its truth.
/// `command_line` is recorded in `truth.json` and `synth.json`; `progress` gets
/// `(stage, done, total)`.
///
/// ```no_run
/// use atoll::synth::{write_scene, SynthConfig};
/// use geo::{polygon, MultiPolygon};
/// let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
///                   (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
/// let truth = write_scene(&MultiPolygon(vec![sq]), &SynthConfig::default(),
///                         std::path::Path::new("scene"), None, &|_, _, _| {}).unwrap();
/// println!("{} m²", truth.areas.land_area_cells_m2);
/// ```
pub fn write_scene(
    outline_lonlat: &MultiPolygon<f64>,
    cfg: &SynthConfig,
    out_dir: &Path,
    command_line: Option<&str>,
    progress: Progress,
) -> Result<Truth, SynthError> {
    let p = plan(outline_lonlat, cfg)?;
    progress(Stage::World, 1, 1);
    let footage = out_dir.join("footage");
    let masks_dir = out_dir.join("masks");
    let frames_dir = footage.join("frames");
    for d in [&footage, &masks_dir, &out_dir.join("reconstruction")] {
        mkdir(d)?;
    }
    if p.cfg.render_rgb {
        mkdir(&frames_dir)?;
    }
    write_file(&footage.join("tracking.json"), |w| {
        write_tracking(w, &p.tracking)
    })?;
    let (reconstruction, stats) = reconstruct(&p, progress);
    let rec_dir = out_dir.join("reconstruction");
    write_reconstruction_dir(&rec_dir, &reconstruction).map_err(|e| SynthError::Write {
        path: e.path,
        source: e.source,
    })?;
    drop(reconstruction);
    struct Files {
        masks: PathBuf,
        frames: PathBuf,
        digits: usize,
    }
    impl Sink for Files {
        fn frame(
            &mut self,
            i: usize,
            mask: &Mask,
            rgb: Option<&[[u8; 3]]>,
        ) -> Result<(), SynthError> {
            let name = format!("frame_{i:0width$}.png", width = self.digits);
            write_file(&self.masks.join(&name), |w| {
                crate::io::masks::write_mask(w, mask).map_err(std::io::Error::other)
            })?;
            if let Some(rgb) = rgb {
                write_file(&self.frames.join(&name), |w| {
                    write_rgb_png(w, mask.width(), mask.height(), rgb)
                })?;
            }
            Ok(())
        }
    }
    let digits = p
        .orbit
        .cameras
        .len()
        .saturating_sub(1)
        .to_string()
        .len()
        .max(4);
    let mut sink = Files {
        masks: masks_dir,
        frames: frames_dir,
        digits,
    };
    let m = render_masks(&p, &mut sink, progress)?;
    let truth = truth(&p, outline_lonlat, stats, m, command_line);
    write_file(&out_dir.join("truth.json"), |w| json(w, &truth))?;
    let synth = serde_json::json!({ "command_line": command_line, "config": &p.given });
    write_file(&out_dir.join("synth.json"), |w| json(w, &synth))?;
    Ok(truth)
}

fn mkdir(d: &Path) -> Result<(), SynthError> {
    std::fs::create_dir_all(d).map_err(|source| SynthError::Write {
        path: d.to_path_buf(),
        source,
    })
}

/// Creates `path` and fills it through a buffered writer.
fn write_file(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), SynthError> {
    let err = |source| SynthError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut w = BufWriter::new(File::create(path).map_err(err)?);
    fill(&mut w).map_err(err)?;
    w.flush().map_err(err)
}

fn json<W: Write>(w: &mut W, value: &impl serde::Serialize) -> std::io::Result<()> {
    serde_json::to_writer_pretty(&mut *w, value)?;
    writeln!(w)
}

/// An 8-bit RGB PNG.
fn write_rgb_png<W: Write>(w: W, width: u32, height: u32, rgb: &[[u8; 3]]) -> std::io::Result<()> {
    let mut enc = png::Encoder::new(w, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // png 0.17's defaults (fdeflate, the Sub filter): scenes stay byte-identical.
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::Filter::Sub);
    let mut writer = enc.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(rgb.as_flattened())
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::ges::read_tracking;
    use crate::method::geodesy::LocalFrame;
    use crate::synth::OrbitConfig;
    use geo::polygon;

    fn small() -> (MultiPolygon<f64>, SynthConfig) {
        // Clockwise on purpose: areas must not depend on the ring's orientation.
        let sq = polygon![(x: -74.046, y: 40.688), (x: -74.046, y: 40.6895),
                          (x: -74.0442, y: 40.6895), (x: -74.0442, y: 40.688)];
        let mut cfg = SynthConfig {
            orbit: OrbitConfig {
                frames: 12,
                width: 192,
                height: 108,
                ..OrbitConfig::default()
            },
            ..SynthConfig::default()
        };
        cfg.reconstruction.model_width = 56;
        (MultiPolygon(vec![sq]), cfg)
    }

    #[test]
    fn tracking_round_trips_through_the_ges_format() {
        let (outline, mut cfg) = small();
        for mode in [
            crate::synth::OrbitMode::Circle,
            crate::synth::OrbitMode::Wave,
        ] {
            cfg.orbit.mode = mode;
            let p = plan(&outline, &cfg).unwrap();
            let mut bytes = Vec::new();
            write_tracking(&mut bytes, &p.tracking).unwrap();
            let back = read_tracking(bytes.as_slice()).unwrap();
            let cams = back.cameras_enu(&LocalFrame::new(p.world.frame.origin));
            assert_eq!(cams.len(), p.orbit.cameras.len());
            for (a, b) in cams.iter().zip(&p.orbit.cameras) {
                assert!(
                    (a.pose.centre - b.pose.centre).norm() < 1e-6,
                    "{} vs {}",
                    a.pose.centre,
                    b.pose.centre
                );
                // ‖Ra − Rb‖ (Frobenius) is √2 × the angle between them, radians.
                let angle = (a.pose.rotation - b.pose.rotation).norm() / 2f64.sqrt();
                assert!(angle < 1e-9, "{angle}");
                assert!((a.intrinsics.fy - b.intrinsics.fy).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn truth_areas_and_points() {
        let (outline, cfg) = small();
        let s = generate(&outline, &cfg).unwrap();
        let a = s.truth.areas;
        assert!(
            (a.outline_geodesic_area_m2 - a.outline_planar_area_m2).abs()
                / a.outline_planar_area_m2
                < 1e-3,
            "{a:?}"
        );
        assert!(
            (a.outline_geodesic_perimeter_m - a.outline_planar_perimeter_m).abs()
                / a.outline_planar_perimeter_m
                < 1e-3
        );
        assert!(
            (a.land_area_cells_m2 - a.outline_planar_area_m2).abs() / a.outline_planar_area_m2
                < 0.02
        );
        let n = s.truth.points;
        assert_eq!(n.rays, 12 * 56 * 28);
        assert_eq!(n.kept as usize, s.reconstruction.cloud.len());
        assert_eq!(s.reconstruction.poses.len(), 12);
        assert_eq!(s.masks.len(), 12);
        // Noisy masks differ from the clean ones, and the same seed repeats them exactly.
        let again = generate(&outline, &cfg).unwrap();
        assert_eq!(again.masks, s.masks);
        assert_eq!(again.reconstruction, s.reconstruction);
        let clean = generate(
            &outline,
            &SynthConfig {
                clean: true,
                ..cfg.clone()
            },
        )
        .unwrap();
        assert_ne!(clean.masks, s.masks);
        assert_eq!(clean.truth.points.kept_floaters, 0);
    }

    #[test]
    fn bad_settings_are_refused() {
        let (outline, mut cfg) = small();
        cfg.reconstruction.keep = 0.0;
        match generate(&outline, &cfg) {
            Err(SynthError::Config(e)) => {
                assert_eq!(
                    e.setting,
                    crate::setting::Setting::Synth("reconstruction.keep")
                )
            }
            other => panic!("{other:?}"),
        }
    }
}
