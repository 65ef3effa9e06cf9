//! `report.json`: the measurement report, described by `schemas/report.schema.json`.
//!
//! The report is spec-shaped: [`Report`] mirrors the JSON field for field, and is assembled once,
//! after every stage, from the [`Measurement`], the georeferenced [`Products`] and what the
//! caller knows of the inputs and timings. Areas are m² in local ENU (planar, horizontal),
//! lengths metres.

use crate::method::georef::headline::Headline;
use crate::method::georef::Products;
use crate::method::measure::{Measurement, StageTimings};
use crate::method::vote::{VoteConfig, VoteRule, ZBufferCell};
use serde::{Deserialize, Serialize};
use std::io::{self, Write};

/// The version of atoll that wrote a report.
use crate::ATOLL_VERSION;

/// One input file or folder.
#[derive(Debug, Clone, Serialize)]
pub struct InputInfo {
    /// The path as given when relative, else from the scene folder's name down
    /// (`liberty/masks`), or its last component when it lies outside the scene
    /// ([`crate::io::shown::shown_path`]): never an absolute path.
    pub path: String,
    /// Total size in bytes.
    pub bytes: u64,
    /// Number of files (1 for a file).
    pub files: u64,
}

/// The inputs of a measurement.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    /// GES tracking JSON.
    pub tracking: InputInfo,
    /// Pi-Long reconstruction folder.
    pub reconstruction: InputInfo,
    /// Mask folder.
    pub masks: InputInfo,
}

/// The ENU origin.
#[derive(Debug, Clone, Serialize)]
pub struct OriginReport {
    /// Degrees north, WGS 84.
    pub latitude: f64,
    /// Degrees east, WGS 84.
    pub longitude: f64,
    /// Metres above the WGS 84 ellipsoid.
    pub height_m: f64,
    /// The local frame's definition.
    pub frame: &'static str,
}

/// The Sim(3) alignment.
#[derive(Debug, Clone, Serialize)]
pub struct AlignmentReport {
    /// Reconstruction units → metres.
    pub scale: f64,
    /// Row-major 3×3 rotation, reconstruction axes → ENU.
    pub rotation: [[f64; 3]; 3],
    /// ENU metres.
    pub translation: [f64; 3],
    /// Root mean square camera-centre residual over the frames used, metres.
    pub rmse_m: f64,
    /// Largest residual over the frames used, metres.
    pub max_residual_m: f64,
    /// Residual per frame (all frames), metres.
    pub residuals_m: Vec<f64>,
    /// Frame indices used in the final fit.
    pub frames_used: Vec<usize>,
    /// Frame indices dropped as outliers.
    pub frames_dropped: Vec<usize>,
    /// True when the real camera centres lie in a plane (a constant-altitude orbit).
    pub coplanar: bool,
}

/// How island points were chosen: the back-projection vote of the cloud into the masks.
#[derive(Debug, Clone, Serialize)]
pub struct VotingReport {
    /// Points in the reconstruction.
    pub points_total: usize,
    /// Island points under the configured rule.
    pub points_island: usize,
    /// Island points under the paper's rule (votes ≥ 3).
    pub points_island_paper: usize,
    /// `visibility` (atoll's default) or `min_votes` (the paper's).
    pub rule: &'static str,
    /// Minimum votes.
    pub min_votes: u16,
    /// Minimum fraction of the views that see a point which must mark it (visibility rule).
    pub min_fraction: Option<f64>,
    /// Z-buffer depth tolerance, metres.
    pub depth_tolerance_m: f64,
    /// Points nearer than this to a camera are culled, metres.
    pub min_depth_m: f64,
    /// Extra depth margin per metre of z-buffer cell footprint (0 = the paper's fixed margin).
    pub slope_tolerance: f64,
    /// `auto` or the fixed z-buffer cell side in pixels.
    pub zbuffer: String,
    /// Mean z-buffer cell side used over the frames, pixels.
    pub zbuffer_cell_px_mean: f64,
}

