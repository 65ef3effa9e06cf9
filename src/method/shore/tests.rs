//! A raised disc island (a cylinder with a vertical sea wall) seen from an orbit, with masks
//! rendered exactly by ray casting: the shore refinement must put the coastline back on the wall
//! from a traced coastline 3 m too far out, and only because it votes from the sea side.

use super::*;
use crate::method::camera::{Camera, Intrinsics, Pose};
use crate::method::coastline::{trace, CoastlineConfig};
use crate::method::mask::Mask;
use geo::{Area, LineString, Polygon};
use nalgebra::{Matrix3, Vector3};

const RADIUS_M: f64 = 60.0;
const WALL_M: f64 = 5.0;

fn look_at(centre: Vector3<f64>, target: Vector3<f64>) -> Matrix3<f64> {
    let f = (target - centre).normalize();
    let r = Vector3::z().cross(&f).normalize();
    let d = f.cross(&r);
    Matrix3::from_columns(&[r, d, f])
}

/// Whether the ray from `c` along `d` hits the cylinder (radius, 0..WALL_M) before the sea.
fn hits_island(c: &Vector3<f64>, d: &Vector3<f64>) -> bool {
    if d.z >= 0.0 {
        return false;
    }
    let t_top = (WALL_M - c.z) / d.z;
    let top = c + d * t_top;
    if top.x.hypot(top.y) <= RADIUS_M {
        return true;
    }
    // The wall: |c.xy + t d.xy| = R, the nearer root, between the top and the sea.
    let (a, b, cc) = (
        d.x * d.x + d.y * d.y,
        2.0 * (c.x * d.x + c.y * d.y),
        c.x * c.x + c.y * c.y - RADIUS_M * RADIUS_M,
    );
    let disc = b * b - 4.0 * a * cc;
    if a <= 0.0 || disc < 0.0 {
        return false;
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    let z = c.z + t * d.z;
    t > 0.0 && (0.0..=WALL_M).contains(&z)
}

fn orbit(frames: usize) -> (Vec<Camera>, Vec<Mask>) {
    let (w, h) = (320u32, 240u32);
    let mut cams = Vec::new();
    let mut masks = Vec::new();
    for k in 0..frames {
        let a = k as f64 / frames as f64 * std::f64::consts::TAU;
        let centre = Vector3::new(250.0 * a.cos(), 250.0 * a.sin(), 200.0);
        let rotation = look_at(centre, Vector3::zeros());
        let cam = Camera {
            intrinsics: Intrinsics::from_vertical_fov(40.0, w, h),
            pose: Pose { rotation, centre },
        };
        let k = &cam.intrinsics;
        let mut m = Mask::empty(w, h);
        for v in 0..h {
            for u in 0..w {
                let ray = rotation
                    * Vector3::new(
                        (f64::from(u) + 0.5 - k.cx) / k.fx,
                        (f64::from(v) + 0.5 - k.cy) / k.fy,
                        1.0,
                    );
                if hits_island(&centre, &ray) {
                    m.set(u, v, true);
                }
            }
        }
        cams.push(cam);
        masks.push(m);
    }
    (cams, masks)
}

fn disc(radius: f64) -> MultiPolygon<f64> {
    let ring: Vec<(f64, f64)> = (0..=180)
        .map(|k| {
            let a = k as f64 / 180.0 * std::f64::consts::TAU;
            (radius * a.cos(), radius * a.sin())
        })
        .collect();
    MultiPolygon(vec![Polygon::new(LineString::from(ring), vec![])])
}

fn disc_field(radius: f64) -> Raster<f32> {
    let spec = GridSpec {
        origin_x_m: -90.0,
        origin_y_m: -90.0,
        cell_size_m: 1.0,
        cols: 180,
        rows: 180,
    };
    let mut f = Raster::filled(spec, 0.0f32);
    for r in 0..spec.rows {
        for c in 0..spec.cols {
            let [x, y] = spec.cell_centre(c, r);
            if x.hypot(y) < radius {
                f.data[spec.index(c, r)] = 1.0;
            }
        }
    }
    f
}

/// The area traced at 0.5 on the refined field, m².
fn refined_area(cfg: &ShoreConfig, views: &ShoreViews<'_>) -> (f64, ShoreReport) {
    let traced = 63.0;
    let (fine, report) = refine_shore(
        &disc_field(traced),
        0.5,
        &disc(traced),
        &|_, _| 0.0,
        views,
        cfg,
    )
    .unwrap();
    let coast = trace(&fine, &CoastlineConfig::default()).unwrap();
    (coast.multipolygon().unsigned_area(), report)
}

#[test]
fn puts_the_coastline_back_on_the_wall() {
    let (cams, masks) = orbit(36);
    let cfg = ShoreConfig {
        step_m: Some(0.5),
        ..ShoreConfig::default()
    };
    let views = ShoreViews {
        cameras: &cams,
        masks: &masks,
    };
    let (area, report) = refined_area(&cfg, &views);
    let truth = std::f64::consts::PI * RADIUS_M * RADIUS_M;
    let traced = std::f64::consts::PI * 63.0 * 63.0;
    // The traced disc is 10 % too large; the refined one within 1 % (the mask pixels are about
    // 0.45 m on the ground here).
    assert!((traced / truth - 1.0) > 0.09);
    assert!(
        (area / truth - 1.0).abs() < 0.01,
        "refined {area:.0} m² against {truth:.0} m²"
    );
    assert!(report.probes_decided > report.probes / 2, "{report:?}");
    assert!(report.probes_flipped > 0);
    assert!(report.median_views >= 5);
}

#[test]
fn votes_only_from_the_sea_side() {
    // Every frame voting: from across the island the wall hides the water just outside it
    // (5 m of wall at 39° elevation hides about 6 m), so the shore moves out.
    let (cams, masks) = orbit(36);
    let sea_side = ShoreConfig {
        step_m: Some(0.5),
        ..ShoreConfig::default()
    };
    let every = ShoreConfig {
        max_bearing_deg: 180.0,
        ..sea_side.clone()
    };
    let views = ShoreViews {
        cameras: &cams,
        masks: &masks,
    };
    let (a_sea, _) = refined_area(&sea_side, &views);
    let (a_all, _) = refined_area(&every, &views);
    let truth = std::f64::consts::PI * RADIUS_M * RADIUS_M;
    assert!(
        a_all / truth - 1.0 > 0.03 && a_all > a_sea,
        "every frame {a_all:.0} m², sea side {a_sea:.0} m², truth {truth:.0} m²"
    );
}

#[test]
fn refuses_cameras_and_masks_that_disagree() {
    let (cams, mut masks) = orbit(4);
    masks.pop();
    let views = ShoreViews {
        cameras: &cams,
        masks: &masks,
    };
    let r = refine_shore(
        &disc_field(63.0),
        0.5,
        &disc(63.0),
        &|_, _| 0.0,
        &views,
        &ShoreConfig::default(),
    );
    assert!(matches!(
        r,
        Err(ShoreError::FrameCounts {
            cameras: 4,
            masks: 3
        })
    ));
}

#[test]
fn the_band_grows_where_the_masks_call_its_edge_land() {
    // The points traced the disc 15 m inside its wall, beyond the 8 m band: the masks call the
    // band's outer edge land, so the band grows there until they call it water.
    let (cams, masks) = orbit(36);
    let views = ShoreViews {
        cameras: &cams,
        masks: &masks,
    };
    let refine = |cfg: &ShoreConfig| {
        let (fine, report) = refine_shore(
            &disc_field(45.0),
            0.5,
            &disc(45.0),
            &|_, _| 0.0,
            &views,
            cfg,
        )
        .unwrap();
        let coast = trace(&fine, &CoastlineConfig::default()).unwrap();
        (coast.multipolygon().unsigned_area(), report)
    };
    let cfg = ShoreConfig {
        step_m: Some(0.5),
        ..ShoreConfig::default()
    };
    let truth = std::f64::consts::PI * RADIUS_M * RADIUS_M;
    let (grown, report) = refine(&cfg);
    assert!(
        report.grown_probes > 0 && report.grown_m >= 8.0,
        "{report:?}"
    );
    assert!(
        (grown / truth - 1.0).abs() < 0.01,
        "grown {grown:.0} m² against {truth:.0} m²"
    );
    // Capped at the band, the shore stops at its edge, 7 m short.
    let (capped, report) = refine(&ShoreConfig {
        max_growth_m: 0.0,
        ..cfg
    });
    assert_eq!(report.grown_probes, 0);
    assert!(capped / truth - 1.0 < -0.15, "capped {capped:.0} m²");
}
