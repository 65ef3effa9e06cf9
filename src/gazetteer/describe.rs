//! Places as `atoll locate` shows them: text for people and JSON for programs, and the land
//! polygon at a point together with the named place it is. Degrees are WGS 84; extents and
//! distances metres; areas m².

use super::coast::{self, CoastConfig, CoastError, CoastHit};
use super::{Candidate, Gazetteer, LocateError, Place};
use serde_json::json;

/// The GSHHG land polygon that holds a point (WGS 84 degrees) or has the nearest coastline, as
/// a [`Place`] named after the gazetteer place it is when one matches; with the hit and that
/// named place.
///
/// ```
/// use atoll::gazetteer::coast::CoastConfig;
/// use atoll::gazetteer::describe::point_place;
/// use atoll::gazetteer::Gazetteer;
/// let g = Gazetteer::embedded();
/// let (place, hit, named) = point_place(&g, 40.6990, -74.0400, &CoastConfig::default()).unwrap();
/// assert_eq!(place.name, "Ellis Island");
/// assert!(named.is_some() && hit.distance_m < 5_000.0);
/// ```
pub fn point_place(
    gazetteer: &Gazetteer,
    latitude_deg: f64,
    longitude_deg: f64,
    config: &CoastConfig,
) -> Result<(Place, CoastHit, Option<Place>), CoastError> {
    let hit = coast::index()?.locate(latitude_deg, longitude_deg, config.max_distance_m)?;
    let named = gazetteer
        .name_of(&hit.polygon, config.name_area_factor)
        .cloned();
    let mut place = hit.polygon.to_place();
    if let Some(n) = &named {
        place.name = n.name.clone();
        place.alt_names = n.alt_names.clone();
        place.region = n.region.clone();
    }
    Ok((place, hit, named))
}

/// A line that says which polygon was used and how far it is from the point.
pub fn hit_text(hit: &CoastHit, named: Option<&Place>) -> String {
    let p = &hit.polygon;
    let d = hit.distance_m;
    let where_ = match &hit.lake {
        None if d == 0.0 => "the point lies on it".to_string(),
        Some(lake) => format!(
            "the point is on a lake (GSHHG polygon {}); this land's outline is {d:.0} m from the \
             point",
            lake.id
        ),
        None => format!("its coastline is {d:.0} m from the point"),
    };
    let name = named.map_or(String::new(), |n| format!(" ({})", n.name));
    format!(
        "GSHHG polygon {}{name}: {:.3} km², {where_}",
        p.id,
        p.area_m2 / 1e6
    )
}

/// The place as JSON, with its extent (metres) and description added.
pub fn place_json(place: &Place) -> serde_json::Value {
    let mut value = json!(place);
    if let Some(obj) = value.as_object_mut() {
        obj.insert("extent_m".into(), json!(place.extent_m()));
        obj.insert("description".into(), json!(place.describe()));
    }
    value
}

/// Ranked candidates as a JSON array.
pub fn candidates_json(candidates: &[Candidate<'_>]) -> serde_json::Value {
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

/// The answer to a name query as JSON: `status` `found` (with the place), `ambiguous` or
/// `not_found` (with the error), and the ranked candidates.
pub fn located_json(
    query: &str,
    result: Result<&Place, &LocateError>,
    candidates: &[Candidate<'_>],
) -> serde_json::Value {
    match result {
        Ok(place) => json!({
            "query": query,
            "status": "found",
            "place": place_json(place),
            "candidates": candidates_json(candidates),
        }),
        Err(err) => json!({
            "query": query,
            "status": match err {
                LocateError::Ambiguous { .. } => "ambiguous",
                LocateError::NotFound { .. } => "not_found",
            },
            "error": err.to_string(),
            "candidates": candidates_json(candidates),
        }),
    }
}

/// The answer to a point query ([`point_place`]) as JSON: the place, its polygon and the
/// named place it is.
pub fn point_json(
    latitude_deg: f64,
    longitude_deg: f64,
    place: &Place,
    hit: &CoastHit,
    named: Option<&Place>,
) -> serde_json::Value {
    json!({
        "query": { "latitude_deg": latitude_deg, "longitude_deg": longitude_deg },
        "status": "found",
        "place": place_json(place),
        "polygon": hit_json(hit),
        "named": named.map(place_json),
    })
}

/// The polygon of a point's hit as JSON.
pub fn hit_json(hit: &CoastHit) -> serde_json::Value {
    json!({
        "source": coast::GSHHG_SOURCE,
        "id": hit.polygon.id,
        "level": hit.polygon.level,
        "bbox_deg": hit.polygon.bbox_deg,
        "area_m2": hit.polygon.area_m2,
        "distance_m": hit.distance_m,
        "holds_point": hit.distance_m == 0.0,
        "lake_id": hit.lake.map(|l| l.id),
    })
}

/// Ranked candidates as numbered lines of text.
pub fn candidates_text(candidates: &[Candidate<'_>]) -> String {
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
    text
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

/// The place as a few lines of text: names, region, centre, box, extent, area and source.
pub fn place_text(place: &Place) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouping() {
        assert_eq!(grouped(0.0), "0");
        assert_eq!(grouped(999.4), "999");
        assert_eq!(grouped(1000.0), "1,000");
        assert_eq!(grouped(1_234_567.0), "1,234,567");
        assert_eq!(grouped(-5.0), "0");
    }

    #[test]
    fn texts_and_json_of_a_place() {
        let g = Gazetteer::embedded();
        let place = g.locate("Liberty Island").unwrap();
        let text = place_text(place);
        assert!(text.starts_with("Liberty Island\n"), "{text}");
        assert!(
            text.contains(" N, ") && text.contains(" W  (lat 40.6"),
            "{text}"
        );
        assert!(
            text.contains("  area:    ") && text.contains(" m² ("),
            "{text}"
        );
        let json = place_json(place);
        assert_eq!(json["name"], "Liberty Island");
        assert!(json["extent_m"].as_f64().unwrap() > 100.0);
        let candidates = g.search("Liberty Island", 3);
        let list = candidates_text(&candidates);
        assert!(list.starts_with(" 1. "), "{list}");
        assert_eq!(
            candidates_json(&candidates).as_array().unwrap().len(),
            candidates.len()
        );
    }

    #[test]
    fn a_point_on_land_and_one_at_sea() {
        let g = Gazetteer::embedded();
        let (place, hit, _) = point_place(&g, 40.6990, -74.0400, &CoastConfig::default()).unwrap();
        let line = hit_text(&hit, Some(&place));
        assert!(line.starts_with("GSHHG polygon "), "{line}");
        assert_eq!(hit_json(&hit)["holds_point"], hit.distance_m == 0.0);
        let doc = point_json(40.699, -74.04, &place, &hit, Some(&place));
        assert_eq!(doc["status"], "found");
        assert_eq!(doc["named"]["name"], place.name);
        let far = CoastConfig {
            max_distance_m: 1.0,
            ..CoastConfig::default()
        };
        let err = point_place(&g, 0.0, -140.0, &far).unwrap_err();
        assert!(matches!(err, CoastError::NoLand { .. }), "{err}");
    }
}
