//! Shore refinement: the band along a traced coastline decided again by the masks themselves.
//!
//! The coastline traced from the island points ([`crate::method::coastline::trace`]) is only as sharp as
//! the points are dense (0.03–1 point a m² in the accuracy matrix's scenes) and carries whatever
//! the points carry: the reconstruction's leftover drift, points on sea walls, depth noise. The
//! masks are sharper (one pixel is 0.3–0.6 m on the ground at GES orbit distances) and were
//! rendered by the exact GES cameras. This stage keeps the traced coastline as a first guess and
//! re-decides a band of ground cells along it, on a lattice as fine as the masks' ground pixel:
//!
//! - each lattice node is a *probe* at sea level (by default the GES altitude datum's level
//!   surface, [`crate::method::georef::SeaLevel`], curved with the Earth; ENU metres);
//! - a frame votes on a probe when its camera looks at the probe from the sea side: its horizontal
//!   bearing from the probe lies within [`ShoreConfig::max_bearing_deg`] of the traced
//!   coastline's outward normal there. From that side nothing of the island stands between a
//!   water probe and the camera, so the mask shows water there; a probe under land is hidden by
//!   the land above it or beside it on the camera's side, so the mask shows island;
//! - a probe's value is the share of its votes that fall inside the mask, and the coastline is
//!   traced again at 0.5 on the lattice (band nodes with fewer than
//!   [`ShoreConfig::min_views`] votes, and every node outside the band, keep the traced side).
//!
//! The result no longer depends on the point density, and it follows the waterline that the masks
//! draw rather than the points on a wall's face. Pure computation: masks arrive through
//! [`MaskSource`], cameras are ENU [`Camera`]s.

use crate::method::camera::Camera;
use crate::method::measure::MaskSource;
use crate::method::raster::{GridSpec, Raster};
use geo::{LineString, MultiPolygon};
use rayon::prelude::*;
use rstar::primitives::{GeomWithData, Line};
use rstar::{PointDistance, RTree};
use std::collections::HashSet;

/// Tuning of [`refine_shore`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShoreConfig {
    /// Lattice step, metres; `None` takes the median ground size of a mask pixel at the island
    /// (at least `min_step_m`).
    pub step_m: Option<f64>,
    /// Smallest lattice step, metres (default 0.25).
    pub min_step_m: f64,
    /// Half-width of the band re-decided on each side of the traced coastline, in cells of the
    /// traced field (default 8), and at least `min_band_m` metres (default 6).
    pub band_cells: f64,
    /// See `band_cells`.
    pub min_band_m: f64,
    /// Largest angle between a camera's horizontal bearing from a probe and the outward normal of
    /// the traced coastline for the frame to vote on it, degrees (default 60).
    pub max_bearing_deg: f64,
    /// Votes a probe needs to be decided by the masks (default 5).
    pub min_views: u32,
    /// Most lattice nodes (band and all); the step grows until the lattice fits (default 40 M).
    pub max_nodes: usize,
    /// Blocks of consecutive frames left out in turn for the jackknife of the area (default 10).
    pub jackknife_blocks: usize,
    /// Shift of the 0.5 share for the segmentation part of the interval (default 0.08, as the
    /// points' rule margin, [`crate::method::interval::IntervalConfig::rule_margin`]).
    pub share_margin: f64,
    /// How far beyond the band the lattice may grow where the masks call the band's outer edge
    /// land (a pier or a shore the points missed), metres (default 160; 0: the band is all).
    pub max_growth_m: f64,
    /// Length of outer edge, metres, that the masks must call land for the band to grow there
    /// (default 2: a few mask pixels, not one stray probe).
    pub min_growth_edge_m: f64,
}

impl Default for ShoreConfig {
    fn default() -> Self {
        ShoreConfig {
            step_m: None,
            min_step_m: 0.25,
            band_cells: 8.0,
            min_band_m: 6.0,
            max_bearing_deg: 60.0,
            min_views: 5,
            max_nodes: 40_000_000,
            jackknife_blocks: 10,
            share_margin: 0.08,
            max_growth_m: 160.0,
            min_growth_edge_m: 2.0,
        }
    }
}

