//! Similarity transforms of 3-D space: `y = c·R·x + t`.

use crate::method::camera::Pose;
use nalgebra::{Matrix3, Matrix4, Vector3};
use rayon::prelude::*;

/// A similarity transform `y = scale · rotation · x + translation`.
///
/// In atoll it maps the reconstruction's arbitrary frame onto local ENU metres: `scale` is metres
/// per reconstruction unit, `rotation` a proper rotation (det = +1), `translation` in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sim3 {
    /// Uniform scale, destination units per source unit (positive).
    pub scale: f64,
    /// Proper rotation (orthonormal, det = +1).
    pub rotation: Matrix3<f64>,
    /// Translation, destination units.
    pub translation: Vector3<f64>,
}

impl Default for Sim3 {
    fn default() -> Sim3 {
        Sim3::identity()
    }
}

impl Sim3 {
    /// The identity transform.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use nalgebra::Vector3;
    /// let p = Vector3::new(1.0, 2.0, 3.0); // any units
    /// assert_eq!(Sim3::identity().apply(&p), p);
    /// ```
    pub fn identity() -> Sim3 {
        Sim3 {
            scale: 1.0,
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// Maps a point: `scale · rotation · p + translation`.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use nalgebra::{Matrix3, Vector3};
    /// // Reconstruction units → ENU metres: 2 m per unit, then 10 m east.
    /// let s = Sim3 { scale: 2.0, rotation: Matrix3::identity(), translation: Vector3::new(10.0, 0.0, 0.0) };
    /// assert_eq!(s.apply(&Vector3::new(1.0, 1.0, 0.0)), Vector3::new(12.0, 2.0, 0.0));
    /// ```
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.scale * (self.rotation * p) + self.translation
    }

    /// Maps an `f32` point (a cloud position), computing in `f64`.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use nalgebra::{Matrix3, Vector3};
    /// let s = Sim3 { scale: 0.5, rotation: Matrix3::identity(), translation: Vector3::zeros() };
    /// assert_eq!(s.apply_f32(&[2.0, 4.0, -6.0]), [1.0, 2.0, -3.0]); // metres
    /// ```
    pub fn apply_f32(&self, p: &[f32; 3]) -> [f32; 3] {
        let q = self.apply(&Vector3::new(
            f64::from(p[0]),
            f64::from(p[1]),
            f64::from(p[2]),
        ));
        [q.x as f32, q.y as f32, q.z as f32]
    }

    /// Maps every point of a cloud in place, in parallel (same arithmetic as [`Sim3::apply_f32`]).
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use nalgebra::{Matrix3, Vector3};
    /// let s = Sim3 { scale: 1.0, rotation: Matrix3::identity(), translation: Vector3::new(0.0, 0.0, 5.0) };
    /// let mut pts = vec![[0.0f32; 3]; 4];
    /// s.apply_f32_in_place(&mut pts); // metres
    /// assert!(pts.iter().all(|p| *p == [0.0, 0.0, 5.0]));
    /// ```
    pub fn apply_f32_in_place(&self, points: &mut [[f32; 3]]) {
        points.par_iter_mut().for_each(|p| *p = self.apply_f32(p));
    }

    /// The inverse transform: `x = (1/scale) · rotationᵀ · (y − translation)`.
    ///
    /// `scale` must be non-zero (every fitted [`Sim3`] has a positive scale); a zero scale gives
    /// infinite entries rather than a panic.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use nalgebra::{Rotation3, Vector3};
    /// let s = Sim3 {
    ///     scale: 3.0,
    ///     rotation: *Rotation3::from_euler_angles(0.1, 0.2, 0.3).matrix(),
    ///     translation: Vector3::new(1.0, -2.0, 0.5),
    /// };
    /// let p = Vector3::new(4.0, 5.0, 6.0);
    /// assert!((s.inverse().apply(&s.apply(&p)) - p).norm() < 1e-12);
    /// ```
    pub fn inverse(&self) -> Sim3 {
        let inv_scale = 1.0 / self.scale;
        let rt = self.rotation.transpose();
        Sim3 {
            scale: inv_scale,
            rotation: rt,
            translation: -(inv_scale * (rt * self.translation)),
        }
    }

    /// `self ∘ other`: first `other`, then `self`, so that
    /// `a.compose(&b).apply(p) == a.apply(&b.apply(p))`.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use nalgebra::{Matrix3, Vector3};
    /// let a = Sim3 { scale: 2.0, rotation: Matrix3::identity(), translation: Vector3::new(1.0, 0.0, 0.0) };
    /// let b = Sim3 { scale: 3.0, rotation: Matrix3::identity(), translation: Vector3::new(0.0, 1.0, 0.0) };
    /// let p = Vector3::new(1.0, 1.0, 1.0);
    /// assert_eq!(a.compose(&b).apply(&p), a.apply(&b.apply(&p)));
    /// ```
    pub fn compose(&self, other: &Sim3) -> Sim3 {
        Sim3 {
            scale: self.scale * other.scale,
            rotation: self.rotation * other.rotation,
            translation: self.scale * (self.rotation * other.translation) + self.translation,
        }
    }

    /// Maps a camera-to-world pose: `rotation_new = R · rotation_orig`,
    /// `centre_new = c · R · centre_orig + t`.
    ///
    /// A reconstruction's pose matrix may carry a uniform scale (or slight non-orthogonality) in
    /// its rotation block; since a camera's axes are unit vectors, that block is first replaced by
    /// its nearest proper rotation (the polar factor `U·S·Vᵀ` of its SVD, with `S` flipping the
    /// last axis when the block is a reflection), so the result is always a rigid pose. A
    /// rotation block with non-finite entries is passed through unchanged.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// use atoll::method::camera::Pose;
    /// use nalgebra::{Matrix3, Vector3};
    /// let s = Sim3 { scale: 10.0, rotation: Matrix3::identity(), translation: Vector3::new(0.0, 0.0, 100.0) };
    /// // A pose whose rotation block carries a scale of 0.5 (a similarity from the reconstruction).
    /// let pose = Pose { rotation: Matrix3::identity() * 0.5, centre: Vector3::new(1.0, 0.0, 0.0) };
    /// let out = s.apply_pose(&pose);
    /// assert!((out.rotation - Matrix3::identity()).norm() < 1e-12);
    /// assert_eq!(out.centre, Vector3::new(10.0, 0.0, 100.0)); // ENU metres
    /// ```
    pub fn apply_pose(&self, pose: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * nearest_rotation(&pose.rotation),
            centre: self.apply(&pose.centre),
        }
    }

    /// The 4×4 homogeneous matrix `[c·R t; 0 1]`.
    ///
    /// ```
    /// use atoll::method::align::Sim3;
    /// let m = Sim3::identity().to_matrix();
    /// assert_eq!(m, nalgebra::Matrix4::identity());
    /// ```
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(self.rotation * self.scale));
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }
}

/// The proper rotation nearest to `m` in the Frobenius norm (polar factor with a determinant
/// fix); `m` itself when it is already orthonormal to 1e-12 or cannot be decomposed.
pub(crate) fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    let gram_error = (m.transpose() * m - Matrix3::identity()).amax();
    if gram_error <= 1e-12 && m.determinant() > 0.0 {
        return *m;
    }
    if !m.iter().all(|v| v.is_finite()) {
        return *m;
    }
    let Some(svd) = m.try_svd(true, true, f64::EPSILON, 1000) else {
        return *m;
    };
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return *m;
    };
    let mut s = Matrix3::identity();
    if u.determinant() * v_t.determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    u * s * v_t
}
