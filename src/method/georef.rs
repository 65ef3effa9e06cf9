//! The georeferencing stage: a [`Measurement`] (island points in local ENU metres) → the
//! [`Products`] every GIS writer encodes: coastline polygons in ENU, WGS 84 and the products'
//! projected CRS (the UTM zone by default, [`GeorefConfig::crs`]), their figures, the rasters
//! and the island points above the observed sea surface in that CRS.
//!
//! ```text
//! Measurement ─coverage grid─trace→ Coastline (ENU) ─exact ENU→WGS 84→ lon/lat polygons, geodesic figures
//!             ─votes of the points inside─retain_rings→ only holes the masks call water, parts they call land
//!             ─island points─find_outliers→ clean points
//!             ─clean points + coastline─build_rasters→ projected polygons, heights, footprint, orthophoto, points
//! ```
//!
//! Floaters and isolated points are removed from the island points before the rasters and the
//! point cloud ([`crate::method::cloud::outliers`]); the headline area and the coastline are measured
//! before, on every island point, so they do not change.
//!
//! Pure computation: nothing here touches a file. Every conversion is exact (through ECEF, see
//! [`crate::method::geodesy`] and [`crate::method::utm`]).

pub mod classify;
pub mod evidence;
pub mod headline;
pub mod parts;
pub mod rasters;
pub mod sea;
pub mod sea_level;
mod steps;

pub use evidence::{judge_rings, verdict_from_counts, PointEvidence, RingEvidenceConfig};
pub use parts::{orbit_centre, split_parts, Neighbour, PartsConfig};
pub use sea::{sea_surface, SeaSurfaceConfig};
pub use sea_level::{decide_sea_level, SeaLevel, SeaLevelConfig, SeaLevelSource, VerticalError};

use crate::method::coastline::{trace, Coastline, CoastlineConfig, CoastlineError, RingVerdict};

use crate::method::cloud::outliers::{OutlierConfig, OutlierStats};
use crate::method::consistency::frames::{
    disagreeing_frames, frame_disagreement, island_majority, FrameAgreement, FrameAgreementConfig,
    KeptMasks,
};
use crate::method::crs::Crs;
use crate::method::geodesy::LocalFrame;
use crate::method::measure::Measurement;
use crate::method::shore::{
    refine_shore, shore_interval, ShoreConfig, ShoreError, ShoreInterval, ShoreReport, ShoreViews,
};
use crate::setting::{check, positive, ConfigError, Setting};
use classify::{classify_points, ClassifyConfig, PointClass};
use geo::Polygon;
use headline::Headline;
use rasters::{build_rasters_beside, RasterInput, Rasters, RastersConfig, RastersError};

/// Tuning of [`georeference`].
#[derive(Debug, Clone)]
pub struct GeorefConfig {
    /// Coastline tracing; its `target_area_m2` is set to the measurement's headline area.
    pub coastline: CoastlineConfig,
    /// The CRS of the rasters, projected polygons and points: projected, in metres, with an EPSG
    /// code ([`Crs::for_products`]); `None` takes the WGS 84 / UTM zone of the site.
    pub crs: Option<Crs>,
    /// Raster cell side in metres of the products' CRS; `None` takes the paper's adaptive cell
    /// `max(2·d_avg, 0.05 m)` rounded to the centimetre.
    pub raster_cell_size_m: Option<f64>,
    /// Fill footprint cells without points by natural-neighbour interpolation (default true;
    /// false leaves them nodata).
    pub fill_gaps: bool,
    /// Which holes and separate parts stand (by the masks' votes of the points inside).
    pub rings: RingEvidenceConfig,
    /// Removal of floaters and isolated island points before the rasters and the point cloud;
    /// `None` keeps every point.
    pub outliers: Option<OutlierConfig>,
    /// ASPRS classes of the island points (ground, water, noise).
    pub classify: ClassifyConfig,
    /// The coastline is traced on a coverage field this many times finer than the density grid
    /// (its density unchanged, see [`DensityGrid::fine_coverage`](crate::method::area::DensityGrid::fine_coverage));
    /// 1 traces on the density grid itself. Default 2: on the accuracy matrix it brings the
    /// coastline closer to the true outline on the dense scenes and slightly away on the sparse
    /// 3 km island (the measured offsets are in docs/method.md).
    pub trace_refinement: usize,
    /// Re-deciding the band along the traced coastline by the masks ([`crate::method::shore`]) when the
    /// views are given ([`georeference_with_views`]); `None` keeps the traced coastline.
    pub shore: Option<ShoreConfig>,
    /// Which points measure the observed sea surface (the cross-check of the sea level).
    pub sea: SeaSurfaceConfig,
    /// Which surface is the sea: the datum of heights and of the shore's probes.
    pub sea_level: SeaLevelConfig,
    /// Which traced parts are the island at the orbit's centre, which its neighbours.
    pub parts: PartsConfig,
    /// Which frames' masks disagree with the others, to be left out of the shore's vote.
    pub frames: FrameAgreementConfig,
}

