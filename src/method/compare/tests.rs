use super::*;
use geo::{polygon, Translate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn origin() -> Geodetic {
    Geodetic {
        latitude_deg: 40.6892,
        longitude_deg: -74.0445,
        height_m: 0.0,
    }
}

fn square(side: f64) -> MultiPolygon<f64> {
    MultiPolygon(vec![
        polygon![(x: 0.0, y: 0.0), (x: side, y: 0.0), (x: side, y: side), (x: 0.0, y: side)],
    ])
}

#[test]
fn identical_outlines_agree_perfectly() {
    let a = square(100.0);
    let c = compare_enu(&a, &a, origin(), &CompareConfig::default()).unwrap();
    assert!((c.iou - 1.0).abs() < 1e-12);
    assert!(c.area_relative_error.abs() < 1e-12);
    assert!(c.symmetric_difference_m2.abs() < 1e-6);
    assert!(c.hausdorff_m < 1e-9 && c.boundary_offset_p95_m < 1e-9);
    assert!(c.centroid_offset_m < 1e-9);
    for l in &c.lengths {
        assert!((l.result_m - l.reference_m).abs() < 1e-9);
    }
    // At a 10 m ruler the divider walks the square exactly.
    assert_eq!(c.lengths[3].ruler_m, 10.0);
    assert!(
        (c.lengths[3].result_m - 400.0).abs() < 1e-6,
        "{:?}",
        c.lengths
    );
}

#[test]
fn shifted_square_has_known_figures() {
    let a = square(100.0);
    let b = a.translate(3.0, 4.0);
    let c = compare_enu(&b, &a, origin(), &CompareConfig::default()).unwrap();
    let inter = 97.0 * 96.0;
    let union = 2.0 * 10_000.0 - inter;
    assert!((c.iou - inter / union).abs() < 1e-12);
    assert!((c.symmetric_difference_m2 - (union - inter)).abs() < 1e-6);
    assert!((c.centroid_offset_m - 5.0).abs() < 1e-9);
    // The corner (0, 0) of the reference is 5 m from the shifted square's corner (3, 4).
    assert!((c.hausdorff_m - 5.0).abs() < 1e-9, "{}", c.hausdorff_m);
    assert!(c.boundary_offset_mean_m > 3.0 && c.boundary_offset_mean_m < 5.0);
}

#[test]
fn offsets_match_brute_force_on_random_outlines() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let blob = |rng: &mut ChaCha8Rng, r0: f64| {
        let n = 60;
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                let r = r0 * (1.0 + rng.gen_range(-0.1..0.1));
                (r * t.cos(), r * t.sin())
            })
            .collect();
        MultiPolygon(vec![Polygon::new(LineString::from(pts), vec![])])
    };
    let a = blob(&mut rng, 200.0);
    let b = blob(&mut rng, 205.0);
    let cfg = CompareConfig::default();
    let c = compare_enu(&a, &b, origin(), &cfg).unwrap();
    let sa = segments(&a);
    let sb = segments(&b);
    let brute = |p: [f64; 2], s: &[[f64; 4]]| {
        s.iter()
            .map(|s| nearest::point_segment_distance(p, s))
            .fold(f64::INFINITY, f64::min)
    };
    let fwd: Vec<f64> = densify(&sb, 1.0)
        .into_iter()
        .map(|p| brute(p, &sa))
        .collect();
    let bwd = densify(&sa, 1.0)
        .into_iter()
        .map(|p| brute(p, &sb))
        .fold(0.0f64, f64::max);
    let mean = fwd.iter().sum::<f64>() / fwd.len() as f64;
    let h = fwd.iter().copied().fold(bwd, f64::max);
    assert!((c.boundary_offset_mean_m - mean).abs() < 1e-9);
    assert!((c.hausdorff_m - h).abs() < 1e-9);
    assert!((c.boundary_offset_p95_m - percentile(fwd, 0.95)).abs() < 1e-12);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let a = square(100.0);
    let nan = MultiPolygon(vec![
        polygon![(x: 0.0, y: 0.0), (x: f64::NAN, y: 0.0), (x: 1.0, y: 1.0)],
    ]);
    assert_eq!(
        compare_enu(&nan, &a, origin(), &CompareConfig::default()),
        Err(CompareError::NonFinite {
            outline: Outline::Result,
            polygon: 0
        })
    );
    let flat = MultiPolygon(vec![
        polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 2.0, y: 0.0)],
    ]);
    assert_eq!(
        compare_enu(&a, &flat, origin(), &CompareConfig::default()),
        Err(CompareError::Empty(Outline::Reference))
    );
    let cfg = CompareConfig {
        densify_step_m: 0.0,
        ..CompareConfig::default()
    };
    assert!(matches!(
        compare_enu(&a, &a, origin(), &cfg),
        Err(CompareError::BadConfig { .. })
    ));
}

