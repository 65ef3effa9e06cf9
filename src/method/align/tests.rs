use super::*;
use crate::method::camera::Pose;
use nalgebra::{Quaternion, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn random_rotation(rng: &mut ChaCha8Rng) -> Matrix3<f64> {
    let n = Normal::new(0.0, 1.0).unwrap();
    let q = Quaternion::new(n.sample(rng), n.sample(rng), n.sample(rng), n.sample(rng));
    *UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .matrix()
}

fn random_sim3(rng: &mut ChaCha8Rng) -> Sim3 {
    let scale = 10f64.powf(rng.gen_range(-3.0..3.0));
    let t = Vector3::new(
        rng.gen_range(-1e3..1e3),
        rng.gen_range(-1e3..1e3),
        rng.gen_range(-1e3..1e3),
    );
    Sim3 {
        scale,
        rotation: random_rotation(rng),
        translation: t,
    }
}

fn random_points(rng: &mut ChaCha8Rng, n: usize, half_side: f64) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|_| {
            Vector3::new(
                rng.gen_range(-half_side..half_side),
                rng.gen_range(-half_side..half_side),
                rng.gen_range(-half_side..half_side),
            )
        })
        .collect()
}

/// Relative agreement of two transforms: scale, rotation entries, and translation relative to
/// the size of the mapped data.
fn assert_close(got: &Sim3, want: &Sim3, data_size: f64, tol: f64) {
    assert!(
        ((got.scale - want.scale) / want.scale).abs() < tol,
        "scale {} vs {}",
        got.scale,
        want.scale
    );
    let dr = (got.rotation - want.rotation).amax();
    assert!(dr < tol, "rotation differs by {dr}");
    let dt = (got.translation - want.translation).norm();
    let size = want.translation.norm() + want.scale * data_size;
    assert!(dt < tol * size, "translation differs by {dt} (size {size})");
}

fn assert_proper_rotation(r: &Matrix3<f64>) {
    assert!(
        (r.determinant() - 1.0).abs() < 1e-12,
        "det = {}",
        r.determinant()
    );
    assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-12);
}

#[test]
fn recovers_random_sim3_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..50 {
        let truth = random_sim3(&mut rng);
        let n = rng.gen_range(3..100);
        let half_side = rng.gen_range(0.01..100.0);
        let src = random_points(&mut rng, n, half_side);
        let size = src.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
        let got = umeyama(&src, &dst).unwrap();
        assert_close(&got, &truth, size, 1e-9);
        assert_proper_rotation(&got.rotation);
        // And the reverse fit is the inverse transform.
        let back = umeyama(&dst, &src).unwrap();
        assert_close(
            &back,
            &truth.inverse(),
            truth.scale * size + truth.translation.norm(),
            1e-9,
        );
    }
}

#[test]
fn recovers_random_sim3_with_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..20 {
        let truth = random_sim3(&mut rng);
        let src = random_points(&mut rng, 300, 5.0);
        // Noise of 1e-3 of the mapped spread (≈ 2.9 units · scale).
        let sigma = 1e-3 * 2.9 * truth.scale;
        let noise = Normal::new(0.0, sigma).unwrap();
        let dst: Vec<_> = src
            .iter()
            .map(|p| {
                truth.apply(p)
                    + Vector3::new(
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                    )
            })
            .collect();
        let cfg = AlignConfig {
            robust: false,
            ..AlignConfig::default()
        };
        let a = align(&src, &dst, &cfg).unwrap();
        assert_close(&a.sim3, &truth, 5.0 * 3f64.sqrt(), 5e-4);
        assert_proper_rotation(&a.sim3.rotation);
        // 3-D residual norms: rmse ≈ σ·√3 (less the few fitted degrees of freedom).
        let expected = sigma * 3f64.sqrt();
        assert!(
            a.rmse_m > 0.85 * expected && a.rmse_m < 1.1 * expected,
            "{} vs {expected}",
            a.rmse_m
        );
        assert!(!a.conditioning.coplanar);
        assert_eq!(a.frames_used.len(), 300);
    }
}

