//! `atoll synth OUTLINE --out DIR`: a synthetic island scene in the real input formats.
//! Argument glue over [`atoll::pipeline::synth`].

use super::ui::Ui;
use atoll::pipeline::synth::{make_scene, SynthRunError};
use atoll::synth::{
    MainlandConfig, NeighbourConfig, OrbitConfig, OrbitMode, ReconstructionConfig, Stage,
    SynthConfig, SynthProfile, WorldConfig,
};
use std::path::PathBuf;

/// Orbit altitude profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OrbitArg {
    /// Constant altitude.
    Circle,
    /// Altitude rising linearly over the orbit.
    Helix,
    /// Altitude going up and down twice per orbit.
    Wave,
}

/// Error model of the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileArg {
    /// atoll's long-standing error model.
    Default,
    /// Conditions measured on realistic reconstructions.
    Realistic,
}

/// Arguments of `atoll synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Island outline: GeoJSON Polygon or MultiPolygon in lon/lat (bare, Feature or FeatureCollection).
    pub outline: PathBuf,
    /// Scene folder to write (created; must be empty unless --force).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Write into a folder that already has files (they are overwritten).
    #[arg(long)]
    pub force: bool,
    /// Number of frames, evenly round one orbit.
    #[arg(long, default_value_t = OrbitConfig::default().frames)]
    pub frames: usize,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1920x1080", value_parser = super::parse_size)]
    pub size: (u32, u32),
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = OrbitConfig::default().fov_vertical_deg)]
    pub fov: f64,
    /// View angle to the island centre off nadir, degrees.
    #[arg(long, default_value_t = OrbitConfig::default().tilt_deg)]
    pub tilt: f64,
    /// Orbit radius, metres (default: automatic framing).
    #[arg(long)]
    pub radius: Option<f64>,
    /// Orbit altitude above the sea, metres (default: automatic framing).
    #[arg(long)]
    pub altitude: Option<f64>,
    /// Altitude profile of the orbit.
    #[arg(long, value_enum, default_value_t = OrbitArg::Circle)]
    pub orbit: OrbitArg,
    /// Relative altitude change of the helix and wave orbits.
    #[arg(long, default_value_t = OrbitConfig::default().altitude_variation)]
    pub altitude_variation: f64,
    /// Fraction of confident points kept (Pi-Long's sample_ratio).
    #[arg(long, default_value_t = ReconstructionConfig::default().keep)]
    pub keep: f64,
    /// Error model: `default` (atoll's long-standing one, the shipped sample) or `realistic`
    /// (drift, per-chunk scale, noisier masks and buildings as measured on realistic
    /// reconstructions; docs/synthetic.md). Flags given with it override its values.
    #[arg(long, value_enum, default_value_t = ProfileArg::Default)]
    pub profile: ProfileArg,
    /// Seed of every random draw.
    #[arg(long, default_value_t = SynthConfig::default().seed)]
    pub seed: u64,
    /// Turn every error off (thinning and the random similarity still apply).
    #[arg(long)]
    pub clean: bool,
    /// Model input width, pixels (height: the aspect ratio rounded to a multiple of 14).
    #[arg(long, default_value_t = ReconstructionConfig::default().model_width)]
    pub model_width: u32,
    /// Also write shaded RGB frames to footage/frames/.
    #[arg(long)]
    pub frames_rgb: bool,
    /// Number of box buildings on the island [default: 0; realistic profile: 1 per hectare].
    #[arg(long)]
    pub buildings: Option<usize>,
    /// Box buildings per hectare of land, added to --buildings [default: 0; realistic: 1].
    #[arg(long)]
    pub buildings_per_ha: Option<f64>,
    /// Frames per reconstruction chunk with its own scale error [default: 0 (none); realistic: 30].
    #[arg(long)]
    pub chunk_frames: Option<usize>,
    /// Standard deviation of each chunk's relative scale error [default: 0; realistic: 0.004].
    #[arg(long)]
    pub chunk_scale: Option<f64>,
    /// Number of piers from the shore (island in the masks, not in the truth's area).
    #[arg(long, default_value_t = WorldConfig::default().piers)]
    pub piers: usize,
    /// Width of each pier deck, metres [default: 4].
    #[arg(long)]
    pub pier_width: Option<f64>,
    /// Range of pier lengths from the shore, MIN,MAX metres [default: 20,50].
    #[arg(long, value_parser = parse_range)]
    pub pier_length: Option<(f64, f64)>,
    /// Height of the pier decks above the sea, metres [default: 0.75 × the shore height; 1 with
    /// --shore-height 0].
    #[arg(long)]
    pub pier_deck: Option<f64>,
    /// A neighbouring island (the outline turned by 180°, terrain like the island's, island in
    /// the masks, not in the truth's area) this many metres of water from the island: the
    /// nearest gap between the two outlines.
    #[arg(long)]
    pub neighbour_distance: Option<f64>,
    /// Direction of the neighbour from the island's centroid, degrees clockwise from north.
    #[arg(long, requires = "neighbour_distance", default_value_t = NeighbourConfig::default().bearing_deg)]
    pub neighbour_bearing: f64,
    /// The neighbour's area as a fraction of the island's.
    #[arg(long, requires = "neighbour_distance", default_value_t = NeighbourConfig::default().area_fraction)]
    pub neighbour_area: f64,
    /// A mainland beyond a straight coast this many metres of water from the island (nearest
    /// gap), island in the masks, not in the truth's area.
    #[arg(long)]
    pub mainland_distance: Option<f64>,
    /// Direction from the island to the mainland, degrees clockwise from north.
    #[arg(long, requires = "mainland_distance", default_value_t = MainlandConfig::default().bearing_deg)]
    pub mainland_bearing: f64,
    /// Height of the mainland's flat top, metres above the sea.
    #[arg(long, requires = "mainland_distance", default_value_t = MainlandConfig::default().height_m)]
    pub mainland_height: f64,
    /// Rise of the mainland's ground per metre inland from its coast, from the shore height.
    #[arg(long, requires = "mainland_distance", default_value_t = MainlandConfig::default().slope)]
    pub mainland_slope: f64,
    /// Land height at the shoreline, metres.
    #[arg(long, default_value_t = WorldConfig::default().shore_height_m)]
    pub shore_height: f64,
    /// Highest ground, metres (default: from the island's size, 10 to 30 m).
    #[arg(long)]
    pub peak_height: Option<f64>,
    /// Heightfield cell size, metres (default: max(0.5, extent / 4000)).
    #[arg(long)]
    pub cell_size: Option<f64>,
    /// Relative depth noise on land (standard deviation) [default: 0.003; realistic profile: 0.004].
    #[arg(long)]
    pub depth_noise_land: Option<f64>,
    /// Relative depth noise on the sea (standard deviation) [default: 0.02; realistic profile: 0.012].
    #[arg(long)]
    pub depth_noise_sea: Option<f64>,
    /// Systematic depth-scale bias of the reconstruction: every point's depth along its ray × (1 +
    /// this), the poses unchanged, so the aligned sea lies about this × the camera altitude too
    /// low [default: 0].
    #[arg(long, allow_hyphen_values = true)]
    pub depth_bias: Option<f64>,
    /// Fraction of rays that become floaters [default: 0.002; realistic profile: 0.003].
    #[arg(long)]
    pub floaters: Option<f64>,
    /// RMS pose-drift rotation, degrees [default: 0.1; realistic profile: 0.08].
    #[arg(long)]
    pub drift_deg: Option<f64>,
    /// RMS pose-drift translation, fraction of the camera-to-target distance [default: 0.002; realistic profile: 0.0025].
    #[arg(long)]
    pub drift_frac: Option<f64>,
    /// Peak mask boundary jitter, pixels [default: 2; realistic profile: 2].
    #[arg(long)]
    pub mask_jitter: Option<f64>,
    /// Standard deviation of the per-frame mask dilation/erosion, pixels [default: 1; realistic profile: 1.5].
    #[arg(long)]
    pub mask_bias: Option<f64>,
    /// Mean number of false mask blobs on the water per frame [default: 0.3; realistic profile: 0.08].
    #[arg(long)]
    pub false_blobs: Option<f64>,
}

