//! Tuning of synthetic scenes: one `...Config` per stage, gathered in [`SynthConfig`].
//!
//! Every default is explained in `docs/synthetic.md`. Lengths are metres in the local ENU frame,
//! angles are degrees, image quantities are pixels at the stated image size.

use crate::setting::{check, non_negative, positive, ConfigError, Setting};
use serde::{Deserialize, Serialize};

/// Everything that decides a synthetic scene: the seed, the world, the orbit, the
/// reconstruction error model and the mask error model.
///
/// ```
/// use atoll::synth::SynthConfig;
/// let cfg = SynthConfig { clean: true, ..SynthConfig::default() };
/// let eff = cfg.effective();
/// assert_eq!(eff.reconstruction.depth_noise_land, 0.0); // --clean turns every error off
/// assert_eq!(eff.reconstruction.keep, cfg.reconstruction.keep); // thinning still applies
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SynthConfig {
    /// Seed of every random stream (world bumps, buildings, noise, thinning, similarity).
    pub seed: u64,
    /// Turn every error off: no drift, depth noise, floaters or mask error. Thinning, the
    /// confidence filter and the random similarity still apply.
    pub clean: bool,
    /// Terrain, buildings and piers.
    pub world: WorldConfig,
    /// Camera path and image geometry.
    pub orbit: OrbitConfig,
    /// Pi-Long-like pointmaps and their errors.
    pub reconstruction: ReconstructionConfig,
    /// SAM3-like mask errors.
    pub masks: MaskNoiseConfig,
    /// Also render shaded RGB frames (`footage/frames/frame_0000.png`, ...).
    pub render_rgb: bool,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            seed: 20_240_601,
            clean: false,
            world: WorldConfig::default(),
            orbit: OrbitConfig::default(),
            reconstruction: ReconstructionConfig::default(),
            masks: MaskNoiseConfig::default(),
            render_rgb: false,
        }
    }
}

/// A named set of error parameters for [`SynthConfig::profile`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SynthProfile {
    /// atoll's long-standing defaults (the shipped sample).
    #[default]
    Default,
    /// The conditions measured on realistic reconstructions (issue 13; `docs/synthetic.md`):
    /// smooth pose drift (rotation RMS 0.08°, peaks about 0.15°; centre RMS 0.25 % of the camera
    /// distance per axis, about 0.4 % in all), a 0.4 % scale error per 30-frame chunk, depth noise
    /// 0.4 % on land and 1.2 % on the sea, 0.3 % floaters, masks whose boundary shifts by one or
    /// two pixels from frame to frame with a smooth wiggle and a false blob in about 8 % of
    /// frames, and a building per hectare.
    Realistic,
}

impl SynthConfig {
    /// The defaults of a profile (every other parameter as in [`SynthConfig::default`]).
    ///
    /// ```
    /// use atoll::synth::{SynthConfig, SynthProfile};
    /// let r = SynthConfig::profile(SynthProfile::Realistic);
    /// assert_eq!(r.reconstruction.chunk_frames, 30); // frames per Pi-Long-like chunk
    /// assert_eq!(r.reconstruction.depth_noise_sea, 0.012); // 1.2 % of the depth
    /// assert_eq!(SynthConfig::profile(SynthProfile::Default), SynthConfig::default());
    /// ```
    pub fn profile(profile: SynthProfile) -> SynthConfig {
        let mut c = SynthConfig::default();
        if profile == SynthProfile::Realistic {
            let r = &mut c.reconstruction;
            r.depth_noise_land = 0.004;
            r.depth_noise_sea = 0.012;
            r.floater_fraction = 0.003;
            r.drift_rotation_deg = 0.08;
            r.drift_translation_frac = 0.0025;
            r.drift_scale_frac = 0.001;
            r.drift_smoothing_frames = 20.0;
            r.chunk_frames = 30;
            r.chunk_scale_frac = 0.004;
            let m = &mut c.masks;
            m.jitter_px = 2.0;
            m.jitter_wavelength_px = 64.0;
            m.bias_sd_px = 1.5;
            m.blob_rate = 0.08;
            c.world.buildings_per_ha = 1.0;
        }
        c
    }