/// atoll's robust estimate.
#[derive(Debug, Clone, Serialize)]
pub struct RobustReport {
    /// Method name.
    pub method: &'static str,
    /// Density grid cell side, metres.
    pub cell_size_m: f64,
    /// Mean points per full land cell.
    pub points_per_cell: f64,
    /// Confidence level of its sampling interval `sampling_interval_m2`.
    pub confidence: f64,
    /// The Poisson bootstrap's interval (point sampling only), m².
    pub sampling_interval_m2: [f64; 2],
}

/// Other estimates, to see what each stage contributes.
#[derive(Debug, Clone, Serialize)]
pub struct EstimatesReport {
    /// The paper's grid rule on atoll's island points, m².
    pub paper_grid_on_atoll_points_m2: Option<f64>,
}

/// Seconds per stage.
#[derive(Debug, Clone, Serialize)]
pub struct TimingsReport {
    /// Reading inputs.
    pub read: f64,
    /// Alignment.
    pub align: f64,
    /// Loading masks and voting.
    pub vote: f64,
    /// Area estimates.
    pub area: f64,
    /// Coastline and GIS products, when made.
    pub products: Option<f64>,
    /// The whole command.
    pub total: f64,
}

/// One ruler of the Richardson ladder.
#[derive(Debug, Clone, Serialize)]
pub struct RulerReport {
    /// Divider opening, metres.
    pub ruler_m: f64,
    /// Coastline length at that ruler, metres.
    pub length_m: f64,
}

/// The traced coastline (local ENU, planar).
#[derive(Debug, Clone, Serialize)]
pub struct CoastlineReport {
    /// Number of islands (polygons).
    pub islands: usize,
    /// Number of holes (lagoons) over all islands.
    pub holes: usize,
    /// Area of the smoothed polygons, m².
    pub area_m2: f64,
    /// Planar length of every ring vertex to vertex (no ruler), metres; the headline length at a
    /// stated ruler is `length_m`.
    pub planar_perimeter_m: f64,
    /// The headline coastline length, metres, measured with `headline_ruler_m`.
    pub length_m: f64,
    /// The ruler of `length_m`, metres.
    pub headline_ruler_m: f64,
    /// Richardson divider lengths.
    pub rulers: Vec<RulerReport>,
    /// Fitted fractal dimension (L ∝ r^(1−D)).
    pub fractal_dimension: Option<f64>,
    /// Coverage level the coastline was traced at (chosen so its area matches `area_m2`).
    pub iso_level: f64,
    /// Cell side of the coverage grid it was traced on, metres.
    pub cell_size_m: f64,
    /// Largest vertex displacement by smoothing, metres.
    pub smoothing_max_displacement_m: f64,
    /// Every hole and separate part the trace gave, and whether it stands.
    pub rings: Vec<crate::method::coastline::RingVerdict>,
    /// What re-deciding the shore band by the masks did (`None`: not run).
    pub shore: Option<crate::method::shore::ShoreReport>,
}

/// Geodesic figures of the WGS 84 polygons.
#[derive(Debug, Clone, Serialize)]
pub struct GeodesicReport {
    /// Area on the WGS 84 ellipsoid, m².
    pub area_m2: f64,
    /// Ring lengths on the WGS 84 ellipsoid, metres.
    pub perimeter_m: f64,
}

