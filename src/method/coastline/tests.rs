//! Tests of tracing, smoothing, validity and lengths.

use super::assemble::{point_in_ring, signed_area};
use super::testkit::*;
use super::*;
use crate::method::raster::GridSpec;
use geo::Winding;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn disc_field(radius_m: f64, cell_m: f64, ss: usize) -> Raster<f32> {
    let spec = grid_around([-radius_m; 2], [radius_m; 2], cell_m, 3);
    rasterise(spec, ss, |x, y| x * x + y * y < radius_m * radius_m)
}

/// Every check the coastline promises: valid, winding, displacement and area bounds.
fn assert_constraints(coast: &Coastline) {
    let mp = coast.multipolygon();
    assert_eq!(check_valid(&mp.0), Ok(()));
    for island in &coast.islands {
        assert!(island.polygon.exterior().is_ccw());
        assert!(island.polygon.interiors().iter().all(|h| h.is_cw()));
    }
    let s = coast.cell_size_m;
    assert!(
        coast.smoothing.max_displacement_m <= s,
        "{:?}",
        coast.smoothing
    );
    assert!(
        coast.smoothing.max_area_change <= 0.005,
        "{:?}",
        coast.smoothing
    );
    let rel = (coast.area_m2() - coast.traced_area_m2).abs() / coast.traced_area_m2;
    assert!(rel <= 0.005, "smoothed vs traced area {rel}");
}

#[test]
fn disc_area_and_perimeter() {
    let r = 60.0;
    for (ss, area_tol) in [(1, 0.01), (4, 0.003)] {
        let coast = trace(&disc_field(r, 2.0, ss), &CoastlineConfig::default()).unwrap();
        assert_constraints(&coast);
        assert_eq!(coast.islands.len(), 1);
        let (a, p) = (coast.area_m2(), coast.perimeter_m());
        let (ea, ep) = (PI * r * r, 2.0 * PI * r);
        assert!((a - ea).abs() < area_tol * ea, "ss {ss}: area {a} vs {ea}");
        assert!((p - ep).abs() < 0.02 * ep, "ss {ss}: perimeter {p} vs {ep}");
        eprintln!(
            "disc ss {ss}: area {a:.1} (πr² {ea:.1}), perimeter {p:.2} (2πr {ep:.2}), {:?}, {:?}",
            coast.smoothing, coast.lengths
        );
        // Smoothing removed the chamfer excess of the trace.
        let traced = march::march(&disc_field(r, 2.0, ss), 0.5);
        let tp: f64 = traced[0]
            .iter()
            .zip(traced[0].iter().cycle().skip(1))
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
            .sum();
        assert!((p - ep).abs() <= (tp - ep).abs(), "{p} vs traced {tp}");
        eprintln!("disc ss {ss}: traced perimeter {tp:.2}");
        assert!((coast.headline.ruler_m - 5.0).abs() < 1e-12);
        let d = coast.fractal_dimension.unwrap();
        assert!((d - 1.0).abs() < 0.03, "disc D {d}");
    }
}

#[test]
fn lagoon_is_a_clockwise_hole() {
    let (outer, inner) = (50.0, 20.0);
    let spec = grid_around([-outer; 2], [outer; 2], 2.0, 2);
    let field = rasterise(spec, 4, |x, y| {
        let d2 = x * x + y * y;
        d2 < outer * outer && d2 >= inner * inner
    });
    let coast = trace(&field, &CoastlineConfig::default()).unwrap();
    assert_constraints(&coast);
    assert_eq!(coast.islands.len(), 1);
    let poly = &coast.islands[0].polygon;
    assert_eq!(poly.interiors().len(), 1);
    assert!(poly.exterior().is_ccw() && poly.interiors()[0].is_cw());
    let expected = PI * (outer * outer - inner * inner);
    assert!((coast.area_m2() - expected).abs() < 0.005 * expected);
}

#[test]
fn islands_holes_and_islets_in_lagoons() {
    // Two discs, one of them an atoll with an islet in its lagoon.
    let spec = grid_around([-100.0, -50.0], [100.0, 50.0], 2.0, 2);
    let field = rasterise(spec, 1, |x, y| {
        let l = (x + 50.0).powi(2) + y * y;
        let r = (x - 50.0).powi(2) + y * y;
        (l < 40f64.powi(2) && l >= 25f64.powi(2)) || l < 8f64.powi(2) || r < 30f64.powi(2)
    });
    let coast = trace(&field, &CoastlineConfig::default()).unwrap();
    assert_constraints(&coast);
    assert_eq!(coast.islands.len(), 3);
    let holes: Vec<usize> = coast
        .islands
        .iter()
        .map(|i| i.polygon.interiors().len())
        .collect();
    assert_eq!(
        holes,
        vec![1, 0, 0],
        "largest first: the atoll has the lagoon"
    );
    // A speck below the minimum area goes.
    let cfg = CoastlineConfig {
        min_area_m2: PI * 10.0 * 10.0,
        ..CoastlineConfig::default()
    };
    assert_eq!(trace(&field, &cfg).unwrap().islands.len(), 2);
}

