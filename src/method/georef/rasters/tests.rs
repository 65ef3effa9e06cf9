use super::*;
use crate::method::geodesy::Geodetic;
use crate::method::utm::{from_utm, to_utm, UtmZone};
use geo::{Area, Coord, LineString, Polygon};
use rand::{Rng, SeedableRng};

/// The UTM zone of products built without a configured CRS.
fn zone(p: &Rasters) -> UtmZone {
    match p.crs {
        Crs::Utm(z) => z,
        ref other => panic!("not UTM: {other:?}"),
    }
}

fn frame() -> LocalFrame {
    // Liberty Island (WGS 84), UTM zone 18N.
    LocalFrame::new(Geodetic {
        latitude_deg: 40.6892,
        longitude_deg: -74.0445,
        height_m: 0.0,
    })
}

fn ring(pts: &[(f64, f64)]) -> LineString<f64> {
    let mut v: Vec<Coord<f64>> = pts.iter().map(|&(x, y)| Coord { x, y }).collect();
    v.push(v[0]);
    LineString(v)
}

/// A 200 m square island (ENU) with a 40 m square lagoon.
fn coast() -> MultiPolygon<f64> {
    let outer = ring(&[
        (-100.0, -100.0),
        (100.0, -100.0),
        (100.0, 100.0),
        (-100.0, 100.0),
    ]);
    let lagoon = ring(&[
        (-60.0, -60.0),
        (-60.0, -20.0),
        (-20.0, -20.0),
        (-20.0, -60.0),
    ]);
    MultiPolygon(vec![Polygon::new(outer, vec![lagoon])])
}

fn slope(x: f64, y: f64) -> f64 {
    2.0 + 0.05 * x + 0.02 * y
}

/// Random points on the slope inside the island (not in the lagoon, not in a 12 m hole at (40, 30)).
fn points(n: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<[u8; 3]>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut pts = Vec::with_capacity(n);
    let mut cols = Vec::with_capacity(n);
    while pts.len() < n {
        let x: f64 = rng.gen_range(-100.0..100.0);
        let y: f64 = rng.gen_range(-100.0..100.0);
        let in_lagoon = (-60.0..-20.0).contains(&x) && (-60.0..-20.0).contains(&y);
        let in_hole = (x - 40.0).hypot(y - 30.0) < 12.0;
        if in_lagoon || in_hole {
            continue;
        }
        pts.push([x as f32, y as f32, slope(x, y) as f32]);
        let r = (128.0 + x) as u8;
        cols.push([r, 100, 50]);
    }
    (pts, cols)
}

/// UTM (easting, northing) of an ENU position at height 0, metres.
fn utm_of_enu(frame: &LocalFrame, zone: UtmZone, x: f64, y: f64) -> [f64; 2] {
    let g = frame.enu_to_geodetic(&Vector3::new(x, y, 0.0));
    let (e, n) = to_utm(g.latitude_deg, g.longitude_deg, zone);
    [e, n]
}

/// ENU of a UTM position (metres) in `frame`.
fn utm_to_enu(frame: &LocalFrame, zone: UtmZone, e: f64, n: f64) -> Vector3<f64> {
    let (lat, lon) = from_utm(e, n, zone);
    frame.geodetic_to_enu(&Geodetic {
        latitude_deg: lat,
        longitude_deg: lon,
        height_m: 0.0,
    })
}