    /// The configuration actually used: with `clean` set, every error parameter is zero.
    pub fn effective(&self) -> SynthConfig {
        let mut c = self.clone();
        if c.clean {
            let r = &mut c.reconstruction;
            r.depth_noise_land = 0.0;
            r.depth_noise_sea = 0.0;
            r.depth_bias = 0.0;
            r.floater_fraction = 0.0;
            r.drift_rotation_deg = 0.0;
            r.drift_translation_frac = 0.0;
            r.drift_scale_frac = 0.0;
            r.chunk_scale_frac = 0.0;
            c.masks = MaskNoiseConfig::none();
        }
        c
    }

    /// Checks every parameter's range; the error names the parameter ([`Setting::Synth`]) and
    /// its allowed range.
    ///
    /// ```
    /// use atoll::setting::Setting;
    /// use atoll::synth::SynthConfig;
    /// let mut cfg = SynthConfig::default();
    /// cfg.orbit.frames = 0;
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::Synth("orbit.frames"));
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        let o = &self.orbit;
        let r = &self.reconstruction;
        let w = &self.world;
        let m = &self.masks;
        let s = Setting::Synth;
        check(
            s("orbit.frames"),
            (1..=100_000).contains(&o.frames),
            "between 1 and 100000",
            o.frames,
        )?;
        check(
            s("orbit.size"),
            (2..=16_384).contains(&o.width) && (2..=16_384).contains(&o.height),
            "between 2x2 and 16384x16384 pixels",
            format!("{}x{}", o.width, o.height),
        )?;
        let deg = o.fov_vertical_deg;
        check(
            s("orbit.fov_vertical_deg"),
            (1.0..=150.0).contains(&deg),
            "between 1 and 150 degrees",
            deg,
        )?;
        check(
            s("orbit.tilt_deg"),
            (5.0..=85.0).contains(&o.tilt_deg),
            "between 5 and 85 degrees off nadir",
            o.tilt_deg,
        )?;
        check(
            s("orbit.fill"),
            (0.05..=1.0).contains(&o.fill),
            "between 0.05 and 1",
            o.fill,
        )?;
        let v = o.altitude_variation;
        check(
            s("orbit.altitude_variation"),
            (0.0..0.9).contains(&v),
            "in [0, 0.9)",
            v,
        )?;
        positive(s("orbit.frame_rate"), Some(o.frame_rate))?;
        positive(s("orbit.radius_m"), o.radius_m)?;
        positive(s("orbit.altitude_m"), o.altitude_m)?;
        check(
            s("reconstruction.model_width"),
            r.model_width >= 14 && r.model_width <= o.width.max(14),
            "at least 14 px and at most the image width",
            r.model_width,
        )?;
        check(
            s("reconstruction.keep"),
            r.keep > 0.0 && r.keep <= 1.0,
            "in (0, 1]",
            r.keep,
        )?;
        positive(
            s("reconstruction.max_range_factor"),
            Some(r.max_range_factor),
        )?;
        for (name, v) in [
            ("reconstruction.depth_noise_land", r.depth_noise_land),
            ("reconstruction.depth_noise_sea", r.depth_noise_sea),
            ("reconstruction.floater_fraction", r.floater_fraction),
            (
                "reconstruction.drift_translation_frac",
                r.drift_translation_frac,
            ),
            ("reconstruction.drift_scale_frac", r.drift_scale_frac),
            ("reconstruction.chunk_scale_frac", r.chunk_scale_frac),
            ("reconstruction.conf_filter_factor", r.conf_filter_factor),
        ] {
            check(s(name), (0.0..=1.0).contains(&v), "in [0, 1]", v)?;
        }
        let b = r.depth_bias;
        check(
            s("reconstruction.depth_bias"),
            (-0.2..=0.2).contains(&b),
            "in [-0.2, 0.2]",
            b,
        )?;
        let d = r.drift_rotation_deg;
        check(
            s("reconstruction.drift_rotation_deg"),
            (0.0..=10.0).contains(&d),
            "in [0, 10] degrees",
            d,
        )?;
        non_negative(
            s("reconstruction.drift_smoothing_frames"),
            r.drift_smoothing_frames,
        )?;
        let [lo, hi] = r.scale_range;
        check(
            s("reconstruction.scale_range"),
            lo > 0.0 && hi >= lo && hi.is_finite(),
            "0 < min <= max",
            format!("{lo}..{hi}"),
        )?;
        let h = w.shore_height_m;
        check(
            s("world.shore_height_m"),
            (0.0..1000.0).contains(&h),
            "in [0, 1000) m",
            h,
        )?;
        if let Some(p) = w.peak_height_m {
            check(
                s("world.peak_height_m"),
                p >= h && p < 5000.0,
                "at least the shore height and below 5000 m",
                p,
            )?;
        }
        if let Some(c) = w.cell_size_m {
            check(
                s("world.cell_size_m"),
                c >= 0.01 && c.is_finite(),
                "at least 0.01 m",
                c,
            )?;
        }
        let f = w.bump_fraction;
        check(
            s("world.bump_fraction"),
            (0.0..=1.0).contains(&f),
            "in [0, 1]",
            f,
        )?;
        let n = w.buildings_per_ha;
        check(
            s("world.buildings_per_ha"),
            (0.0..=50.0).contains(&n),
            "in [0, 50]",
            n,
        )?;
        check(
            s("world.buildings"),
            w.buildings <= 10_000,
            "at most 10000",
            w.buildings,
        )?;
        check(s("world.piers"), w.piers <= 1000, "at most 1000", w.piers)?;
        validate_surroundings(w)?;
        for (name, v) in [
            ("masks.jitter_px", m.jitter_px),
            ("masks.bias_sd_px", m.bias_sd_px),
            ("masks.blob_rate", m.blob_rate),
        ] {
            check(s(name), (0.0..=100.0).contains(&v), "in [0, 100]", v)?;
        }
        let wl = m.jitter_wavelength_px;
        check(
            s("masks.jitter_wavelength_px"),
            wl >= 1.0 && wl.is_finite(),
            "at least 1 px",
            wl,
        )?;
        let [a, b] = m.blob_radius_px;
        check(
            s("masks.blob_radius_px"),
            a >= 0.5 && b >= a && b <= 1000.0,
            "0.5 <= min <= max <= 1000 px",
            format!("{a}..{b}"),
        )
    }
}