/// The GIS products.
#[derive(Debug, Clone, Serialize)]
pub struct ProductsReport {
    /// CRS of the rasters and the point cloud, `EPSG:N`: the UTM zone (`EPSG:326zz`,
    /// `EPSG:327zz`) unless another was asked for.
    pub crs: String,
    /// The CRS's name, e.g. `WGS 84 / UTM zone 18N`.
    pub crs_name: String,
    /// The UTM zone's name when the CRS is a WGS 84 / UTM zone, else `None`.
    pub utm_zone: Option<String>,
    /// Raster cell side, metres.
    pub cell_size_m: f64,
    /// Raster columns.
    pub cols: usize,
    /// Raster rows.
    pub rows: usize,
    /// What heights are measured from.
    pub height_datum: String,
    /// Height of that datum above mean sea level (the GES altitude datum), metres.
    pub height_datum_offset_m: f64,
    /// The range of the products' height ramp, metres (heightmap.png, report.html's colour bar,
    /// the QGIS styles; [`Products::height_display_range_m`]); `None` without heights.
    pub height_display_range_m: Option<[f64; 2]>,
    /// Island cells holding points.
    pub cells_occupied: usize,
    /// Island cells filled by natural-neighbour interpolation.
    pub cells_filled: usize,
    /// Island cells holding points whose orthophoto colour comes from their neighbours (none of
    /// their points voted island by enough of the frames that see it).
    pub cells_color_from_neighbours: usize,
    /// The smoothing of `heightmap.tif` (the raw cells are `heightmap_raw.tif`; `None`: off).
    pub height_smoothing: Option<crate::method::georef::rasters::smooth::HeightSmoothing>,
    /// Floaters and isolated points removed from the island points before the rasters and
    /// `island.laz` (`None`: removal off).
    pub outliers: Option<OutliersReport>,
    /// Product files written beside report.json, in the order they were written: the staged
    /// set itself, so it names exactly what the folder holds (`stac.json` last).
    pub files: Vec<String>,
}

/// The statistical outlier removal on the island points ([`crate::method::cloud::outliers`]).
#[derive(Debug, Clone, Serialize)]
pub struct OutliersReport {
    /// Method, in words.
    pub method: String,
    /// Island points examined.
    pub points: usize,
    /// Points removed as outliers.
    pub removed: usize,
    /// Nearest neighbours each point's mean distance is taken over.
    pub neighbours: usize,
    /// Robust standard deviations above the median allowed.
    pub max_deviations: f64,
    /// Median over the points of the mean neighbour distance, metres.
    pub median_distance_m: f64,
    /// Mean neighbour distance above which a point was removed, metres.
    pub threshold_m: f64,
}

impl ProductsReport {
    /// The report of the georeferenced products, `files` the files written beside report.json.
    pub fn new(p: &Products, files: Vec<String>) -> ProductsReport {
        let g = &p.rasters.grid;
        ProductsReport {
            crs: format!("EPSG:{}", p.epsg()),
            crs_name: p.crs().name(),
            utm_zone: match p.crs() {
                crate::method::crs::Crs::Utm(zone) => Some(zone.name()),
                _ => None,
            },
            cell_size_m: g.cell_size_m,
            cols: g.cols,
            rows: g.rows,
            height_datum: crate::io::las::height_words(p.sea_level.height_m),
            height_datum_offset_m: p.sea_level.height_m,
            height_display_range_m: p.height_display_range_m(),
            cells_occupied: p.rasters.occupied_cells,
            cells_filled: p.rasters.filled_cells,
            cells_color_from_neighbours: p.rasters.color_from_neighbours_cells,
            height_smoothing: p.rasters.smoothing,
            outliers: p.outliers.as_ref().map(|(cfg, stats)| OutliersReport {
                method: "statistical: mean distance to the nearest neighbours over the median + \
                         max_deviations × 1.4826 MAD (and over three times the median)"
                    .to_string(),
                points: stats.points,
                removed: stats.removed,
                neighbours: cfg.neighbours,
                max_deviations: cfg.max_deviations,
                median_distance_m: finite_or_zero(stats.median_distance),
                threshold_m: finite_or_zero(stats.threshold),
            }),
            files,
        }
    }
}

/// JSON has no NaN or infinity: too few points to judge report 0.
fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