/// The views the probes are voted in: the cameras that rendered the masks (ENU metres, intrinsics
/// at any size: they are scaled to each mask) and the masks, in frame order.
pub struct ShoreViews<'a> {
    /// One camera per frame.
    pub cameras: &'a [Camera],
    /// One mask per frame.
    pub masks: &'a dyn MaskSource,
}

/// What [`refine_shore`] did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ShoreReport {
    /// Lattice step, metres.
    pub step_m: f64,
    /// Half-width of the band, metres.
    pub band_m: f64,
    /// Probes added beyond the band where the masks called its outer edge land
    /// ([`ShoreConfig::max_growth_m`]).
    pub grown_probes: usize,
    /// How far beyond the band the growth reached, metres (0: none).
    pub grown_m: f64,
    /// Height of the probes (the sea surface) at the traced coastline's centroid, ENU metres.
    pub probe_height_m: f64,
    /// Probes in the band.
    pub probes: usize,
    /// Probes decided by the masks (at least `min_views` votes).
    pub probes_decided: usize,
    /// Median number of votes of a decided probe.
    pub median_views: u32,
    /// Decided probes whose side (island share ≥ 0.5) differs from the traced coastline's.
    pub probes_flipped: usize,
    /// Standard deviation of the area by a delete-one-block jackknife over
    /// [`ShoreConfig::jackknife_blocks`] blocks of consecutive frames, m².
    pub frames_sd_m2: f64,
    /// Half the area change when the share that makes a probe island moves from
    /// 0.5 − [`ShoreConfig::share_margin`] to 0.5 + it, m².
    pub segmentation_sd_m2: f64,
    /// How much the area grows per metre the probes are raised, m² per m: the coastline's
    /// length times the mean cotangent of the votes' elevation (a probe set too high is seen
    /// over the land behind it).
    pub area_per_height_m2_per_m: f64,
}

/// The interval of the refined coastline's area and what each source contributes (relative
/// standard deviations of the area, dimensionless), as [`crate::method::interval::AreaInterval`] is for
/// the points' estimate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ShoreInterval {
    /// The interval, square metres.
    pub interval_m2: [f64; 2],
    /// Its coverage.
    pub confidence: f64,
    /// Which frames voted: the jackknife over blocks of frames ([`ShoreReport::frames_sd_m2`]).
    pub frames_rel_sd: f64,
    /// Segmentation: the share that makes a probe island moved by ± the margin
    /// ([`ShoreReport::segmentation_sd_m2`]).
    pub segmentation_rel_sd: f64,
    /// The probes' height: the sea surface's spread round the island times the area's change per
    /// metre of height ([`ShoreReport::area_per_height_m2_per_m`]).
    pub sea_level_rel_sd: f64,
    /// All three in quadrature.
    pub total_rel_sd: f64,
}

/// The interval of `area_m2`, the refined coastline's area, at `confidence`: the three parts of
/// `report` in quadrature, the sea level's with `sea_level_sd_m` (metres).
///
/// ```
/// use atoll::method::shore::{shore_interval, ShoreReport};
/// let r = ShoreReport { step_m: 0.5, band_m: 6.0, grown_probes: 0, grown_m: 0.0,
///     probe_height_m: 0.0, probes: 1000,
///     probes_decided: 1000, median_views: 30, probes_flipped: 10, frames_sd_m2: 30.0,
///     segmentation_sd_m2: 40.0, area_per_height_m2_per_m: 1500.0 };
/// let i = shore_interval(10_000.0, &r, 0.0, 0.95);
/// assert!((i.total_rel_sd - 0.005).abs() < 1e-12); // 50 m² of 10,000 m²
/// assert!((i.interval_m2[1] - 10_098.0).abs() < 0.1);
/// ```
pub fn shore_interval(
    area_m2: f64,
    report: &ShoreReport,
    sea_level_sd_m: f64,
    confidence: f64,
) -> ShoreInterval {
    let a = area_m2.max(f64::MIN_POSITIVE);
    let frames = report.frames_sd_m2 / a;
    let segmentation = report.segmentation_sd_m2.abs() / a;
    let sea = report.area_per_height_m2_per_m * sea_level_sd_m.abs() / a;
    let total = (frames.powi(2) + segmentation.powi(2) + sea.powi(2)).sqrt();
    let z = crate::method::interval::normal_quantile(0.5 + 0.5 * confidence);
    ShoreInterval {
        interval_m2: [a * (1.0 - z * total), a * (1.0 + z * total)],
        confidence,
        frames_rel_sd: frames,
        segmentation_rel_sd: segmentation,
        sea_level_rel_sd: sea,
        total_rel_sd: total,
    }
}

