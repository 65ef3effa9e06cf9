//! `atoll locate` driven through the real binary.

mod common;

use common::Harness;

fn json_of(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn liberty_island_by_name_and_prefix() {
    let h = Harness::new();
    for q in ["liberty island", "LIBERTY"] {
        let run = h.atoll(["locate", q]).success();
        let out = run.stdout();
        assert!(out.starts_with("Liberty Island\n"), "{q}: {out}");
        assert!(out.contains("40.689860 N, 74.045287 W"), "{out}");
        assert!(out.contains("59,471 m²"), "{out}");
        assert!(out.contains("NYC Department of City Planning"), "{out}");
    }
}

#[test]
fn json_output_is_machine_readable() {
    let h = Harness::new();
    let run = h.atoll(["locate", "Liberty Island", "--json"]).success();
    let doc = json_of(&run.stdout());
    assert_eq!(doc["status"], "found");
    assert_eq!(doc["place"]["name"], "Liberty Island");
    assert!((doc["place"]["area_m2"].as_f64().unwrap() - 59_471.0).abs() < 1.0);
    assert!((doc["place"]["latitude_deg"].as_f64().unwrap() - 40.68986).abs() < 1e-4);
    let extent = doc["place"]["extent_m"].as_f64().unwrap();
    assert!(extent > 400.0 && extent < 600.0, "{extent}");
    assert_eq!(doc["candidates"][0]["kind"], "exact");
    assert_eq!(doc["place"]["bbox_deg"].as_array().unwrap().len(), 4);
}

#[test]
fn matiu_somes_island_by_each_name() {
    let h = Harness::new();
    for q in ["Matiu / Somes Island", "somes", "Matiu", "matiu/somes"] {
        let out = h.atoll(["locate", q]).success().stdout();
        assert!(out.starts_with("Matiu / Somes Island\n"), "{q}: {out}");
        assert!(out.contains("41.2579") && out.contains("174.8654"), "{out}");
        assert!(out.contains("LINZ"), "{out}");
    }
}

#[test]
fn macron_names_match_without_macrons() {
    let h = Harness::new();
    let out = h.atoll(["locate", "Motiti Island"]).success().stdout();
    assert!(out.starts_with("Mōtītī Island\n"), "{out}");
    let out = h
        .atoll(["locate", "omaui island", "--json"])
        .success()
        .stdout();
    assert_eq!(json_of(&out)["place"]["name"], "Ōmāui Island");
}

#[test]
fn misspelling_exits_1_with_suggestions() {
    let h = Harness::new();
    let run = h.atoll(["locate", "Libety Island"]);
    assert_eq!(run.code(), 1);
    let err = run.stderr();
    assert!(err.contains("no island named 'Libety Island'"), "{err}");
    assert!(
        err.contains("did you mean: Liberty Island (New York"),
        "{err}"
    );
    assert!(err.contains("--gazetteer FILE"), "{err}");
    assert!(run.stdout().is_empty());
    let run = h.atoll(["locate", "Libety Island", "--json"]);
    assert_eq!(run.code(), 1);
    let doc = json_of(&run.stdout());
    assert_eq!(doc["status"], "not_found");
    assert_eq!(doc["candidates"][0]["place"]["name"], "Liberty Island");
    assert_eq!(doc["candidates"][0]["kind"], "fuzzy");
}

#[test]
fn ambiguous_name_exits_1_listing_candidates() {
    let h = Harness::new();
    let run = h.atoll(["locate", "Rabbit Island"]);
    assert_eq!(run.code(), 1);
    let err = run.stderr();
    assert!(err.contains("ambiguous"), "{err}");
    assert!(err.matches("Rabbit Island (").count() >= 7, "{err}");
    assert!(
        err.contains("Southland") && err.contains("Chatham Islands"),
        "{err}"
    );
    let out = h
        .atoll(["locate", "Rabbit Island, Southland"])
        .success()
        .stdout();
    assert!(out.contains("region:  Southland"), "{out}");
    let list = h
        .atoll(["locate", "rabbit", "--list", "--limit", "3"])
        .success()
        .stdout();
    assert_eq!(list.lines().count(), 3, "{list}");
}

#[test]
fn user_csv_and_geojson_via_gazetteer_flag() {
    let h = Harness::new();
    let csv = h.path("mine.csv");
    std::fs::write(
        &csv,
        "Name,Lat,Lon,Alt_Names,area_m2\n\"Motu Nui\",-27.2036,-109.4540,Motunui Rapa Nui|Motu-Nui,39000\n",
    )
    .unwrap();
    let out = h
        .atoll(["locate", "motu nui", "--gazetteer", "mine.csv"])
        .success()
        .stdout();
    assert!(out.starts_with("Motu Nui\n"), "{out}");
    assert!(out.contains("27.203600 S, 109.454000 W"), "{out}");
    assert!(out.contains("39,000 m²"), "{out}");
    assert!(out.contains("mine.csv"), "{out}");
    // Without the file it is not there.
    assert_eq!(h.atoll(["locate", "motunui rapa nui"]).code(), 1);

    std::fs::write(
        h.path("isles.geojson"),
        r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"name":"Square Isle"},
            "geometry":{"type":"Polygon","coordinates":[[[10,0],[10.01,0],[10.01,0.01],[10,0.01],[10,0]]]}}]}"#,
    )
    .unwrap();
    let doc = json_of(
        &h.atoll([
            "locate",
            "square isle",
            "--gazetteer",
            "isles.geojson",
            "--json",
        ])
        .success()
        .stdout(),
    );
    let area = doc["place"]["area_m2"].as_f64().unwrap();
    assert!((area - 1.2308e6).abs() < 5e3, "{area}");

    std::fs::write(h.path("bad.csv"), "name,lat\nX,1\n").unwrap();
    let run = h.atoll(["locate", "x", "--gazetteer", "bad.csv"]);
    assert_eq!(run.code(), 1);
    assert!(
        run.stderr()
            .contains("no lon or lng or long or longitude column"),
        "{}",
        run.stderr()
    );
}

