//! One row per island and the atlas-wide products built from them: `summary.csv`,
//! `islands.geojson` and `index.html`.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// How an island ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Measured; its folder has a completion marker.
    Done,
    /// The run failed; the reason is in the row's message.
    Failed,
    /// Planned only (no scene to measure); an orbit plan may be in its folder.
    Planned,
    /// Not run (yet), for example an interrupted shard.
    Missing,
}

impl Status {
    /// The lower-case word used in the CSV and the page.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Done => "done",
            Status::Failed => "failed",
            Status::Planned => "planned",
            Status::Missing => "missing",
        }
    }
}

/// The headline figures of one island (areas in m², lengths in metres, times in seconds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IslandRow {
    /// Name from the manifest.
    pub name: String,
    /// Folder name below `islands/`.
    pub slug: String,
    /// How it ended.
    pub status: Status,
    /// Headline (robust) area, m².
    pub area_m2: Option<f64>,
    /// 95% interval of the area, m².
    pub area_interval_m2: Option<[f64; 2]>,
    /// The paper's rule area, m².
    pub area_paper_m2: Option<f64>,
    /// Coastline length at the headline ruler, metres.
    pub coastline_length_m: Option<f64>,
    /// The headline ruler, metres.
    pub ruler_m: Option<f64>,
    /// Geodesic (ellipsoidal) area of the coastline polygons, m².
    pub geodesic_area_m2: Option<f64>,
    /// Alignment RMSE, metres.
    pub rmse_m: Option<f64>,
    /// Wall time of the island's run, seconds.
    pub duration_s: Option<f64>,
    /// IoU of the coastline with the manifest's reference outline.
    #[serde(default)]
    pub reference_iou: Option<f64>,
    /// Relative area error against the reference outline.
    #[serde(default)]
    pub reference_area_error: Option<f64>,
    /// The mask gate's figure: the share of the points some mask calls island that get split
    /// votes (refused above 0.30; see `consistency.masks` in report.json).
    #[serde(default)]
    pub masks_split_share: Option<f64>,
    /// Frames whose masks disagreed with the others and were left out of the shore's vote.
    #[serde(default)]
    pub masks_left_out: Option<usize>,
    /// Error for failed islands, a note for planned ones.
    pub message: Option<String>,
}

impl IslandRow {
    /// How the island ended, in a few words: its area and time when done, else its status and
    /// message.
    ///
    /// ```
    /// use atoll::atlas::{IslandRow, Status};
    /// let row = IslandRow::bare("A", "a", Status::Failed, Some("no masks".into()));
    /// assert_eq!(row.outcome(), "failed no masks");
    /// ```
    pub fn outcome(&self) -> String {
        match self.status {
            Status::Done => format!(
                "area {:.0} m², {:.1} s",
                self.area_m2.unwrap_or(f64::NAN),
                self.duration_s.unwrap_or(0.0)
            ),
            s => format!(
                "{} {}",
                s.as_str(),
                self.message.as_deref().unwrap_or_default()
            ),
        }
    }

    /// A row with no figures.
    pub fn bare(name: &str, slug: &str, status: Status, message: Option<String>) -> IslandRow {
        IslandRow {
            name: name.to_string(),
            slug: slug.to_string(),
            status,
            area_m2: None,
            area_interval_m2: None,
            area_paper_m2: None,
            coastline_length_m: None,
            ruler_m: None,
            geodesic_area_m2: None,
            rmse_m: None,
            duration_s: None,
            reference_iou: None,
            reference_area_error: None,
            masks_split_share: None,
            masks_left_out: None,
            message,
        }
    }
}

/// 64-bit FNV-1a of `bytes`: a stable fingerprint (same value on every platform and release).
///
/// ```
/// assert_eq!(atoll::atlas::fnv1a64(b""), 0xcbf29ce484222325);
/// ```
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

