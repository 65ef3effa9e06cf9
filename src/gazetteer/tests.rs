//! Tests of the gazetteer against the embedded data and small user files.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn embedded() -> Gazetteer {
    Gazetteer::embedded()
}

#[test]
fn embedded_data_parses_whole_and_is_consistent() {
    let g = embedded();
    assert_eq!(
        g.len(),
        1050,
        "970 LINZ places + 1 curated + 79 world islands"
    );
    for p in g.places() {
        let [w, s, e, n] = p.bbox_deg;
        assert!(
            s <= p.latitude_deg && p.latitude_deg <= n,
            "{}",
            p.describe()
        );
        assert!(
            w <= p.longitude_deg && p.longitude_deg <= e,
            "{}",
            p.describe()
        );
        // Only the curated world islands without a GSHHG polygon of their size lack an area.
        let curated_box = p.source.contains("no GSHHG polygon");
        assert!(
            curated_box || p.area_m2.is_some_and(|a| a > 0.0),
            "{}",
            p.name
        );
        assert!(!p.source.is_empty() && p.region.is_some(), "{}", p.name);
        // Madagascar, the largest, is 1,699 km corner to corner.
        assert!(
            p.extent_m() > 0.0 && p.extent_m() < 2_000_000.0,
            "{} {}",
            p.name,
            p.extent_m()
        );
    }
}

#[test]
fn liberty_island_is_the_nybb_outline() {
    let g = embedded();
    for q in [
        "liberty island",
        "LIBERTY",
        "Liberty Island, New York",
        "statue of liberty",
        "  liberty   ISLAND ",
    ] {
        let p = g.locate(q).unwrap_or_else(|e| panic!("{q}: {e}"));
        assert_eq!(p.name, "Liberty Island", "{q}");
    }
    let p = g.locate("liberty island").unwrap();
    assert!((p.area_m2.unwrap() - 59_471.0).abs() < 1.0);
    assert!((p.latitude_deg - 40.6899).abs() < 1e-3 && (p.longitude_deg + 74.0453).abs() < 1e-3);
    // About 230 m × 145 m of bbox: a diagonal near 270 m... of the box 0.00518° × 0.00261°.
    let extent = p.extent_m();
    assert!((extent - 502.0).abs() < 30.0, "{extent}");
}

#[test]
fn matiu_somes_is_found_by_every_name() {
    let g = embedded();
    for q in [
        "Matiu / Somes Island",
        "matiu/somes",
        "Matiu",
        "Somes Island",
        "somes",
        "SOMES ISLAND",
        "somes matiu",
    ] {
        let p = g.locate(q).unwrap_or_else(|e| panic!("{q}: {e}"));
        assert_eq!(p.name, "Matiu / Somes Island", "{q}");
    }
    let p = g.locate("matiu").unwrap();
    assert_eq!(p.region.as_deref(), Some("Wellington"));
    assert!((p.extent_m() - 1_100.0).abs() < 150.0, "{}", p.extent_m());
}

#[test]
fn macrons_fold_both_ways() {
    let g = embedded();
    assert_eq!(g.locate("Omaui Island").unwrap().name, "Ōmāui Island");
    assert_eq!(g.locate("ōmāui island").unwrap().name, "Ōmāui Island");
    assert_eq!(g.locate("Makaro").unwrap().name, "Mākaro/Ward Island");
    assert_eq!(g.locate("ward island").unwrap().name, "Mākaro/Ward Island");
    let c = g.search("Motiti Island", 1);
    assert_eq!(c[0].kind, MatchKind::Exact);
    assert_eq!(c[0].place.name, "Mōtītī Island");
}

#[test]
fn same_named_islands_are_ambiguous_with_telling_descriptions() {
    let g = embedded();
    let Err(LocateError::Ambiguous { candidates, .. }) = g.locate("rabbit island") else {
        panic!("Rabbit Island must be ambiguous");
    };
    assert!(candidates.len() >= 7, "{candidates:?}");
    let mut unique = candidates.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(
        unique.len(),
        candidates.len(),
        "descriptions tell them apart"
    );
    assert!(
        candidates.iter().any(|c| c.contains("Chatham Islands")),
        "{candidates:?}"
    );
    let message = g.locate("Rabbit Island").unwrap_err().to_string();
    assert!(
        message.contains("ambiguous") && message.contains("region"),
        "{message}"
    );
    // The region after a comma picks one.
    let p = g.locate("Rabbit Island, Chatham").unwrap();
    assert!(p.longitude_deg < -176.0);
    // A dual name that contains "Rabbit Island" is found by its other half.
    assert_eq!(
        g.locate("Moturoa/Rabbit Island").unwrap().region.as_deref(),
        Some("Tasman")
    );
}

