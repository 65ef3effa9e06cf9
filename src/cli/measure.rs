//! `atoll measure`: tracking JSON + Pi-Long folder + masks folder → report.json and products.
//! Argument glue over [`atoll::pipeline::measure_scene`].

use super::ui::Ui;
use super::UsageError;
use anyhow::Result;
use atoll::io::masks::MaskThreshold;
use atoll::io::output::ReplacePolicy;
use atoll::io::report::Report;
use atoll::method::align::AlignConfig;
use atoll::method::area::AreaConfig;
use atoll::method::consistency::ConsistencyConfig;
use atoll::method::drift::DriftConfig;
use atoll::method::geodesy::Geodetic;
use atoll::method::georef::{GeorefConfig, SeaLevelSource};
use atoll::method::measure::{MeasureConfig, ProjectWith};
use atoll::method::vote::{VoteConfig, VoteRule, ZBufferCell};
use atoll::pipeline::{measure_scene, RunConfig, RunObserver, ScenePaths};
use indicatif::ProgressBar;
use std::path::{Path, PathBuf};

/// Arguments of `atoll measure`.
#[derive(Debug, clap::Args)]
pub struct MeasureArgs {
    /// Google Earth Studio 3D camera tracking export (JSON, Global coordinate space).
    #[arg(long, value_name = "FILE")]
    pub tracking: PathBuf,
    /// Pi-Long / VGGT-Long output folder (camera_poses.txt, pcd/combined_pcd.ply).
    #[arg(long, value_name = "DIR")]
    pub reconstruction: PathBuf,
    /// Folder of island masks, one PNG per frame, in name order.
    #[arg(long, value_name = "DIR")]
    pub masks: PathBuf,
    /// Output folder (created when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even when it holds files atoll did not write (all of its content).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub options: MeasureOptions,
}

/// Which island rule decides the headline points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RuleArg {
    /// Island when at least --min-fraction of the views that see a point mark it (default).
    Visibility,
    /// The paper's rule: island when at least --min-votes views mark it.
    Paper,
}

/// Which cameras project the cloud into the masks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProjectArg {
    /// The aligned reconstruction poses (as the paper; they carry the reconstruction's drift).
    Reconstruction,
    /// The GES tracked cameras, which rendered the masks (default).
    Tracking,
}