#[test]
fn mirrored_data_still_gives_a_proper_rotation() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let src = random_points(&mut rng, 40, 3.0);
        let mirror =
            random_rotation(&mut rng) * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let dst: Vec<_> = src.iter().map(|p| 7.0 * (mirror * p)).collect();
        // The unconstrained solution U·Vᵀ would be the reflection.
        let mx = src.iter().sum::<Vector3<f64>>() / 40.0;
        let my = dst.iter().sum::<Vector3<f64>>() / 40.0;
        let sigma = src.iter().zip(&dst).fold(Matrix3::zeros(), |a, (x, y)| {
            a + (y - my) * (x - mx).transpose()
        });
        let svd = sigma.svd(true, true);
        let raw = svd.u.unwrap() * svd.v_t.unwrap();
        assert!(raw.determinant() < 0.0);
        let a = align(
            &src,
            &dst,
            &AlignConfig {
                robust: false,
                ..AlignConfig::default()
            },
        )
        .unwrap();
        assert_proper_rotation(&a.sim3.rotation);
        assert!(a.sim3.scale > 0.0 && a.sim3.scale < 7.0);
        assert!(a.rmse_m > 0.1);
    }
}

/// `n` cameras on a circle of `radius_m` at `altitude_m` (ENU metres): a GES orbit.
fn orbit(n: usize, radius_m: f64, altitude_m: f64) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / n as f64;
            Vector3::new(radius_m * a.cos(), radius_m * a.sin(), altitude_m)
        })
        .collect()
}

#[test]
fn coplanar_constant_altitude_orbit_is_recovered() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..20 {
        let truth = random_sim3(&mut rng);
        let dst = orbit(90, 2000.0, 1500.0);
        let src: Vec<_> = dst.iter().map(|p| truth.inverse().apply(p)).collect();
        let size = src.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let a = align(&src, &dst, &AlignConfig::default()).unwrap();
        assert_close(&a.sim3, &truth, size, 1e-9);
        assert_proper_rotation(&a.sim3.rotation);
        assert!(a.conditioning.coplanar);
        assert!(a.conditioning.min_spread_ratio < 1e-9);
        assert!((a.conditioning.mid_spread_ratio - 1.0).abs() < 1e-9);
        // A circle of radius r has principal spreads r/√2, r/√2, 0.
        let s = a.conditioning.tracked_spread_m;
        assert!((s[0] - 2000.0 / 2f64.sqrt()).abs() < 1e-6 && s[2] < 1e-6);
        assert!(a.frames_dropped.is_empty() && a.rmse_m < 1e-6);
    }
}

/// A 60-frame orbit with altitude changes, noise of 5 cm, and the listed frames corrupted.
fn corrupted_orbit(
    rng: &mut ChaCha8Rng,
    bad: &[usize],
) -> (Sim3, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let truth = random_sim3(rng);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let mut dst = orbit(60, 1800.0, 1200.0);
    for (i, p) in dst.iter_mut().enumerate() {
        p.z += 200.0 * (i as f64 * 0.3).sin();
    }
    let src: Vec<_> = dst.iter().map(|p| truth.inverse().apply(p)).collect();
    for p in dst.iter_mut() {
        *p += Vector3::new(noise.sample(rng), noise.sample(rng), noise.sample(rng));
    }
    for &i in bad {
        let dir = Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        dst[i] += dir.normalize() * rng.gen_range(15.0..40.0);
    }
    (truth, src, dst)
}

#[test]
fn robust_refit_drops_exactly_the_corrupted_frames() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let bad = [7, 23, 51];
    for _ in 0..20 {
        let (truth, src, dst) = corrupted_orbit(&mut rng, &bad);
        let a = align(&src, &dst, &AlignConfig::default()).unwrap();
        assert_eq!(a.frames_dropped, bad.to_vec());
        assert_eq!(a.frames_used.len(), 57);
        assert!(!a.frames_used.iter().any(|i| bad.contains(i)));
        assert!(((a.sim3.scale - truth.scale) / truth.scale).abs() < 1e-4);
        assert!(
            a.rmse_m < 0.12 && a.max_residual_m < 0.5,
            "rmse {}",
            a.rmse_m
        );
        assert_eq!(a.residuals_m.len(), 60);
        assert!(bad.iter().all(|&i| a.residuals_m[i] > 10.0));
        // The plain fit keeps everything and is visibly worse.
        let plain = align(
            &src,
            &dst,
            &AlignConfig {
                robust: false,
                ..AlignConfig::default()
            },
        )
        .unwrap();
        assert!(plain.frames_dropped.is_empty() && plain.rmse_m > 3.0 * a.rmse_m);
    }
}