#[test]
fn saddles_never_cross() {
    let spec = GridSpec {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        cell_size_m: 1.0,
        cols: 40,
        rows: 40,
    };
    // Pure checkerboards, with the centre average on both sides of the level.
    for (hi, lo) in [(1.0f32, 0.0f32), (0.7, 0.4), (0.6, 0.3)] {
        let mut f = Raster::filled(spec, 0.0f32);
        for r in 2..38 {
            for c in 2..38 {
                f.data[spec.index(c, r)] = if (r + c) % 2 == 0 { hi } else { lo };
            }
        }
        let polys = assemble::assemble(march::march(&f, 0.5), 0.0);
        assert_eq!(check_valid(&polys), Ok(()), "checkerboard {hi}/{lo}");
        let coast = trace(
            &f,
            &CoastlineConfig {
                min_area_m2: 0.0,
                ..Default::default()
            },
        );
        assert_constraints(&coast.unwrap());
    }
    // Random fields full of saddles and values exactly at the level.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..20 {
        let mut f = Raster::filled(spec, 0.0f32);
        for v in &mut f.data {
            *v = [0.0, 0.5, 1.0, rng.gen_range(0.0..1.0)][rng.gen_range(0..4)];
        }
        let polys = assemble::assemble(march::march(&f, 0.5), 0.0);
        assert_eq!(check_valid(&polys), Ok(()));
        let coast = trace(
            &f,
            &CoastlineConfig {
                min_area_m2: 0.0,
                ..Default::default()
            },
        );
        assert_constraints(&coast.unwrap());
    }
}

/// Brute-force oracle for the bucketed segment check: every pair.
fn brute_force_crossing(rings: &[Vec<[f64; 2]>]) -> bool {
    let segs: Vec<(usize, usize, [f64; 2], [f64; 2])> = rings
        .iter()
        .enumerate()
        .flat_map(|(ri, r)| (0..r.len()).map(move |k| (ri, k, r[k], r[(k + 1) % r.len()])))
        .collect();
    let cross = |a: f64, b: f64, c: f64, d: f64| a * d - b * c;
    for (i, s) in segs.iter().enumerate() {
        for t in &segs[i + 1..] {
            let n = rings[s.0].len();
            if s.0 == t.0 && (t.1 == s.1 + 1 || (s.1 == 0 && t.1 == n - 1)) {
                continue; // adjacent: generic random data never fold back
            }
            let (p, r) = (s.2, [s.3[0] - s.2[0], s.3[1] - s.2[1]]);
            let (q, u) = (t.2, [t.3[0] - t.2[0], t.3[1] - t.2[1]]);
            let den = cross(r[0], r[1], u[0], u[1]);
            if den == 0.0 {
                continue;
            }
            let w = [q[0] - p[0], q[1] - p[1]];
            let a = cross(w[0], w[1], u[0], u[1]) / den;
            let b = cross(w[0], w[1], r[0], r[1]) / den;
            if (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b) {
                return true;
            }
        }
    }
    false
}

#[test]
fn bucketed_crossing_check_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut agree_invalid = 0;
    for trial in 0..200 {
        // Jittered circles, sometimes overlapping, sometimes self-crossing.
        let n_rings = 1 + trial % 3;
        let jitter = [0.0, 0.3, 2.0][trial % 3];
        let rings: Vec<Vec<[f64; 2]>> = (0..n_rings)
            .map(|k| {
                let c = [k as f64 * rng.gen_range(8.0..14.0), 0.0];
                (0..30)
                    .map(|i| {
                        let t = std::f64::consts::TAU * i as f64 / 30.0;
                        let r = 6.0 + rng.gen_range(-jitter..=jitter);
                        [c[0] + r * t.cos(), c[1] + r * t.sin()]
                    })
                    .collect()
            })
            .collect();
        let polys: Vec<_> = rings.iter().map(|r| polygon(r)).collect();
        let bucketed = validity::problems(&polys)
            .iter()
            .any(|p| matches!(p, Invalidity::Crossing(..)));
        assert_eq!(bucketed, brute_force_crossing(&rings), "trial {trial}");
        agree_invalid += usize::from(bucketed);
    }
    assert!(agree_invalid > 20 && agree_invalid < 180, "{agree_invalid}");
}