/// Tuning shared by `measure` and `run`.
#[derive(Debug, Clone, clap::Args)]
pub struct MeasureOptions {
    /// Island rule for the headline area.
    #[arg(long, value_enum, default_value_t = RuleArg::Visibility)]
    pub rule: RuleArg,
    /// Minimum number of views whose mask marks a point.
    #[arg(long, default_value_t = default_rule().1, value_name = "N")]
    pub min_votes: u16,
    /// Visibility rule: minimum fraction of the views that see a point that must mark it.
    #[arg(long, default_value_t = default_rule().0, value_name = "F")]
    pub min_fraction: f64,
    /// Z-buffer depth tolerance, metres.
    #[arg(long, default_value_t = VoteConfig::default().depth_tolerance_m, value_name = "M")]
    pub depth_tolerance: f64,
    /// Points nearer than this to a camera are culled, metres.
    #[arg(long, default_value_t = VoteConfig::default().min_depth_m, value_name = "M")]
    pub min_depth: f64,
    /// Z-buffer cell side in pixels, or `auto` (1 is the paper's per-pixel z-buffer).
    #[arg(long, default_value = "auto", value_name = "PX|auto")]
    pub zbuffer_cell: String,
    /// Cameras used to project the cloud into the masks.
    #[arg(long, value_enum, default_value_t = match ProjectWith::default() {
        ProjectWith::Reconstruction => ProjectArg::Reconstruction,
        ProjectWith::Tracking => ProjectArg::Tracking,
    })]
    pub project_with: ProjectArg,
    /// Leave the reconstruction's drift in the cloud: only the one global Sim(3), no local
    /// correction onto the GES cameras.
    #[arg(long)]
    pub no_drift_correction: bool,
    /// Fit the Sim(3) on all frames, without dropping outlying frames.
    #[arg(long)]
    pub no_robust_align: bool,
    /// Measure even when the alignment says the reconstruction does not fit the tracked
    /// cameras (RMSE or camera rotations); the report records it under consistency.
    #[arg(long)]
    pub accept_poor_alignment: bool,
    /// How mask pixels become island: `auto` (half the range, 128 of 255, unless no pixel
    /// reaches it: then every non-zero pixel, as 0/1 and instance masks hold), `nonzero`, or a
    /// fraction of the range in (0, 1] (soft masks, probabilities, JPEG).
    #[arg(long, default_value = "auto", value_name = "auto|nonzero|F")]
    pub mask_threshold: String,
    /// The mask images hold instance ids (each non-zero value one object): the island is the
    /// instance at the orbit's point of interest in each frame, the others are left out. COCO
    /// run-length JSON masks (SAM's automatic generator) are always read so.
    #[arg(long)]
    pub mask_instances: bool,
    /// Measure even when the masks do not agree with each other through the cloud (masks of
    /// another render, shifted, out of order); the report records it under consistency.
    #[arg(long)]
    pub accept_poor_masks: bool,
    /// Robust alignment: drop frames whose residual exceeds the median by this many MADs.
    #[arg(long, value_name = "K")]
    pub outlier_mads: Option<f64>,
    /// ENU origin as LAT,LON in degrees (default: mean camera position).
    #[arg(long, value_name = "LAT,LON", allow_hyphen_values = true)]
    pub origin: Option<String>,
    /// Robust area: expected points in a full density cell.
    #[arg(long, value_name = "N")]
    pub points_per_cell: Option<f64>,
    /// Robust area: bootstrap replicates for the interval.
    #[arg(long, value_name = "N")]
    pub bootstrap: Option<usize>,
    /// Skip the paper's own voting pass (per-pixel z-buffer); `area_paper_m2` then uses the
    /// configured z-buffer. Saves one projection of the cloud per frame.
    #[arg(long)]
    pub no_paper: bool,
    /// Extra z-buffer depth margin per metre of cell footprint, for obliquely seen ground
    /// (0 gives the paper's fixed tolerance).
    #[arg(long, default_value_t = VoteConfig::default().slope_tolerance, value_name = "K")]
    pub slope_tolerance: f64,
    /// Write report.json only: no coastline, rasters, point cloud or report.html.
    #[arg(long)]
    pub no_products: bool,
    /// CRS of the rasters and island.laz, EPSG:N: a projected CRS in metres (default: the
    /// site's WGS 84 / UTM zone). Without the `proj` feature only UTM zones (326zz/327zz) and
    /// EPSG:2193; with it any projected metre CRS PROJ knows.
    #[arg(long, value_name = "EPSG:N")]
    pub crs: Option<String>,
    /// Raster cell side of the products, metres (default: the paper's adaptive cell).
    #[arg(long, value_name = "M")]
    pub raster_cell: Option<f64>,
    /// Keep floaters and isolated points in the rasters and island.laz (no outlier removal).
    #[arg(long)]
    pub keep_outliers: bool,
    /// Drop islands and lagoons smaller than this, m².
    #[arg(long, value_name = "M2")]
    pub min_island_area: Option<f64>,
    /// Keep every hole and separate part as traced, even those the masks do not support (by
    /// default a hole stays only where the masks call its inside water, and a part only where
    /// they call it land).
    #[arg(long)]
    pub keep_all_rings: bool,
    /// Trace the coastline on a coverage field this many times finer than the density grid
    /// (1 traces on the density grid itself).
    #[arg(long, default_value_t = GeorefConfig::default().trace_refinement, value_name = "K")]
    pub trace_refinement: usize,
    /// Keep the coastline traced from the island points as it is (by default the band along it
    /// is decided again by the masks, seen from the sea side at sea level).
    #[arg(long)]
    pub no_shore_refinement: bool,
    /// The sea level the shore's probes lie on and heights are measured from: `ges` (the
    /// tracking's altitude 0, mean sea level as Google Earth Studio exports it), `observed` (the
    /// reconstruction's open water) or a water level in metres above the GES datum (a known
    /// tide).
    #[arg(
        long,
        default_value = "ges",
        value_name = "ges|observed|METRES",
        allow_hyphen_values = true
    )]
    pub sea_level: String,
    /// Measure every part the masks call land, not only the island at the orbit's centre
    /// (neighbouring islands and the mainland's edge are otherwise set apart).
    #[arg(long)]
    pub include_neighbours: bool,
    /// Ruler of the headline coastline length, metres (default: the smallest ladder ruler of
    /// at least two grid cells).
    #[arg(long, value_name = "M")]
    pub ruler: Option<f64>,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = AreaConfig::default().seed, value_name = "N")]
    pub seed: u64,
}