#[test]
fn a_far_larger_exact_match_wins() {
    let g = embedded();
    let p = g.locate("Stewart Island").unwrap();
    assert_eq!(p.name, "Stewart Island/Rakiura");
    assert_eq!(g.locate("rakiura").unwrap().name, "Stewart Island/Rakiura");
    assert_eq!(
        g.locate("North Island").unwrap().name,
        "North Island or Te Ika-a-Māui"
    );
    assert_eq!(
        g.locate("te waipounamu").unwrap().name,
        "South Island or Te Waipounamu"
    );
    // Without the area rule the two are ambiguous.
    let strict = embedded().with_config(LocateConfig {
        dominance_area_ratio: f64::INFINITY,
        ..LocateConfig::default()
    });
    assert!(matches!(
        strict.locate("Stewart Island"),
        Err(LocateError::Ambiguous { .. })
    ));
}

#[test]
fn misspellings_give_suggestions() {
    let g = embedded();
    let err = g.locate("Libety Island").unwrap_err();
    let LocateError::NotFound { suggestions, .. } = &err else {
        panic!("{err:?}");
    };
    assert!(
        suggestions[0].starts_with("Liberty Island (New York"),
        "{suggestions:?}"
    );
    let message = err.to_string();
    assert!(
        message.contains("did you mean: Liberty Island")
            && message.contains("gazetteer file")
            && !message.contains("--"),
        "{message}"
    );
    let LocateError::NotFound { suggestions, .. } = g.locate("Matui Somes").unwrap_err() else {
        panic!("a misspelling is not found");
    };
    assert!(
        suggestions
            .iter()
            .take(3)
            .any(|s| s.starts_with("Matiu / Somes")),
        "{suggestions:?}"
    );
    let LocateError::NotFound { suggestions, .. } = g.locate("zzqqxxjj").unwrap_err() else {
        panic!("nonsense is not found");
    };
    assert!(suggestions.is_empty(), "{suggestions:?}");
    assert!(matches!(g.locate(" / "), Err(LocateError::NotFound { .. })));
}

#[test]
fn ranking_is_by_kind_then_score_one_candidate_per_place() {
    let g = embedded();
    for q in [
        "rabbit",
        "moturoa island",
        "motu",
        "green",
        "island",
        "libety",
        "somes",
    ] {
        let c = g.search(q, 50);
        for w in c.windows(2) {
            assert!(w[0].score >= w[1].score, "{q}");
            assert!(w[0].kind <= w[1].kind, "{q}: kinds rank with scores");
        }
        let mut names: Vec<*const Place> = c.iter().map(|c| c.place as *const Place).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), c.len(), "{q}: one candidate per place");
        assert!(c.len() <= 50);
    }
    let c = g.search("Moturoa Island", 10);
    assert!(c
        .iter()
        .take(4)
        .all(|c| c.kind == MatchKind::Exact && c.matched == "Moturoa Island"));
    assert!(g.search("xyz", 0).is_empty());
}

#[test]
fn oracle_search_matches_a_brute_force_scan() {
    // Every place whose folded names contain an exact match of the query is an Exact candidate.
    let g = embedded();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..40 {
        let p = &g.places()[rng.gen_range(0..g.len())];
        let q = fold_name(&p.name);
        let expected: Vec<&Place> = g
            .places()
            .iter()
            .filter(|o| o.names().any(|n| fold_name(n) == q))
            .collect();
        let got: Vec<&Place> = g
            .search(&p.name, usize::MAX)
            .into_iter()
            .filter(|c| c.kind == MatchKind::Exact)
            .map(|c| c.place)
            .collect();
        assert_eq!(got.len(), expected.len(), "{}", p.name);
        assert!(
            expected
                .iter()
                .all(|e| got.iter().any(|g| std::ptr::eq(*g, *e))),
            "{}",
            p.name
        );
    }
}