impl SynthArgs {
    /// The library configuration.
    pub fn config(&self) -> SynthConfig {
        let mut c = SynthConfig::profile(match self.profile {
            ProfileArg::Default => SynthProfile::Default,
            ProfileArg::Realistic => SynthProfile::Realistic,
        });
        c.seed = self.seed;
        c.clean = self.clean;
        c.render_rgb = self.frames_rgb;
        fn set<T: Copy>(field: &mut T, given: Option<T>) {
            if let Some(v) = given {
                *field = v;
            }
        }
        let w = &mut c.world;
        set(&mut w.buildings, self.buildings);
        set(&mut w.buildings_per_ha, self.buildings_per_ha);
        w.piers = self.piers;
        set(&mut w.pier_width_m, self.pier_width.map(Some));
        set(
            &mut w.pier_length_m,
            self.pier_length.map(|(a, b)| Some([a, b])),
        );
        set(&mut w.pier_deck_m, self.pier_deck.map(Some));
        w.neighbour = self.neighbour_distance.map(|distance_m| NeighbourConfig {
            distance_m,
            bearing_deg: self.neighbour_bearing,
            area_fraction: self.neighbour_area,
        });
        w.mainland = self.mainland_distance.map(|distance_m| MainlandConfig {
            distance_m,
            bearing_deg: self.mainland_bearing,
            height_m: self.mainland_height,
            slope: self.mainland_slope,
        });
        w.shore_height_m = self.shore_height;
        w.peak_height_m = self.peak_height;
        w.cell_size_m = self.cell_size;
        let o = &mut c.orbit;
        o.frames = self.frames;
        (o.width, o.height) = self.size;
        o.fov_vertical_deg = self.fov;
        o.tilt_deg = self.tilt;
        o.radius_m = self.radius;
        o.altitude_m = self.altitude;
        o.altitude_variation = self.altitude_variation;
        o.mode = match self.orbit {
            OrbitArg::Circle => OrbitMode::Circle,
            OrbitArg::Helix => OrbitMode::Helix,
            OrbitArg::Wave => OrbitMode::Wave,
        };
        let r = &mut c.reconstruction;
        r.keep = self.keep;
        r.model_width = self.model_width;
        set(&mut r.depth_noise_land, self.depth_noise_land);
        set(&mut r.depth_noise_sea, self.depth_noise_sea);
        set(&mut r.depth_bias, self.depth_bias);
        set(&mut r.floater_fraction, self.floaters);
        set(&mut r.drift_rotation_deg, self.drift_deg);
        set(&mut r.drift_translation_frac, self.drift_frac);
        set(&mut r.chunk_frames, self.chunk_frames);
        set(&mut r.chunk_scale_frac, self.chunk_scale);
        let m = &mut c.masks;
        set(&mut m.jitter_px, self.mask_jitter);
        set(&mut m.bias_sd_px, self.mask_bias);
        set(&mut m.blob_rate, self.false_blobs);
        c
    }
}

