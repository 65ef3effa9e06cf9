//! VGGT's camera encoding and outputs mapped onto a [`ChunkPrediction`]: the 9-value pose
//! encoding (`absT_quaR_FoV`: translation, quaternion x y z w, field of view h and w) of a
//! world-to-camera extrinsic `[R|t]` (OpenCV axes, the chunk's first frame as the world, as in
//! VGGT's `pose_encoding_to_extri_intri`), depth unprojection, and VGGT's confidences.

use crate::method::camera::Pose;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Values per frame of VGGT's `pose_enc`.
pub const POSE_ENCODING_LEN: usize = 9;

/// A camera decoded from one frame's pose encoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodedCamera {
    /// Camera-to-world pose (OpenCV axes) in the chunk's world, the first frame's camera.
    pub pose: Pose,
    /// Pinhole `[fx, fy, cx, cy]` at the model input size, principal point at the centre.
    pub intrinsics: [f64; 4],
}

/// Decodes one frame's pose encoding at the model input size `width × height` (pixels):
/// the extrinsic `[R|t]` maps world to camera (`x_cam = R·x_world + t`), so the pose is its
/// inverse; `fy = (H/2) / tan(fov_h/2)`, `fx = (W/2) / tan(fov_w/2)`, centre `(W/2, H/2)`.
/// The quaternion is normalised first. `None` when a value is not finite, the quaternion is
/// zero or a field of view is outside (0, π).
///
/// ```
/// use atoll::method::reconstruct::decode_pose_encoding;
/// let half = std::f64::consts::FRAC_PI_2; // 90° fields of view
/// let cam = decode_pose_encoding(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, half, half], 56, 28).unwrap();
/// assert_eq!(cam.pose.centre, nalgebra::Vector3::zeros());
/// assert!((cam.intrinsics[0] - 28.0).abs() < 1e-9 && (cam.intrinsics[1] - 14.0).abs() < 1e-9);
/// ```
pub fn decode_pose_encoding(
    enc: &[f64; POSE_ENCODING_LEN],
    width: usize,
    height: usize,
) -> Option<DecodedCamera> {
    if !enc.iter().all(|v| v.is_finite()) {
        return None;
    }
    let q = Quaternion::new(enc[6], enc[3], enc[4], enc[5]);
    if q.norm() < 1e-12 {
        return None;
    }
    let (fov_h, fov_w) = (enc[7], enc[8]);
    let pi = std::f64::consts::PI;
    if !(fov_h > 0.0 && fov_h < pi && fov_w > 0.0 && fov_w < pi) {
        return None;
    }
    let r: Matrix3<f64> = UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner();
    let t = Vector3::new(enc[0], enc[1], enc[2]);
    let rotation = r.transpose();
    let pose = Pose {
        rotation,
        centre: -(rotation * t),
    };
    let (w, h) = (width as f64, height as f64);
    let fy = (h / 2.0) / (fov_h / 2.0).tan();
    let fx = (w / 2.0) / (fov_w / 2.0).tan();
    Some(DecodedCamera {
        pose,
        intrinsics: [fx, fy, w / 2.0, h / 2.0],
    })
}

/// The pose encoding of a camera-to-world `pose` (a rotation, no scale) with focal lengths
/// `fx`, `fy` at `width × height` pixels: the inverse of [`decode_pose_encoding`], as VGGT's
/// `extri_intri_to_pose_encoding` writes it (the quaternion with w ≥ 0).
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::method::reconstruct::{decode_pose_encoding, encode_pose};
/// let pose = Pose { rotation: nalgebra::Matrix3::identity(), centre: nalgebra::Vector3::new(1.0, 2.0, 3.0) };
/// let enc = encode_pose(&pose, 30.0, 30.0, 56, 28);
/// let back = decode_pose_encoding(&enc, 56, 28).unwrap();
/// assert!((back.pose.centre - pose.centre).norm() < 1e-12);
/// ```
pub fn encode_pose(
    pose: &Pose,
    fx: f64,
    fy: f64,
    width: usize,
    height: usize,
) -> [f64; POSE_ENCODING_LEN] {
    let r = pose.rotation.transpose();
    let t = -(r * pose.centre);
    let mut q = UnitQuaternion::from_matrix(&r).into_inner();
    if q.w < 0.0 {
        q = -q;
    }
    let fov_h = 2.0 * ((height as f64 / 2.0) / fy).atan();
    let fov_w = 2.0 * ((width as f64 / 2.0) / fx).atan();
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w, fov_h, fov_w]
}