#[test]
fn slope_island_heights_gaps_nodata_and_footprint() {
    let f = frame();
    let (pts, cols) = points(200_000, 1);
    let cfg = RastersConfig::default();
    let p = build_rasters(&pts, Some(&cols), &f, &coast(), 0.5, &cfg).unwrap();
    assert_eq!(p.crs.epsg(), Some(32618));
    let g = p.grid;
    // Aligned to whole metres, covering the coastline plus a cell.
    assert_eq!(g.origin_x_m, g.origin_x_m.round());
    assert_eq!(g.origin_y_m, g.origin_y_m.round());
    let coast_xy: MultiPolygon<f64> = coast().map_coords(|c| {
        let q = utm_of_enu(&f, zone(&p), c.x, c.y);
        Coord { x: q[0], y: q[1] }
    });
    let bb = coast_xy.bounding_rect().unwrap();
    assert!(g.origin_x_m <= bb.min().x - 1.0 && g.origin_y_m <= bb.min().y - 1.0);
    assert!(g.origin_x_m + g.cols as f64 > bb.max().x + 1.0);
    assert!(g.origin_y_m + g.rows as f64 > bb.max().y + 1.0);
    assert!(g.origin_x_m > bb.min().x - 2.0);

    // Footprint area = UTM polygon area within one cell row of its perimeter.
    let cells = p.footprint.data.iter().filter(|v| **v == 1).count() as f64;
    let area_utm = coast_xy.unsigned_area();
    assert!(
        (cells - area_utm).abs() < 0.5 * 960.0,
        "{cells} vs {area_utm}"
    );
    // UTM area is the ENU area times k² (k = 0.99968 here).
    assert!((area_utm / (40_000.0 - 1_600.0) - 0.99968f64.powi(2)).abs() < 1e-4);

    let mut checked = (0, 0, 0);
    for row in 0..g.rows {
        for col in 0..g.cols {
            let i = g.index(col, row);
            let c = g.cell_centre(col, row);
            let q = utm_to_enu(&f, zone(&p), c[0], c[1]);
            let h = p.height_m.data[i];
            if p.footprint.data[i] == 0 {
                assert!(h.is_nan(), "{col} {row}");
                assert_eq!(p.ortho_rgb.as_ref().unwrap().data[i], [0, 0, 0]);
                checked.0 += 1;
                continue;
            }
            // Height above the 0.5 m datum; curvature adds < 2 mm at 140 m. Every point of a
            // 1 m cell is within |grad| × half-diagonal = 0.054 × 0.71 = 0.038 m of the centre
            // value, so its median is too, and Sibson fills are convex combinations of such
            // medians on a plane. Edge cells without points (the UTM grid is turned 0.6° from
            // ENU) take the nearest occupied cell's value: off by up to one more cell of slope.
            let want = slope(q.x, q.y) - 0.5;
            let lagoon_d = (q.x + 40.0).abs().max((q.y + 40.0).abs()) - 20.0;
            let edge = q.x.abs().max(q.y.abs()) > 98.5
                || lagoon_d.abs() < 1.5
                || ((q.x - 40.0).hypot(q.y - 30.0) - 12.0).abs() < 1.5;
            let tol = if edge { 0.1 } else { 0.04 };
            assert!(
                (f64::from(h) - want).abs() < tol,
                "{col} {row}: {h} vs {want}"
            );
            let red = f64::from(p.ortho_rgb.as_ref().unwrap().data[i][0]);
            assert!((red - (128.0 + q.x)).abs() < 2.0, "{red} at x {}", q.x);
            if (q.x - 40.0).hypot(q.y - 30.0) < 10.0 {
                checked.1 += 1;
            } else {
                checked.2 += 1;
            }
        }
    }
    // The 12 m hole (~450 cells of 1 m²) is filled; check those within 10 m (~314).
    assert!(checked.1 > 250, "{checked:?}");
    assert!(
        p.filled_cells >= checked.1,
        "{} {checked:?}",
        p.filled_cells
    );
    assert_eq!(p.occupied_cells + p.filled_cells, cells as usize);
    assert_eq!(p.points_xy.len(), pts.len());
}

#[test]
fn without_filling_gaps_stay_nodata_and_no_colours_no_ortho() {
    let f = frame();
    let (pts, _) = points(50_000, 2);
    let cfg = RastersConfig {
        cell_size_m: 2.0,
        fill_gaps: false,
        ..Default::default()
    };
    let p = build_rasters(&pts, None, &f, &coast(), 0.0, &cfg).unwrap();
    assert!(p.ortho_rgb.is_none());
    assert_eq!(p.filled_cells, 0);
    let g = p.grid;
    assert_eq!(g.origin_x_m % 2.0, 0.0);
    // Centre of the hole: no points, no fill.
    let hole = utm_of_enu(&f, zone(&p), 40.0, 30.0);
    let (c, r) = g.cell_of(hole[0], hole[1]).unwrap();
    assert_eq!(p.footprint.data[g.index(c, r)], 1);
    assert!(p.height_m.data[g.index(c, r)].is_nan());
}

#[test]
fn bad_input_is_an_error() {
    let f = frame();
    let (pts, cols) = points(100, 3);
    let cfg = RastersConfig::default();
    let run = |pts: &[[f32; 3]],
               cols: Option<&[[u8; 3]]>,
               coast: &MultiPolygon<f64>,
               d: f64,
               cfg: &RastersConfig| { build_rasters(pts, cols, &f, coast, d, cfg) };
    assert!(matches!(
        run(&pts, Some(&cols[..5]), &coast(), 0.0, &cfg),
        Err(RastersError::ColorCount { .. })
    ));
    assert!(matches!(
        run(&pts, None, &coast(), f64::NAN, &cfg),
        Err(RastersError::BadDatum(_))
    ));
    assert!(matches!(
        run(&pts, None, &MultiPolygon(vec![]), 0.0, &cfg),
        Err(RastersError::BadCoastline)
    ));
    let bad_cell = RastersConfig {
        cell_size_m: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        run(&pts, None, &coast(), 0.0, &bad_cell),
        Err(RastersError::BadCellSize(_))
    ));
    let tiny = RastersConfig {
        max_cells: 1000,
        ..Default::default()
    };
    assert!(matches!(
        run(&pts, None, &coast(), 0.0, &tiny),
        Err(RastersError::GridTooLarge { .. })
    ));
    let far: Vec<[f32; 3]> = vec![[5000.0, 5000.0, 1.0], [f32::NAN, 0.0, 0.0]];
    assert!(matches!(
        run(&far, None, &coast(), 0.0, &cfg),
        Err(RastersError::NoPointsInside)
    ));
}