#[test]
fn smoothing_constraints_on_noisy_shapes() {
    for seed in 0..6u64 {
        let shape = blob(80.0, seed, 720);
        let (lo, hi) = ([-110.0; 2], [110.0; 2]);
        let cell = [1.0, 2.0, 3.0][seed as usize % 3];
        let mut field = rasterise(grid_around(lo, hi, cell, 2), 3, in_ring(&shape));
        add_noise(&mut field, 0.35, seed);
        let cfg = CoastlineConfig {
            min_area_m2: 0.0,
            ..CoastlineConfig::default()
        };
        let coast = trace(&field, &cfg).unwrap();
        assert_constraints(&coast);
        assert!(coast.smoothing.rings_full > 0);
        let truth = PI * 80.0 * 80.0;
        assert!((coast.islands[0].area_m2 - truth).abs() < 0.03 * truth);
    }
}

#[test]
fn richardson_square_circle_koch() {
    let square = polygon(&[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]);
    let l = richardson([square.exterior()], &[1.0, 2.0, 5.0, 10.0, 20.0, 50.0]).unwrap();
    // Rounding may land a step a hair before a corner; the chord then cuts it (≤ 0.1 m here).
    assert!(l.iter().all(|x| (x.length_m - 400.0).abs() < 0.2), "{l:?}");
    assert!((fractal_dimension(&l).unwrap() - 1.0).abs() < 1e-3);

    let circle: Vec<[f64; 2]> = (0..4000)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 4000.0;
            [200.0 * t.cos(), 200.0 * t.sin()]
        })
        .collect();
    let circle = polygon(&circle);
    let l = richardson([circle.exterior()], &[1.0, 2.0, 5.0, 10.0, 20.0, 50.0]).unwrap();
    for x in &l {
        assert!((x.length_m - 400.0 * PI).abs() < 0.01 * 400.0 * PI, "{x:?}");
    }
    assert!((fractal_dimension(&l).unwrap() - 1.0).abs() < 0.01);

    let k = polygon(&koch(3000.0, 6));
    let l = richardson([k.exterior()], &[5.0, 10.0, 20.0, 40.0, 80.0, 160.0]).unwrap();
    let d = fractal_dimension(&l).unwrap();
    assert!((d - 4f64.ln() / 3f64.ln()).abs() < 0.05, "Koch D {d}");
    eprintln!("Koch D {d:.4}");
}

#[test]
fn liberty_iou_at_2_to_4_m_cells() {
    let ring = liberty();
    assert!((signed_area(&ring) - 59_531.0).abs() < 5.0);
    let truth = MultiPolygon(vec![polygon(&ring)]);
    let bb = assemble::bbox(&ring);
    for cell in [2.0, 3.0, 4.0] {
        for ss in [1, 4] {
            let field = rasterise(
                grid_around([bb[0], bb[1]], [bb[2], bb[3]], cell, 2),
                ss,
                in_ring(&ring),
            );
            let coast = trace(&field, &CoastlineConfig::default()).unwrap();
            assert_constraints(&coast);
            let v = iou(&coast.multipolygon(), &truth);
            assert!(v >= 0.95, "cell {cell} ss {ss}: IoU {v}");
            let ext: Vec<[f64; 2]> = coast.islands[0]
                .polygon
                .exterior()
                .0
                .iter()
                .map(|c| [c.x, c.y])
                .collect();
            assert!(point_in_ring([50.0, -50.0], &ext));
            let raw_cfg = CoastlineConfig {
                smoothing: SmoothConfig {
                    iterations: 0,
                    ..SmoothConfig::default()
                },
                ..CoastlineConfig::default()
            };
            let raw = iou(&trace(&field, &raw_cfg).unwrap().multipolygon(), &truth);
            assert!(v >= raw - 0.002, "smoothing lost IoU: {v} vs traced {raw}");
            eprintln!(
                "liberty cell {cell} ss {ss}: IoU {v:.4} (traced {raw:.4}), area {:.0} grid {:.0}, \
                 perimeter {:.1}, {:?}",
                coast.area_m2(),
                coast.grid_area_m2,
                coast.perimeter_m(),
                coast.smoothing
            );
        }
    }
}

#[test]
fn target_area_sets_the_level() {
    let field = disc_field(60.0, 2.0, 4);
    let base = trace(&field, &CoastlineConfig::default()).unwrap();
    for scale in [0.98, 1.0, 1.02] {
        let target = base.traced_area_m2 * scale;
        let cfg = CoastlineConfig {
            target_area_m2: Some(target),
            ..CoastlineConfig::default()
        };
        let coast = trace(&field, &cfg).unwrap();
        assert!(
            (coast.traced_area_m2 - target).abs() < 1e-3 * target,
            "{scale}"
        );
        assert!((coast.area_m2() - target).abs() < 0.005 * target);
        assert!(coast.iso_level > 0.2 && coast.iso_level < 0.8);
        assert_eq!(scale > 1.0, coast.iso_level < 0.5);
    }
    // Unreachable targets stop at the ends of the range.
    let cfg = CoastlineConfig {
        target_area_m2: Some(1e9),
        ..CoastlineConfig::default()
    };
    assert_eq!(trace(&field, &cfg).unwrap().iso_level, TARGET_LEVEL_RANGE.0);
}