/// Range checks of the piers, the neighbour and the mainland.
fn validate_surroundings(w: &WorldConfig) -> Result<(), ConfigError> {
    let s = Setting::Synth;
    let pw = w.pier_width();
    check(
        s("world.pier_width_m"),
        (0.5..=100.0).contains(&pw),
        "in [0.5, 100] m",
        pw,
    )?;
    let [lo, hi] = w.pier_length();
    check(
        s("world.pier_length_m"),
        lo >= 1.0 && hi >= lo && hi <= 1000.0,
        "1 <= min <= max <= 1000 m",
        format!("{lo}..{hi}"),
    )?;
    let deck = w.pier_deck();
    check(
        s("world.pier_deck_m"),
        (0.0..=100.0).contains(&deck),
        "in [0, 100] m",
        deck,
    )?;
    if let Some(n) = &w.neighbour {
        let d = n.distance_m;
        check(
            s("world.neighbour.distance_m"),
            d > 0.0 && d <= 50_000.0,
            "in (0, 50000] m",
            d,
        )?;
        let b = n.bearing_deg;
        check(
            s("world.neighbour.bearing_deg"),
            b.is_finite(),
            "a number of degrees",
            b,
        )?;
        let a = n.area_fraction;
        check(
            s("world.neighbour.area_fraction"),
            (0.01..=100.0).contains(&a),
            "in [0.01, 100]",
            a,
        )?;
    }
    if let Some(m) = &w.mainland {
        let d = m.distance_m;
        check(
            s("world.mainland.distance_m"),
            d > 0.0 && d <= 50_000.0,
            "in (0, 50000] m",
            d,
        )?;
        let b = m.bearing_deg;
        check(
            s("world.mainland.bearing_deg"),
            b.is_finite(),
            "a number of degrees",
            b,
        )?;
        let h = m.height_m;
        check(
            s("world.mainland.height_m"),
            h > 0.0 && h <= 1000.0,
            "in (0, 1000] m",
            h,
        )?;
        let sl = m.slope;
        check(
            s("world.mainland.slope"),
            (0.001..=100.0).contains(&sl),
            "in [0.001, 100]",
            sl,
        )?;
    }
    Ok(())
}

