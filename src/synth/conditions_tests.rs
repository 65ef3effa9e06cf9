//! Tests of the optional scene conditions: the depth-scale bias, a neighbouring island, a
//! mainland, pier shapes and beaches (shore height 0).

use super::cloud::{reconstruct_frame, PointmapSetup};
use super::masks::{render_frame, PixelClass};
use super::raycast::cast;
use super::*;
use crate::method::align::Sim3;
use geo::{polygon, Contains, MultiPolygon, Point};
use nalgebra::Vector3;

/// About 220 m × 220 m at 40.69° N, lon/lat.
fn square() -> MultiPolygon<f64> {
    MultiPolygon(vec![
        polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
                 (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)],
    ])
}

/// A small scene configuration: 8 frames at 192 × 108, model width 56.
fn small() -> SynthConfig {
    let mut cfg = SynthConfig {
        orbit: OrbitConfig {
            frames: 8,
            width: 192,
            height: 108,
            ..OrbitConfig::default()
        },
        ..SynthConfig::default()
    };
    cfg.reconstruction.model_width = 56;
    cfg
}

fn down() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -1.0)
}

#[test]
fn depth_bias_scales_every_depth_about_its_camera() {
    let world = build_world(&square(), &WorldConfig::default(), 1).unwrap();
    let orbit = plan_orbit(
        &world,
        &OrbitConfig {
            frames: 4,
            ..OrbitConfig::default()
        },
    )
    .unwrap();
    let clean = SynthConfig {
        clean: true,
        ..SynthConfig::default()
    }
    .effective()
    .reconstruction;
    let exact = ReconstructionConfig {
        keep: 1.0,
        conf_filter_factor: 0.0,
        ..clean
    };
    let biased = ReconstructionConfig {
        depth_bias: 0.01,
        ..exact.clone()
    };
    let cam = &orbit.cameras[1];
    let points = |cfg: &ReconstructionConfig| {
        let setup = PointmapSetup {
            world: &world,
            model_size: [64, 36],
            cfg,
            max_range_m: 1e5,
            seed: 2,
        };
        reconstruct_frame(&setup, cam, &Sim3::identity(), 1).positions
    };
    let (a, b) = (points(&exact), points(&biased));
    assert_eq!(a.len(), b.len());
    let c = cam.pose.centre;
    let mut sea = 0;
    for (p, q) in a.iter().zip(&b) {
        assert!(
            (q - c - 1.01 * (p - c)).norm() < 1e-9 * (p - c).norm(),
            "{p} {q}"
        );
        if p.z.abs() < 1e-9 {
            // The sea comes out the bias × the camera's altitude too low.
            assert!((q.z + 0.01 * c.z).abs() < 1e-6, "{}", q.z);
            sea += 1;
        }
    }
    assert!(sea > 100);
    // The truth predicts the shift; --clean turns the bias off; the range is checked.
    let mut cfg = small();
    cfg.reconstruction.depth_bias = 0.005;
    let s = generate(&square(), &cfg).unwrap();
    let shift = s.truth.depth_bias_sea_shift_m.unwrap();
    assert!(
        (shift + 0.005 * s.truth.orbit.altitude_m).abs() < 1e-9,
        "{shift}"
    );
    assert_eq!(
        SynthConfig {
            clean: true,
            ..cfg.clone()
        }
        .effective()
        .reconstruction
        .depth_bias,
        0.0
    );
    cfg.reconstruction.depth_bias = 0.5;
    assert!(cfg.validate().is_err());
}