#[test]
fn limit_zero_is_a_usage_error() {
    let h = Harness::new();
    assert_eq!(h.atoll(["locate", "liberty", "--limit", "0"]).code(), 2);
}

#[test]
fn paper_islands_and_world_islands_by_any_of_their_names() {
    let h = Harness::new();
    for (q, name, region) in [
        ("Ellis Island", "Ellis Island", "New York Harbor"),
        ("governors island", "Governors Island", "New York Harbor"),
        ("Roosevelt Island", "Roosevelt Island", "East River"),
        ("Rapa Nui", "Easter Island", "Chile"),
        ("Isla de Pascua", "Easter Island", "Chile"),
        ("Île de Pâques", "Easter Island", "Chile"),
        ("Robbeneiland", "Robben Island", "South Africa"),
        ("Gunkanjima", "Hashima Island", "Japan"),
        ("Wadjemup", "Rottnest Island", "Western Australia"),
    ] {
        let out = h.atoll(["locate", q]).success().stdout();
        assert!(out.starts_with(&format!("{name}\n")), "{q}: {out}");
        assert!(out.contains(region), "{q}: {out}");
        assert!(out.contains("GSHHG"), "{q}: {out}");
    }
}

#[test]
fn suggestions_rank_by_similarity_and_the_error_names_the_flags() {
    let h = Harness::new();
    let run = h.atoll(["locate", "Governor Island"]);
    assert_eq!(run.code(), 1);
    let err = run.stderr();
    assert!(
        err.contains("did you mean: Governors Island (New York Harbor"),
        "{err}"
    );
    assert!(
        err.contains("--gazetteer FILE") && err.contains("--lat/--lon"),
        "{err}"
    );
}

#[test]
fn coordinates_find_the_polygon_under_or_nearest_the_point() {
    let h = Harness::new();
    // On Ellis Island: its GSHHG polygon, named from the gazetteer.
    let out = h
        .atoll(["locate", "--lat", "40.6990", "--lon", "-74.0400"])
        .success()
        .stdout();
    assert!(out.starts_with("Ellis Island\n"), "{out}");
    assert!(
        out.contains("GSHHG polygon 51735 (Ellis Island)") && out.contains("the point lies on it"),
        "{out}"
    );
    // At sea in San Francisco Bay, inside North America's bounding box and 1.2 km off the
    // city's waterfront: Alcatraz, whose coastline is nearer, with the distance to it.
    let doc = json_of(
        &h.atoll(["locate", "--lat", "37.8200", "--lon", "-122.4225", "--json"])
            .success()
            .stdout(),
    );
    assert_eq!(doc["polygon"]["id"], 58000, "{doc}");
    assert_eq!(doc["polygon"]["holds_point"], false);
    let d = doc["polygon"]["distance_m"].as_f64().unwrap();
    assert!(d > 300.0 && d < 900.0, "{d}");
    assert_eq!(doc["place"]["name"], "Alcatraz Island");
    // An unnamed islet still gets its polygon.
    let doc = json_of(
        &h.atoll([
            "locate",
            "--lat",
            "-27.2008",
            "--lon",
            "-109.4584",
            "--json",
        ])
        .success()
        .stdout(),
    );
    assert_eq!(doc["named"], serde_json::Value::Null);
    assert!(doc["place"]["name"]
        .as_str()
        .unwrap()
        .starts_with("GSHHG polygon"));
    // Open ocean: a readable refusal.
    let run = h.atoll([
        "locate",
        "--lat",
        "-40",
        "--lon",
        "-120",
        "--max-distance",
        "1000",
    ]);
    assert_eq!(run.code(), 1);
    assert!(
        run.stderr().contains("no land within 1000 m") && run.stderr().contains("--max-distance"),
        "{}",
        run.stderr()
    );
    assert_eq!(h.atoll(["locate", "--lat", "10"]).code(), 2);
}