impl Default for GeorefConfig {
    fn default() -> Self {
        GeorefConfig {
            coastline: CoastlineConfig::default(),
            crs: None,
            raster_cell_size_m: None,
            fill_gaps: true,
            rings: RingEvidenceConfig::default(),
            outliers: Some(OutlierConfig::default()),
            classify: ClassifyConfig::default(),
            trace_refinement: 2,
            shore: Some(ShoreConfig::default()),
            sea: SeaSurfaceConfig::default(),
            sea_level: SeaLevelConfig::default(),
            parts: PartsConfig::default(),
            frames: FrameAgreementConfig::default(),
        }
    }
}

impl GeorefConfig {
    /// Checks the tunable settings' ranges (the first one outside names itself).
    ///
    /// ```
    /// use atoll::method::georef::GeorefConfig;
    /// let cfg = GeorefConfig { trace_refinement: 9, ..GeorefConfig::default() };
    /// assert_eq!(
    ///     cfg.validate().unwrap_err().to_string(),
    ///     "trace_refinement must be between 1 and 8, got 9"
    /// );
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive(Setting::RasterCell, self.raster_cell_size_m)?;
        positive(Setting::MinIslandArea, Some(self.coastline.min_area_m2))?;
        positive(Setting::Ruler, self.coastline.headline_ruler_m)?;
        check(
            Setting::TraceRefinement,
            (1..=8).contains(&self.trace_refinement),
            "between 1 and 8",
            self.trace_refinement,
        )
    }
}

