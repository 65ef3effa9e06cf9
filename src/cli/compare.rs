//! `atoll compare RESULT REFERENCE`: a measured coastline against an official outline →
//! comparison.json and comparison.html (with an SVG overlay figure).

use super::ui::Ui;
use anyhow::{Context, Result};
use atoll::compare::{
    compare, overlay_svg, CompareConfig, CompareError, Comparison, Outline, OverlayStyle,
};
use atoll::crs::Crs;
use atoll::geodesy::lonlat_polygon_to_enu;
use atoll::geodesy::LocalFrame;
use atoll::io::outline::read_outline_file;
use atoll::io::output::StagedOutput;
use atoll::io::reference::{
    read_reference_file, ReferenceError, ReferenceOptions, ReferenceSelection,
};
use geo::MultiPolygon;
use serde::Serialize;
use std::path::{Path, PathBuf};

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

/// What `comparison.json` holds.
#[derive(Debug, Serialize)]
struct ComparisonFile<'a> {
    atoll_version: &'static str,
    result: String,
    reference: String,
    reference_crs: String,
    reference_features: usize,
    reference_names: &'a [String],
    config: &'a CompareConfig,
    #[serde(flatten)]
    comparison: &'a Comparison,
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
    if args.force {
        atoll::io::output::permit_replacing(&out_dir);
    }
    let opts = ReferenceOptions {
        selection,
        crs_override,
    };
    let (comparison, written) = compare_to(&result_file, &args.reference, &opts, &cfg, &out_dir)
        .map_err(|e| match e.downcast_ref::<CompareError>() {
            Some(CompareError::BadConfig {
                name: "densify_step_m",
                ..
            }) => e.context("--densify-step-m"),
            Some(CompareError::BadConfig {
                name: "rulers_m", ..
            }) => e.context("--rulers-m"),
            Some(CompareError::TooManySamples { .. }) => {
                e.context("give a larger --densify-step-m")
            }
            _ => e,
        })?;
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

fn summary(c: &Comparison) -> Vec<String> {
    let mut lines = vec![
        format!(
            "area: result {:.1} m², reference {:.1} m², relative error {:+.2} %",
            c.area_result_m2,
            c.area_reference_m2,
            100.0 * c.area_relative_error
        ),
        format!(
            "IoU {:.4}, symmetric difference {:.1} m²",
            c.iou, c.symmetric_difference_m2
        ),
        format!(
            "boundary: Hausdorff {:.2} m, offset mean {:.2} m, p95 {:.2} m; centroid offset {:.2} m",
            c.hausdorff_m, c.boundary_offset_mean_m, c.boundary_offset_p95_m, c.centroid_offset_m
        ),
    ];
    for l in &c.lengths {
        lines.push(format!(
            "length at ruler {} m: result {:.1} m, reference {:.1} m",
            l.ruler_m, l.result_m, l.reference_m
        ));
    }
    lines
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn page(file: &ComparisonFile<'_>, svg: &str) -> String {
    let rows: String = file
        .comparison
        .warnings
        .iter()
        .map(|w| format!("<li><strong>Warning:</strong> {}</li>\n", escape(w)))
        .chain(
            summary(file.comparison)
                .iter()
                .map(|l| format!("<li>{}</li>\n", escape(l))),
        )
        .collect();
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>atoll compare</title>\
         <style>body{{font-family:sans-serif;max-width:720px;margin:2em auto}}</style></head><body>\n\
         <h1>Coastline comparison</h1>\n<p>Result: <code>{}</code><br>Reference: <code>{}</code> \
         ({}, {} feature(s))</p>\n<ul>\n{rows}</ul>\n<figure>{svg}<figcaption>Both outlines in the \
         local ENU frame at the reference's centroid, north up. Figures in \
         <a href=\"comparison.json\">comparison.json</a>.</figcaption></figure>\n</body></html>\n",
        escape(&file.result),
        escape(&file.reference),
        escape(&file.reference_crs),
        file.reference_features
    )
}

/// Compares a coastline GeoJSON with a reference outline and writes comparison.json and
/// comparison.html into `out_dir` (atomically). Returns the comparison and the files written.
pub fn compare_to(
    result_file: &Path,
    reference_file: &Path,
    opts: &ReferenceOptions,
    cfg: &CompareConfig,
    out_dir: &Path,
) -> Result<(Comparison, Vec<PathBuf>)> {
    let result = read_outline_file(result_file)?;
    let reference = read_reference_file(reference_file, opts).map_err(|e| {
        let flag = match &e.kind {
            ReferenceError::NoMatch { .. } => Some("choose with --feature or --where"),
            ReferenceError::UnknownCrs { .. }
            | ReferenceError::NotLonLat { .. }
            | ReferenceError::Crs(_) => Some("give --reference-crs EPSG:N"),
            _ => None,
        };
        let e = anyhow::Error::new(e);
        match flag {
            Some(flag) => e.context(flag),
            None => e,
        }
    })?;
    let comparison = compare(&result, &reference.polygons_lonlat, cfg)
        .map_err(|e| {
            // Name the file, and the reference feature, an invalid outline comes from.
            let at = match &e {
                CompareError::Invalid { outline, problem } => {
                    let (file, what) = match outline {
                        Outline::Result => (result_file, String::new()),
                        Outline::Reference => {
                            let features: Vec<&str> = problem
                                .polygons()
                                .iter()
                                .filter_map(|&i| reference.polygon_features.get(i))
                                .map(String::as_str)
                                .collect();
                            (reference_file, format!(" ({})", features.join(" and ")))
                        }
                    };
                    Some(format!("{}{what}", file.display()))
                }
                CompareError::NonFinite {
                    outline: Outline::Result,
                    ..
                } => Some(result_file.display().to_string()),
                _ => None,
            };
            let e = anyhow::Error::new(e);
            match at {
                Some(at) => e.context(at),
                None => e,
            }
        })
        .with_context(|| {
            format!(
                "comparing {} with {}",
                result_file.display(),
                reference_file.display()
            )
        })?;
    // Only once the comparison stands, so a refused one leaves no output folder behind. Files
    // are added to the folder (beside a run's report), not a new set swapped in.
    let mut staged = StagedOutput::update(out_dir)?;
    let file = ComparisonFile {
        atoll_version: env!("CARGO_PKG_VERSION"),
        result: result_file.display().to_string(),
        reference: reference_file.display().to_string(),
        reference_crs: reference.crs.label(),
        reference_features: reference.features,
        reference_names: &reference.names,
        config: cfg,
        comparison: &comparison,
    };
    staged.write("comparison.json", |w| {
        serde_json::to_writer_pretty(&mut *w, &file)?;
        writeln!(w)
    })?;
    let frame = LocalFrame::new(comparison.origin);
    let enu = |mp: &MultiPolygon<f64>| {
        MultiPolygon(
            mp.0.iter()
                .map(|p| lonlat_polygon_to_enu(p, &frame))
                .collect(),
        )
    };
    let svg = overlay_svg(
        &enu(&result),
        &enu(&reference.polygons_lonlat),
        &OverlayStyle::default(),
    );
    let html = page(&file, &svg);
    staged.write("comparison.html", |w| w.write_all(html.as_bytes()))?;
    let written = staged.commit()?;
    Ok((comparison, written))
}