impl CoastlineReport {
    /// The report of a traced coastline.
    pub fn new(
        c: &crate::method::coastline::Coastline,
        rings: &[crate::method::coastline::RingVerdict],
        shore: Option<&crate::method::shore::ShoreReport>,
    ) -> CoastlineReport {
        CoastlineReport {
            islands: c.islands.len(),
            holes: c.islands.iter().map(|i| i.polygon.interiors().len()).sum(),
            area_m2: c.area_m2(),
            planar_perimeter_m: c.perimeter_m(),
            length_m: c.headline.length_m,
            headline_ruler_m: c.headline.ruler_m,
            rulers: c
                .lengths
                .iter()
                .map(|r| RulerReport {
                    ruler_m: r.ruler_m,
                    length_m: r.length_m,
                })
                .collect(),
            fractal_dimension: c.fractal_dimension,
            iso_level: c.iso_level,
            cell_size_m: c.cell_size_m,
            smoothing_max_displacement_m: c.smoothing.max_displacement_m,
            rings: rings.to_vec(),
            shore: shore.cloned(),
        }
    }
}

/// `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The atoll version that wrote this report.
    pub atoll_version: &'static str,
    /// Island name, when known.
    pub name: Option<String>,
    /// Headline: atoll's planar area (local ENU), m²: the area of the coastline whose shore the
    /// masks decided (`area_method` "shore"), else the island points' density estimate
    /// (`area_points_m2`, `area_method` "points").
    pub area_m2: f64,
    /// Where `area_m2` comes from: "shore" or "points".
    pub area_method: &'static str,
    /// The island points' density-normalised estimate, m² (the headline before the shore
    /// refinement; `interval` is its interval).
    pub area_points_m2: f64,
    /// Interval of `area_m2` at its confidence (`shore_interval` or `interval` says what each
    /// source contributes), m².
    pub area_interval_m2: [f64; 2],
    /// The interval of the shore's area and its parts (frames, segmentation, sea level), when
    /// `area_method` is "shore".
    pub shore_interval: Option<crate::method::shore::ShoreInterval>,
    /// The interval of `area_points_m2`: sampling, alignment scale and segmentation together.
    pub interval: crate::method::interval::AreaInterval,
    /// The paper's estimate exactly as published (votes ≥ 3, s = max(2·d_avg, 0.05 m)), m².
    pub area_paper_m2: f64,
    /// The paper's cell size s, metres.
    pub cell_size_m: f64,
    /// Mean 2-D nearest-neighbour spacing of the paper's island points, metres.
    pub mean_spacing_m: f64,
    /// Occupied cells of the paper's grid.
    pub paper_occupied_cells: u64,
    /// atoll's estimate in detail.
    pub robust: RobustReport,
    /// Other estimates.
    pub estimates: EstimatesReport,
    /// The Sim(3) alignment.
    pub alignment: AlignmentReport,
    /// The voting.
    pub voting: VotingReport,
    /// The cross-checks of tracking and reconstruction.
    pub consistency: crate::method::consistency::Consistency,
    /// The drift correction: per-frame residuals before and after, and how far points moved.
    pub drift: crate::method::drift::DriftReport,
    /// ENU origin.
    pub origin: OriginReport,
    /// Seconds per stage.
    pub timings_s: TimingsReport,
    /// Input paths and sizes.
    pub inputs: Inputs,
    /// The sea level the shore's probes and the heights used, the GES datum and the observed
    /// sea beside each other, when products were made.
    pub sea_level: Option<crate::method::georef::SeaLevel>,
    /// The point the orbit looks at, ENU metres: the island measured is the one that holds it.
    pub orbit_centre_enu_m: Option<[f64; 2]>,
    /// Other islands and the mainland's edge the masks also call island, left out of `area_m2`
    /// and every coastline product (empty when none, or when kept on request).
    pub neighbours: Vec<crate::method::georef::Neighbour>,
    /// Frames whose masks disagree with the other frames' through the cloud (a failed
    /// segmentation, a frame of another take), left out of the shore's vote: each with the share
    /// of the island points it sees that its mask calls sea.
    pub masks_left_out: Vec<crate::method::consistency::frames::FrameAgreement>,
    /// The coastline, when products were made.
    pub coastline: Option<CoastlineReport>,
    /// Geodesic area and perimeter of the WGS 84 coastline, when products were made.
    pub geodesic: Option<GeodesicReport>,
    /// The GIS products, when made.
    pub products: Option<ProductsReport>,
    /// Model inference times, when `atoll reconstruct` or `atoll segment` made the inputs.
    pub inference: Option<InferenceReport>,
}