impl MeasureOptions {
    /// `--mask-threshold`: `auto`, `nonzero` or a fraction in (0, 1].
    fn mask_threshold(&self) -> Result<MaskThreshold, UsageError> {
        let t = match self.mask_threshold.trim().to_ascii_lowercase().as_str() {
            "auto" => MaskThreshold::Auto,
            "nonzero" | "non-zero" => MaskThreshold::NonZero,
            f => MaskThreshold::Fraction(f.parse::<f64>().unwrap_or(f64::NAN)),
        };
        if t.is_valid() {
            Ok(t)
        } else {
            Err(UsageError(format!(
                "--mask-threshold must be auto, nonzero or a fraction of the range in (0, 1], \
                 got {:?}",
                self.mask_threshold
            )))
        }
    }
}

/// `--sea-level`: `ges`, `observed` or a finite height in metres.
fn parse_sea_level(s: &str) -> Result<SeaLevelSource, UsageError> {
    match s.trim().to_ascii_lowercase().as_str() {
        "ges" | "datum" => Ok(SeaLevelSource::Ges),
        "observed" => Ok(SeaLevelSource::Observed),
        other => match other.parse::<f64>() {
            Ok(h) if h.is_finite() && h.abs() <= 1000.0 => Ok(SeaLevelSource::Fixed(h)),
            _ => Err(UsageError(format!(
                "--sea-level must be ges, observed or a height in metres (-1000..1000) above \
                 the GES altitude datum, got {s:?}"
            ))),
        },
    }
}

impl MeasureOptions {
    /// The georeferencing configuration, or `None` with `--no-products`; checks its settings.
    pub fn to_georef_config(&self) -> Result<Option<GeorefConfig>, UsageError> {
        if self.no_products {
            return Ok(None);
        }
        let crs = match self.crs.as_deref() {
            Some(code) => Some(
                atoll::method::crs::Crs::parse_code(code)
                    .and_then(atoll::method::crs::Crs::for_products)
                    .map_err(|e| UsageError(format!("--crs {code}: {e}")))?,
            ),
            None => GeorefConfig::default().crs,
        };
        let mut cfg = GeorefConfig {
            crs,
            raster_cell_size_m: self.raster_cell,
            outliers: if self.keep_outliers {
                None
            } else {
                GeorefConfig::default().outliers
            },
            ..GeorefConfig::default()
        };
        if let Some(a) = self.min_island_area {
            cfg.coastline.min_area_m2 = a;
        }
        cfg.coastline.headline_ruler_m = self.ruler;
        cfg.rings.enabled = !self.keep_all_rings;
        cfg.trace_refinement = self.trace_refinement;
        if self.no_shore_refinement {
            cfg.shore = None;
        }
        cfg.sea_level.source = parse_sea_level(&self.sea_level)?;
        cfg.parts.include_neighbours = self.include_neighbours;
        cfg.validate().map_err(super::bad_setting)?;
        Ok(Some(cfg))
    }

    /// Checks the options and turns them into the run's configuration.
    pub fn to_run_config(&self) -> Result<RunConfig, UsageError> {
        Ok(RunConfig {
            measure: self.to_config()?,
            georef: self.to_georef_config()?,
            replace: ReplacePolicy::default(),
            mask_threshold: self.mask_threshold()?,
            mask_instances: self.mask_instances,
        })
    }