#[test]
fn robust_refit_never_drops_more_than_allowed() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let bad: Vec<usize> = (0..60).step_by(3).collect(); // 20 of 60 corrupted
    let (_, src, dst) = corrupted_orbit(&mut rng, &bad);
    let a = align(&src, &dst, &AlignConfig::default()).unwrap();
    assert!(a.frames_dropped.len() <= 12, "{:?}", a.frames_dropped);
    let cfg = AlignConfig {
        max_dropped_fraction: 0.5,
        ..AlignConfig::default()
    };
    let a = align(&src, &dst, &cfg).unwrap();
    assert_eq!(a.frames_dropped, bad);
    // Three frames are always kept.
    let src3: Vec<_> = src[..4].to_vec();
    let mut dst3: Vec<_> = dst[1..5].to_vec();
    dst3[0].x += 1e4;
    let cfg = AlignConfig {
        max_dropped_fraction: 1.0,
        ..AlignConfig::default()
    };
    assert!(align(&src3, &dst3, &cfg).unwrap().frames_used.len() >= 3);
}

#[test]
fn errors_say_what_is_wrong() {
    let p = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
    let tri = vec![p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)];
    let cfg = AlignConfig::default();

    assert_eq!(
        align(&tri[..2], &tri[..2], &cfg),
        Err(AlignError::TooFewFrames { n: 2 })
    );
    let e = align(&tri, &tri[..2], &cfg).unwrap_err();
    assert_eq!(
        e,
        AlignError::CountMismatch {
            reconstructed: 3,
            tracked: 2
        }
    );
    assert!(e.to_string().contains("same render"));

    let still = vec![p(5.0, 5.0, 5.0); 10];
    let e = umeyama(&still, &orbit(10, 1.0, 0.0)).unwrap_err();
    assert_eq!(
        e,
        AlignError::Coincident {
            which: Centres::Reconstructed
        }
    );
    assert!(e.to_string().contains("did not move"));

    let line: Vec<_> = (0..10).map(|i| p(i as f64, 2.0 * i as f64, 3.0)).collect();
    let e = umeyama(&line, &orbit(10, 1.0, 0.0)).unwrap_err();
    assert!(
        matches!(
            e,
            AlignError::Collinear {
                which: Centres::Reconstructed,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("line"));
    let e = umeyama(&orbit(10, 1.0, 0.0), &line).unwrap_err();
    assert!(matches!(
        e,
        AlignError::Collinear {
            which: Centres::Tracked,
            ..
        }
    ));

    let mut bad = orbit(10, 1.0, 0.0);
    bad[4].y = f64::NAN;
    let e = umeyama(&orbit(10, 1.0, 0.0), &bad).unwrap_err();
    assert_eq!(
        e,
        AlignError::NonFinite {
            frame: 4,
            which: Centres::Tracked
        }
    );
    bad[4].y = f64::INFINITY;
    assert!(matches!(
        umeyama(&bad, &orbit(10, 1.0, 0.0)),
        Err(AlignError::NonFinite { frame: 4, .. })
    ));

    let cfg = AlignConfig {
        max_dropped_fraction: 2.0,
        ..AlignConfig::default()
    };
    assert!(matches!(
        align(&tri, &tri, &cfg),
        Err(AlignError::Config(_))
    ));
}

#[test]
fn sim3_inverse_compose_and_pose() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..20 {
        let a = random_sim3(&mut rng);
        let b = random_sim3(&mut rng);
        let x = random_points(&mut rng, 1, 10.0)[0];
        let ab = a.compose(&b).apply(&x);
        assert!((ab - a.apply(&b.apply(&x))).norm() < 1e-9 * (1.0 + ab.norm()));
        let id = a.compose(&a.inverse());
        assert!(
            (id.scale - 1.0).abs() < 1e-12 && (id.rotation - Matrix3::identity()).amax() < 1e-12
        );
        let m = a.to_matrix();
        let h = m * x.push(1.0);
        assert!((h.xyz() - a.apply(&x)).norm() < 1e-9 * (1.0 + h.norm()));

        // A pose with a scaled rotation block: after mapping, the camera sees the mapped point
        // exactly where it saw the original one, at `scale` times the depth.
        let r0 = random_rotation(&mut rng);
        let pose = Pose {
            rotation: r0 * 0.37,
            centre: random_points(&mut rng, 1, 5.0)[0],
        };
        let rigid = Pose {
            rotation: r0,
            centre: pose.centre,
        };
        let mapped = a.apply_pose(&pose);
        assert_proper_rotation(&mapped.rotation);
        let before = rigid.world_to_camera(&x);
        let after = mapped.world_to_camera(&a.apply(&x));
        assert!((after - before * a.scale).norm() < 1e-9 * (1.0 + after.norm()));
    }
}
