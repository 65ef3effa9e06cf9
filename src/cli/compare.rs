//! `atoll compare RESULT REFERENCE`: a measured coastline against an official outline →
//! comparison.json and comparison.html (with an SVG overlay figure). Argument glue over
//! [`atoll::pipeline::compare`].

use super::ui::Ui;
use anyhow::{Context, Result};
use atoll::io::output::ReplacePolicy;
use atoll::io::reference::{ReferenceError, ReferenceOptions, ReferenceSelection};
use atoll::method::compare::{CompareConfig, CompareError};
use atoll::method::crs::Crs;
use atoll::pipeline::compare::{compare_to, summary, CompareRunError};
use std::path::PathBuf;

/// Arguments of `atoll compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// A run folder (its coastline.geojson is used) or a coastline GeoJSON in lon/lat.
    #[arg(value_name = "RESULT")]
    pub result: PathBuf,
    /// The reference outline: a Shapefile (.shp with .dbf and .prj) or a GeoJSON.
    #[arg(value_name = "REFERENCE")]
    pub reference: PathBuf,
    /// Use the reference features whose name attribute equals NAME.
    #[arg(long, value_name = "NAME", conflicts_with = "where_")]
    pub feature: Option<String>,
    /// Use the reference features whose attribute FIELD equals VALUE.
    #[arg(long = "where", id = "where_", value_name = "FIELD=VALUE")]
    pub where_: Option<String>,
    /// CRS of the reference's coordinates, overriding its .prj or GeoJSON crs (e.g. EPSG:2263).
    #[arg(long, value_name = "EPSG:N")]
    pub reference_crs: Option<String>,
    /// Output folder (default: the run folder, or the current folder for a GeoJSON RESULT).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into --out even when it holds files atoll did not write (replacing its
    /// comparison.json and comparison.html).
    #[arg(long)]
    pub force: bool,
    /// Spacing of boundary samples for Hausdorff distance and offsets, metres (at least 0.01).
    #[arg(long, value_name = "M", default_value_t = CompareConfig::default().densify_step_m)]
    pub densify_step_m: f64,
    /// Rulers (divider openings) for both coastline lengths, metres, comma-separated.
    #[arg(long, value_name = "M,M,...", value_delimiter = ',')]
    pub rulers_m: Option<Vec<f64>>,
}

/// Runs `atoll compare`.
pub fn run(args: CompareArgs, ui: &Ui) -> Result<()> {
    let (result_file, default_out) = if args.result.is_dir() {
        (args.result.join("coastline.geojson"), args.result.clone())
    } else {
        (args.result.clone(), PathBuf::from("."))
    };
    let selection = match (&args.feature, &args.where_) {
        (Some(name), _) => ReferenceSelection::Feature(name.clone()),
        (None, Some(w)) => ReferenceSelection::parse_where(w)?,
        (None, None) => ReferenceSelection::All,
    };
    let crs_override = args
        .reference_crs
        .as_deref()
        .map(Crs::parse_code)
        .transpose()
        .context("--reference-crs")?;
    let defaults = CompareConfig::default();
    let cfg = CompareConfig {
        densify_step_m: args.densify_step_m,
        rulers_m: args.rulers_m.clone().unwrap_or(defaults.rulers_m.clone()),
        ..defaults
    };
    let out_dir = args.out.clone().unwrap_or(default_out);
    let replace = if args.force {
        ReplacePolicy::Any
    } else {
        ReplacePolicy::AtollOnly
    };
    let opts = ReferenceOptions {
        selection,
        crs_override,
    };
    let (comparison, written) = compare_to(
        &result_file,
        &args.reference,
        &opts,
        &cfg,
        &out_dir,
        replace,
    )
    .map_err(|e| with_flags(e, true))?;
    for w in &comparison.warnings {
        eprintln!("warning: {w}");
    }
    for line in summary(&comparison) {
        ui.say(&line);
    }
    for p in written {
        ui.say(&format!("wrote {}", p.display()));
    }
    Ok(())
}

/// The library's error, with the flag that changes its outcome where one does: the reference's
/// flags, and with `config_flags` those of the comparison's tuning.
pub fn with_flags(e: CompareRunError, config_flags: bool) -> anyhow::Error {
    let flag = match &e {
        CompareRunError::Reference(r) => match &r.kind {
            ReferenceError::NoMatch { .. } => Some("choose with --feature or --where"),
            ReferenceError::UnknownCrs { .. }
            | ReferenceError::NotLonLat { .. }
            | ReferenceError::Crs(_) => Some("give --reference-crs EPSG:N"),
            _ => None,
        },
        CompareRunError::Compare { source, .. } if config_flags => match source {
            CompareError::BadConfig {
                name: "densify_step_m",
                ..
            } => Some("--densify-step-m"),
            CompareError::BadConfig {
                name: "rulers_m", ..
            } => Some("--rulers-m"),
            CompareError::TooManySamples { .. } => Some("give a larger --densify-step-m"),
            _ => None,
        },
        _ => None,
    };
    let e = anyhow::Error::new(e);
    match flag {
        Some(flag) => e.context(flag),
        None => e,
    }
}
