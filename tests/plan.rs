//! `atoll plan`: the reverse check. The written .esp is read back, every rendered frame's camera
//! is rebuilt from the keyframes alone (denormalised position, a look-at rotation towards the
//! point of interest as Google Earth Studio's target effect does, the stated field of view), and
//! the island must be in view in every frame with the orbit the options asked for.

mod common;

use atoll::io::esp::{read_esp, EspProject};
use atoll::method::camera::{Camera, Intrinsics, Pose};
use atoll::method::geodesy::{Geodetic, LocalFrame};
use atoll::method::plan::framing::look_at;
use common::{read_json, Harness};
use nalgebra::Vector3;

/// Every rendered frame's camera in the ENU frame at the island centre (height 0).
fn cameras_from_esp(esp: &EspProject, centre: &LocalFrame) -> Vec<Camera> {
    (0..esp.rendered_frames())
        .map(|i| {
            let f = esp.frame(i);
            let poi = f.poi.expect("the target effect is on in every frame");
            let c = centre.geodetic_to_enu(&f.position);
            let t = centre.geodetic_to_enu(&poi);
            let fov = f.fov_deg.expect("the project states its field of view");
            Camera {
                intrinsics: Intrinsics::from_vertical_fov(fov, esp.width, esp.height),
                pose: Pose {
                    rotation: look_at(&c, &t).expect("not looking straight down"),
                    centre: c,
                },
            }
        })
        .collect()
}

fn local(lat: f64, lon: f64) -> LocalFrame {
    LocalFrame::new(Geodetic {
        latitude_deg: lat,
        longitude_deg: lon,
        height_m: 0.0,
    })
}

fn read(path: &std::path::Path) -> EspProject {
    read_esp(std::fs::File::open(path).unwrap()).unwrap()
}

#[test]
fn explicit_orbit_matches_the_options_in_every_frame() {
    let h = Harness::new();
    let run = h
        .atoll([
            "plan",
            "--lat",
            "40.6892",
            "--lon",
            "-74.0445",
            "--extent",
            "500",
            "--radius",
            "800",
            "--altitude",
            "600",
            "--frames",
            "48",
            "--fov",
            "35",
            "--size",
            "1280x720",
            "--fps",
            "24",
            "--out",
            "orbit.esp",
        ])
        .success();
    assert!(
        run.stderr().contains("radius 800.0 m, altitude 600.0 m"),
        "{}",
        run.stderr()
    );
    let esp = read(&h.path("orbit.esp"));
    assert_eq!(esp.rendered_frames(), 48);
    assert_eq!(esp.frame_rate, 24.0);
    assert_eq!((esp.width, esp.height), (1280, 720));
    assert_eq!(esp.name, "orbit");
    let frame = local(40.6892, -74.0445);
    let cams = cameras_from_esp(&esp, &frame);
    let mut azimuths = Vec::new();
    for (i, cam) in cams.iter().enumerate() {
        let f = esp.frame(i);
        assert!((f.fov_deg.unwrap() - 35.0).abs() < 1e-9);
        assert!(
            (f.position.height_m - 600.0).abs() < 1.0,
            "{}",
            f.position.height_m
        );
        let c = cam.pose.centre;
        assert!(
            (c.xy().norm() - 800.0).abs() < 1.0,
            "frame {i}: radius {}",
            c.xy().norm()
        );
        azimuths.push(c.x.atan2(-c.y).to_degrees().rem_euclid(360.0));
        // The island centre projects to the middle of the image (within a pixel).
        let (u, v, _) = cam.project(&Vector3::zeros(), 1.0).expect("centre in view");
        assert!((f64::from(u) - 640.0).abs() <= 1.0 && (f64::from(v) - 360.0).abs() <= 1.0);
    }
    // Evenly round one full circle, in order.
    for (i, a) in azimuths.iter().enumerate() {
        let expect = 360.0 * i as f64 / 48.0;
        let d = (a - expect + 180.0).rem_euclid(360.0) - 180.0;
        assert!(d.abs() < 0.01, "frame {i}: azimuth {a} vs {expect}");
    }
    // The camera path GeoJSON beside it: lon/lat in frame order.
    let gj = read_json(&h.path("orbit.path.geojson"));
    let line = gj["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    assert_eq!(gj["features"][0]["geometry"]["type"], "LineString");
    assert_eq!(line.len(), 48);
    for (i, p) in line.iter().enumerate() {
        let f = esp.frame(i).position;
        assert!((p[0].as_f64().unwrap() - f.longitude_deg).abs() < 1e-9);
        assert!((p[1].as_f64().unwrap() - f.latitude_deg).abs() < 1e-9);
    }
    assert_eq!(gj["features"][2]["properties"]["role"], "poi");
}

#[test]
fn automatic_orbit_keeps_the_whole_island_in_every_frame() {
    let h = Harness::new();
    let run = h
        .atoll(["plan", "Liberty Island", "--out", "liberty.esp"])
        .success();
    assert!(!run.stderr().contains("warning"), "{}", run.stderr());
    let esp = read(&h.path("liberty.esp"));
    assert_eq!(esp.rendered_frames(), 90);
    let poi = esp.frame(0).poi.unwrap();
    let frame = local(poi.latitude_deg, poi.longitude_deg);
    let g = atoll::gazetteer::Gazetteer::embedded();
    let extent = g.locate("Liberty Island").unwrap().extent_m();
    // The island's modelled edge: a circle of its extent at sea level.
    let edge: Vec<_> = (0..32)
        .map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / 32.0;
            Vector3::new(extent / 2.0 * a.cos(), extent / 2.0 * a.sin(), 0.0)
        })
        .collect();
    for (i, cam) in cameras_from_esp(&esp, &frame).iter().enumerate() {
        let (u, v, _) = cam.project(&Vector3::zeros(), 1.0).expect("centre in view");
        assert!((f64::from(u) - 960.0).abs() <= 1.0 && (f64::from(v) - 540.0).abs() <= 1.0);
        for p in &edge {
            assert!(
                cam.project(p, 1.0).is_some(),
                "frame {i}: edge point {p:?} out of view"
            );
        }
        assert!(esp.frame(i).position.height_m > 100.0);
    }
}