#[test]
fn neighbour_is_land_in_the_raster_and_not_in_the_outline() {
    let cfg = WorldConfig {
        neighbour: Some(NeighbourConfig {
            distance_m: 150.0,
            bearing_deg: 90.0,
            area_fraction: 0.5,
        }),
        ..WorldConfig::default()
    };
    let base = build_world(&square(), &WorldConfig::default(), 4).unwrap();
    let w = build_world(&square(), &cfg, 4).unwrap();
    let n = w.neighbour.as_ref().unwrap();
    assert!((n.gap_m - 150.0).abs() < 0.01);
    // The island's land and outline are as without the neighbour.
    assert_eq!(w.outline_area_m2(), base.outline_area_m2());
    assert!((w.land_area_m2() - base.land_area_m2()).abs() < 0.005 * base.land_area_m2());
    let hf = &w.heightfield;
    let cells = hf.area_m2(Label::Neighbour);
    assert!(
        (cells - n.area_m2).abs() < 0.02 * n.area_m2,
        "{cells} {}",
        n.area_m2
    );
    assert!((n.area_m2 - 0.5 * base.outline_area_m2()).abs() < 1e-6 * n.area_m2);
    for k in (0..hf.labels.len()).filter(|k| hf.labels[*k] == Label::Neighbour) {
        let [x, y] = hf.cell_centre(k);
        assert!(!w.outline_enu.contains(&Point::new(x, y)), "{x},{y}");
        assert!(n.outline_enu.contains(&Point::new(x, y)), "{x},{y}");
        assert!(f64::from(hf.heights[k]) >= w.shore_height_m);
        assert!(Label::Neighbour.is_island());
    }
    // The raster covers it, and a ray straight down at its centroid meets it.
    let [cx, cy] = n.centroid_enu_m;
    let hit = cast(hf, &Vector3::new(cx, cy, 500.0), &down()).unwrap();
    assert_eq!(hit.label, Label::Neighbour);
    assert!(hit.t < 500.0 - 0.5 * w.peak_height_m);
    // The island's own top and land height do not include it.
    assert_eq!(w.mean_land_height_m(), {
        let (s, c) = hf
            .heights
            .iter()
            .zip(&hf.labels)
            .filter(|(_, l)| **l == Label::Land)
            .fold((0.0, 0.0), |(s, c), (h, _)| (s + f64::from(*h), c + 1.0));
        s / c
    });
}

#[test]
fn neighbour_is_in_the_masks_and_the_cloud_and_listed_apart_in_the_truth() {
    let mut cfg = small();
    let base = generate(&square(), &cfg).unwrap();
    cfg.world.neighbour = Some(NeighbourConfig {
        distance_m: 100.0,
        ..NeighbourConfig::default()
    });
    let s = generate(&square(), &cfg).unwrap();
    let (a, b) = (base.truth.areas, s.truth.areas);
    assert_eq!(a.outline_geodesic_area_m2, b.outline_geodesic_area_m2);
    assert_eq!(a.outline_planar_area_m2, b.outline_planar_area_m2);
    assert!((a.land_area_cells_m2 - b.land_area_cells_m2).abs() < 0.005 * a.land_area_cells_m2);
    let n = &s.truth.neighbours;
    assert_eq!(n.len(), 1);
    assert!((n[0].distance_m - 100.0).abs() < 0.01 && n[0].bearing_deg == 90.0);
    assert!(n[0].centroid_enu_m[0] > 100.0);
    let seen = &s.truth.mask_surroundings_coverage;
    assert_eq!(seen.len(), 8);
    assert!(seen.iter().any(|c| *c > 0.001), "{seen:?}");
    assert!(s.truth.points.kept_other_land > 0);
    assert!(base.truth.mask_surroundings_coverage.is_empty());
    assert_eq!(base.truth.points.kept_other_land, 0);
}

