//! Gazetteer CSV: records read with the `csv` crate (as every CSV atoll reads), and the mapping of their columns to
//! [`Place`]s.
//!
//! Columns are found by header name, case-insensitively: `name`, `lat`/`latitude`,
//! `lon`/`lng`/`long`/`longitude` are required; `alt_names` (`|`-separated), `region`, the bounding
//! box as `west`, `south`, `east`, `north` or one `bbox` column (`west south east north`, separated
//! by spaces, commas or semicolons), `area_m2` and `source` are optional.

use super::{GazetteerError, Place};

/// The table's records (see [`crate::csv_records`]), each with its 1-based starting line.
fn records(text: &str) -> Result<Vec<(usize, Vec<String>)>, GazetteerError> {
    crate::csv_records::records(text).map_err(|source| GazetteerError::Csv {
        line: source.line(),
        source,
    })
}

/// Where each known column sits in a header.
struct Columns {
    name: usize,
    lat: usize,
    lon: usize,
    alt_names: Option<usize>,
    region: Option<usize>,
    bbox: Option<[usize; 4]>,
    bbox_one: Option<usize>,
    area_m2: Option<usize>,
    source: Option<usize>,
}

impl Columns {
    fn from_header(header: &[String]) -> Result<Columns, GazetteerError> {
        let find = |names: &[&str]| {
            header
                .iter()
                .position(|h| names.iter().any(|n| h.trim().eq_ignore_ascii_case(n)))
        };
        let need = |names: &[&str]| {
            find(names).ok_or_else(|| GazetteerError::MissingColumn {
                column: names.join(" or "),
                found: header.join(","),
            })
        };
        let bbox = match (
            find(&["west"]),
            find(&["south"]),
            find(&["east"]),
            find(&["north"]),
        ) {
            (Some(w), Some(s), Some(e), Some(n)) => Some([w, s, e, n]),
            _ => None,
        };
        Ok(Columns {
            name: need(&["name"])?,
            lat: need(&["lat", "latitude"])?,
            lon: need(&["lon", "lng", "long", "longitude"])?,
            alt_names: find(&["alt_names", "alt_name", "alternates", "aliases"]),
            region: find(&["region"]),
            bbox,
            bbox_one: find(&["bbox"]),
            area_m2: find(&["area_m2"]),
            source: find(&["source"]),
        })
    }
}

/// A number in `[lo, hi]`, or a typed error naming the line and column.
fn number(
    fields: &[String],
    index: usize,
    column: &str,
    line: usize,
    range: (f64, f64),
) -> Result<f64, GazetteerError> {
    let text = fields.get(index).map(|s| s.trim()).unwrap_or("");
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= range.0 && v <= range.1 => Ok(v),
        _ => Err(GazetteerError::BadValue {
            line,
            column: column.to_string(),
            value: text.to_string(),
            expected: format!("a number from {} to {}", range.0, range.1),
        }),
    }
}

fn optional_text(fields: &[String], index: Option<usize>) -> Option<String> {
    let text = fields.get(index?)?.trim();
    (!text.is_empty()).then(|| text.to_string())
}

/// Parses gazetteer CSV text into places; `default_source` fills an empty or missing `source`.
pub(crate) fn parse_places(text: &str, default_source: &str) -> Result<Vec<Place>, GazetteerError> {
    let mut rows = records(text)?.into_iter();
    let Some((_, header)) = rows.next() else {
        return Err(GazetteerError::Empty);
    };
    let cols = Columns::from_header(&header)?;
    let mut places = Vec::new();
    for (line, fields) in rows {
        let name =
            optional_text(&fields, Some(cols.name)).ok_or_else(|| GazetteerError::BadValue {
                line,
                column: "name".into(),
                value: String::new(),
                expected: "a place name".into(),
            })?;
        let lat = number(&fields, cols.lat, "lat", line, (-90.0, 90.0))?;
        let lon = number(&fields, cols.lon, "lon", line, (-180.0, 180.0))?;
        let bbox_deg = if let Some([w, s, e, n]) = cols
            .bbox
            .filter(|b| b.iter().all(|&i| optional_text(&fields, Some(i)).is_some()))
        {
            [
                number(&fields, w, "west", line, (-180.0, 180.0))?,
                number(&fields, s, "south", line, (-90.0, 90.0))?,
                number(&fields, e, "east", line, (-180.0, 180.0))?,
                number(&fields, n, "north", line, (-90.0, 90.0))?,
            ]
        } else if let Some(text) = optional_text(&fields, cols.bbox_one) {
            parse_bbox(&text, line)?
        } else {
            [lon, lat, lon, lat]
        };
        let area_m2 = match cols.area_m2 {
            Some(i) if optional_text(&fields, Some(i)).is_some() => {
                Some(number(&fields, i, "area_m2", line, (0.0, f64::MAX))?)
            }
            _ => None,
        };
        let alt_names = optional_text(&fields, cols.alt_names)
            .map(|s| {
                s.split('|')
                    .map(str::trim)
                    .filter(|a| !a.is_empty())
                    .map(String::from)
                    .collect()
            })
            .unwrap_or_default();
        places.push(Place {
            name,
            alt_names,
            region: optional_text(&fields, cols.region),
            latitude_deg: lat,
            longitude_deg: lon,
            bbox_deg,
            area_m2,
            source: optional_text(&fields, cols.source).unwrap_or_else(|| default_source.into()),
        });
    }
    Ok(places)
}

/// `west south east north` in one field.
fn parse_bbox(text: &str, line: usize) -> Result<[f64; 4], GazetteerError> {
    let values: Vec<f64> = text
        .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .filter_map(|s| s.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .collect();
    match values.as_slice() {
        &[w, s, e, n] if s <= n && (-90.0..=90.0).contains(&s) && (-90.0..=90.0).contains(&n) => {
            Ok([w, s, e, n])
        }
        _ => Err(GazetteerError::BadValue {
            line,
            column: "bbox".into(),
            value: text.into(),
            expected: "four numbers: west south east north (degrees)".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_case_insensitive_and_optional() {
        let text = "NAME,Latitude,LON,bbox,Area_M2\nFoo,-41.5,174.5,\"174.4 -41.6 174.6 -41.4\",12.5\nBar,1,2,,\n";
        let p = parse_places(text, "user").unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].bbox_deg, [174.4, -41.6, 174.6, -41.4]);
        assert_eq!(p[0].area_m2, Some(12.5));
        assert_eq!(p[0].source, "user");
        assert_eq!(p[1].bbox_deg, [2.0, 1.0, 2.0, 1.0]);
        assert_eq!(p[1].area_m2, None);
    }

    #[test]
    fn bad_rows_are_typed_errors() {
        let missing = parse_places("name,lat\nFoo,1\n", "u").unwrap_err();
        assert!(
            matches!(missing, GazetteerError::MissingColumn { .. }),
            "{missing}"
        );
        let bad = parse_places("name,lat,lon\nFoo,95,1\n", "u").unwrap_err();
        assert!(
            matches!(&bad, GazetteerError::BadValue { line: 2, column, .. } if column == "lat"),
            "{bad}"
        );
        assert!(parse_places("", "u").is_err());
        assert!(parse_places("name,lat,lon,bbox\nFoo,1,2,1 2 3\n", "u").is_err());
    }
}