#[test]
fn warnings_and_usage_errors() {
    let h = Harness::new();
    let low = h
        .atoll([
            "plan",
            "--lat",
            "-41.2583",
            "--lon",
            "174.8676",
            "--altitude",
            "60",
            "--radius",
            "2000",
            "--out",
            "low.esp",
        ])
        .success();
    assert!(
        low.stderr().contains("warning: too low"),
        "{}",
        low.stderr()
    );
    for (args, what) in [
        (vec!["plan", "--out", "a.esp"], "NAME"),
        (
            vec!["plan", "--lat", "10", "--out", "a.esp"],
            "both --lat and --lon",
        ),
        (
            vec!["plan", "--lat", "10", "--lon", "20", "--out", "a.json"],
            "must end in .esp",
        ),
        (
            vec!["plan", "--lat", "10", "--lon", "20", "--out", "low.esp"],
            "--force",
        ),
        (
            vec![
                "plan", "--lat", "10", "--lon", "20", "--frames", "1", "--out", "b.esp",
            ],
            "frames",
        ),
        (
            vec!["plan", "--lat", "95", "--lon", "20", "--out", "b.esp"],
            "latitude",
        ),
        (
            vec![
                "plan", "--lat", "1", "--lon", "2", "--size", "big", "--out", "b.esp",
            ],
            "WIDTHxHEIGHT",
        ),
    ] {
        let run = h.atoll(&args);
        assert_eq!(run.code(), 2, "{args:?}: {}", run.stderr());
        assert!(run.stderr().contains(what), "{args:?}: {}", run.stderr());
    }
    assert!(!h.path("b.esp").exists());
    let unknown = h.atoll(["plan", "Atlantis Island Nowhere", "--out", "c.esp"]);
    assert_ne!(unknown.code(), 0);
    assert!(
        unknown.stderr().contains("no island named"),
        "{}",
        unknown.stderr()
    );
    // --force overwrites.
    h.atoll([
        "plan", "--lat", "10", "--lon", "20", "--out", "low.esp", "--force",
    ])
    .success();
}

#[test]
fn coordinates_frame_the_island_polygon_under_the_point() {
    let h = Harness::new();
    // A point near Governors Island's western shore: the orbit is centred on the island's
    // polygon, sized from it, and the output says which polygon.
    let run = h
        .atoll([
            "plan", "--lat", "40.6880", "--lon", "-74.0230", "--out", "gov.esp",
        ])
        .success();
    let err = run.stderr();
    assert!(
        err.contains("GSHHG polygon 23131 (Governors Island)"),
        "{err}"
    );
    // The orbit centre is the polygon's box centre (40.6889 N, 74.0197 W), not the point, and
    // the island's size its box diagonal (about 1.8 km), not the 500 m default.
    assert!(
        err.contains("centre 40.6889") && err.contains("-74.0197"),
        "{err}"
    );
    assert!(err.contains("island 1756 m across"), "{err}");
    assert!(h.path("gov.esp").exists() && h.path("gov.path.geojson").exists());
    // On a continent: the point, with a warning.
    let run = h
        .atoll(["plan", "--lat", "10", "--lon", "20", "--out", "chad.esp"])
        .success();
    assert!(
        run.stderr().contains("too large to orbit"),
        "{}",
        run.stderr()
    );
}