/// Performance on 1 million points (run with `--ignored --nocapture`; no timing assertion).
#[test]
#[ignore]
fn performance_one_million_points() {
    let f = frame();
    let (pts, cols) = points(1_000_000, 4);
    let t = std::time::Instant::now();
    let p = build_rasters(
        &pts,
        Some(&cols),
        &f,
        &coast(),
        0.0,
        &RastersConfig::default(),
    )
    .unwrap();
    let dt = t.elapsed();
    let t2 = std::time::Instant::now();
    let cfg = RastersConfig {
        cell_size_m: 0.25,
        ..Default::default()
    };
    let q = build_rasters(&pts, Some(&cols), &f, &coast(), 0.0, &cfg).unwrap();
    eprintln!(
        "build_rasters, 1e6 points: 1 m cells {} × {} ({} filled) {:.3} s; 0.25 m cells {} × {} ({} filled) {:.3} s",
        p.grid.cols,
        p.grid.rows,
        p.filled_cells,
        dt.as_secs_f64(),
        q.grid.cols,
        q.grid.rows,
        q.filled_cells,
        t2.elapsed().as_secs_f64()
    );
    assert!(p.occupied_cells > 30_000);
}

/// Writes the products of the slope island to `$ATOLL_PRODUCTS_DIR` for checks with GDAL/PDAL
/// (`gdalinfo -json`, `pdal info`): run with `--ignored`.
#[test]
#[ignore]
fn write_sample_products_for_gdal() {
    use crate::io::geotiff::{encode_geotiff, GeoRaster};
    use crate::io::las::{encode_las, LasCloud, LasCompression, LasMeta};
    let Ok(dir) = std::env::var("ATOLL_PRODUCTS_DIR") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let f = frame();
    let (pts, cols) = points(20_000, 5);
    let p = build_rasters(
        &pts,
        Some(&cols),
        &f,
        &coast(),
        0.5,
        &RastersConfig::default(),
    )
    .unwrap();
    let epsg = p.crs.epsg().unwrap();
    let write = |name: &str, bytes: Vec<u8>| std::fs::write(dir.join(name), bytes).unwrap();
    write(
        "heightmap.tif",
        encode_geotiff(&GeoRaster::heights(&p.height_m, epsg)).unwrap(),
    );
    write(
        "footprint.tif",
        encode_geotiff(&GeoRaster::mask(&p.footprint, epsg)).unwrap(),
    );
    let ortho = p.ortho_rgb.as_ref().unwrap();
    write(
        "orthophoto.tif",
        encode_geotiff(&GeoRaster::rgb(ortho, epsg)).unwrap(),
    );
    write(
        "heightmap.png",
        crate::io::preview::heightmap_png(
            &p.height_m,
            crate::method::raster::display_range(&p.height_m.data).unwrap_or([0.0, 1.0]),
        )
        .unwrap(),
    );
    write(
        "island.laz",
        encode_las(
            &LasCloud {
                colors: Some(&cols),
                ..LasCloud::new(&p.points_xy)
            },
            &LasMeta::new(epsg),
            LasCompression::Laz,
        )
        .unwrap(),
    );
    eprintln!("grid {:?}", p.grid);
}

#[test]
fn a_configured_crs_holds_grid_coastline_and_points() {
    // Matiu/Somes Island in NZTM (EPSG:2193) instead of its UTM zone 60S.
    let f = LocalFrame::new(Geodetic {
        latitude_deg: -41.2583,
        longitude_deg: 174.8676,
        height_m: 0.0,
    });
    let (pts, _) = points(20_000, 3);
    let cfg = RastersConfig {
        crs: Some(Crs::Nztm2193),
        ..RastersConfig::default()
    };
    let p = build_rasters(&pts, None, &f, &coast(), 0.0, &cfg).unwrap();
    assert_eq!(p.crs, Crs::Nztm2193);
    let g = f.enu_to_geodetic(&Vector3::new(-100.0, -100.0, 0.0));
    let (x, y) = Crs::Nztm2193.from_lonlat(g.longitude_deg, g.latitude_deg);
    let first = p.coastline_xy.0[0].exterior().0[0];
    assert!(
        (first.x - x).abs() < 1e-6 && (first.y - y).abs() < 1e-6,
        "{first:?}"
    );
    // NZTM eastings are near 1.76e6 m, UTM 60S ones near 3.2e5 m.
    assert!(
        (p.grid.origin_x_m - 1_756_357.0).abs() < 200.0,
        "{:?}",
        p.grid
    );
    let sq = p.points_xy[0];
    let q = f.enu_to_geodetic(&Vector3::new(
        f64::from(pts[0][0]),
        f64::from(pts[0][1]),
        f64::from(pts[0][2]),
    ));
    let (qx, qy) = Crs::Nztm2193.from_lonlat(q.longitude_deg, q.latitude_deg);
    assert!((sq[0] - qx).abs() < 1e-6 && (sq[1] - qy).abs() < 1e-6);
    for bad in [Crs::Wgs84LonLat, Crs::NyLongIsland2263] {
        let cfg = RastersConfig {
            crs: Some(bad),
            ..RastersConfig::default()
        };
        let e = build_rasters(&pts, None, &f, &coast(), 0.0, &cfg).unwrap_err();
        assert!(matches!(e, RastersError::Crs(_)), "{e:?}");
    }
}