/// VGGT's confidence (`1 + exp(x)`, at least 1, higher is surer) as the logit that atoll's
/// merge and filter read through [`super::sigmoid`]: `ln(c)`, so `sigmoid = c / (1 + c)`
/// (½ at VGGT's floor of 1, → 1 as the confidence grows). Non-positive or non-finite values
/// get −∞ (weight 0).
///
/// ```
/// use atoll::method::reconstruct::{sigmoid, vggt_conf_logit};
/// assert_eq!(sigmoid(vggt_conf_logit(1.0)), 0.5);
/// assert_eq!(sigmoid(vggt_conf_logit(0.0)), 0.0);
/// ```
pub fn vggt_conf_logit(conf: f32) -> f32 {
    if conf > 0.0 && conf.is_finite() {
        conf.ln()
    } else {
        f32::NEG_INFINITY
    }
}

/// World points of one frame from its z-depth map (`width × height`, row-major), its
/// camera-to-world `pose` and pinhole `[fx, fy, cx, cy]` (pixel centres at `i + 0.5`, atoll's
/// convention): `pose · (d·(u − cx)/fx, d·(v − cy)/fy, d)`.
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::method::reconstruct::unproject_depth;
/// let pose = Pose { rotation: nalgebra::Matrix3::identity(), centre: nalgebra::Vector3::zeros() };
/// let p = unproject_depth(&[2.0], &pose, [1.0, 1.0, 0.5, 0.5], 1, 1);
/// assert_eq!(p, vec![[0.0, 0.0, 2.0]]);
/// ```
pub fn unproject_depth(
    depth: &[f32],
    pose: &Pose,
    intrinsics: [f64; 4],
    width: usize,
    height: usize,
) -> Vec<[f32; 3]> {
    let [fx, fy, cx, cy] = intrinsics;
    let mut out = Vec::with_capacity(width * height);
    for (i, &d) in depth.iter().enumerate().take(width * height) {
        let (u, v) = ((i % width) as f64 + 0.5, (i / width) as f64 + 0.5);
        let d = f64::from(d);
        let cam = Vector3::new(d * (u - cx) / fx, d * (v - cy) / fy, d);
        let w = pose.camera_to_world(&cam);
        out.push([w.x as f32, w.y as f32, w.z as f32]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn a_pose_round_trips_through_the_pose_encoding() {
        for (k, axis) in [
            Vector3::new(0.3, -0.8, 0.5),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 0.2, -0.1),
        ]
        .iter()
        .enumerate()
        {
            // Angles up to nearly π, where the quaternion's w is small.
            for angle in [0.0, 0.4, 2.0, 3.1] {
                let rotation = Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(*axis),
                    angle + 0.01 * k as f64,
                )
                .into_inner();
                let pose = Pose {
                    rotation,
                    centre: Vector3::new(120.0, -35.5, 300.25),
                };
                let enc = encode_pose(&pose, 40.0, 38.0, 56, 28);
                let back = decode_pose_encoding(&enc, 56, 28).unwrap();
                assert!((back.pose.rotation - rotation).norm() < 1e-6, "{angle}");
                assert!((back.pose.centre - pose.centre).norm() < 1e-6, "{angle}");
                for (got, want) in back.intrinsics.iter().zip([40.0, 38.0, 28.0, 14.0]) {
                    assert!((got - want).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn the_extrinsic_is_world_to_camera() {
        // A camera at (0, 0, −5) looking along +z: the world origin is 5 in front of it.
        let enc = [0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let cam = decode_pose_encoding(&enc, 14, 14).unwrap();
        assert!((cam.pose.centre - Vector3::new(0.0, 0.0, -5.0)).norm() < 1e-12);
        assert!(decode_pose_encoding(&[0.0; 9], 14, 14).is_none());
        let mut bad = enc;
        bad[7] = f64::NAN;
        assert!(decode_pose_encoding(&bad, 14, 14).is_none());
    }

    #[test]
    fn depth_unprojects_onto_the_points_it_came_from() {
        let pose = Pose {
            rotation: Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner(),
            centre: Vector3::new(10.0, 20.0, 30.0),
        };
        let k = [30.0, 31.0, 7.0, 3.5];
        let (w, h) = (14, 7);
        let depth: Vec<f32> = (0..w * h).map(|i| 5.0 + 0.1 * i as f32).collect();
        let pts = unproject_depth(&depth, &pose, k, w, h);
        for (i, p) in pts.iter().enumerate() {
            let x = Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let c = pose.world_to_camera(&x);
            let (u, v) = (k[0] * c.x / c.z + k[2], k[1] * c.y / c.z + k[3]);
            assert!((c.z - f64::from(depth[i])).abs() < 1e-4);
            assert!((u - ((i % w) as f64 + 0.5)).abs() < 1e-4);
            assert!((v - ((i / w) as f64 + 0.5)).abs() < 1e-4);
        }
    }
}
