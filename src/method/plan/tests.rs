use super::*;
use nalgebra::Matrix3;

fn liberty(extent_m: f64) -> Site {
    Site {
        name: "Liberty Island".into(),
        latitude_deg: 40.6892,
        longitude_deg: -74.0445,
        extent_m,
    }
}

#[test]
fn automatic_orbit_frames_the_island_and_looks_at_it() {
    let cfg = PlanConfig {
        frames: 36,
        ..PlanConfig::default()
    };
    let plan = plan_orbit(&liberty(500.0), &cfg).unwrap();
    assert_eq!(plan.frames.len(), 36);
    assert!(plan.warnings.is_empty(), "{:?}", plan.warnings);
    assert!((plan.view_tilt_deg - 55.0).abs() < 1e-9);
    // The closest framing: the edge sits at `fill` of the half-frame (the exact-altitude
    // correction moves cameras by millimetres only).
    assert!(
        (plan.worst_extent - cfg.fill).abs() < 1e-3,
        "{}",
        plan.worst_extent
    );
    let t = Vector3::new(0.0, 0.0, cfg.target_altitude_m);
    for f in &plan.frames {
        assert!((f.position.height_m - plan.altitude_m).abs() < 1e-9);
        let r = f.camera.pose.rotation;
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        let c = f.camera.pose.world_to_camera(&t);
        assert!(c.x.abs() < 1e-9 * c.z && c.y.abs() < 1e-9 * c.z);
        assert!((f.camera.pose.centre.xy().norm() - plan.radius_m).abs() < 0.05);
        assert!((f.tilt_deg - 55.0).abs() < 0.01, "{}", f.tilt_deg);
        assert_eq!(f.roll_deg, 0.0);
    }
    // Frame 0 is south of the island looking north; a quarter turn later it is east, looking west.
    assert!(plan.frames[0].pan_deg < 1e-6 || plan.frames[0].pan_deg > 360.0 - 1e-6);
    assert!((plan.frames[9].pan_deg - 270.0).abs() < 0.01);
    assert!(plan.frames[9].position.longitude_deg > -74.0445);
}

#[test]
fn automatic_distance_matches_a_brute_force_scan() {
    let cfg = PlanConfig {
        frames: 12,
        ..PlanConfig::default()
    };
    let site = liberty(800.0);
    let plan = plan_orbit(&site, &cfg).unwrap();
    let k = Intrinsics::from_vertical_fov(cfg.fov_deg, cfg.width, cfg.height);
    let edge = island_edge(site.extent_m);
    let (s, c) = cfg.tilt_deg.to_radians().sin_cos();
    // Smallest distance on a 0.5 m grid at which the island fits.
    let best = (1..20_000)
        .map(|i| f64::from(i) * 0.5)
        .find(|d| {
            let cams = ring_cameras(k, &Vector3::zeros(), d * s, d * c, cfg.frames, |_| 1.0);
            worst_extent(&cams.unwrap(), &edge) <= cfg.fill
        })
        .unwrap();
    assert!(
        (plan.distance_m - best).abs() <= 0.5,
        "{} {best}",
        plan.distance_m
    );
}

#[test]
fn explicit_radius_and_altitude_are_kept() {
    let cfg = PlanConfig {
        radius_m: Some(700.0),
        altitude_m: Some(450.0),
        frames: 8,
        ..PlanConfig::default()
    };
    let plan = plan_orbit(&liberty(500.0), &cfg).unwrap();
    assert_eq!(plan.radius_m, 700.0);
    assert_eq!(plan.altitude_m, 450.0);
    for f in &plan.frames {
        assert!((f.position.height_m - 450.0).abs() < 1e-9);
        assert!((f.camera.pose.centre.xy().norm() - 700.0).abs() < 0.05);
    }
    // Only the radius: the altitude follows the tilt.
    let r_only = PlanConfig {
        altitude_m: None,
        ..cfg.clone()
    };
    let p = plan_orbit(&liberty(500.0), &r_only).unwrap();
    assert!((p.altitude_m - 700.0 / 55f64.to_radians().tan()).abs() < 1e-9);
}

