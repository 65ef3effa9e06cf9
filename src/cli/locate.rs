//! `atoll locate`: an island name → its position, extent and area from the offline gazetteer.

use super::ui::Ui;
use super::UsageError;
use anyhow::{Context, Result};
use atoll::gazetteer::{Candidate, Gazetteer, LocateConfig, LocateError, Place};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `atoll locate`.
#[derive(Debug, clap::Args)]
pub struct LocateArgs {
    /// Island name; case, accents (macrons) and punctuation are ignored. "NAME, REGION" picks
    /// among islands of the same name (e.g. "Rabbit Island, Southland").
    #[arg(value_name = "NAME")]
    pub name: String,
    /// A user gazetteer to search too: CSV (name, lat, lon columns; optional alt_names,
    /// region, bbox or west/south/east/north, area_m2, source) or GeoJSON (Point or Polygon
    /// features with a "name" property). Repeatable.
    #[arg(long, value_name = "FILE")]
    pub gazetteer: Vec<PathBuf>,
    /// Most candidates or suggestions listed.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub limit: usize,
    /// List the ranked candidates instead of resolving one place.
    #[arg(long)]
    pub list: bool,
    /// Print machine-readable JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `atoll locate`.
pub fn run(args: LocateArgs, ui: &Ui) -> Result<()> {
    if args.limit == 0 {
        return Err(UsageError("--limit must be at least 1".into()).into());
    }
    let mut gazetteer = Gazetteer::embedded().with_config(LocateConfig {
        max_listed: args.limit,
        ..LocateConfig::default()
    });
    for path in &args.gazetteer {
        let n = gazetteer
            .add_user_file(path)
            .with_context(|| format!("loading --gazetteer {}", path.display()))?;
        ui.say(&format!("{}: {n} places added", path.display()));
    }
    let candidates = gazetteer.search(&args.name, args.limit);
    if args.list {
        if args.json {
            let doc = json!({ "query": args.name, "candidates": candidates_json(&candidates) });
            emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))?;
        } else {
            let mut text = String::new();
            for (i, c) in candidates.iter().enumerate() {
                text += &format!(
                    "{:>2}. {}  [{:?} on '{}', score {:.3}]\n",
                    i + 1,
                    c.place.describe(),
                    c.kind,
                    c.matched,
                    c.score
                );
            }
            emit(&text)?;
        }
        if candidates.is_empty() {
            anyhow::bail!("no place in the gazetteer resembles '{}'", args.name);
        }
        return Ok(());
    }
    match gazetteer.locate(&args.name) {
        Ok(place) => {
            if args.json {
                let doc = json!({
                    "query": args.name,
                    "status": "found",
                    "place": place_json(place),
                    "candidates": candidates_json(&candidates),
                });
                emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))?;
            } else {
                emit(&place_text(place))?;
            }
            Ok(())
        }
        Err(err) => {
            if args.json {
                let status = match err {
                    LocateError::Ambiguous { .. } => "ambiguous",
                    LocateError::NotFound { .. } => "not_found",
                };
                let doc = json!({
                    "query": args.name,
                    "status": status,
                    "error": err.to_string(),
                    "candidates": candidates_json(&candidates),
                });
                emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))?;
            }
            Err(err.into())
        }
    }
}

/// Writes to stdout; a closed pipe (`| head`) is an error, not a panic.
fn emit(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("writing to standard output")
}

fn place_json(place: &Place) -> serde_json::Value {
    let mut value = json!(place);
    if let Some(obj) = value.as_object_mut() {
        obj.insert("extent_m".into(), json!(place.extent_m()));
        obj.insert("description".into(), json!(place.describe()));
    }
    value
}

fn candidates_json(candidates: &[Candidate<'_>]) -> serde_json::Value {
    candidates
        .iter()
        .map(|c| {
            json!({
                "place": place_json(c.place),
                "score": c.score,
                "kind": c.kind,
                "matched": c.matched,
            })
        })
        .collect()
}

/// Thousands separators for a non-negative whole number.
fn grouped(value: f64) -> String {
    let digits = format!("{:.0}", value.max(0.0));
    let mut out = String::new();
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

fn place_text(place: &Place) -> String {
    let [west, south, east, north] = place.bbox_deg;
    let ns = if place.latitude_deg < 0.0 { 'S' } else { 'N' };
    let ew = if place.longitude_deg < 0.0 { 'W' } else { 'E' };
    let mut out = format!("{}\n", place.name);
    if !place.alt_names.is_empty() {
        out += &format!("  also known as: {}\n", place.alt_names.join(", "));
    }
    if let Some(region) = &place.region {
        out += &format!("  region:  {region}\n");
    }
    out += &format!(
        "  centre:  {:.6} {ns}, {:.6} {ew}  (lat {:.7}, lon {:.7}; WGS 84 degrees)\n",
        place.latitude_deg.abs(),
        place.longitude_deg.abs(),
        place.latitude_deg,
        place.longitude_deg
    );
    out +=
        &format!("  bbox:    west {west:.7}, south {south:.7}, east {east:.7}, north {north:.7}\n");
    out += &format!(
        "  extent:  {} m (bounding-box diagonal)\n",
        grouped(place.extent_m())
    );
    match place.area_m2 {
        Some(a) => out += &format!("  area:    {} m² ({:.3} km²)\n", grouped(a), a / 1e6),
        None => out += "  area:    unknown (a point)\n",
    }
    out += &format!("  source:  {}\n", place.source);
    out
}