#[test]
fn one_typo_still_ranks_the_place_near_the_top() {
    let g = embedded();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut hits = 0;
    let trials = 60;
    for _ in 0..trials {
        let p = &g.places()[rng.gen_range(0..g.len())];
        let mut chars: Vec<char> = fold_name(&p.name).chars().collect();
        if chars.len() < 6 {
            hits += 1;
            continue;
        }
        let i = rng.gen_range(1..chars.len());
        chars[i] = if chars[i] == 'q' { 'x' } else { 'q' };
        let q: String = chars.into_iter().collect();
        let c = g.search(&q, 10);
        if c.iter()
            .any(|c| fold_name(&c.place.name) == fold_name(&p.name))
        {
            hits += 1;
        }
    }
    assert!(hits >= trials * 9 / 10, "{hits}/{trials}");
}

#[test]
fn random_queries_never_panic() {
    let g = embedded();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let alphabet: Vec<char> = "aāeōu /-,()'Ø漢 \u{0304}".chars().collect();
    for _ in 0..200 {
        let len = rng.gen_range(0..12);
        let q: String = (0..len)
            .map(|_| alphabet[rng.gen_range(0..alphabet.len())])
            .collect();
        let _ = g.search(&q, 5);
        let _ = g.locate(&q);
    }
}

#[test]
fn user_csv_and_geojson_are_searchable() {
    let mut g = embedded();
    let csv = "NAME,LAT,LON,alt_names,area_m2\nTe Motu Test,-41.3,174.8,Testisle|Ōtest,1200\n";
    assert_eq!(g.add_csv(csv.as_bytes(), "my file").unwrap(), 1);
    let p = g.locate("otest").unwrap();
    assert_eq!(
        (p.name.as_str(), p.source.as_str(), p.area_m2),
        ("Te Motu Test", "my file", Some(1200.0))
    );
    // A point with an area: the extent is the equal-area circle's diameter.
    assert!((p.extent_m() - 2.0 * (1200.0 / std::f64::consts::PI).sqrt()).abs() < 1e-9);

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.geojson");
    std::fs::write(
        &path,
        r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"name":"Île Carrée"},
           "geometry":{"type":"Polygon","coordinates":[[[2,48],[2.01,48],[2.01,48.01],[2,48.01],[2,48]]]}}]}"#,
    )
    .unwrap();
    let g = Gazetteer::with_user_file(&path).unwrap();
    assert_eq!(g.len(), Gazetteer::embedded().len() + 1);
    let p = g.locate("ile carree").unwrap();
    assert!(p.area_m2.unwrap() > 800_000.0 && p.area_m2.unwrap() < 850_000.0);
    let csv_path = dir.path().join("list.txt");
    std::fs::write(&csv_path, "name,lat,lon\nCsvland,10,20\n").unwrap();
    let mut g = Gazetteer::new();
    assert_eq!(g.add_user_file(&csv_path).unwrap(), 1);
    assert!(g.places()[0].source.contains("list.txt"));
    let missing = Gazetteer::with_user_file(dir.path().join("nope.csv")).unwrap_err();
    assert!(matches!(missing, GazetteerError::Io { .. }), "{missing}");
}

/// Every curated world island resolves by its name and by each alternative name, and lies within
/// 2 km (or half its extent) of its reference centre in `data/gazetteer/world_facts.csv`.
#[test]
fn world_islands_resolve_by_every_name_near_their_reference_centre() {
    let g = embedded();
    let facts = include_str!("../../data/gazetteer/world_facts.csv");
    let mut reader = csv::Reader::from_reader(facts.as_bytes());
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (name_i, alt_i, region_i) = (col("name"), col("alt_names"), col("region"));
    let (lat_i, lon_i) = (col("ref_lat"), col("ref_lon"));
    let mut n = 0;
    for row in reader.records() {
        let row = row.unwrap();
        let name = &row[name_i];
        let (lat, lon): (f64, f64) = (row[lat_i].parse().unwrap(), row[lon_i].parse().unwrap());
        let names = std::iter::once(name).chain(row[alt_i].split('|').filter(|a| !a.is_empty()));
        for q in names {
            // Where a name is also a New Zealand island's, the region picks the world one.
            let place = g
                .locate(q)
                .or_else(|_| g.locate(&format!("{q}, {}", &row[region_i])))
                .unwrap_or_else(|e| panic!("{q}: {e}"));
            assert_eq!(place.name, name, "{q}");
            let d = haversine(lat, lon, place.latitude_deg, place.longitude_deg);
            let tolerance_m = (place.extent_m() / 2.0).max(2_000.0);
            assert!(
                d <= tolerance_m,
                "{name}: {d:.0} m from its reference centre"
            );
        }
        n += 1;
    }
    assert!(n >= 60, "{n}");
}