/// Why the shore could not be refined.
#[derive(Debug, thiserror::Error)]
pub enum ShoreError {
    /// Cameras and masks disagree in number.
    #[error("{cameras} cameras but {masks} masks: one mask per camera is needed")]
    FrameCounts {
        /// Cameras given.
        cameras: usize,
        /// Masks given.
        masks: usize,
    },
    /// A mask could not be loaded.
    #[error("mask of frame {frame}")]
    Mask {
        /// Frame index.
        frame: usize,
        /// Why.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// One probe of the band: its lattice node and the traced coastline's outward normal there.
struct Probe {
    node: usize,
    x: f64,
    y: f64,
    z: f64,
    normal: [f64; 2],
    traced_land: bool,
}

/// Re-decides the band along `coast` (the traced coastline of `field` at `level`, ENU metres) by
/// the masks, with probes on the sea surface `sea_z` (its ENU z at each x, y; metres); returns the field to trace at 0.5 (the share of
/// a probe's views inside the mask in the band, 1 or 0 by the traced side elsewhere; ENU metres,
/// on a lattice of [`ShoreReport::step_m`]) and what it did.
///
/// ```
/// use atoll::method::camera::{Camera, Intrinsics, Pose};
/// use atoll::method::mask::Mask;
/// use atoll::method::raster::{GridSpec, Raster};
/// use atoll::method::shore::{refine_shore, ShoreConfig, ShoreViews};
/// use geo::{polygon, MultiPolygon};
/// use nalgebra::{Matrix3, Vector3};
/// // A traced field and coastline: land x < 0 in a 40 m square, traced 3 m too far east.
/// let spec = GridSpec { origin_x_m: -20.0, origin_y_m: -20.0, cell_size_m: 1.0, cols: 40, rows: 40 };
/// let mut field = Raster::filled(spec, 0.0f32);
/// for r in 0..40 { for c in 0..23 { field.data[spec.index(c, r)] = 1.0; } }
/// let coast = MultiPolygon(vec![polygon![(x: -20.0, y: -20.0), (x: 3.0, y: -20.0),
///     (x: 3.0, y: 20.0), (x: -20.0, y: 20.0)]]);
/// // Eight cameras 100 m east, 60 m up, looking down at the shore; masks show land at x < 0.
/// let mut cams = Vec::new();
/// let mut masks = Vec::new();
/// for k in 0..8 {
///     let centre = Vector3::new(100.0, (k as f64 - 3.5) * 5.0, 60.0);
///     let f = (Vector3::new(0.0, 0.0, 0.0) - centre).normalize();
///     let r = Vector3::z().cross(&f).normalize();
///     let d = f.cross(&r);
///     let rotation = Matrix3::from_columns(&[r, d, f]);
///     let cam = Camera { intrinsics: Intrinsics::from_vertical_fov(60.0, 320, 240),
///         pose: Pose { rotation, centre } };
///     let mut m = Mask::empty(320, 240);
///     for v in 0..240 { for u in 0..320 {
///         // The ground point seen at (u, v), at sea level (0 m).
///         let k = &cam.intrinsics;
///         let ray = rotation * Vector3::new((u as f64 + 0.5 - k.cx) / k.fx, (v as f64 + 0.5 - k.cy) / k.fy, 1.0);
///         if ray.z < 0.0 && (centre + ray * (-centre.z / ray.z)).x < 0.0 { m.set(u, v, true); }
///     } }
///     cams.push(cam);
///     masks.push(m);
/// }
/// let views = ShoreViews { cameras: &cams, masks: &masks };
/// let cfg = ShoreConfig { step_m: Some(0.5), ..ShoreConfig::default() };
/// let (fine, report) = refine_shore(&field, 0.5, &coast, &|_, _| 0.0, &views, &cfg).unwrap();
/// // The masks put the shore back at x = 0: the node at x = 1.75 m is water again.
/// let (c, r) = fine.spec.cell_of(1.75, 0.0).unwrap();
/// assert!(fine.data[fine.spec.index(c, r)] < 0.5);
/// let (c, r) = fine.spec.cell_of(-0.75, 0.0).unwrap();
/// assert!(fine.data[fine.spec.index(c, r)] > 0.5);
/// assert!(report.probes_flipped > 0);
/// ```
pub fn refine_shore(
    field: &Raster<f32>,
    level: f64,
    coast: &MultiPolygon<f64>,
    sea_z: &(dyn Fn(f64, f64) -> f64 + Sync),
    views: &ShoreViews<'_>,
    cfg: &ShoreConfig,
) -> Result<(Raster<f32>, ShoreReport), ShoreError> {
    if views.cameras.len() != views.masks.len() {
        return Err(ShoreError::FrameCounts {
            cameras: views.cameras.len(),
            masks: views.masks.len(),
        });
    }
    let fs = field.spec;
    let spec = probe_spec(&fs, || ground_pixel_m(coast, sea_z, views.cameras), cfg);
    let step = spec.cell_size_m;
    let band_m = (cfg.band_cells * fs.cell_size_m).max(cfg.min_band_m);
    let traced_land = |x: f64, y: f64| -> bool {
        fs.cell_of(x, y)
            .is_some_and(|(c, r)| f64::from(field.data[fs.index(c, r)]) >= level)
    };
    let segments = coast_segments(coast);
    let mut probes = band_probes(&segments, &spec, band_m, &traced_land, sea_z);
    let tree = RTree::bulk_load(segments);

    let cos_max = cfg.max_bearing_deg.to_radians().cos();
    let frames = views.cameras.len();
    let blocks = cfg.jackknife_blocks.clamp(1, frames.max(1));
    let width = 2 + 2 * blocks;
    let mut tally = tally_votes(&probes, views, cos_max, blocks)?;
    // Where the masks call land at the band's outer edge, the band grows there.
    let growth = grow::grow_band(
        &mut probes,
        &mut tally,
        &grow::Frontier {
            spec: &spec,
            tree: &tree,
            band_m,
            traced_land: &traced_land,
            sea_z,
        },
        |p: &[Probe]| tally_votes(p, views, cos_max, blocks),
        cfg,
    )?;
    let votes: Vec<&[u32]> = tally.votes.chunks_exact(width).collect();

    let (data, mut decided_views, flipped) =
        decided_field(&spec, &probes, &votes, &traced_land, cfg.min_views);
    let cell_m2 = step * step;
    let frames_sd_m2 = jackknife_sd(&votes, blocks, cfg.min_views) * cell_m2;
    let segmentation_sd_m2 = segmentation_sd_probes(&votes, cfg) * cell_m2;
    let median_views = if decided_views.is_empty() {
        0
    } else {
        let mid = decided_views.len() / 2;
        *decided_views.select_nth_unstable(mid).1
    };
    Ok((
        Raster { spec, data },
        ShoreReport {
            step_m: step,
            band_m,
            grown_probes: growth.probes,
            grown_m: growth.reach_m,
            probe_height_m: {
                use geo::Centroid;
                coast
                    .centroid()
                    .map_or(sea_z(0.0, 0.0), |c| sea_z(c.x(), c.y()))
            },
            probes: probes.len(),
            probes_decided: decided_views.len(),
            median_views,
            probes_flipped: flipped,
            frames_sd_m2,
            segmentation_sd_m2,
            area_per_height_m2_per_m: area_per_height_m2_per_m(coast, &tally),
        },
    ))
}

/// The probes' grid: the field's extent at the ground pixel's step (`ground_pixel_m`, unless the
/// configuration sets it), coarsened by 1.25 at a time until it has at most `cfg.max_nodes`.
fn probe_spec(fs: &GridSpec, ground_pixel_m: impl FnOnce() -> f64, cfg: &ShoreConfig) -> GridSpec {
    let extent_x = fs.cols as f64 * fs.cell_size_m;
    let extent_y = fs.rows as f64 * fs.cell_size_m;
    let mut step = cfg
        .step_m
        .unwrap_or_else(ground_pixel_m)
        .max(cfg.min_step_m);
    while (extent_x / step).ceil() * (extent_y / step).ceil() > cfg.max_nodes as f64 {
        step *= 1.25;
    }
    GridSpec {
        origin_x_m: fs.origin_x_m,
        origin_y_m: fs.origin_y_m,
        cell_size_m: step,
        cols: (extent_x / step).ceil() as usize,
        rows: (extent_y / step).ceil() as usize,
    }
}

/// The refined field: 1 on traced land, 0 elsewhere, and each probe seen by `min_views` or more
/// set to its share of views inside a mask. Also the decided probes' view counts and how many
/// flipped the traced side.
fn decided_field(
    spec: &GridSpec,
    probes: &[Probe],
    votes: &[&[u32]],
    traced_land: &(dyn Fn(f64, f64) -> bool + Sync),
    min_views: u32,
) -> (Vec<f32>, Vec<u32>, usize) {
    let mut data: Vec<f32> = (0..spec.len())
        .into_par_iter()
        .map(|i| {
            let [x, y] = spec.cell_centre(i % spec.cols, i / spec.cols);
            if traced_land(x, y) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let mut decided_views = Vec::new();
    let mut flipped = 0;
    for (p, v) in probes.iter().zip(votes) {
        let (inside, seen) = (v[0], v[1]);
        if seen < min_views {
            continue;
        }
        let share = inside as f32 / seen as f32;
        data[p.node] = share;
        decided_views.push(seen);
        if (share >= 0.5) != p.traced_land {
            flipped += 1;
        }
    }
    (data, decided_views, flipped)
}

/// Half the difference of the probes island at a share of 0.5 ∓ the margin: the segmentation's
/// part of the area's spread, in probes.
fn segmentation_sd_probes(votes: &[&[u32]], cfg: &ShoreConfig) -> f64 {
    let island_at = |share: f64| {
        votes
            .iter()
            .filter(|v| v[1] >= cfg.min_views && f64::from(v[0]) >= share * f64::from(v[1]))
            .count() as f64
    };
    0.5 * (island_at(0.5 - cfg.share_margin) - island_at(0.5 + cfg.share_margin))
}

/// How the area changes with the probes' height: the coast's length times the views' mean
/// cotangent of elevation, m² per metre.
fn area_per_height_m2_per_m(coast: &MultiPolygon<f64>, tally: &Tally) -> f64 {
    use geo::{Euclidean, Length};
    let perimeter_m: f64 = coast
        .0
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .map(|r| r.length::<Euclidean>())
        .sum();
    let (cot_sum, cot_n) = tally
        .cot
        .iter()
        .fold((0.0, 0u64), |(s, n), (fs, fn_)| (s + fs, n + fn_));
    if cot_n > 0 {
        perimeter_m * (cot_sum / cot_n as f64)
    } else {
        0.0
    }
}

/// Votes `frame` on every probe that its camera sees from the sea side, into `acc` (island votes,
/// votes); returns the sum of the votes' elevation cotangents and their number.
fn vote_frame(
    probes: &[Probe],
    views: &ShoreViews<'_>,
    frame: usize,
    cos_max: f64,
    acc: &mut [[u32; 2]],
) -> Result<(f64, u64), ShoreError> {
    let mask = views
        .masks
        .mask(frame)
        .map_err(|source| ShoreError::Mask { frame, source })?;
    let cam = Camera {
        intrinsics: views.cameras[frame]
            .intrinsics
            .scaled_to(mask.width(), mask.height()),
        pose: views.cameras[frame].pose,
    };
    let c = cam.pose.centre;
    let (mut cot_sum, mut cot_n) = (0.0, 0u64);
    for (p, a) in probes.iter().zip(acc.iter_mut()) {
        let (dx, dy) = (c.x - p.x, c.y - p.y);
        let len = dx.hypot(dy);
        if len <= 0.0 || (dx * p.normal[0] + dy * p.normal[1]) < cos_max * len {
            continue;
        }
        let world = nalgebra::Vector3::new(p.x, p.y, p.z);
        if let Some((u, v, _)) = cam.project(&world, 0.0) {
            a[0] += u32::from(mask.get(u, v));
            a[1] += 1;
            let rise = c.z - p.z;
            if rise > 0.0 {
                cot_sum += len / rise;
                cot_n += 1;
            }
        }
    }
    Ok((cot_sum, cot_n))
}

/// The votes of `probes` in every frame of `views` that sees them from the sea side: one block of
/// frames at a time, its frames in parallel, each worker with one pair of counts a probe (8 bytes),
/// so the scratch is a few workers' pairs, not a per-block table each. Summed in frame order, so
/// the result does not depend on how the frames were split.
fn tally_votes(
    probes: &[Probe],
    views: &ShoreViews<'_>,
    cos_max: f64,
    blocks: usize,
) -> Result<Tally, ShoreError> {
    let frames = views.cameras.len();
    let block_of = |frame: usize| frame * blocks / frames.max(1);
    // Per probe: island votes and votes in all, then the same per block of frames; and per
    // frame the votes' summed cotangent of elevation.
    let width = 2 + 2 * blocks;
    let mut all = vec![0u32; probes.len() * width];
    let mut cot = vec![(0.0, 0u64); frames];
    for b in 0..blocks {
        let in_block: Vec<usize> = (0..frames).filter(|&f| block_of(f) == b).collect();
        let zero = || (vec![[0u32; 2]; probes.len()], Vec::new());
        let (pairs, frame_cot) = in_block
            .par_iter()
            .try_fold(zero, |(mut acc, mut fc), &frame| -> Result<_, ShoreError> {
                fc.push((frame, vote_frame(probes, views, frame, cos_max, &mut acc)?));
                Ok((acc, fc))
            })
            .try_reduce(zero, |(mut a, mut fa), (b, fb)| {
                for (x, y) in a.iter_mut().zip(&b) {
                    x[0] += y[0];
                    x[1] += y[1];
                }
                fa.extend(fb);
                Ok((a, fa))
            })?;
        for (frame, c) in frame_cot {
            cot[frame] = c;
        }
        for (v, p) in all.chunks_exact_mut(width).zip(&pairs) {
            v[0] += p[0];
            v[1] += p[1];
            v[2 + 2 * b] = p[0];
            v[3 + 2 * b] = p[1];
        }
    }
    Ok(Tally { votes: all, cot })
}

/// The votes of every probe, summed over frames.
struct Tally {
    /// Per probe `2 + 2·blocks` counts: island votes and votes, then the same for each block.
    votes: Vec<u32>,
    /// Per frame, the sum of the cotangent of its votes' elevation angles, and how many.
    cot: Vec<(f64, u64)>,
}

/// Delete-one-block jackknife standard deviation of the number of decided probes that are
/// island (share ≥ 0.5): each block's votes are taken out of every probe in turn. A probe with
/// fewer than `min_views` votes left keeps its full-vote side.
fn jackknife_sd(votes: &[&[u32]], blocks: usize, min_views: u32) -> f64 {
    if blocks < 2 {
        return 0.0;
    }
    let counts: Vec<f64> = (0..blocks)
        .map(|b| {
            votes
                .iter()
                .filter(|v| v[1] >= min_views)
                .filter(|v| {
                    let (inside, seen) = (v[0] - v[2 + 2 * b], v[1] - v[3 + 2 * b]);
                    if seen >= min_views {
                        2 * inside >= seen
                    } else {
                        2 * v[0] >= v[1]
                    }
                })
                .count() as f64
        })
        .collect();
    let n = blocks as f64;
    let mean = counts.iter().sum::<f64>() / n;
    ((n - 1.0) / n * counts.iter().map(|c| (c - mean).powi(2)).sum::<f64>()).sqrt()
}

/// A segment of the coastline's rings with its outward normal (land is on the left of every
/// ring, exterior and hole alike).
type Segment = GeomWithData<Line<[f64; 2]>, [f64; 2]>;

/// Every ring segment of `coast` with its outward normal.
fn coast_segments(coast: &MultiPolygon<f64>) -> Vec<Segment> {
    let rings: Vec<&LineString<f64>> = coast
        .0
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .collect();
    rings
        .iter()
        .flat_map(|r| r.lines())
        .filter_map(|l| {
            let (dx, dy) = (l.end.x - l.start.x, l.end.y - l.start.y);
            let len = dx.hypot(dy);
            (len > 0.0).then(|| {
                GeomWithData::new(
                    Line::new([l.start.x, l.start.y], [l.end.x, l.end.y]),
                    [dy / len, -dx / len],
                )
            })
        })
        .collect()
}

/// The probe at lattice node `node`, with the outward normal of the nearest segment of `tree`.
fn probe_at(
    node: usize,
    spec: &GridSpec,
    tree: &RTree<Segment>,
    traced_land: &(dyn Fn(f64, f64) -> bool + Sync),
    sea_z: &(dyn Fn(f64, f64) -> f64 + Sync),
) -> Option<Probe> {
    let [x, y] = spec.cell_centre(node % spec.cols, node / spec.cols);
    let nearest = tree.nearest_neighbor(&[x, y])?;
    Some(Probe {
        node,
        x,
        y,
        z: sea_z(x, y),
        normal: nearest.data,
        traced_land: traced_land(x, y),
    })
}

/// The lattice nodes within `band_m` of the coastline's `segments`, as probes.
fn band_probes(
    segments: &[Segment],
    spec: &GridSpec,
    band_m: f64,
    traced_land: &(dyn Fn(f64, f64) -> bool + Sync),
    sea_z: &(dyn Fn(f64, f64) -> f64 + Sync),
) -> Vec<Probe> {
    // Every node within the band of some segment (its box widened by the band), once.
    let mut nodes: HashSet<usize> = HashSet::new();
    let s = spec.cell_size_m;
    for seg in segments {
        let (a, b) = (seg.geom().from, seg.geom().to);
        let c0 = ((a[0].min(b[0]) - band_m - spec.origin_x_m) / s)
            .floor()
            .max(0.0) as usize;
        let c1 = ((a[0].max(b[0]) + band_m - spec.origin_x_m) / s)
            .ceil()
            .max(0.0) as usize;
        let r0 = ((a[1].min(b[1]) - band_m - spec.origin_y_m) / s)
            .floor()
            .max(0.0) as usize;
        let r1 = ((a[1].max(b[1]) + band_m - spec.origin_y_m) / s)
            .ceil()
            .max(0.0) as usize;
        for r in r0..r1.min(spec.rows) {
            for c in c0..c1.min(spec.cols) {
                let p = spec.cell_centre(c, r);
                if seg.geom().distance_2(&p) <= band_m * band_m {
                    nodes.insert(spec.index(c, r));
                }
            }
        }
    }
    let tree = RTree::bulk_load(segments.to_vec());
    let mut nodes: Vec<usize> = nodes.into_iter().collect();
    nodes.sort_unstable();
    nodes
        .into_par_iter()
        .filter_map(|node| probe_at(node, spec, &tree, traced_land, sea_z))
        .collect()
}

/// The median ground size of one mask pixel at the coastline's centre (on the sea surface
/// `sea_z`), over the cameras, metres: the distance to it over the focal length in pixels.
fn ground_pixel_m(
    coast: &MultiPolygon<f64>,
    sea_z: &(dyn Fn(f64, f64) -> f64 + Sync),
    cameras: &[Camera],
) -> f64 {
    use geo::Centroid;
    let Some(centre) = coast.centroid() else {
        return 0.5;
    };
    let target = nalgebra::Vector3::new(centre.x(), centre.y(), sea_z(centre.x(), centre.y()));
    let mut sizes: Vec<f64> = cameras
        .iter()
        .map(|c| (c.pose.centre - target).norm() / c.intrinsics.fy.max(1e-9))
        .filter(|s| s.is_finite() && *s > 0.0)
        .collect();
    if sizes.is_empty() {
        return 0.5;
    }
    let mid = sizes.len() / 2;
    *sizes.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[cfg(test)]
mod tests;

mod grow;