/// The caller's timings of a run, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunTimings {
    /// Reading the inputs.
    pub read_s: f64,
    /// Georeferencing and writing the products, when made.
    pub products_s: Option<f64>,
    /// The whole run up to the report.
    pub total_s: f64,
}

/// What a report is assembled from, besides the measurement.
#[derive(Debug, Clone)]
pub struct ReportParts<'a> {
    /// The voting configuration of the headline points.
    pub vote: &'a VoteConfig,
    /// The georeferenced coastline: the headline area when its shore was refined
    /// ([`Products::headline`]), and the `coastline` and `geodesic` sections.
    pub outline: Option<&'a Products>,
    /// The georeferenced products, when written, with the files staged beside report.json in
    /// the order they were written (the `products` section).
    pub products: Option<(&'a Products, &'a [String])>,
    /// The caller's timings.
    pub timings: RunTimings,
}

impl AlignmentReport {
    /// The report of the Sim(3) alignment.
    fn new(a: &crate::method::align::Alignment) -> AlignmentReport {
        let r = &a.sim3.rotation;
        AlignmentReport {
            scale: a.sim3.scale,
            rotation: [
                [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
            ],
            translation: [
                a.sim3.translation.x,
                a.sim3.translation.y,
                a.sim3.translation.z,
            ],
            rmse_m: a.rmse_m,
            max_residual_m: a.max_residual_m,
            residuals_m: a.residuals_m.clone(),
            frames_used: a.frames_used.clone(),
            frames_dropped: a.frames_dropped.clone(),
            coplanar: a.conditioning.coplanar,
        }
    }
}

impl VotingReport {
    /// The report of the vote of `m` under `vote`.
    fn new(m: &Measurement, vote: &VoteConfig) -> VotingReport {
        let (rule, min_votes, min_fraction) = match vote.rule {
            VoteRule::MinVotes { min_votes } => ("min_votes", min_votes, None),
            VoteRule::Visibility {
                min_fraction,
                min_votes,
            } => ("visibility", min_votes, Some(min_fraction)),
        };
        let zbuffer = match vote.zbuffer {
            ZBufferCell::Fixed(px) => px.to_string(),
            ZBufferCell::Auto { .. } => "auto".to_string(),
        };
        let zmean = if m.frame_stats.is_empty() {
            0.0
        } else {
            m.frame_stats
                .iter()
                .map(|s| f64::from(s.zbuffer_cell_px))
                .sum::<f64>()
                / m.frame_stats.len() as f64
        };
        VotingReport {
            points_total: m.points_total,
            points_island: m.island.iter().filter(|b| **b).count(),
            points_island_paper: m.island_paper.iter().filter(|b| **b).count(),
            rule,
            min_votes,
            min_fraction,
            depth_tolerance_m: vote.depth_tolerance_m,
            min_depth_m: vote.min_depth_m,
            slope_tolerance: vote.slope_tolerance,
            zbuffer,
            zbuffer_cell_px_mean: zmean,
        }
    }
}

impl TimingsReport {
    /// The stages' timings of the measurement with the caller's.
    fn new(stages: &StageTimings, run: &RunTimings) -> TimingsReport {
        TimingsReport {
            read: run.read_s,
            align: stages.align_s,
            vote: stages.vote_s,
            area: stages.area_s,
            products: run.products_s,
            total: run.total_s,
        }
    }
}

impl Report {
    /// Assembles the report of a run from every stage's result.
    pub fn new(
        m: &Measurement,
        parts: ReportParts<'_>,
        inputs: Inputs,
        name: Option<String>,
        inference: Option<InferenceReport>,
    ) -> Report {
        let ReportParts {
            vote,
            outline,
            products,
            timings,
        } = parts;
        let headline = outline.map_or_else(|| Headline::of_points(m), |p| p.headline);
        Report {
            atoll_version: ATOLL_VERSION,
            name,
            area_m2: headline.area_m2,
            area_method: headline.method.name(),
            area_points_m2: m.robust.area_m2,
            area_interval_m2: headline.interval_m2,
            shore_interval: outline.and_then(|p| p.shore_interval),
            interval: m.interval,
            drift: m.drift.clone(),
            area_paper_m2: m.paper.area_m2,
            cell_size_m: m.paper.cell_size_m,
            mean_spacing_m: m.paper.mean_spacing_m,
            paper_occupied_cells: m.paper.occupied_cells,
            robust: RobustReport {
                method: "density-normalised count",
                cell_size_m: m.robust.cell_size_m,
                points_per_cell: m.robust.points_per_cell,
                confidence: m.robust.confidence,
                sampling_interval_m2: m.robust.interval_m2,
            },
            estimates: EstimatesReport {
                paper_grid_on_atoll_points_m2: m
                    .paper_grid_on_robust_votes
                    .as_ref()
                    .map(|p| p.area_m2),
            },
            alignment: AlignmentReport::new(&m.alignment),
            voting: VotingReport::new(m, vote),
            consistency: m.consistency.clone(),
            origin: OriginReport {
                latitude: m.origin.latitude_deg,
                longitude: m.origin.longitude_deg,
                height_m: m.origin.height_m,
                frame: "local East-North-Up tangent to WGS 84 at the origin, metres",
            },
            timings_s: TimingsReport::new(&m.timings, &timings),
            inputs,
            sea_level: outline.map(|p| p.sea_level.clone()),
            orbit_centre_enu_m: outline.and_then(|p| p.orbit_centre_enu_m),
            neighbours: outline.map_or_else(Vec::new, |p| p.neighbours.clone()),
            masks_left_out: outline.map_or_else(Vec::new, |p| p.frames_left_out.clone()),
            coastline: outline
                .map(|p| CoastlineReport::new(&p.coastline, &p.rings, p.shore.as_ref())),
            geodesic: outline.map(|p| GeodesicReport {
                area_m2: p.geodesic_area_m2,
                perimeter_m: p.geodesic_perimeter_m,
            }),
            products: products.map(|(p, files)| ProductsReport::new(p, files.to_vec())),
            inference,
        }
    }