#[test]
fn mainland_rays_are_land_beyond_the_coast_to_the_frame_borders() {
    let cfg = WorldConfig {
        mainland: Some(MainlandConfig {
            distance_m: 150.0,
            ..MainlandConfig::default()
        }),
        ..WorldConfig::default()
    };
    let w = build_world(&square(), &cfg, 1).unwrap();
    let hf = &w.heightfield;
    let m = hf.mainland.unwrap();
    let north = w
        .outline_enu
        .iter()
        .flat_map(|p| p.exterior().coords())
        .map(|c| c.y)
        .fold(f64::MIN, f64::max);
    assert!((m.coast_offset_m - (north + 150.0)).abs() < 1e-9);
    // Straight down: sea short of the coast, then the slope, then the top, far beyond the raster.
    let y0 = m.coast_offset_m;
    let at = |y: f64| cast(hf, &Vector3::new(10.0, y, 500.0), &down()).unwrap();
    assert_eq!(at(y0 - 1.0).label, Label::Sea);
    let slope = at(y0 + 50.0);
    assert_eq!(slope.label, Label::Mainland);
    assert!(
        (slope.t - (500.0 - 2.0 - 0.1 * 50.0)).abs() < 1e-9,
        "{}",
        slope.t
    );
    let far = at(y0 + 20_000.0);
    assert_eq!((far.label, far.t), (Label::Mainland, 480.0));
    assert!(Label::Mainland.is_island());
    // The camera south of the island sees the mainland beyond it, across the whole frame.
    let orbit = plan_orbit(&w, &small().orbit).unwrap();
    let frame = render_frame(&w, &orbit.cameras[0], false);
    let row = |v: usize| &frame.classes[v * 192..(v + 1) * 192];
    let v = (0..108)
        .find(|v| row(*v).contains(&PixelClass::Surroundings))
        .unwrap();
    assert!(row(v + 2).iter().all(|c| *c == PixelClass::Surroundings));
    assert!(frame.surroundings_coverage() > 0.01);
    assert!(frame.clean_mask().get(0, v as u32 + 2));
    // Cameras must fly above it.
    let high = WorldConfig {
        mainland: Some(MainlandConfig {
            distance_m: 20.0,
            height_m: 900.0,
            slope: 10.0,
            ..MainlandConfig::default()
        }),
        ..WorldConfig::default()
    };
    let w = build_world(&square(), &high, 1).unwrap();
    assert!(plan_orbit(&w, &small().orbit).is_err());
}

#[test]
fn mainland_truth_keeps_the_island_and_records_the_coast() {
    let mut cfg = small();
    let base = generate(&square(), &cfg).unwrap();
    cfg.world.mainland = Some(MainlandConfig {
        distance_m: 120.0,
        bearing_deg: 180.0,
        ..MainlandConfig::default()
    });
    let s = generate(&square(), &cfg).unwrap();
    assert_eq!(s.truth.areas, base.truth.areas);
    let m = s.truth.mainland.unwrap();
    assert_eq!((m.distance_m, m.bearing_deg), (120.0, 180.0));
    assert!(s.truth.mask_surroundings_coverage.iter().any(|c| *c > 0.01));
    assert!(s.truth.points.kept_other_land > 0);
    // The frames are the same cameras: the masks only grow.
    for (a, b) in base.masks.iter().zip(&s.masks) {
        assert!(a.coverage() <= b.coverage() + 0.01);
    }
}

#[test]
fn wide_piers_are_island_in_the_masks_and_not_in_the_land() {
    let narrow = WorldConfig {
        piers: 6,
        ..WorldConfig::default()
    };
    let wide = WorldConfig {
        pier_width_m: Some(12.0),
        ..narrow.clone()
    };
    let none = build_world(&square(), &WorldConfig::default(), 7).unwrap();
    let a = build_world(&square(), &narrow, 7).unwrap();
    let b = build_world(&square(), &wide, 7).unwrap();
    let (pa, pb) = (
        a.heightfield.area_m2(Label::Pier),
        b.heightfield.area_m2(Label::Pier),
    );
    // The same piers (same draws), three times as wide.
    assert!(pb > 2.5 * pa && pb > 6.0 * 12.0 * 20.0, "{pa} {pb}");
    assert_eq!(b.land_area_m2(), a.land_area_m2());
    let fixed = WorldConfig {
        pier_length_m: Some([30.0, 30.0]),
        ..wide.clone()
    };
    let c = build_world(&square(), &fixed, 7).unwrap();
    assert!(c.piers == 6 && c.heightfield.area_m2(Label::Pier) > 0.0);
    assert_eq!(b.land_area_m2(), none.land_area_m2());
    // The piers show in the clean masks of the same cameras.
    let orbit = plan_orbit(&none, &small().orbit).unwrap();
    let cover = |w: &World| {
        render_frame(w, &orbit.cameras[3], false)
            .clean_mask()
            .coverage()
    };
    assert!(
        cover(&b) > cover(&none) + 0.002,
        "{} {}",
        cover(&b),
        cover(&none)
    );
    let bad = WorldConfig {
        pier_width_m: Some(0.1),
        ..WorldConfig::default()
    };
    let cfg = SynthConfig {
        world: bad,
        ..SynthConfig::default()
    };
    assert!(cfg.validate().is_err());
}