/// Lines in GeoNames' dump format (19 tab-separated columns; the geonameids are illustrative,
/// the coordinates approximate): three islands the embedded list lacks, and a town.
const GEONAMES_LINES: [&str; 4] = [
    "9000001\tDelos\tDelos\tDilos,Dhílos,Δήλος\t37.3960\t25.2686\tT\tISL\tGR\t\tESYE42\t\t\t\t14\t\t50\tEurope/Athens\t2022-01-01",
    "9000002\tKo Tao\tKo Tao\tKoh Tao,Ko Tao Island,เกาะเต่า\t10.0956\t99.8404\tT\tISL\tTH\t\t67\t\t\t\t2000\t\t50\tAsia/Bangkok\t2022-01-01",
    "9000003\tIsola di San Michele\tIsola di San Michele\tSan Michele\t45.4476\t12.3464\tT\tISL\tIT\t\t20\tVE\t\t\t0\t\t1\tEurope/Rome\t2022-01-01",
    "9000004\tMykonos Town\tMykonos Town\tChora\t37.4450\t25.3280\tP\tPPL\tGR\t\tESYE42\t\t\t\t4000\t\t20\tEurope/Athens\t2022-01-01",
];

#[test]
fn a_geonames_dump_adds_islands_the_embedded_list_lacks() {
    let h = Harness::new();
    let dump = h.path("GR.txt");
    std::fs::write(&dump, GEONAMES_LINES.join("\n") + "\n").unwrap();
    let gz = dump.to_str().unwrap();
    // Not in the embedded gazetteer...
    assert_eq!(h.atoll(["locate", "San Michele"]).code(), 1);
    // ...found by an alternate name, case and accents ignored.
    for (query, lat, lon) in [
        ("san michele", 45.4476, 12.3464),
        ("DHILOS", 37.3960, 25.2686),
        ("Koh Tao", 10.0956, 99.8404),
    ] {
        let run = h
            .atoll(["locate", query, "--gazetteer", gz, "--json"])
            .success();
        let doc = json_of(&run.stdout());
        assert_eq!(doc["status"], "found", "{query}: {doc}");
        let place = &doc["place"];
        assert!(
            (place["latitude_deg"].as_f64().unwrap() - lat).abs() < 1e-9,
            "{doc}"
        );
        assert!(
            (place["longitude_deg"].as_f64().unwrap() - lon).abs() < 1e-9,
            "{doc}"
        );
        assert!(
            place["source"]
                .as_str()
                .unwrap()
                .contains("GeoNames GR.txt"),
            "{doc}"
        );
    }
    // The town (feature class P) is not an island: "Mykonos Town" resolves to no place of its
    // own.
    let run = h.atoll(["locate", "Chora", "--gazetteer", gz, "--json"]);
    assert_eq!(run.code(), 1);
    assert!(!run.stdout().contains("Mykonos Town"), "{}", run.stdout());
    // A malformed line is refused with the file and its line number.
    let bad = h.path("bad.txt");
    let mut lines = GEONAMES_LINES.map(String::from).to_vec();
    lines.insert(2, "9000009\tBroken\tonly five\tcolumns\t1.0".to_string());
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let run = h.atoll([
        "locate",
        "San Michele",
        "--gazetteer",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(run.code(), 1);
    let err = run.stderr();
    assert!(
        err.contains("bad.txt line 3") && err.contains("5 tab-separated columns"),
        "{err}"
    );
}