    /// The run in one line: the area with its interval and the paper's rule (m²), the
    /// coastline's length at its ruler (metres), the alignment RMSE, and where the products are.
    pub fn summary(&self, out: &std::path::Path) -> String {
        let coast = self.coastline.as_ref().map_or(String::new(), |c| {
            format!(
                "; coastline {:.0} m at a {:.0} m ruler",
                c.length_m, c.headline_ruler_m
            )
        });
        format!(
            "area {:.0} m² (95% interval {:.0}–{:.0}); paper's rule {:.0} m²{coast}; alignment \
             RMSE {:.2} m; products in {}",
            self.area_m2,
            self.area_interval_m2[0],
            self.area_interval_m2[1],
            self.area_paper_m2,
            self.alignment.rmse_m,
            out.display()
        )
    }
}

/// File name of an inference record, written by `atoll reconstruct` into its output folder and
/// by `atoll segment` into its mask folder; `atoll measure` copies them into the report.
pub const INFERENCE_FILE: &str = "inference.json";

/// How one chunk was merged by `atoll reconstruct`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChunkRecord {
    /// First and one-past-last frame of the chunk.
    pub frames: [usize; 2],
    /// Scale of the chunk's frame → merged frame similarity (1 for the first chunk).
    pub scale: f64,
    /// Overlapping points used for the fit (0 for the first chunk).
    pub correspondences: usize,
    /// Weighted fraction of them within the Huber threshold.
    pub inlier_fraction: Option<f64>,
    /// Median residual of the fit, merged-frame units.
    pub median_residual: Option<f64>,
    /// Huber threshold, merged-frame units.
    pub huber_threshold: Option<f64>,
}