#[test]
fn paper_islands_and_famous_alternative_names() {
    let g = embedded();
    for (q, name) in [
        ("Ellis Island", "Ellis Island"),
        ("Governors Island", "Governors Island"),
        ("Roosevelt Island", "Roosevelt Island"),
        ("Rapa Nui", "Easter Island"),
        ("Isla de Pascua", "Easter Island"),
        ("ile de paques", "Easter Island"),
        ("Osterinsel", "Easter Island"),
        ("宮島", "Itsukushima"),
        ("Fraser Island", "K'gari"),
        ("Majorca", "Mallorca"),
    ] {
        assert_eq!(g.locate(q).map(|p| p.name.as_str()), Ok(name), "{q}");
    }
}

fn haversine(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let (p1, p2) = (lat1.to_radians(), lat2.to_radians());
    let dl = (lon2 - lon1).to_radians();
    let h = ((p2 - p1) / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * 6_371_008.8 * h.sqrt().asin()
}

#[test]
fn suggestions_rank_by_similarity_then_size_within_the_margin() {
    let mut g = Gazetteer::new();
    let csv = "name,lat,lon,area_m2\n\
               Rabbit Island,-41,173,1000\n\
               Rabbit Island,-36,174,250000\n\
               Rabbit Island,-46,168,40\n\
               Rabbitt Islet Group,-37,175,9000000\n\
               Robin Rock,-38,176,5000000\n";
    g.add_csv(csv.as_bytes(), "test").unwrap();
    let LocateError::NotFound { suggestions, .. } = g.locate("Rabit Island").unwrap_err() else {
        panic!("a misspelling is not found");
    };
    // The three equally similar names, largest first; the far-off name is left out.
    let lats: Vec<&str> = suggestions
        .iter()
        .map(|s| s.split('(').nth(1).unwrap_or(""))
        .collect();
    assert!(
        lats.len() >= 3
            && lats[0].starts_with("36.0000 S")
            && lats[1].starts_with("41.0000 S")
            && lats[2].starts_with("46.0000 S"),
        "{suggestions:?}"
    );
    assert!(
        !suggestions.iter().any(|s| s.starts_with("Robin Rock")),
        "{suggestions:?}"
    );
    let message = g.locate("Qqqqqqqq").unwrap_err().to_string();
    assert!(
        message.contains("nothing similar either: add the island"),
        "{message}"
    );
}

/// The famous islands added for issue 29 locate by name, near their well-known centres and with
/// about their well-known land areas (public figures, rounded); Poveglia's GSHHG polygon is a
/// fragment of the island (0.5 of its 7 ha), so only its position is checked.
#[test]
fn issue_29_islands_locate_near_their_public_centres() {
    let g = embedded();
    // (query, name, latitude, longitude, land area km² or none)
    for (q, name, lat, lon, area_km2) in [
        ("Mykonos", "Mykonos", 37.45, 25.37, Some(85.5)),
        ("Staten Island", "Staten Island", 40.58, -74.15, Some(152.0)),
        ("Koh Samui", "Koh Samui", 9.50, 100.00, Some(228.7)),
        ("Ko Samui", "Koh Samui", 9.50, 100.00, Some(228.7)),
        ("Boracay", "Boracay", 11.97, 121.92, Some(10.3)),
        ("Lantau Island", "Lantau Island", 22.26, 113.94, Some(147.2)),
        ("Lantau", "Lantau Island", 22.26, 113.94, Some(147.2)),
        ("Tresco", "Tresco", 49.95, -6.33, Some(3.0)),
        (
            "Ilha de Moçambique",
            "Ilha de Moçambique",
            -15.03,
            40.73,
            None,
        ),
        (
            "Mozambique Island",
            "Ilha de Moçambique",
            -15.03,
            40.73,
            None,
        ),
        ("Poveglia", "Poveglia", 45.38, 12.33, None),
    ] {
        let p = g.locate(q).unwrap_or_else(|e| panic!("{q}: {e}"));
        assert_eq!(p.name, name, "{q}");
        let d = haversine(lat, lon, p.latitude_deg, p.longitude_deg);
        assert!(d < 2_500.0, "{q}: {d:.0} m from {lat}, {lon}");
        if let Some(a) = area_km2 {
            let got = p.area_m2.expect("a GSHHG area") / 1e6;
            assert!(
                got > a / 1.5 && got < a * 1.5,
                "{q}: {got:.1} km², not about {a}"
            );
        }
    }
}