/// What can go wrong while georeferencing.
#[derive(Debug, thiserror::Error)]
pub enum GeorefError {
    /// The coastline could not be traced.
    #[error("tracing the coastline")]
    Coastline(#[from] CoastlineError),
    /// The raster products could not be built.
    #[error("building the raster products")]
    Rasters(#[from] RastersError),
    /// The shore band could not be re-decided by the masks.
    #[error("refining the shore by the masks")]
    Shore(#[from] ShoreError),
}

/// The observed sea surface ([`sea_surface`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightDatum {
    /// Height of the observed sea above the frame's level surface of height 0 (the GES altitude
    /// datum), metres.
    pub offset_m: f64,
    /// Number of points it was measured on (0 when none qualified).
    pub points: usize,
    /// Standard deviation of the medians of the sea points in eight sectors round the island,
    /// metres: how far the observed sea surface tilts or bends (the reconstruction's leftover
    /// drift), 0 when fewer than two sectors hold points.
    pub sector_sd_m: f64,
}

/// One island of the coastline, georeferenced, in the order of `Coastline::islands`.
#[derive(Debug, Clone)]
pub struct IslandOutline {
    /// The polygon in lon/lat degrees (WGS 84; x longitude, y latitude), exterior
    /// counter-clockwise and holes clockwise (RFC 7946).
    pub lonlat: Polygon<f64>,
    /// The polygon in metres of [`Products::crs`].
    pub projected: Polygon<f64>,
    /// Planar length of all its rings at the coastline's headline ruler, metres.
    pub ruler_length_m: f64,
    /// Area on the WGS 84 ellipsoid, m².
    pub geodesic_area_m2: f64,
    /// Length of all its rings on the WGS 84 ellipsoid, metres.
    pub geodesic_perimeter_m: f64,
}

/// Everything the GIS writers need: the output of [`georeference`].
#[derive(Debug, Clone)]
pub struct Products {
    /// The ENU frame the measurement is in.
    pub frame: LocalFrame,
    /// The coastline in local ENU metres.
    pub coastline: Coastline,
    /// Each island georeferenced, in the order of `coastline.islands`.
    pub islands: Vec<IslandOutline>,
    /// Geodesic area of all islands on the WGS 84 ellipsoid, m².
    pub geodesic_area_m2: f64,
    /// Geodesic length of all rings on the WGS 84 ellipsoid, metres.
    pub geodesic_perimeter_m: f64,
    /// The sea level: the probes' surface and the datum of every height, with the observed sea
    /// beside it.
    pub sea_level: SeaLevel,
    /// The point the orbit looks at (ENU metres), by which the island was told from its
    /// neighbours.
    pub orbit_centre_enu_m: Option<[f64; 2]>,
    /// Other islands and the mainland's edge that the masks also call island, set apart.
    pub neighbours: Vec<Neighbour>,
    /// Frames whose masks disagree with the others, left out of the shore's vote.
    pub frames_left_out: Vec<FrameAgreement>,
    /// Rasters (heights above `sea_level`, footprint, orthophoto) and the island points with
    /// heights above it; its `crs` is the CRS of every projected value here.
    pub rasters: Rasters,
    /// Colours of the island points, in the order of `rasters.points_xy`.
    pub island_colors: Option<Vec<[u8; 3]>>,
    /// Every hole and separate part the trace gave, with whether it stands (ENU metres).
    pub rings: Vec<RingVerdict>,
    /// The outlier removal that ran on the island points, and what it removed (`None`: off).
    pub outliers: Option<(OutlierConfig, OutlierStats)>,
    /// ASPRS class of each island point, in the order of `rasters.points_xy`
    /// ([`classify::classify_points`]).
    pub point_classes: Vec<PointClass>,
    /// What the shore refinement did (`None`: not run).
    pub shore: Option<ShoreReport>,
    /// The interval of the refined coastline's area, the headline when the shore was refined.
    pub shore_interval: Option<ShoreInterval>,
    /// The headline area every product states: the refined coastline's when the shore was
    /// refined, else the points' estimate.
    pub headline: Headline,
}

impl Products {
    /// The projected CRS of the rasters, polygons and points (metres, with an EPSG code).
    pub fn crs(&self) -> &Crs {
        &self.rasters.crs
    }

    /// The height ramp's range, metres: the 2nd and 98th percentile of the height map's cells
    /// ([`crate::method::raster::display_range`]), `None` without a height. The one range
    /// `heightmap.png`, `report.html`, the QGIS styles, `report.json` and `stac.json` state.
    pub fn height_display_range_m(&self) -> Option<[f64; 2]> {
        crate::method::raster::display_range(&self.rasters.height_m.data)
    }

    /// The EPSG code of [`Products::crs`].
    pub fn epsg(&self) -> u32 {
        // `Crs::for_products` let only CRSs with a code through.
        self.rasters.crs.epsg().unwrap_or_default()
    }
}

/// Georeferences a measurement: traces the coastline on a coverage field finer than the robust
/// area's density grid ([`GeorefConfig::trace_refinement`]; at the iso level whose area equals
/// the headline area), converts it exactly to WGS 84 and the products' CRS, and builds the
/// rasters and points with heights above the observed sea surface ([`sea_surface`]).
///
/// ```no_run
/// # fn demo(m: &atoll::method::measure::Measurement) -> Result<(), atoll::method::georef::GeorefError> {
/// use atoll::method::georef::{georeference, GeorefConfig};
/// let p = georeference(m, &GeorefConfig::default())?;
/// println!("{:.0} m² on the WGS 84 ellipsoid, rasters in EPSG:{}", p.geodesic_area_m2, p.epsg());
/// # Ok(()) }
/// ```
pub fn georeference(m: &Measurement, cfg: &GeorefConfig) -> Result<Products, GeorefError> {
    georeference_with_views(m, cfg, None)
}

/// [`georeference`], with the band along the traced coastline re-decided by the masks seen
/// through `views` ([`crate::method::shore`], [`GeorefConfig::shore`]).
pub fn georeference_with_views(
    m: &Measurement,
    cfg: &GeorefConfig,
    views: Option<&ShoreViews<'_>>,
) -> Result<Products, GeorefError> {
    let mut clock = StepClock::new();
    let island_xy: Vec<[f64; 2]> = m
        .aligned_cloud
        .positions
        .iter()
        .zip(&m.island)
        .filter(|(_, f)| **f)
        .map(|(p, _)| [f64::from(p[0]), f64::from(p[1])])
        .collect();
    let field = m
        .robust
        .grid
        .fine_coverage(&island_xy, cfg.trace_refinement);
    clock.lap("fine coverage");
    let coastline_cfg = CoastlineConfig {
        target_area_m2: Some(m.robust.area_m2),
        ..cfg.coastline.clone()
    };
    let mut coastline = trace(&field, &coastline_cfg)?;
    clock.lap("trace");
    let frame = LocalFrame::new(m.origin);
    let observed = sea_surface(m, &field, &coastline, &cfg.sea);
    let centre = orbit_centre(&m.cameras, 0.0);
    let sea_level = decide_sea_level(
        &observed,
        &VerticalError {
            scale_rel_sd: m.interval.scale_rel_sd,
            rmse_m: m.alignment.rmse_m,
            camera_distance_m: crate::method::camera::median_distance_m(
                &m.cameras,
                centre.unwrap_or([0.0, 0.0]),
            )
            .unwrap_or(0.0),
        },
        &cfg.sea_level,
    );
    if let Some(w) = &sea_level.warning {
        log::warn!("{w}");
    }
    let sea_z = |x: f64, y: f64| sea_level.z_at(&frame, x, y);
    clock.lap("sea surface");
    // Only the island the orbit looks at: the other parts' cells leave the field.
    let split = |c: &Coastline| {
        split_parts(
            c,
            centre.unwrap_or([0.0, 0.0]),
            &m.cameras,
            sea_level.height_m,
            &frame,
            &cfg.parts,
        )
    };
    let (keep, mut neighbours) = split(&coastline);
    let (field, apart_flags) = steps::set_apart(m, field, &mut coastline, &keep, &neighbours);
    let island_flags = apart_flags.map_or(
        std::borrow::Cow::Borrowed(&m.island),
        std::borrow::Cow::Owned,
    );
    // Frames whose masks disagree with the others vote on no probe.
    let mut frames_left_out = Vec::new();
    let (kept_cameras, kept_masks);
    let kept_views;
    let views = match (views, &cfg.shore) {
        (Some(v), Some(_)) => {
            let sample: Vec<nalgebra::Vector3<f64>> = island_majority(&m.counts, &cfg.frames)
                .into_iter()
                .map(|i| {
                    let p = m.aligned_cloud.positions[i];
                    nalgebra::Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
                })
                .collect();
            let agreement = frame_disagreement(&sample, v.cameras, v.masks)
                .map_err(|(frame, source)| ShoreError::Mask { frame, source })?;
            frames_left_out = disagreeing_frames(&agreement, &cfg.frames);
            if frames_left_out.is_empty() {
                Some(v)
            } else {
                steps::warn_frames_left_out(&frames_left_out);
                let out: Vec<usize> = frames_left_out.iter().map(|f| f.frame).collect();
                let kept: Vec<usize> = (0..v.cameras.len()).filter(|k| !out.contains(k)).collect();
                kept_cameras = kept.iter().map(|&k| v.cameras[k]).collect::<Vec<_>>();
                kept_masks = KeptMasks {
                    inner: v.masks,
                    kept,
                };
                kept_views = ShoreViews {
                    cameras: &kept_cameras,
                    masks: &kept_masks,
                };
                Some(&kept_views)
            }
        }
        (v, _) => v,
    };
    clock.lap("frame agreement");
    let mut shore = None;
    let coastline_cfg = match (views, &cfg.shore) {
        (Some(views), Some(sc)) => {
            let (fine, report) = refine_shore(
                &field,
                coastline.iso_level,
                &coastline.multipolygon(),
                &sea_z,
                views,
                sc,
            )?;
            let refined_cfg = CoastlineConfig {
                target_area_m2: None,
                iso_level: 0.5,
                headline_ruler_m: Some(coastline.headline.ruler_m),
                ..cfg.coastline.clone()
            };
            clock.lap("shore refinement");
            coastline = trace(&fine, &refined_cfg)?;
            // The masks may have drawn land the first trace did not hold: only the island's.
            let (keep, more) = split(&coastline);
            if !more.is_empty() {
                keep_parts(&mut coastline, &keep);
                neighbours.extend(more);
            }
            clock.lap("trace refined");
            shore = Some(report);
            refined_cfg
        }
        _ => coastline_cfg,
    };
    let evidence = judge_rings(
        &coastline,
        &PointEvidence {
            positions: &m.aligned_cloud.positions,
            island: &island_flags,
            counts: &m.counts,
        },
        &cfg.rings,
    );
    let rings = coastline.retain_rings(&coastline_cfg, &evidence)?;
    clock.lap("ring evidence");
    let shore_interval = shore.as_ref().map(|r| {
        shore_interval(
            coastline.area_m2(),
            r,
            sea_level.sd_m,
            m.interval.confidence,
        )
    });
    let (island, shares, outliers) = steps::island_points(m, &island_flags, cfg.outliers.as_ref());
    clock.lap("outliers");
    let cell = cfg
        .raster_cell_size_m
        .unwrap_or_else(|| (m.paper.cell_size_m * 100.0).round().max(5.0) / 100.0);
    // The point classes are made while the rasters' gaps are filled.
    let coastline_enu = coastline.multipolygon();
    let input = RasterInput {
        points_enu: &island.positions,
        colors: island.colors.as_deref(),
        vote_shares: (shares.len() == island.positions.len()).then_some(shares.as_slice()),
        frame: &frame,
        coastline_enu: &coastline_enu,
        height_datum_m: sea_level.height_m,
    };
    let (rasters, point_classes) = build_rasters_beside(
        &input,
        &RastersConfig {
            cell_size_m: cell,
            crs: cfg.crs.clone(),
            fill_gaps: cfg.fill_gaps,
            ..RastersConfig::default()
        },
        |points_xy, footprint| classify_points(points_xy, footprint, &cfg.classify),
    )?;
    clock.lap("rasters and classify");
    let islands = steps::outlines(&coastline, &rasters.coastline_xy.0, &frame);
    clock.lap("outlines");
    let coastline_area_m2 = coastline.area_m2();
    Ok(Products {
        frame,
        geodesic_area_m2: islands.iter().map(|i| i.geodesic_area_m2).sum(),
        geodesic_perimeter_m: islands.iter().map(|i| i.geodesic_perimeter_m).sum(),
        coastline,
        islands,
        sea_level,
        orbit_centre_enu_m: centre,
        neighbours,
        frames_left_out,
        rasters,
        island_colors: island.colors,
        rings,
        outliers,
        point_classes,
        shore,
        headline: Headline::from_parts(
            m.robust.area_m2,
            (m.interval.interval_m2, m.interval.confidence),
            shore_interval.as_ref().map(|i| (coastline_area_m2, i)),
        ),
        shore_interval,
    })
}

/// Keeps the parts of `coastline` at the indices `keep` (in their order).
fn keep_parts(coastline: &mut Coastline, keep: &[usize]) {
    let mut k = 0;
    coastline.islands.retain(|_| {
        k += 1;
        keep.contains(&(k - 1))
    });
}

/// Wall time of each step of [`georeference_with_views`], logged at debug level (`-vv`).
struct StepClock(std::time::Instant);

impl StepClock {
    fn new() -> Self {
        StepClock(std::time::Instant::now())
    }

    /// Logs the time since the last lap under `step` and starts the next.
    fn lap(&mut self, step: &str) {
        log::debug!("georef: {step} in {:.2} s", self.0.elapsed().as_secs_f64());
        self.0 = std::time::Instant::now();
    }
}