/// Terrain over a sea plane at ENU z = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WorldConfig {
    /// Heightfield cell size, metres; `None` chooses `max(0.5, extent / 4000)`.
    pub cell_size_m: Option<f64>,
    /// Height of the land at the shoreline (a seawall or low cliff), metres above the sea.
    pub shore_height_m: f64,
    /// Highest ground (without buildings), metres; `None` chooses
    /// `clamp(0.05·√area, 10, 30)`.
    pub peak_height_m: Option<f64>,
    /// Amplitude of the smooth bumps as a fraction of `peak - shore`.
    pub bump_fraction: f64,
    /// Number of box buildings placed on land.
    pub buildings: usize,
    /// More buildings: this many per hectare of land (added to `buildings`).
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub buildings_per_ha: f64,
    /// Number of piers (low boxes from the shore into the sea; seen as island by the masks, not
    /// counted in the outline's land).
    pub piers: usize,
    /// Width of each pier deck, metres; `None` = 4 m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pier_width_m: Option<f64>,
    /// Range of pier lengths from the shore (drawn uniformly), metres; `None` = 20–50 m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pier_length_m: Option<[f64; 2]>,
    /// Height of the pier decks above the sea, metres; `None` = 0.75 × the shore height, or 1 m
    /// when the shore height is 0 (a beach).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pier_deck_m: Option<f64>,
    /// A second island in view (a rotated, scaled copy of the outline); `None` = none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub neighbour: Option<NeighbourConfig>,
    /// Mainland beyond a straight coast; `None` = none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mainland: Option<MainlandConfig>,
}

impl WorldConfig {
    /// Pier deck width used, metres.
    pub fn pier_width(&self) -> f64 {
        self.pier_width_m.unwrap_or(4.0)
    }

    /// Pier length range used, metres.
    pub fn pier_length(&self) -> [f64; 2] {
        self.pier_length_m.unwrap_or([20.0, 50.0])
    }

    /// Pier deck height used, metres above the sea.
    pub fn pier_deck(&self) -> f64 {
        self.pier_deck_m.unwrap_or(if self.shore_height_m > 0.0 {
            0.75 * self.shore_height_m
        } else {
            1.0
        })
    }
}

/// A neighbouring island: the island's outline turned by 180° about its centroid and scaled to
/// `area_fraction` of its area, with terrain made like the island's (same shore and peak
/// heights). It is island to the masks and the reconstruction, and not in the truth's area.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NeighbourConfig {
    /// Water gap between the two outlines (nearest shore to shore), metres.
    pub distance_m: f64,
    /// Direction from the island's centroid to the neighbour's, degrees clockwise from north.
    pub bearing_deg: f64,
    /// The neighbour's area as a fraction of the island's.
    pub area_fraction: f64,
}

impl Default for NeighbourConfig {
    fn default() -> Self {
        NeighbourConfig {
            distance_m: 1000.0,
            bearing_deg: 90.0,
            area_fraction: 1.0,
        }
    }
}

