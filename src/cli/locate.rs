//! `atoll locate`: an island name → its position, extent and area from the offline gazetteer.
//! Argument glue over [`atoll::gazetteer`] and its [`describe`](atoll::gazetteer::describe) texts.

use super::ui::Ui;
use super::{emit, UsageError};
use anyhow::{Context, Result};
use atoll::gazetteer::coast::{CoastConfig, CoastError, CoastHit};
use atoll::gazetteer::describe::{
    candidates_json, candidates_text, hit_text, located_json, place_text, point_json, point_place,
};
use atoll::gazetteer::{Gazetteer, LocateConfig, Place};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `atoll locate`.
#[derive(Debug, clap::Args)]
pub struct LocateArgs {
    /// Island name; case, accents (macrons) and punctuation are ignored. "NAME, REGION" picks
    /// among islands of the same name (e.g. "Rabbit Island, Southland").
    #[arg(value_name = "NAME", required_unless_present_all = ["lat", "lon"], conflicts_with_all = ["lat", "lon"])]
    pub name: Option<String>,
    /// Latitude, degrees north (WGS 84): find the GSHHG land polygon that holds the point, or
    /// the one whose coastline is nearest, instead of a name (with --lon).
    #[arg(long, allow_hyphen_values = true, requires = "lon")]
    pub lat: Option<f64>,
    /// Longitude, degrees east (WGS 84), with --lat.
    #[arg(long, allow_hyphen_values = true, requires = "lat")]
    pub lon: Option<f64>,
    /// With --lat/--lon: the farthest the nearest coastline may lie from a point at sea, metres.
    #[arg(long, value_name = "M", default_value_t = CoastConfig::default().max_distance_m)]
    pub max_distance: f64,
    /// A user gazetteer to search too: CSV (name, lat, lon columns; optional alt_names,
    /// region, bbox or west/south/east/north, area_m2, source) or GeoJSON (Point or Polygon
    /// features with a "name" property), or a GeoNames dump (allCountries.txt or XX.txt, plain
    /// text, read line by line; its islands: feature class T). Repeatable.
    #[arg(long, value_name = "FILE")]
    pub gazetteer: Vec<PathBuf>,
    /// Most candidates or suggestions listed.
    #[arg(long, value_name = "N", default_value_t = LocateConfig::default().max_listed)]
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
    let name = match (&args.name, args.lat, args.lon) {
        (Some(name), _, _) => name.clone(),
        (None, Some(lat), Some(lon)) => return locate_point(&gazetteer, &args, lat, lon),
        _ => {
            return Err(UsageError(
                "give an island NAME, or a point with --lat LAT --lon LON".into(),
            )
            .into())
        }
    };
    let candidates = gazetteer.search(&name, args.limit);
    if args.list {
        if args.json {
            let doc = json!({ "query": name, "candidates": candidates_json(&candidates) });
            emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))?;
        } else {
            emit(&candidates_text(&candidates))?;
        }
        if candidates.is_empty() {
            anyhow::bail!("no place in the gazetteer resembles '{}'", name);
        }
        return Ok(());
    }
    match gazetteer.locate(&name) {
        Ok(place) => {
            if args.json {
                let doc = located_json(&name, Ok(place), &candidates);
                emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))?;
            } else {
                emit(&place_text(place))?;
            }
            Ok(())
        }
        Err(err) => {
            if args.json {
                let doc = located_json(&name, Err(&err), &candidates);
                emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))?;
            }
            Err(anyhow::Error::new(err).context(format!(
                "locating '{name}' (more places: --gazetteer FILE; a point: --lat/--lon)"
            )))
        }
    }
}

/// [`point_place`], with the flag that searches farther.
pub fn point_place_flagged(
    gazetteer: &Gazetteer,
    latitude_deg: f64,
    longitude_deg: f64,
    config: &CoastConfig,
) -> Result<(Place, CoastHit, Option<Place>)> {
    point_place(gazetteer, latitude_deg, longitude_deg, config).map_err(with_flags)
}

/// The coastline index's error, with the flags that search elsewhere.
pub fn with_flags(e: CoastError) -> anyhow::Error {
    match e {
        CoastError::Damaged { .. } => e.into(),
        e => anyhow::Error::new(e)
            .context("with --lat/--lon (raise --max-distance to search farther)"),
    }
}

fn locate_point(gazetteer: &Gazetteer, args: &LocateArgs, lat: f64, lon: f64) -> Result<()> {
    let config = CoastConfig {
        max_distance_m: args.max_distance,
        ..CoastConfig::default()
    };
    let (place, hit, named) = point_place_flagged(gazetteer, lat, lon, &config)?;
    if args.json {
        let doc = point_json(lat, lon, &place, &hit, named.as_ref());
        emit(&format!("{}\n", serde_json::to_string_pretty(&doc)?))
    } else {
        emit(&format!(
            "{}  {}\n",
            place_text(&place),
            hit_text(&hit, named.as_ref())
        ))
    }
}
