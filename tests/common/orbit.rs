//! The test orbit of tests/models/orbit.json (the truth the tiny ONNX graphs hold), its frames
//! rendered (island green, sea blue, red = frame index) and its GES tracking export, shared by
//! tests/onnx.rs and tests/sam.rs.

use super::{read_json, repo_root};
use atoll::io::ges::{matrix_to_euler_xyz_deg, write_tracking, TrackedFrame, Tracking};
use atoll::method::geodesy::{Geodetic, LocalFrame};
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::path::{Path, PathBuf};

/// Frame size of the rendered test frames (2:1, so a 56 px model keeps the aspect exactly).
pub const FRAME_W: u32 = 224;
pub const FRAME_H: u32 = 112;

/// The truth of the test graphs: the cameras (camera-to-world, ENU metres) and the island disc.
pub struct Orbit {
    pub fov_vertical_deg: f64,
    pub island_radius_m: f64,
    pub origin: Geodetic,
    pub poses: Vec<Matrix4<f64>>,
}

/// tests/models/orbit.json.
pub fn orbit() -> Orbit {
    let v = read_json(&repo_root().join("tests/models/orbit.json"));
    let poses = v["poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let m: Vec<f64> = p
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            Matrix4::from_row_slice(&m)
        })
        .collect();
    Orbit {
        fov_vertical_deg: v["fov_vertical_deg"].as_f64().unwrap(),
        island_radius_m: v["island_radius_m"].as_f64().unwrap(),
        origin: Geodetic {
            latitude_deg: v["origin"]["latitude"].as_f64().unwrap(),
            longitude_deg: v["origin"]["longitude"].as_f64().unwrap(),
            height_m: v["origin"]["height_m"].as_f64().unwrap(),
        },
        poses,
    }
}

/// A committed test model.
pub fn model(name: &str) -> PathBuf {
    repo_root().join("tests/models").join(name)
}

/// Whether pixel position (u, v) (pixel centres at +0.5) of camera `pose` sees the island disc
/// centred at ENU `centre` (metres).
pub fn island_pixel(o: &Orbit, pose: &Matrix4<f64>, centre: [f64; 2], u: f64, v: f64) -> bool {
    let f = f64::from(FRAME_H) / (2.0 * (o.fov_vertical_deg.to_radians() / 2.0).tan());
    let r: Matrix3<f64> = pose.fixed_view::<3, 3>(0, 0).into();
    let c: Vector3<f64> = pose.fixed_view::<3, 1>(0, 3).into();
    let d = r * Vector3::new(
        (u - f64::from(FRAME_W) / 2.0) / f,
        (v - f64::from(FRAME_H) / 2.0) / f,
        1.0,
    );
    let p = c + (-c.z / d.z) * d;
    (p.x - centre[0]).hypot(p.y - centre[1]) < o.island_radius_m
}

/// Renders frames 0..n into `dir` (red = index, the island at `centre` green, sea blue).
pub fn render_frames(o: &Orbit, dir: &Path, n: usize, centre: [f64; 2]) {
    std::fs::create_dir_all(dir).unwrap();
    for (i, pose) in o.poses.iter().enumerate().take(n) {
        let img = image::RgbImage::from_fn(FRAME_W, FRAME_H, |u, v| {
            let island = island_pixel(o, pose, centre, f64::from(u) + 0.5, f64::from(v) + 0.5);
            image::Rgb(if island {
                [i as u8, 200, 40]
            } else {
                [i as u8, 40, 200]
            })
        });
        img.save(dir.join(format!("frame_{i:04}.png"))).unwrap();
    }
}

/// The GES tracking export of frames 0..n, named `name`, at `path`.
pub fn write_orbit_tracking(o: &Orbit, path: &Path, n: usize, name: &str) {
    let frame = LocalFrame::new(o.origin);
    let enu_to_ecef = frame.ecef_to_enu_rotation().transpose();
    let frames = o
        .poses
        .iter()
        .take(n)
        .map(|m| {
            let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
            let c: Vector3<f64> = m.fixed_view::<3, 1>(0, 3).into();
            TrackedFrame {
                coordinate: frame.enu_to_geodetic(&c),
                rotation_deg: matrix_to_euler_xyz_deg(&(enu_to_ecef * r)),
                fov_vertical_deg: o.fov_vertical_deg,
            }
        })
        .collect();
    let t = Tracking {
        name: name.into(),
        width: FRAME_W,
        height: FRAME_H,
        frame_rate: 30.0,
        frames,
    };
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    write_tracking(std::fs::File::create(path).unwrap(), &t).unwrap();
}