    /// Checks the options and turns them into the measurement's configuration.
    pub fn to_config(&self) -> Result<MeasureConfig, UsageError> {
        let zbuffer = match self.zbuffer_cell.as_str() {
            "auto" => VoteConfig::default().zbuffer,
            s => ZBufferCell::Fixed(s.parse::<u32>().map_err(|_| {
                UsageError(format!(
                    "--zbuffer-cell must be auto or 1..256 pixels, got {s:?}"
                ))
            })?),
        };
        let rule = match self.rule {
            RuleArg::Paper => VoteRule::MinVotes {
                min_votes: self.min_votes,
            },
            RuleArg::Visibility => VoteRule::Visibility {
                min_fraction: self.min_fraction,
                min_votes: self.min_votes,
            },
        };
        let mut align = AlignConfig {
            robust: !self.no_robust_align,
            ..AlignConfig::default()
        };
        if let Some(k) = self.outlier_mads {
            align.outlier_mads = k;
        }
        let mut area = AreaConfig {
            seed: self.seed,
            ..AreaConfig::default()
        };
        if let Some(n) = self.points_per_cell {
            area.target_points_per_cell = n;
        }
        if let Some(n) = self.bootstrap {
            area.bootstrap_replicates = n;
        }
        let origin = self.origin.as_deref().map(parse_origin).transpose()?;
        let config = MeasureConfig {
            align,
            vote: VoteConfig {
                min_depth_m: self.min_depth,
                depth_tolerance_m: self.depth_tolerance,
                slope_tolerance: self.slope_tolerance,
                zbuffer,
                rule,
            },
            area,
            origin,
            project_with: match self.project_with {
                ProjectArg::Reconstruction => ProjectWith::Reconstruction,
                ProjectArg::Tracking => ProjectWith::Tracking,
            },
            paper_pass: !self.no_paper,
            consistency: ConsistencyConfig {
                accept_poor_alignment: self.accept_poor_alignment,
                agreement: atoll::method::consistency::agreement::AgreementConfig {
                    accept_poor_masks: self.accept_poor_masks,
                    ..Default::default()
                },
                ..ConsistencyConfig::default()
            },
            drift: DriftConfig {
                enabled: !self.no_drift_correction,
                ..DriftConfig::default()
            },
            ..MeasureConfig::default()
        };
        config.validate().map_err(super::bad_setting)?;
        Ok(config)
    }
}

fn parse_origin(s: &str) -> Result<Geodetic, UsageError> {
    let bad = || UsageError(format!("--origin must be LAT,LON in degrees, got {s:?}"));
    let (lat, lon) = s.split_once(',').ok_or_else(bad)?;
    let latitude_deg: f64 = lat.trim().parse().map_err(|_| bad())?;
    let longitude_deg: f64 = lon.trim().parse().map_err(|_| bad())?;
    if !(-90.0..=90.0).contains(&latitude_deg) || !(-180.0..=180.0).contains(&longitude_deg) {
        return Err(bad());
    }
    Ok(Geodetic {
        latitude_deg,
        longitude_deg,
        height_m: 0.0,
    })
}

/// The default visibility rule's (min_fraction, min_votes).
fn default_rule() -> (f64, u16) {
    match VoteRule::default() {
        VoteRule::Visibility {
            min_fraction,
            min_votes,
        } => (min_fraction, min_votes),
        VoteRule::MinVotes { min_votes } => (0.0, min_votes),
    }
}

/// Runs `atoll measure`.
pub fn run(args: MeasureArgs, ui: &Ui) -> Result<()> {
    let paths = [&args.tracking, &args.reconstruction, &args.masks].map(PathBuf::as_path);
    let replace = super::check_out(&args.out, args.force, &paths)?;
    let config = RunConfig {
        replace,
        ..args.options.to_run_config()?
    };
    let inputs = ScenePaths {
        tracking: args.tracking,
        reconstruction: args.reconstruction,
        masks: args.masks,
    };
    measure_to(&inputs, &args.out, None, &config, ui).map(|_| ())
}

/// Progress of a run on the terminal: a bar while voting.
struct Progress {
    bar: ProgressBar,
}

impl RunObserver for Progress {
    fn frames_voted(&self, done: u64, total: u64) {
        self.bar.set_length(total);
        self.bar.set_position(done);
    }
}

/// Measures one scene into `out` and prints its summary line.
pub fn measure_to(
    inputs: &ScenePaths,
    out: &Path,
    name: Option<&str>,
    config: &RunConfig,
    ui: &Ui,
) -> Result<Report> {
    let progress = Progress {
        bar: ui.progress(0, "voting"),
    };
    let report = measure_scene(inputs, out, name, config, &progress)?;
    progress.bar.finish_and_clear();
    ui.say(&report.summary(out));
    Ok(report)
}