#[test]
fn warnings_name_the_problem() {
    let site = liberty(500.0);
    let low = plan_orbit(
        &site,
        &PlanConfig {
            radius_m: Some(1500.0),
            altitude_m: Some(60.0),
            ..PlanConfig::default()
        },
    )
    .unwrap();
    assert!(
        low.warnings.iter().any(|w| w.starts_with("too low")),
        "{:?}",
        low.warnings
    );
    let far = plan_orbit(
        &site,
        &PlanConfig {
            radius_m: Some(20_000.0),
            ..PlanConfig::default()
        },
    )
    .unwrap();
    assert!(
        far.warnings.iter().any(|w| w.starts_with("too far")),
        "{:?}",
        far.warnings
    );
    assert!(!far.warnings.iter().any(|w| w.starts_with("too close")));
    let close = plan_orbit(
        &site,
        &PlanConfig {
            radius_m: Some(150.0),
            altitude_m: Some(200.0),
            ..PlanConfig::default()
        },
    )
    .unwrap();
    assert!(
        close.warnings.iter().any(|w| w.starts_with("too close")),
        "{:?}",
        close.warnings
    );
    assert!(close
        .warnings
        .iter()
        .any(|w| w.contains("smaller than the island")));
    let big = plan_orbit(
        &site,
        &PlanConfig {
            width: 8000,
            height: 4500,
            ..PlanConfig::default()
        },
    )
    .unwrap();
    assert!(big
        .warnings
        .iter()
        .any(|w| w.contains("larger than Google Earth Studio")));
}

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let cfg = PlanConfig::default();
    for site in [
        Site {
            latitude_deg: 91.0,
            ..liberty(500.0)
        },
        Site {
            latitude_deg: f64::NAN,
            ..liberty(500.0)
        },
        Site {
            longitude_deg: 200.0,
            ..liberty(500.0)
        },
        liberty(0.0),
        liberty(f64::INFINITY),
    ] {
        assert!(matches!(
            plan_orbit(&site, &cfg),
            Err(PlanError::InvalidSite(_))
        ));
    }
    for bad in [
        PlanConfig {
            frames: 1,
            ..cfg.clone()
        },
        PlanConfig {
            fov_deg: 0.0,
            ..cfg.clone()
        },
        PlanConfig {
            width: 0,
            ..cfg.clone()
        },
        PlanConfig {
            radius_m: Some(-5.0),
            ..cfg.clone()
        },
        PlanConfig {
            altitude_m: Some(f64::NAN),
            ..cfg.clone()
        },
        PlanConfig {
            frame_rate: 0.0,
            ..cfg.clone()
        },
        // Cameras below the point they look at.
        PlanConfig {
            altitude_m: Some(50.0),
            target_altitude_m: 80.0,
            ..cfg.clone()
        },
    ] {
        assert!(
            matches!(
                plan_orbit(&liberty(500.0), &bad),
                Err(PlanError::InvalidConfig(_))
            ),
            "{bad:?}"
        );
    }
}

#[test]
fn path_preview_is_lon_lat_in_frame_order() {
    let plan = plan_orbit(
        &liberty(500.0),
        &PlanConfig {
            frames: 10,
            ..PlanConfig::default()
        },
    )
    .unwrap();
    let fc = preview::path_geojson(&plan);
    let Some(geojson::Value::LineString(line)) = fc.features[0].geometry.as_ref().map(|g| &g.value)
    else {
        panic!("first feature is the path");
    };
    assert_eq!(line.len(), 10);
    for (p, f) in line.iter().zip(&plan.frames) {
        assert_eq!(p[0], f.position.longitude_deg);
        assert_eq!(p[1], f.position.latitude_deg);
        assert_eq!(p[2], f.position.height_m);
    }
    let Some(geojson::Value::Point(poi)) = fc.features[2].geometry.as_ref().map(|g| &g.value)
    else {
        panic!("last feature is the POI");
    };
    assert_eq!((poi[0], poi[1]), (-74.0445, 40.6892));
}