/// A mainland: all land beyond a straight coast perpendicular to the bearing, rising from the
/// island's shore height with a constant slope to a flat top, as far as any ray goes (handled
/// analytically by the ray caster). It is island to the masks and the reconstruction, and not in
/// the truth's area.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MainlandConfig {
    /// Water gap from the island's outline to the mainland's coast (nearest), metres.
    pub distance_m: f64,
    /// Direction from the island to the mainland, degrees clockwise from north.
    pub bearing_deg: f64,
    /// Height of the mainland's flat top, metres above the sea.
    pub height_m: f64,
    /// Rise of the mainland's ground per metre inland from its coast (dimensionless).
    pub slope: f64,
}

impl Default for MainlandConfig {
    fn default() -> Self {
        MainlandConfig {
            distance_m: 600.0,
            bearing_deg: 0.0,
            height_m: 20.0,
            slope: 0.1,
        }
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            cell_size_m: None,
            shore_height_m: 2.0,
            peak_height_m: None,
            bump_fraction: 0.2,
            buildings: 0,
            buildings_per_ha: 0.0,
            piers: 0,
            pier_width_m: None,
            pier_length_m: None,
            pier_deck_m: None,
            neighbour: None,
            mainland: None,
        }
    }
}

/// How the altitude changes round the orbit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum OrbitMode {
    /// Constant altitude (Google Earth Studio's usual orbit).
    #[default]
    Circle,
    /// Altitude rising linearly from `1 - v` to `1 + v` times the base height over the orbit.
    Helix,
    /// Altitude `1 + v·sin(4π·i/N)`: two waves per orbit.
    Wave,
}

/// Camera path and image geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OrbitConfig {
    /// Number of frames, evenly spaced round one full circle.
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Vertical field of view, degrees.
    pub fov_vertical_deg: f64,
    /// Angle of the view to the island centre off nadir, degrees (used unless both radius and
    /// altitude are given).
    pub tilt_deg: f64,
    /// Orbit radius, metres; `None` = automatic framing.
    pub radius_m: Option<f64>,
    /// Orbit altitude above the sea, metres; `None` = automatic framing.
    pub altitude_m: Option<f64>,
    /// Automatic framing: the island's farthest point reaches this fraction of the half-frame.
    pub fill: f64,
    /// Altitude profile.
    pub mode: OrbitMode,
    /// Relative altitude variation `v` of the helix and wave modes.
    pub altitude_variation: f64,
    /// Frame rate written to the tracking file, frames per second.
    pub frame_rate: f64,
}

impl Default for OrbitConfig {
    fn default() -> Self {
        OrbitConfig {
            frames: 90,
            width: 1920,
            height: 1080,
            fov_vertical_deg: 40.0,
            tilt_deg: 55.0,
            radius_m: None,
            altitude_m: None,
            fill: 0.9,
            mode: OrbitMode::Circle,
            altitude_variation: 0.15,
            frame_rate: 30.0,
        }
    }
}