/// One inference stage: which model ran where, and how long per frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InferenceRecord {
    /// `reconstruct` or `segment`.
    pub stage: String,
    /// The model file as given when relative, else its file name (never an absolute path:
    /// [`crate::io::shown::shown_path`]).
    pub model: String,
    /// `cpu` or `cuda`.
    pub device: String,
    /// ONNX Runtime version.
    pub onnxruntime: String,
    /// Frames processed.
    pub frames: u64,
    /// Model runs (chunks or images).
    pub runs: u64,
    /// Model input width, pixels.
    pub input_width: u32,
    /// Model input height, pixels.
    pub input_height: u32,
    /// Time inside the model's runs, milliseconds (reading and writing files excluded).
    pub total_ms: f64,
    /// `total_ms / frames`.
    pub per_frame_ms: f64,
    /// The reconstruction model's kind, `pi3` or `vggt`, for `reconstruct` (absent in
    /// records written before VGGT was supported: those were Pi3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_kind: Option<String>,
    /// Chunk merging, for `reconstruct`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chunks: Option<Vec<ChunkRecord>>,
    /// The prompts and scores of a promptable (SAM-family) `segment`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prompted: Option<PromptedRecord>,
}

/// A promptable segmentation run: which graphs, and each frame's prompt and score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PromptedRecord {
    /// `sam`, `sam2` or `efficientsam`.
    pub family: String,
    /// The encoder file, named as [`InferenceRecord::model`] is.
    pub encoder: String,
    /// The decoder file, likewise.
    pub decoder: String,
    /// The orbit's point of interest, ENU metres east and north of the tracking's origin.
    pub point_of_interest_enu_m: [f64; 2],
    /// Frames whose best score is below this are flagged `low_score`.
    pub min_score: f32,
    /// Frames flagged `low_score`.
    pub low_score_frames: u64,
    /// One record per frame, in frame order.
    pub frames: Vec<PromptedFrame>,
}

/// One frame's prompt and the chosen mask's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PromptedFrame {
    /// The frame's file name.
    pub frame: String,
    /// The positive point, frame pixels (continuous: pixel centres at +0.5).
    pub prompt_px: [f64; 2],
    /// Negative points sent with it, frame pixels.
    pub negatives: usize,
    /// The chosen (best-scored) candidate's index among the decoder's masks.
    pub candidate: usize,
    /// Its predicted IoU.
    pub score: f32,
    /// Whether the score is below `min_score`.
    pub low_score: bool,
    /// Island pixels in the mask.
    pub island_px: u64,
}

/// The inference stages that made a measurement's inputs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct InferenceReport {
    /// The reconstruction stage, when the reconstruction folder holds a record.
    pub reconstruct: Option<InferenceRecord>,
    /// The segmentation stage, when the mask folder holds a record.
    pub segment: Option<InferenceRecord>,
}

/// Writes an inference record as pretty JSON.
///
/// ```
/// use atoll::io::report::{read_inference, write_inference, InferenceRecord};
/// let r = InferenceRecord {
///     stage: "segment".into(), model: "m.onnx".into(), device: "cpu".into(),
///     onnxruntime: "1.22.1".into(), frames: 2, runs: 2, input_width: 56, input_height: 28,
///     total_ms: 3.0, per_frame_ms: 1.5, model_kind: None, chunks: None, prompted: None,
/// };
/// let mut out = Vec::new();
/// write_inference(&mut out, &r).unwrap();
/// assert_eq!(read_inference(&out[..]).unwrap(), r); // milliseconds round-trip
/// ```
pub fn write_inference<W: Write>(mut w: W, record: &InferenceRecord) -> io::Result<()> {
    serde_json::to_writer_pretty(&mut w, record)?;
    w.write_all(b"\n")
}

/// Reads an inference record.
pub fn read_inference<R: std::io::Read>(r: R) -> Result<InferenceRecord, serde_json::Error> {
    serde_json::from_reader(r)
}

/// Writes a report as pretty JSON.
pub fn write_report<W: Write>(mut w: W, report: &Report) -> io::Result<()> {
    serde_json::to_writer_pretty(&mut w, report)?;
    w.write_all(b"\n")
}
