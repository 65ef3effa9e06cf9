//! GeoNames dumps as a user gazetteer: `allCountries.txt` or a country's `XX.txt` from
//! <https://download.geonames.org/export/dump/> (CC BY 4.0), read line by line (the world file
//! is 1.5 GB: it is never held whole), keeping the islands.
//!
//! Each line holds 19 tab-separated columns: geonameid, name, asciiname, alternatenames
//! (comma-separated), latitude, longitude, feature class, feature code, country code, cc2,
//! admin1 to admin4, population, elevation, dem, timezone, modification date. Kept: feature
//! class `T` with code ISL, ISLS, ISLET, ISLX, ATOL, ISLF, ISLM or ISLT. The name, ASCII name
//! and alternate names are all searchable (matching folds case and accents, as for every
//! place). A GeoNames place is a point: its size comes from the GSHHG outline at the point
//! where the command looks one up (`atoll plan`), else a default with a warning.
//!
//! Zipped dumps are not read (no zip reader is built in): unzip them first.
//!
//! ```
//! use atoll::gazetteer::geonames::read_geonames;
//! let line = "258316\tMykonos\tMykonos\tMikonos,Μύκονος\t37.45\t25.35\tT\tISL\tGR\t\t47\t\t\t\t10134\t\t154\tEurope/Athens\t2021-03-02\n";
//! let places = read_geonames(line.as_bytes(), "GR.txt").unwrap();
//! assert_eq!(places[0].name, "Mykonos");
//! assert!(places[0].alt_names.iter().any(|n| n == "Μύκονος"));
//! ```

use super::{GazetteerError, Place};
use std::io::BufRead;

/// The GeoNames feature codes of islands (feature class `T`).
pub const ISLAND_CODES: [&str; 8] = [
    "ISL", "ISLS", "ISLET", "ISLX", "ATOL", "ISLF", "ISLM", "ISLT",
];

/// The number of tab-separated columns of a GeoNames dump line.
pub const COLUMNS: usize = 19;

/// Whether `line` looks like a GeoNames dump line (19 tab-separated columns).
///
/// ```
/// assert!(!atoll::gazetteer::geonames::is_geonames_line("name,lat,lon"));
/// ```
pub fn is_geonames_line(line: &str) -> bool {
    line.trim_end_matches(['\n', '\r']).split('\t').count() == COLUMNS
}

/// The islands of a GeoNames dump read from `reader` line by line; `label` names the file in
/// errors and in each place's source. A line without 19 columns, or with a latitude or
/// longitude that is not a number in range, is refused with its line number (1-based).
pub fn read_geonames<R: BufRead>(mut reader: R, label: &str) -> Result<Vec<Place>, GazetteerError> {
    let mut places = Vec::new();
    let mut line = String::new();
    let mut number = 0;
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .map_err(|source| GazetteerError::Io {
                path: label.to_string(),
                source,
            })?;
        if n == 0 {
            break;
        }
        number += 1;
        let text = line.trim_end_matches(['\n', '\r']);
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let bad = |message: String| GazetteerError::GeoNames {
            path: label.to_string(),
            line: number,
            message,
        };
        let cols: Vec<&str> = text.split('\t').collect();
        if cols.len() != COLUMNS {
            return Err(bad(format!(
                "{} tab-separated columns, a GeoNames dump line has {COLUMNS}",
                cols.len()
            )));
        }
        if cols[6] != "T" || !ISLAND_CODES.contains(&cols[7]) {
            continue;
        }
        let coordinate = |i: usize, what: &str, limit: f64| {
            cols[i]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.abs() <= limit)
                .ok_or_else(|| {
                    bad(format!(
                        "{what} '{}' is not a number within ±{limit}",
                        cols[i]
                    ))
                })
        };
        let latitude_deg = coordinate(4, "latitude", 90.0)?;
        let longitude_deg = coordinate(5, "longitude", 180.0)?;
        let name = cols[1].trim().to_string();
        if name.is_empty() {
            return Err(bad("the name column is empty".to_string()));
        }
        let mut alt_names: Vec<String> = Vec::new();
        for alt in std::iter::once(cols[2]).chain(cols[3].split(',')) {
            let alt = alt.trim();
            if !alt.is_empty() && alt != name && !alt_names.iter().any(|a| a == alt) {
                alt_names.push(alt.to_string());
            }
        }
        let region = [cols[8], cols[10]]
            .iter()
            .filter(|s| !s.trim().is_empty())
            .map(|s| s.trim())
            .collect::<Vec<_>>();
        places.push(Place {
            name,
            alt_names,
            region: (!region.is_empty()).then(|| {
                let cc = region[0];
                match region.get(1) {
                    Some(admin1) => format!("{cc}, admin1 {admin1}"),
                    None => cc.to_string(),
                }
            }),
            latitude_deg,
            longitude_deg,
            bbox_deg: [longitude_deg, latitude_deg, longitude_deg, latitude_deg],
            area_m2: None,
            source: format!("GeoNames {label}, geonameid {} (CC BY 4.0)", cols[0]),
        });
    }
    Ok(places)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(id: &str, name: &str, class: &str, code: &str, lat: &str, lon: &str) -> String {
        format!("{id}\t{name}\t{name}\t\t{lat}\t{lon}\t{class}\t{code}\tXX\t\t01\t\t\t\t0\t\t0\tUTC\t2024-01-01\n")
    }

    #[test]
    fn keeps_islands_only_and_names_the_bad_line() {
        let text = [
            line("1", "Isle A", "T", "ISL", "10.5", "20.5"),
            line("2", "Mount B", "T", "MT", "10.0", "20.0"),
            line("3", "Town C", "P", "PPL", "10.0", "20.0"),
            line("4", "Atoll D", "T", "ATOL", "-5", "179.9"),
        ]
        .concat();
        let places = read_geonames(text.as_bytes(), "x.txt").unwrap();
        let names: Vec<&str> = places.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["Isle A", "Atoll D"]);
        assert_eq!(places[0].region.as_deref(), Some("XX, admin1 01"));
        let bad = format!("{}{}", line("1", "A", "T", "ISL", "1", "2"), "5\tshort\n");
        let err = read_geonames(bad.as_bytes(), "x.txt").unwrap_err();
        assert!(
            matches!(err, GazetteerError::GeoNames { line: 2, .. }),
            "{err}"
        );
        let lat = line("1", "A", "T", "ISL", "91", "2");
        let err = read_geonames(lat.as_bytes(), "x.txt")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("x.txt line 1") && err.contains("latitude '91'"),
            "{err}"
        );
    }
}
