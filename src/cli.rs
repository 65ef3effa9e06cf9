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