#[test]
fn invalid_outlines_are_refused_naming_the_polygon() {
    let a = square(100.0);
    let cfg = CompareConfig::default();
    let bowtie =
        polygon![(x: 0.0, y: 0.0), (x: 100.0, y: 100.0), (x: 100.0, y: 0.0), (x: 0.0, y: 100.0)];
    let far = a.0[0].translate(1000.0, 0.0);
    let cases = [
        (
            MultiPolygon(vec![far.clone(), bowtie]),
            OutlineProblem::SelfIntersection { polygon: 1 },
        ),
        (
            MultiPolygon(vec![a.0[0].clone(), a.0[0].clone()]),
            OutlineProblem::Overlap {
                first: 0,
                second: 1,
            },
        ),
        (
            // A degenerate polygon first (dropped), then two overlapping squares: the indices
            // are those of the outline as given.
            MultiPolygon(vec![
                polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 2.0, y: 0.0)],
                a.0[0].clone(),
                a.0[0].translate(50.0, 50.0),
            ]),
            OutlineProblem::Overlap {
                first: 1,
                second: 2,
            },
        ),
        (
            MultiPolygon(vec![
                a.0[0].clone(),
                square(10.0).0[0].translate(20.0, 20.0),
            ]),
            OutlineProblem::Overlap {
                first: 0,
                second: 1,
            },
        ),
    ];
    for (bad, problem) in cases {
        let e = compare_enu(&a, &bad, origin(), &cfg).unwrap_err();
        assert_eq!(
            e,
            CompareError::Invalid {
                outline: Outline::Reference,
                problem: problem.clone()
            }
        );
        assert!(
            e.to_string().contains("reference outline is not a valid"),
            "{e}"
        );
        let e = compare_enu(&bad, &a, origin(), &cfg).unwrap_err();
        assert!(
            matches!(
                e,
                CompareError::Invalid {
                    outline: Outline::Result,
                    ..
                }
            ),
            "{e}"
        );
    }
    // Clockwise rings (a Shapefile's exteriors) and an island in a lake are valid.
    let cw = MultiPolygon(vec![
        polygon![(x: 0.0, y: 0.0), (x: 0.0, y: 100.0), (x: 100.0, y: 100.0), (x: 100.0, y: 0.0)],
    ]);
    let lake = Polygon::new(
        square(100.0).0[0].exterior().clone(),
        vec![square(60.0).0[0].translate(20.0, 20.0).exterior().clone()],
    );
    let islet = square(20.0).0[0].translate(40.0, 40.0);
    let nested = MultiPolygon(vec![lake, islet]);
    assert!(compare_enu(&cw, &a, origin(), &cfg).is_ok());
    assert!(compare_enu(&nested, &a, origin(), &cfg).is_ok());
}

