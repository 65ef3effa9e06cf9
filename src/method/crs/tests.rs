use super::*;

/// Reference values: pyproj 3.7.2 (PROJ 9), `Transformer.from_crs("EPSG:4326", "EPSG:N",
/// always_xy=True)`, printed to 6 decimals. (lon, lat, x, y).
const NY_2263: [(f64, f64, f64, f64); 3] = [
    (-74.0445, 40.6892, 971_909.004_806, 190_373.715_116), // Liberty Island
    (-73.9857, 40.7484, 988_212.237_183, 211_939.278_568), // Empire State Building
    (-72.5, 41.0, 1_398_279.346_507, 307_151.833_017),     // eastern Long Island
];
const NZ_2193: [(f64, f64, f64, f64); 3] = [
    (174.8676, -41.2583, 1_756_456.900_611, 5_430_886.669_093), // Matiu/Somes Island
    (172.6362, -43.5321, 1_570_604.409_170, 5_180_029.367_580), // Christchurch
    (178.0, -38.0, 2_039_122.413_764, 5_782_371.756_795),       // East Cape
];

fn check(crs: Crs, table: &[(f64, f64, f64, f64)], unit_m: f64) {
    for &(lon, lat, x, y) in table {
        let (fx, fy) = crs.from_lonlat(lon, lat);
        assert!(((fx - x) * unit_m).abs() < 1e-3, "{crs:?} x {fx} vs {x}");
        assert!(((fy - y) * unit_m).abs() < 1e-3, "{crs:?} y {fy} vs {y}");
        let (blon, blat) = crs.to_lonlat(x, y);
        // 1e-8° ≈ 1 mm.
        assert!(
            (blon - lon).abs() < 1e-8 && (blat - lat).abs() < 1e-8,
            "{crs:?} {blon} {blat}"
        );
        let (rlon, rlat) = crs.to_lonlat(fx, fy);
        assert!((rlon - lon).abs() < 1e-11 && (rlat - lat).abs() < 1e-11);
    }
}

#[test]
fn ny_long_island_matches_proj_to_a_millimetre() {
    check(Crs::NyLongIsland2263, &NY_2263, US_SURVEY_FOOT_M);
}

#[test]
fn nztm_matches_proj_to_a_millimetre() {
    check(Crs::Nztm2193, &NZ_2193, 1.0);
}

#[test]
fn utm_matches_proj() {
    let crs = Crs::from_epsg(32618).unwrap();
    check(
        crs,
        &[(-74.0445, 40.6892, 580_735.870_703, 4_504_695.165_219)],
        1.0,
    );
}

#[test]
fn recognises_prj_files() {
    let nztm = r#"PROJCS["NZGD_2000_New_Zealand_Transverse_Mercator",GEOGCS["GCS_NZGD_2000",DATUM["D_NZGD_2000",SPHEROID["GRS_1980",6378137.0,298.257222101]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],PARAMETER["False_Easting",1600000.0],PARAMETER["False_Northing",10000000.0],PARAMETER["Central_Meridian",173.0],PARAMETER["Scale_Factor",0.9996],PARAMETER["Latitude_Of_Origin",0.0],UNIT["Meter",1.0]]"#;
    assert_eq!(Crs::from_prj_wkt(nztm), Ok(Crs::Nztm2193));
    let ny = r#"PROJCS["NAD_1983_StatePlane_New_York_Long_Island_FIPS_3104_Feet",GEOGCS["GCS_North_American_1983",DATUM["D_North_American_1983",SPHEROID["GRS_1980",6378137.0,298.257222101]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic"],PARAMETER["False_Easting",984250.0],PARAMETER["False_Northing",0.0],PARAMETER["Central_Meridian",-74.0],PARAMETER["Standard_Parallel_1",40.66666666666666],PARAMETER["Standard_Parallel_2",41.03333333333333],PARAMETER["Latitude_Of_Origin",40.16666666666666],UNIT["Foot_US",0.3048006096012192]]"#;
    assert_eq!(Crs::from_prj_wkt(ny), Ok(Crs::NyLongIsland2263));
    // Not EPSG:2263 (feet false easting read as metres): refused without PROJ, PROJ's own with it.
    let metres = ny
        .replace("_Feet", "")
        .replace("Foot_US\",0.3048006096012192", "Meter\",1.0");
    assert_ne!(Crs::from_prj_wkt(&metres).ok(), Some(Crs::NyLongIsland2263));
    let geo = r#"GEOGCS["GCS_WGS_1984",DATUM["D_WGS_1984",SPHEROID["WGS_1984",6378137.0,298.257223563]],PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]]"#;
    assert_eq!(Crs::from_prj_wkt(geo), Ok(Crs::Wgs84LonLat));
    let utm = UtmZone {
        number: 60,
        north: false,
    };
    assert_eq!(Crs::from_prj_wkt(&utm.wkt()), Ok(Crs::Utm(utm)));
    #[cfg(not(feature = "proj"))]
    {
        let merc = r#"PROJCS["WGS_1984_Web_Mercator_Auxiliary_Sphere",GEOGCS["GCS_WGS_1984"]]"#;
        let e = Crs::from_prj_wkt(merc).unwrap_err().to_string();
        assert!(e.contains("WGS_1984_Web_Mercator_Auxiliary_Sphere"), "{e}");
    }
}

#[test]
fn parses_codes() {
    assert_eq!(
        Crs::parse_code("EPSG:32760").map(|c| c.epsg()),
        Ok(Some(32760))
    );
    assert_eq!(Crs::parse_code("4326"), Ok(Crs::Wgs84LonLat));
    assert!(matches!(
        Crs::parse_code("EPSG:x"),
        Err(CrsError::BadCode(_))
    ));
}

#[cfg(not(feature = "proj"))]
#[test]
fn without_proj_other_crss_are_refused_naming_the_feature() {
    let e = Crs::parse_code("EPSG:3857").unwrap_err();
    assert_eq!(e, CrsError::UnsupportedEpsg(3857));
    assert!(e.to_string().contains("--features proj"), "{e}");
    let merc = r#"PROJCS["WGS_1984_Web_Mercator_Auxiliary_Sphere",GEOGCS["GCS_WGS_1984"]]"#;
    let e = Crs::from_prj_wkt(merc).unwrap_err().to_string();
    assert!(e.contains("`proj` feature") && e.contains("cmake"), "{e}");
}

#[test]
fn products_take_only_projected_metres_with_a_code() {
    assert_eq!(
        Crs::parse_code("EPSG:32618").and_then(Crs::for_products),
        Ok(Crs::Utm(UtmZone {
            number: 18,
            north: true
        }))
    );
    let geo = Crs::Wgs84LonLat.for_products().unwrap_err().to_string();
    assert!(geo.contains("geographic"), "{geo}");
    let feet = Crs::NyLongIsland2263
        .for_products()
        .unwrap_err()
        .to_string();
    assert!(
        feet.contains("0.3048006") && feet.contains("not metres"),
        "{feet}"
    );
}

#[test]
fn builtin_wkt_names_its_code() {
    for code in [4326, 2193, 2263, 32618, 32760] {
        let crs = Crs::from_epsg(code).unwrap();
        let wkt = crs.wkt();
        assert!(
            wkt.ends_with(&format!("AUTHORITY[\"EPSG\",\"{code}\"]]")),
            "{wkt}"
        );
        assert_eq!(Crs::from_prj_wkt(&wkt), Ok(crs));
    }
}