#[test]
fn bad_input_is_an_error() {
    let spec = GridSpec {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        cell_size_m: 1.0,
        cols: 0,
        rows: 3,
    };
    let cfg = CoastlineConfig::default();
    assert_eq!(
        trace(&Raster::filled(spec, 0.0), &cfg),
        Err(CoastlineError::EmptyField)
    );
    let spec = GridSpec { cols: 4, ..spec };
    let short = Raster {
        spec,
        data: vec![0.0; 3],
    };
    assert!(matches!(
        trace(&short, &cfg),
        Err(CoastlineError::DataLength { .. })
    ));
    let sea = Raster::filled(spec, 0.0);
    assert!(matches!(
        trace(&sea, &cfg),
        Err(CoastlineError::NoIsland { .. })
    ));
    let nan = Raster::filled(spec, f32::NAN);
    assert!(matches!(
        trace(&nan, &cfg),
        Err(CoastlineError::NoIsland { .. })
    ));
    let bad = CoastlineConfig {
        iso_level: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        trace(&sea, &bad),
        Err(CoastlineError::BadConfig { .. })
    ));
    let bad = CoastlineConfig {
        rulers_m: vec![1.0, -2.0],
        ..Default::default()
    };
    assert!(matches!(
        trace(&sea, &bad),
        Err(CoastlineError::BadConfig { .. })
    ));
    let bad_grid = Raster::filled(
        GridSpec {
            cell_size_m: f64::NAN,
            ..spec
        },
        0.0,
    );
    assert!(matches!(
        trace(&bad_grid, &cfg),
        Err(CoastlineError::BadGrid { .. })
    ));
}

/// Timing on a 1000 × 1000 coverage grid (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn timing_1000_by_1000() {
    let shape = blob(900.0, 3, 4000);
    let spec = grid_around([-1000.0; 2], [1000.0; 2], 2.0, 0);
    let clean = rasterise(spec, 2, in_ring(&shape));
    for (name, target, noise) in [
        ("level 0.5", None, 0.2),
        ("target area", Some(PI * 900f64.powi(2)), 0.2),
        ("level 0.5, noise 0.6", None, 0.6),
        ("level 0.5, noise 0.6, all specks", None, -0.6),
    ] {
        let mut field = clean.clone();
        add_noise(&mut field, f32::abs(noise), 1);
        let cfg = CoastlineConfig {
            target_area_m2: target,
            min_area_m2: if noise < 0.0 { 0.0 } else { 25.0 },
            ..CoastlineConfig::default()
        };
        let t = std::time::Instant::now();
        let coast = trace(&field, &cfg).unwrap();
        eprintln!(
            "{name}: {:.3} s, {} islands, {} vertices, area {:.0} m², {:?}",
            t.elapsed().as_secs_f64(),
            coast.islands.len(),
            coast
                .islands
                .iter()
                .map(|i| i.polygon.exterior().0.len())
                .sum::<usize>(),
            coast.area_m2(),
            coast.smoothing
        );
    }
}

#[test]
fn coverage_crossing_sits_at_sub_cell_accuracy() {
    // Land fraction of a rectangle whose east coast is at x = 37.3 m on 2 m cells: the traced
    // east edge must sit on it, not on a cell boundary.
    let spec = GridSpec {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        cell_size_m: 2.0,
        cols: 30,
        rows: 30,
    };
    let mut f = Raster::filled(spec, 0.0f32);
    for r in 3..27 {
        for c in 3..30 {
            let x0 = c as f64 * 2.0;
            f.data[spec.index(c, r)] = ((37.3 - x0) / 2.0).clamp(0.0, 1.0) as f32;
        }
    }
    let rings = march::march(&f, 0.5);
    assert_eq!(rings.len(), 1);
    let east: Vec<_> = rings[0]
        .iter()
        .filter(|p| p[0] > 30.0 && p[1] > 12.0 && p[1] < 44.0)
        .collect();
    assert!(east.len() > 10);
    // Linear interpolation between a fractional and a full or empty cell is off by at most
    // (a − ½)(1 − a)/a ≤ 0.086 cell along the edge (unbiased over coast positions); cell-edge
    // snapping would be up to 0.5 cell off.
    for p in east {
        assert!((p[0] - 37.3).abs() < 0.086 * 2.0, "{p:?}");
    }
}
