//! Command-line glue: one file per subcommand. Each parses its clap arguments, turns them into a
//! validated library configuration, runs the library and reports.

pub mod atlas;
pub mod bench;
pub mod compare;
pub mod inspect;
pub mod locate;
pub mod measure;
pub mod plan;
pub mod reconstruct;
pub mod run;
pub mod segment;
pub mod synth;
pub mod ui;

/// The command-line flag that changes the outcome of a library error, when there is one: the
/// library names the setting ([`atoll::remedy`]), the command line says which of its flags
/// changes it.
pub fn flag_hint(err: &anyhow::Error) -> Option<&'static str> {
    use atoll::remedy::{remedy_of, Remedy};
    Some(match err.chain().find_map(remedy_of)? {
        Remedy::AcceptPoorAlignment => "to measure anyway, give --accept-poor-alignment",
        Remedy::AcceptPoorMasks => "to measure anyway, give --accept-poor-masks",
        Remedy::ReplaceOutput => "give --force to replace that folder and all it holds",
        Remedy::MinVotes => "--min-votes sets the votes an island point needs",
        Remedy::CpuDevice => "--device cpu runs on the CPU",
        Remedy::ChunkOverlap => "--overlap sets the frames two chunks share",
    })
}

/// A configuration setting out of range as a usage error naming the command-line flag that sets
/// it: the library names the setting ([`atoll::setting`]), the command line its flag.
pub fn bad_setting(err: atoll::setting::ConfigError) -> UsageError {
    use atoll::setting::Setting;
    let flag = match err.setting {
        Setting::DepthTolerance => "depth-tolerance",
        Setting::MinDepth => "min-depth",
        Setting::SlopeTolerance => "slope-tolerance",
        Setting::MinFraction => "min-fraction",
        Setting::ZBufferCell => "zbuffer-cell",
        Setting::OutlierMads => "outlier-mads",
        Setting::PointsPerCell => "points-per-cell",
        Setting::RasterCell => "raster-cell",
        Setting::MinIslandArea => "min-island-area",
        Setting::Ruler => "ruler",
        Setting::TraceRefinement => "trace-refinement",
        Setting::ModelWidth => "width",
        Setting::Threads => "threads",
        Setting::SegmentInputSize => "input-size",
        Setting::Normalisation => "mean/--std",
        Setting::Threshold => "threshold",
        Setting::PromptMinScore => "prompt-min-score",
        Setting::ChunkFrames => "chunk",
        Setting::OverlapFrames => "overlap",
        Setting::HuberThreshold => "huber-threshold",
        Setting::ConfFilter => "conf-filter",
        Setting::SampleRatio => "sample-ratio",
        Setting::Synth(field) => match synth_flag(field) {
            Some(flag) => flag,
            None => return UsageError(err.to_string()),
        },
        // Settings no flag sets keep the library's wording.
        Setting::ZBufferPointsPerCell
        | Setting::MinOutlierResidual
        | Setting::MaxDroppedFraction
        | Setting::Convergence => return UsageError(err.to_string()),
    };
    UsageError(format!(
        "--{flag} must be {}, got {}",
        err.allowed, err.value
    ))
}

/// The `atoll synth` flag that sets a `SynthConfig` field, when one does.
fn synth_flag(field: &str) -> Option<&'static str> {
    Some(match field {
        "orbit.frames" => "frames",
        "orbit.size" => "size",
        "orbit.fov_vertical_deg" => "fov",
        "orbit.tilt_deg" => "tilt",
        "orbit.radius_m" => "radius",
        "orbit.altitude_m" => "altitude",
        "orbit.altitude_variation" => "altitude-variation",
        "reconstruction.keep" => "keep",
        "reconstruction.model_width" => "model-width",
        "reconstruction.chunk_scale_frac" => "chunk-scale",
        "reconstruction.depth_noise_land" => "depth-noise-land",
        "reconstruction.depth_noise_sea" => "depth-noise-sea",
        "reconstruction.depth_bias" => "depth-bias",
        "reconstruction.floater_fraction" => "floaters",
        "reconstruction.drift_rotation_deg" => "drift-deg",
        "reconstruction.drift_translation_frac" => "drift-frac",
        "world.buildings" => "buildings",
        "world.buildings_per_ha" => "buildings-per-ha",
        "world.piers" => "piers",
        "world.pier_width_m" => "pier-width",
        "world.pier_length_m" => "pier-length",
        "world.pier_deck_m" => "pier-deck",
        "world.neighbour.distance_m" => "neighbour-distance",
        "world.neighbour.bearing_deg" => "neighbour-bearing",
        "world.neighbour.area_fraction" => "neighbour-area",
        "world.mainland.distance_m" => "mainland-distance",
        "world.mainland.bearing_deg" => "mainland-bearing",
        "world.mainland.height_m" => "mainland-height",
        "world.mainland.slope" => "mainland-slope",
        "world.shore_height_m" => "shore-height",
        "world.peak_height_m" => "peak-height",
        "world.cell_size_m" => "cell-size",
        "masks.jitter_px" => "mask-jitter",
        "masks.bias_sd_px" => "mask-bias",
        "masks.blob_rate" => "false-blobs",
        _ => return None,
    })
}

/// Writes to stdout; a closed pipe (`| head`) is an error, not a panic.
pub fn emit(text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("writing to standard output")
}

/// A bad combination or value of arguments: exit code 2, like clap's own usage errors.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Checks the `--out` folder before a run writes anything: not an input, not inside or around
/// one, and a folder atoll wrote (or empty, or missing) unless `force` allows replacing it.
/// Returns the policy the run writes `out` under.
pub fn check_out(
    out: &std::path::Path,
    force: bool,
    inputs: &[&std::path::Path],
) -> anyhow::Result<atoll::io::output::ReplacePolicy> {
    use anyhow::Context;
    use atoll::io::output::{check_output_folder, ReplacePolicy};
    let policy = if force {
        ReplacePolicy::Any
    } else {
        ReplacePolicy::AtollOnly
    };
    check_output_folder(out, inputs, policy).context("checking the output folder (--out)")?;
    Ok(policy)
}

/// Parses an image size `WIDTHxHEIGHT` in pixels (`1920x1080`), for clap.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("size {s:?} is not WIDTHxHEIGHT, e.g. 1920x1080");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w = w.trim().parse::<u32>().map_err(|_| bad())?;
    let h = h.trim().parse::<u32>().map_err(|_| bad())?;
    Ok((w, h))
}