#[test]
fn beach_land_meets_the_water_at_the_outline() {
    // A land column of height 0 is land where the ray meets the sea plane (here the only land:
    // the sea plane is all the ray meets).
    let mut l = vec![Label::Sea; 16];
    l[5] = Label::Land;
    let hf = Heightfield::new([0.0, 0.0], 1.0, 4, 4, vec![0.0; 16], l).unwrap();
    let hit = cast(&hf, &Vector3::new(1.5, 1.5, 10.0), &down()).unwrap();
    assert_eq!((hit.label, hit.t), (Label::Land, 10.0));
    // Oblique rays, whatever the rounding of their height at the sea plane.
    for k in 0..400 {
        let o = Vector3::new(-3.0 + 0.01 * k as f64, -2.0, 3.0 + 0.37 * k as f64);
        let target = Vector3::new(1.05 + 0.002 * k as f64, 1.95 - 0.002 * k as f64, 0.0);
        let hit = cast(&hf, &o, &(target - o).normalize()).unwrap();
        assert_eq!(hit.label, Label::Land, "{k}");
    }
    assert_eq!(
        cast(&hf, &Vector3::new(0.5, 1.5, 10.0), &down())
            .unwrap()
            .label,
        Label::Sea
    );
    // With shore height 0 every land cell is land to a ray from above, piers stand 1 m high.
    let cfg = WorldConfig {
        shore_height_m: 0.0,
        piers: 3,
        ..WorldConfig::default()
    };
    let w = build_world(&square(), &cfg, 2).unwrap();
    let hf = &w.heightfield;
    for k in 0..hf.labels.len() {
        if hf.labels[k] == Label::Sea {
            continue;
        }
        let [x, y] = hf.cell_centre(k);
        let hit = cast(hf, &Vector3::new(x, y, 100.0), &down()).unwrap();
        assert_eq!(hit.label, hf.labels[k], "{x},{y}");
        if hf.labels[k] == Label::Pier {
            assert_eq!(hf.heights[k], 1.0);
        }
    }
    assert!(w.piers > 0);
}

#[test]
fn default_configuration_writes_none_of_the_new_keys() {
    let text = serde_json::to_string(&SynthConfig::default()).unwrap();
    for key in [
        "depth_bias",
        "neighbour",
        "mainland",
        "pier_width_m",
        "pier_length_m",
        "pier_deck_m",
    ] {
        assert!(!text.contains(key), "{key}");
    }
    let mut cfg = SynthConfig::default();
    cfg.world.neighbour = Some(NeighbourConfig::default());
    cfg.world.mainland = Some(MainlandConfig::default());
    cfg.world.pier_width_m = Some(10.0);
    cfg.reconstruction.depth_bias = 0.004;
    let back: SynthConfig = serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
    assert_eq!(back, cfg);
    for bad in [
        |c: &mut SynthConfig| c.world.neighbour.as_mut().unwrap().distance_m = 0.0,
        |c: &mut SynthConfig| c.world.neighbour.as_mut().unwrap().area_fraction = 0.0,
        |c: &mut SynthConfig| c.world.mainland.as_mut().unwrap().slope = 0.0,
        |c: &mut SynthConfig| c.world.mainland.as_mut().unwrap().height_m = -1.0,
        |c: &mut SynthConfig| c.world.pier_length_m = Some([50.0, 20.0]),
    ] {
        let mut c = cfg.clone();
        assert!(c.validate().is_ok());
        bad(&mut c);
        assert!(c.validate().is_err());
    }
}