const CSV_HEADER: &str = "name,slug,status,area_m2,area_low_m2,area_high_m2,area_paper_m2,\
coastline_length_m,ruler_m,geodesic_area_m2,rmse_m,duration_s,reference_iou,reference_area_error,\
masks_split_share,masks_left_out,message";

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// `summary.csv`: a header and one row per island (empty cells where a figure is unknown).
///
/// ```
/// use atoll::atlas::{summary_csv, IslandRow, Status};
/// let csv = summary_csv(&[IslandRow::bare("A, b", "a-b", Status::Failed, Some("no masks".into()))]);
/// assert!(csv.lines().nth(1).unwrap().starts_with("\"A, b\",a-b,failed,"));
/// ```
pub fn summary_csv(rows: &[IslandRow]) -> String {
    // Quoted only where needed (a comma, quote or line break in a name or message), lines
    // ending in \n.
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let mut records = vec![CSV_HEADER
        .split(',')
        .map(str::to_string)
        .collect::<Vec<_>>()];
    for r in rows {
        let [lo, hi] = r
            .area_interval_m2
            .map_or([None, None], |[a, b]| [Some(a), Some(b)]);
        records.push(vec![
            r.name.clone(),
            r.slug.clone(),
            r.status.as_str().to_string(),
            num(r.area_m2),
            num(lo),
            num(hi),
            num(r.area_paper_m2),
            num(r.coastline_length_m),
            num(r.ruler_m),
            num(r.geodesic_area_m2),
            num(r.rmse_m),
            num(r.duration_s),
            num(r.reference_iou),
            num(r.reference_area_error),
            num(r.masks_split_share),
            r.masks_left_out.map_or(String::new(), |n| n.to_string()),
            r.message.clone().unwrap_or_default(),
        ]);
    }
    for record in &records {
        // Writing into memory cannot fail.
        let _ = out.write_record(record);
    }
    let bytes = out.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// `islands.geojson`: every island's coastline features (from its `coastline.geojson`, lon/lat
/// WGS 84) in one FeatureCollection, each feature's properties extended with `island`, `slug`
/// and the island's headline figures.
pub fn islands_geojson(islands: &[(IslandRow, Value)]) -> Value {
    let mut features = Vec::new();
    for (row, collection) in islands {
        let Some(list) = collection.get("features").and_then(Value::as_array) else {
            continue;
        };
        for feature in list {
            let mut feature = feature.clone();
            if let Some(props) = feature
                .as_object_mut()
                .map(|f| f.entry("properties").or_insert_with(|| json!({})))
                .and_then(Value::as_object_mut)
            {
                props.insert("island".into(), json!(row.name));
                props.insert("slug".into(), json!(row.slug));
                props.insert("island_area_m2".into(), json!(row.area_m2));
                props.insert(
                    "island_area_interval_m2".into(),
                    json!(row.area_interval_m2),
                );
                props.insert(
                    "island_coastline_length_m".into(),
                    json!(row.coastline_length_m),
                );
                props.insert("island_ruler_m".into(), json!(row.ruler_m));
                props.insert("island_rmse_m".into(), json!(row.rmse_m));
            }
            features.push(feature);
        }
    }
    json!({"type": "FeatureCollection", "name": "atlas", "features": features})
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn fmt0(v: Option<f64>) -> String {
    v.map_or("–".to_string(), |x| format!("{x:.0}"))
}

/// `index.html`: a table of every island with its heightmap thumbnail, figures and a link to its
/// report. `files(slug, name)` says whether `islands/<slug>/<name>` exists (links are relative).
pub fn index_html(title: &str, rows: &[IslandRow], files: &dyn Fn(&str, &str) -> bool) -> String {
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    let mut body = String::new();
    for r in rows {
        let dir = format!("islands/{}", html_escape(&r.slug));
        let thumb = if files(&r.slug, "heightmap.png") {
            format!("<a href=\"{dir}/heightmap.png\"><img src=\"{dir}/heightmap.png\" alt=\"heightmap\" loading=\"lazy\"></a>")
        } else {
            String::new()
        };
        let name = if files(&r.slug, "report.html") {
            format!("<a href=\"{dir}/report.html\">{}</a>", html_escape(&r.name))
        } else {
            html_escape(&r.name)
        };
        let interval = r
            .area_interval_m2
            .map_or("–".to_string(), |[a, b]| format!("{a:.0}–{b:.0}"));
        let coast = match (r.coastline_length_m, r.ruler_m) {
            (Some(l), Some(u)) => format!("{l:.0} m at {u:.0} m"),
            _ => "–".to_string(),
        };
        let rmse = r.rmse_m.map_or("–".to_string(), |x| format!("{x:.2}"));
        let secs = r.duration_s.map_or("–".to_string(), |x| format!("{x:.1}"));
        body.push_str(&format!(
            "<tr class=\"{st}\"><td>{thumb}</td><td>{name}</td><td>{st}</td><td>{}</td><td>{interval}</td><td>{}</td><td>{coast}</td><td>{}</td><td>{rmse}</td><td>{secs}</td><td>{}</td></tr>\n",
            fmt0(r.area_m2),
            fmt0(r.area_paper_m2),
            fmt0(r.geodesic_area_m2),
            html_escape(r.message.as_deref().unwrap_or("")),
            st = r.status.as_str(),
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>\
body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}\
td:nth-child(2),td:last-child{{text-align:left}}img{{max-width:160px;max-height:120px}}tr.failed{{background:#fdd}}tr.planned,tr.missing{{color:#777}}\
</style></head><body>\n<h1>{t}</h1>\n<p>{} islands: {} done, {} failed, {} planned only, {} missing. \
Figures: <a href=\"summary.csv\">summary.csv</a>, coastlines: <a href=\"islands.geojson\">islands.geojson</a>.</p>\n\
<table><thead><tr><th>heightmap</th><th>island</th><th>status</th><th>area m²</th><th>95% interval m²</th><th>paper's rule m²</th>\
<th>coastline</th><th>geodesic area m²</th><th>RMSE m</th><th>time s</th><th>note</th></tr></thead><tbody>\n{body}</tbody></table>\n</body></html>\n",
        rows.len(),
        count(Status::Done),
        count(Status::Failed),
        count(Status::Planned),
        count(Status::Missing),
        t = html_escape(title),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geojson_carries_the_island_figures() {
        let row = IslandRow {
            area_m2: Some(5.0),
            coastline_length_m: Some(9.0),
            ruler_m: Some(1.0),
            ..IslandRow::bare("A", "a", Status::Done, None)
        };
        let coast = json!({"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {"area_m2": 4.0}, "geometry": null},
            {"type": "Feature", "geometry": null}]});
        let all = islands_geojson(&[(row.clone(), coast), (row, json!({}))]);
        let f = all["features"].as_array().unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f[0]["properties"]["island"], "A");
        assert_eq!(f[0]["properties"]["area_m2"], 4.0);
        assert_eq!(f[1]["properties"]["island_coastline_length_m"], 9.0);
    }

    #[test]
    fn csv_round_trips_through_the_manifest_reader_rules() {
        let mut row = IslandRow {
            area_m2: Some(1.5),
            ..IslandRow::bare("Q \"x\"", "q-x", Status::Done, None)
        };
        row.message = Some("a\nb".into());
        let csv = summary_csv(&[row]);
        assert_eq!(csv.lines().count(), 3, "the quoted newline spans two lines");
        assert!(csv.contains("\"Q \"\"x\"\"\",q-x,done,1.5,"));
    }

    #[test]
    fn index_escapes_names_and_links_existing_files() {
        let rows = [
            IslandRow {
                area_m2: Some(10.4),
                ..IslandRow::bare("<A>", "a", Status::Done, None)
            },
            IslandRow::bare("B", "b", Status::Failed, Some("boom".into())),
        ];
        let html = index_html("atlas", &rows, &|slug, _| slug == "a");
        assert!(html.contains("&lt;A&gt;"));
        assert!(html.contains("islands/a/report.html"));
        assert!(!html.contains("islands/b/report.html"));
        assert!(html.contains("1 done, 1 failed"));
    }
}