#[test]
fn outlines_apart_warn_and_far_apart_are_refused() {
    let a = square(100.0);
    let cfg = CompareConfig::default();
    let c = compare_enu(&a, &a.translate(300.0, 0.0), origin(), &cfg).unwrap();
    assert_eq!(c.iou, 0.0);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(c.warnings[0].contains("do not overlap"));
    assert!(compare_enu(&a, &a.translate(30.0, 0.0), origin(), &cfg)
        .unwrap()
        .warnings
        .is_empty());
    // 10 diameters (1414 m) apart and beyond: refused.
    let e = compare_enu(&a, &a.translate(1500.0, 0.0), origin(), &cfg).unwrap_err();
    assert!(matches!(
        e,
        CompareError::TooFarApart {
            axes_swapped_would_overlap: false,
            ..
        }
    ));
    assert!(e.to_string().contains("1500 m apart"), "{e}");
    // A reference given as (lat, lon): refused, with the swap suggested.
    let lonlat = |x0: f64, y0: f64| {
        MultiPolygon(vec![
            polygon![(x: x0, y: y0), (x: x0 + 0.002, y: y0), (x: x0 + 0.002, y: y0 + 0.002), (x: x0, y: y0 + 0.002)],
        ])
    };
    let result = lonlat(-74.0455, 40.6882);
    let swapped = lonlat(40.6882, -74.0455);
    let e = compare(&result, &swapped, &cfg).unwrap_err();
    assert!(
        matches!(
            e,
            CompareError::TooFarApart {
                axes_swapped_would_overlap: true,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("latitude, longitude"), "{e}");
    let e = compare(&result, &lonlat(-73.0, 40.6882), &cfg).unwrap_err();
    assert!(e.to_string().contains("check that the reference"), "{e}");
}

#[test]
fn sample_spacing_is_bounded() {
    let a = square(100.0);
    for step in [1e-5, 0.009, f64::NAN] {
        let cfg = CompareConfig {
            densify_step_m: step,
            ..CompareConfig::default()
        };
        let e = compare_enu(&a, &a, origin(), &cfg).unwrap_err();
        assert!(e.to_string().contains("at least 0.01"), "{e}");
    }
    let cfg = CompareConfig {
        densify_step_m: 0.01,
        ..CompareConfig::default()
    };
    let big = square(1_000_000.0 / 4.0 * 0.9);
    let e = compare_enu(&big, &big, origin(), &cfg).unwrap_err();
    assert!(
        matches!(
            e,
            CompareError::TooManySamples {
                outline: Outline::Result,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn percentile_is_nearest_rank() {
    let v: Vec<f64> = (1..=20).map(f64::from).collect();
    assert_eq!(percentile(v.clone(), 0.95), 19.0);
    assert_eq!(percentile(v, 1.0), 20.0);
    assert!(percentile(Vec::new(), 0.5).is_nan());
}

#[test]
fn a_sliver_reference_is_warned_about() {
    // A 300 m reference ring 4 mm wide (1.3 m²) against a 100 m square island.
    let origin = Geodetic {
        latitude_deg: 40.69,
        longitude_deg: -74.04,
        height_m: 0.0,
    };
    let island = MultiPolygon(vec![polygon![(x: 0.0, y: 0.0), (x: 100.0, y: 0.0),
        (x: 100.0, y: 100.0), (x: 0.0, y: 100.0)]]);
    let sliver = MultiPolygon(vec![polygon![(x: -100.0, y: 50.0), (x: 200.0, y: 50.0),
        (x: 200.0, y: 50.004), (x: -100.0, y: 50.0043)]]);
    let c = compare_enu(&island, &sliver, origin, &CompareConfig::default()).unwrap();
    assert!(
        c.warnings.iter().any(|w| w.contains("sliver")),
        "{:?}",
        c.warnings
    );
    // A real outline is not.
    let near = MultiPolygon(vec![polygon![(x: 0.0, y: 0.0), (x: 101.0, y: 0.0),
        (x: 101.0, y: 99.0), (x: 0.0, y: 99.0)]]);
    let c = compare_enu(&island, &near, origin, &CompareConfig::default()).unwrap();
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}