/// Pi-Long-like reconstruction: pointmaps, their errors, confidence filter and thinning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReconstructionConfig {
    /// Model input width, pixels; the height is `W·h/w` rounded to a multiple of 14.
    pub model_width: u32,
    /// Hits farther than this multiple of the camera-to-target distance give no point.
    pub max_range_factor: f64,
    /// Relative depth noise (standard deviation) on land.
    pub depth_noise_land: f64,
    /// Relative depth noise (standard deviation) on the sea.
    pub depth_noise_sea: f64,
    /// Systematic relative depth-scale bias: every point's depth along its ray is multiplied by
    /// `1 + depth_bias` (the poses stay as they are), so after the Sim(3) alignment onto the
    /// cameras the sea comes out about `depth_bias` × the camera altitude too low.
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub depth_bias: f64,
    /// Fraction of rays that become floaters (a random depth between 20% and 95% of the true one).
    pub floater_fraction: f64,
    /// RMS of the smooth pose-drift rotation, degrees.
    pub drift_rotation_deg: f64,
    /// RMS of the smooth pose-drift translation, as a fraction of the camera-to-target distance.
    pub drift_translation_frac: f64,
    /// RMS of the smooth per-frame scale drift (about the orbit target), as a fraction.
    pub drift_scale_frac: f64,
    /// Gaussian smoothing of the drift random walk, frames (standard deviation).
    pub drift_smoothing_frames: f64,
    /// Frames per reconstruction chunk for the per-chunk scale error (Pi-Long aligns chunks to
    /// each other with a Sim(3) each, whose scale is off by a little); 0 = no chunk error.
    #[serde(skip_serializing_if = "is_zero_usize")]
    pub chunk_frames: usize,
    /// Standard deviation of each chunk's log-scale error (a step from chunk to chunk).
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub chunk_scale_frac: f64,
    /// Mean and standard deviation of the confidence of land points.
    pub conf_land: [f64; 2],
    /// Mean and standard deviation of the confidence of sea points.
    pub conf_sea: [f64; 2],
    /// Points below this factor × the frame's mean confidence are dropped (Pi-Long: 0.75).
    pub conf_filter_factor: f64,
    /// Fraction of the surviving points kept at random (Pi-Long's `sample_ratio`).
    pub keep: f64,
    /// Range of the random similarity's scale, sampled log-uniformly.
    pub scale_range: [f64; 2],
}

impl Default for ReconstructionConfig {
    fn default() -> Self {
        ReconstructionConfig {
            model_width: 504,
            max_range_factor: 4.0,
            depth_noise_land: 0.003,
            depth_noise_sea: 0.02,
            depth_bias: 0.0,
            floater_fraction: 0.002,
            drift_rotation_deg: 0.1,
            drift_translation_frac: 0.002,
            drift_scale_frac: 0.002,
            drift_smoothing_frames: 8.0,
            chunk_frames: 0,
            chunk_scale_frac: 0.0,
            conf_land: [0.9, 0.05],
            conf_sea: [0.4, 0.15],
            conf_filter_factor: 0.75,
            keep: 0.05,
            scale_range: [0.01, 100.0],
        }
    }
}

/// SAM3-like errors of the island masks, in pixels at the mask's own size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MaskNoiseConfig {
    /// Peak boundary displacement of the smooth jitter field, pixels.
    pub jitter_px: f64,
    /// Wavelength of the jitter field, pixels.
    pub jitter_wavelength_px: f64,
    /// Standard deviation of the per-frame dilation (+) or erosion (−) bias, pixels.
    pub bias_sd_px: f64,
    /// Mean number of false blobs on the water per frame (Poisson).
    pub blob_rate: f64,
    /// Radius range of a false blob, pixels.
    pub blob_radius_px: [f64; 2],
}

impl MaskNoiseConfig {
    /// No mask error at all.
    pub fn none() -> Self {
        MaskNoiseConfig {
            jitter_px: 0.0,
            bias_sd_px: 0.0,
            blob_rate: 0.0,
            ..MaskNoiseConfig::default()
        }
    }

    /// True when every error is off.
    pub fn is_none(&self) -> bool {
        self.jitter_px == 0.0 && self.bias_sd_px == 0.0 && self.blob_rate == 0.0
    }
}

impl Default for MaskNoiseConfig {
    fn default() -> Self {
        MaskNoiseConfig {
            jitter_px: 2.0,
            jitter_wavelength_px: 48.0,
            bias_sd_px: 1.0,
            blob_rate: 0.3,
            blob_radius_px: [3.0, 12.0],
        }
    }
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero_usize(v: &usize) -> bool {
    *v == 0
}

/// Model input height for a model width: `width·h/w` rounded to a multiple of 14 (at least 14).
///
/// ```
/// use atoll::synth::model_height;
/// assert_eq!(model_height(504, 1920, 1080), 280); // pixels, as Pi-Long resizes full HD
/// ```
pub fn model_height(model_width: u32, width: u32, height: u32) -> u32 {
    let exact = f64::from(model_width) * f64::from(height) / f64::from(width.max(1));
    (((exact / 14.0).round() as u32).max(1)) * 14
}
