//! `atoll compare` as one library call: a measured coastline against an official outline →
//! `comparison.json` and `comparison.html` (with an SVG overlay figure), added to a folder.

use crate::io::outline::{read_outline_file, OutlineFileError};
use crate::io::output::{OutputError, ReplacePolicy, StagedOutput};
use crate::io::reference::{read_reference_file, ReferenceFileError, ReferenceOptions};
use crate::method::compare::{
    compare, overlay_svg, CompareConfig, CompareError, Comparison, Outline, OverlayStyle,
};
use crate::method::geodesy::{lonlat_polygon_to_enu, LocalFrame};
use geo::MultiPolygon;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Why a comparison run failed.
#[derive(Debug, thiserror::Error)]
pub enum CompareRunError {
    /// The result's coastline could not be read.
    #[error(transparent)]
    Result(#[from] OutlineFileError),
    /// The reference outline could not be read.
    #[error(transparent)]
    Reference(#[from] ReferenceFileError),
    /// The comparison refused the outlines or the configuration.
    #[error(
        "comparing {} with {}{}",
        result.display(),
        reference.display(),
        at.as_ref().map_or(String::new(), |at| format!(": {at}"))
    )]
    Compare {
        /// The result's coastline file.
        result: PathBuf,
        /// The reference file.
        reference: PathBuf,
        /// The file (and reference features) an invalid outline comes from, when known.
        at: Option<String>,
        /// Why.
        #[source]
        source: CompareError,
    },
    /// The files could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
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

/// The comparison's figures as lines of text (areas in m², distances in metres), as
/// `atoll compare` prints them and `comparison.html` lists them.
pub fn summary(c: &Comparison) -> Vec<String> {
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

/// Compares a coastline GeoJSON (lon/lat) with a reference outline and adds comparison.json and
/// comparison.html to `out_dir` (atomically; `replace` says whether files of the same names may
/// be replaced in a folder atoll did not write). Returns the comparison and the files written.
/// A refused comparison writes nothing.
///
/// ```no_run
/// use atoll::method::compare::CompareConfig;
/// use atoll::io::output::ReplacePolicy;
/// use atoll::io::reference::ReferenceOptions;
/// use atoll::pipeline::compare::compare_to;
/// use std::path::Path;
/// let (c, _files) = compare_to(
///     Path::new("out/liberty/coastline.geojson"),
///     Path::new("reference/liberty.geojson"),
///     &ReferenceOptions::default(),
///     &CompareConfig::default(),
///     Path::new("out/liberty"),
///     ReplacePolicy::default(),
/// )?;
/// println!("IoU {:.3}", c.iou);
/// # Ok::<(), atoll::pipeline::compare::CompareRunError>(())
/// ```
pub fn compare_to(
    result_file: &Path,
    reference_file: &Path,
    opts: &ReferenceOptions,
    cfg: &CompareConfig,
    out_dir: &Path,
    replace: ReplacePolicy,
) -> Result<(Comparison, Vec<PathBuf>), CompareRunError> {
    let result = read_outline_file(result_file)?;
    let reference = read_reference_file(reference_file, opts)?;
    let comparison = compare(&result, &reference.polygons_lonlat, cfg).map_err(|e| {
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
        CompareRunError::Compare {
            result: result_file.to_path_buf(),
            reference: reference_file.to_path_buf(),
            at,
            source: e,
        }
    })?;
    // Only once the comparison stands, so a refused one leaves no output folder behind. Files
    // are added to the folder (beside a run's report), not a new set swapped in.
    let mut staged = StagedOutput::update_with(out_dir, replace)?;
    let file = ComparisonFile {
        atoll_version: env!("CARGO_PKG_VERSION"),
        // Named as the products name paths: relative as given, else the file name alone.
        result: crate::io::shown::shown_path(result_file, None),
        reference: crate::io::shown::shown_path(reference_file, None),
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write as _;

    fn square(path: &Path, side_deg: f64) {
        let (x0, y0) = (-74.046, 40.688);
        let (x1, y1) = (x0 + side_deg, y0 + side_deg);
        let mut f = std::fs::File::create(path).unwrap();
        write!(
            f,
            r#"{{"type":"Polygon","coordinates":[[[{x0},{y0}],[{x1},{y0}],[{x1},{y1}],[{x0},{y1}],[{x0},{y0}]]]}}"#
        )
        .unwrap();
    }

    #[test]
    fn writes_both_files_and_escapes_the_page() {
        let tmp = tempfile::tempdir().unwrap();
        let (result, reference) = (tmp.path().join("a.geojson"), tmp.path().join("b&c.geojson"));
        square(&result, 0.002);
        square(&reference, 0.002);
        let out = tmp.path().join("out");
        let (c, written) = compare_to(
            &result,
            &reference,
            &ReferenceOptions::default(),
            &CompareConfig::default(),
            &out,
            ReplacePolicy::default(),
        )
        .unwrap();
        assert!(c.iou > 0.999, "{}", c.iou);
        assert_eq!(written.len(), 2);
        let html = std::fs::read_to_string(out.join("comparison.html")).unwrap();
        assert!(html.contains("b&amp;c.geojson") && !html.contains("b&c.geojson"));
        for line in summary(&c) {
            assert!(html.contains(&escape(&line)), "{line}");
        }
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("comparison.json")).unwrap())
                .unwrap();
        assert_eq!(json["iou"].as_f64(), Some(c.iou));
        assert!(json["atoll_version"].is_string());
    }

    #[test]
    fn a_refused_comparison_writes_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let (result, reference) = (tmp.path().join("a.geojson"), tmp.path().join("b.geojson"));
        square(&result, 0.002);
        square(&reference, 0.002);
        let cfg = CompareConfig {
            densify_step_m: 0.0,
            ..CompareConfig::default()
        };
        let out = tmp.path().join("out");
        let err = compare_to(
            &result,
            &reference,
            &ReferenceOptions::default(),
            &cfg,
            &out,
            ReplacePolicy::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                &err,
                CompareRunError::Compare {
                    source: CompareError::BadConfig { .. },
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().starts_with("comparing "), "{err}");
        assert!(!out.exists());
    }
}