/// `MIN,MAX` as two numbers.
fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("{s:?} is not MIN,MAX, e.g. 20,50");
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let a = a.trim().parse::<f64>().map_err(|_| bad())?;
    let b = b.trim().parse::<f64>().map_err(|_| bad())?;
    Ok((a, b))
}

/// The command line as typed, with arguments quoted where a shell would need it.
fn command_line() -> String {
    std::env::args()
        .enumerate()
        .map(|(i, a)| {
            let a = if i == 0 { "atoll".to_string() } else { a };
            if a.is_empty()
                || a.chars()
                    .any(|c| !(c.is_ascii_alphanumeric() || "-_./=:,+@".contains(c)))
            {
                format!("'{}'", a.replace('\'', r"'\''"))
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs `atoll synth`.
pub fn run(args: SynthArgs, ui: &Ui) -> anyhow::Result<()> {
    let cfg = args.config();
    cfg.validate().map_err(super::bad_setting)?;
    let n = cfg.orbit.frames as u64;
    let points = ui.progress(n, "pointmaps");
    let masks = ui.progress(n, if cfg.render_rgb { "masks+rgb" } else { "masks" });
    let progress = |stage: Stage, done: usize, _total: usize| match stage {
        Stage::World => {}
        Stage::Reconstruction => points.set_position(done as u64),
        Stage::Masks => masks.set_position(done as u64),
    };
    let line = command_line();
    let truth = make_scene(
        &args.outline,
        &cfg,
        &args.out,
        args.force,
        Some(&line),
        &progress,
    )
    .map_err(|e| match e {
        SynthRunError::NotEmpty(_) => anyhow::anyhow!("{e} or pass --force to overwrite"),
        e => e.into(),
    })?;
    points.finish_and_clear();
    masks.finish_and_clear();
    ui.say(&format!(
        "wrote {}: {} frames {}x{}, {} points, land {:.0} m² (outline {:.0} m² geodesic), scale {:.4}",
        args.out.display(),
        truth.frames,
        truth.image_size[0],
        truth.image_size[1],
        truth.points.kept,
        truth.areas.land_area_cells_m2,
        truth.areas.outline_geodesic_area_m2,
        truth.enu_to_reconstruction.scale,
    ));
    Ok(())
}
