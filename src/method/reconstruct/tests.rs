use super::*;
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_sim(rng: &mut ChaCha8Rng) -> Sim3 {
    let axis = Vector3::new(
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
        rng.gen_range(-1.0..1.0),
    );
    let rotation = *Rotation3::new(axis.normalize() * rng.gen_range(0.1..3.0)).matrix();
    Sim3 {
        scale: rng.gen_range(0.2..5.0),
        rotation,
        translation: Vector3::new(
            rng.gen_range(-100.0..100.0),
            rng.gen_range(-100.0..100.0),
            rng.gen_range(-100.0..100.0),
        ),
    }
}

fn sim_error(a: &Sim3, b: &Sim3, scale: f64) -> f64 {
    (a.scale / b.scale - 1.0).abs()
        + (a.rotation - b.rotation).norm()
        + (a.translation - b.translation).norm() / scale
}

/// Brute-force weighted least-squares objective.
fn objective(sim: &Sim3, src: &[Vector3<f64>], dst: &[Vector3<f64>], w: &[f64]) -> f64 {
    src.iter()
        .zip(dst)
        .zip(w)
        .map(|((x, y), w)| w * (sim.apply(x) - y).norm_squared())
        .sum()
}

#[test]
fn weighted_umeyama_is_the_weighted_least_squares_optimum() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let truth = random_sim(&mut rng);
        let n = 200;
        let src: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(rng.gen(), rng.gen(), rng.gen::<f64>() * 0.3) * 10.0)
            .collect();
        let dst: Vec<Vector3<f64>> = src
            .iter()
            .map(|p| {
                truth.apply(p)
                    + Vector3::new(
                        rng.gen_range(-0.5..0.5),
                        rng.gen_range(-0.5..0.5),
                        rng.gen_range(-0.5..0.5),
                    )
            })
            .collect();
        let w: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
        let fit = weighted_umeyama(&src, &dst, &w).unwrap();
        let best = objective(&fit, &src, &dst, &w);
        // Any perturbation of scale, rotation or translation does worse.
        for k in 0..30 {
            let eps = 1e-3 * (1 + k % 3) as f64;
            let d = Rotation3::new(Vector3::new(
                rng.gen_range(-eps..eps),
                rng.gen_range(-eps..eps),
                rng.gen_range(-eps..eps),
            ));
            let other = Sim3 {
                scale: fit.scale * (1.0 + rng.gen_range(-eps..eps)),
                rotation: d.matrix() * fit.rotation,
                translation: fit.translation
                    + Vector3::new(rng.gen_range(-eps..eps), 0.0, rng.gen_range(-eps..eps)),
            };
            assert!(objective(&other, &src, &dst, &w) >= best * (1.0 - 1e-12));
        }
        // Zero weights remove points exactly: same fit as the unweighted fit on the rest.
        let keep: Vec<usize> = (0..n).filter(|i| i % 3 != 0).collect();
        let w01: Vec<f64> = (0..n).map(|i| if i % 3 != 0 { 1.0 } else { 0.0 }).collect();
        let sub_src: Vec<_> = keep.iter().map(|&i| src[i]).collect();
        let sub_dst: Vec<_> = keep.iter().map(|&i| dst[i]).collect();
        let a = weighted_umeyama(&src, &dst, &w01).unwrap();
        let b = crate::method::align::umeyama(&sub_src, &sub_dst).unwrap();
        assert!(sim_error(&a, &b, 10.0) < 1e-9);
    }
}

#[test]
fn degenerate_inputs_are_errors_not_panics() {
    let p = vec![Vector3::new(1.0, 2.0, 3.0); 10];
    assert!(weighted_umeyama(&p, &p, &[1.0; 10]).is_none());
    let line: Vec<_> = (0..10).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
    assert!(weighted_umeyama(&line, &line, &[1.0; 10]).is_none());
    assert!(weighted_umeyama(&line, &line, &[0.0; 10]).is_none());
    let cfg = MergeConfig::default();
    assert_eq!(
        fit_sim3_huber(&line[..2], &line[..2], &[1.0; 2], &cfg),
        Err(MergeError::TooFewCorrespondences { found: 2 })
    );
    assert_eq!(
        fit_sim3_huber(&line, &line, &[1.0; 10], &cfg),
        Err(MergeError::Degenerate)
    );
    let nan = vec![Vector3::new(f64::NAN, 0.0, 0.0); 5];
    assert!(weighted_umeyama(&nan, &nan, &[1.0; 5]).is_none());
}

#[test]
fn huber_irls_ignores_gross_outliers_that_bias_least_squares() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for trial in 0..10 {
        let truth = random_sim(&mut rng);
        let n = 2000;
        let src: Vec<Vector3<f64>> = (0..n)
            .map(|_| {
                Vector3::new(
                    rng.gen_range(-50.0..50.0),
                    rng.gen_range(-50.0..50.0),
                    rng.gen_range(-5.0..5.0),
                )
            })
            .collect();
        let noise = 0.05;
        let mut dst: Vec<Vector3<f64>> = src
            .iter()
            .map(|p| {
                truth.apply(p)
                    + truth.scale
                        * Vector3::new(
                            rng.gen_range(-noise..noise),
                            rng.gen_range(-noise..noise),
                            rng.gen_range(-noise..noise),
                        )
            })
            .collect();
        // 15 % outliers, displaced by 20 to 60 units, all on one side (a biased floater sheet).
        for y in dst.iter_mut().take(n * 15 / 100) {
            *y += truth.scale * Vector3::new(0.0, 0.0, rng.gen_range(20.0..60.0));
        }
        let w: Vec<f64> = (0..n).map(|_| rng.gen_range(0.5..1.0)).collect();
        let plain = weighted_umeyama(&src, &dst, &w).unwrap();
        let robust = fit_sim3_huber(&src, &dst, &w, &MergeConfig::default()).unwrap();
        let e_plain = sim_error(&plain, &truth, 50.0 * truth.scale);
        let e_robust = sim_error(&robust.sim3, &truth, 50.0 * truth.scale);
        assert!(e_robust < 5e-3, "trial {trial}: robust error {e_robust}");
        assert!(e_robust * 5.0 < e_plain, "{e_robust} vs {e_plain}");
        assert!((0.8..0.9).contains(&robust.inlier_fraction), "{robust:?}");
        assert!(robust.iterations >= 1);
    }
}

#[test]
fn plans_cover_every_frame_once_with_the_overlap() {
    for (n, chunk, overlap) in [
        (1, 60, 30),
        (60, 60, 30),
        (61, 60, 30),
        (150, 60, 30),
        (151, 60, 30),
        (100, 7, 3),
        (37, 5, 4),
    ] {
        let cfg = MergeConfig {
            chunk_frames: chunk,
            overlap_frames: overlap,
            ..MergeConfig::default()
        };
        let plan = plan_chunks(n, &cfg).unwrap();
        assert_eq!(plan[0].frames.start, 0);
        assert_eq!(plan.last().unwrap().frames.end, n);
        let mut owner = vec![0; n];
        for (k, c) in plan.iter().enumerate() {
            assert!(c.frames.len() <= chunk && !c.frames.is_empty());
            assert!(c.owned.start >= c.frames.start && c.owned.end <= c.frames.end);
            for f in c.owned.clone() {
                owner[f] += 1;
            }
            if k > 0 {
                let prev = &plan[k - 1].frames;
                assert_eq!(prev.end - c.frames.start, overlap, "{n} {chunk} {overlap}");
                assert!(c.frames.len() > overlap);
            }
        }
        assert!(owner.iter().all(|&o| o == 1), "{n} {chunk} {overlap}");
    }
    assert!(plan_chunks(0, &MergeConfig::default()).unwrap().is_empty());
    let bad = MergeConfig {
        overlap_frames: 60,
        ..MergeConfig::default()
    };
    assert!(matches!(plan_chunks(10, &bad), Err(MergeError::Config(_))));
}

/// A scene: `frames` cameras looking at a bumpy ground, pointmaps of `w×h`.
fn scene(frames: usize, w: usize, h: usize) -> (Vec<Pose>, Vec<[f32; 3]>) {
    let mut poses = Vec::new();
    let mut points = Vec::new();
    for i in 0..frames {
        let a = i as f64 * 0.05;
        let c = Vector3::new(100.0 * a.cos(), 100.0 * a.sin(), 80.0);
        let z = (-c).normalize();
        let x = z.cross(&Vector3::z()).normalize();
        let y = z.cross(&x);
        let pose = Pose {
            rotation: Matrix3::from_columns(&[x, y, z]),
            centre: c,
        };
        for v in 0..h {
            for u in 0..w {
                let d = pose.rotation
                    * Vector3::new(
                        (u as f64 + 0.5 - w as f64 / 2.0) / w as f64,
                        (v as f64 + 0.5 - h as f64 / 2.0) / w as f64,
                        1.0,
                    );
                let t = -c.z / d.z;
                let p = c + t * d;
                let bump = 5.0 * (p.x * 0.05).sin() * (p.y * 0.04).cos();
                points.push([p.x as f32, p.y as f32, bump as f32]);
            }
        }
        poses.push(pose);
    }
    (poses, points)
}

#[test]
fn merging_chunks_in_random_frames_recovers_one_frame() {
    let (w, h, n) = (12, 8, 40);
    let (poses, points) = scene(n, w, h);
    let cfg = MergeConfig {
        chunk_frames: 12,
        overlap_frames: 5,
        ..MergeConfig::default()
    };
    let plan = plan_chunks(n, &cfg).unwrap();
    assert!(plan.len() >= 4);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut merger = ChunkMerger::new(cfg).unwrap();
    let mut first: Option<Sim3> = None;
    let px = w * h;
    for c in &plan {
        let sim = random_sim(&mut rng);
        let mut chunk = ChunkPrediction {
            width: w,
            height: h,
            points: points[c.frames.start * px..c.frames.end * px].to_vec(),
            conf_logits: (0..c.frames.len() * px)
                .map(|i| (i % 7) as f32 - 1.0)
                .collect(),
            poses: poses[c.frames.clone()].to_vec(),
        };
        chunk.transform(&sim);
        let step = merger.push(c.frames.clone(), &mut chunk).unwrap();
        let to_first = *first.get_or_insert(sim);
        // Merged = first chunk's frame: truth mapped by the first similarity.
        let scale = 100.0 * to_first.scale;
        for (k, f) in c.frames.clone().enumerate() {
            let want = to_first.apply_pose(&poses[f]);
            let got = chunk.poses[k];
            assert!((want.centre - got.centre).norm() < 1e-4 * scale);
            assert!((want.rotation - got.rotation).norm() < 1e-5);
            let p = points[f * px];
            let q = to_first.apply_f32(&p);
            let r = chunk.points[k * px];
            let d = ((q[0] - r[0]).powi(2) + (q[1] - r[1]).powi(2) + (q[2] - r[2]).powi(2)).sqrt();
            assert!(f64::from(d) < 1e-4 * scale, "frame {f}: {d}");
        }
        if let Some(fit) = step.fit {
            assert!(fit.inlier_fraction > 0.999);
        }
    }
}

#[test]
fn merger_rejects_bad_chunks() {
    let (w, h) = (4, 3);
    let (poses, points) = scene(6, w, h);
    let cfg = MergeConfig {
        chunk_frames: 3,
        overlap_frames: 1,
        ..MergeConfig::default()
    };
    let mut m = ChunkMerger::new(cfg).unwrap();
    let mut chunk = ChunkPrediction {
        width: w,
        height: h,
        points: points[..3 * w * h].to_vec(),
        conf_logits: vec![1.0; 3 * w * h - 1],
        poses: poses[..3].to_vec(),
    };
    assert!(matches!(
        m.push(0..3, &mut chunk),
        Err(MergeError::BadPrediction { .. })
    ));
    chunk.conf_logits.push(1.0);
    m.push(0..3, &mut chunk).unwrap();
    let mut far = chunk.clone();
    assert!(matches!(
        m.push(4..7, &mut far),
        Err(MergeError::NoOverlap { .. })
    ));
}

#[test]
fn confidence_filter_and_thinning() {
    let (w, h) = (50, 40);
    let (poses, points) = scene(2, w, h);
    let n = points.len();
    let chunk = ChunkPrediction {
        width: w,
        height: h,
        points,
        conf_logits: (0..n)
            .map(|i| if i % 4 == 0 { -6.0 } else { 6.0 })
            .collect(),
        poses,
    };
    let all = CloudConfig {
        conf_filter_factor: 0.0,
        sample_ratio: 1.0,
        seed: 1,
    };
    assert_eq!(select_points(&chunk, 0..2, None, &all, 0).unwrap().len(), n);
    // Mean confidence ≈ 0.75, threshold ≈ 0.56: the quarter at 0.0025 goes.
    let filtered = CloudConfig {
        conf_filter_factor: 0.75,
        ..all.clone()
    };
    let colors: Vec<[u8; 3]> = (0..n).map(|i| [(i % 256) as u8, 0, 0]).collect();
    let f = select_points(&chunk, 0..1, Some(&colors), &filtered, 0).unwrap();
    assert_eq!(f.len(), w * h * 3 / 4);
    assert_eq!(f.colors.as_ref().unwrap()[0], [1, 0, 0]);
    let thin = CloudConfig {
        sample_ratio: 0.1,
        ..filtered.clone()
    };
    let a = select_points(&chunk, 0..2, None, &thin, 3).unwrap();
    let b = select_points(&chunk, 0..2, None, &thin, 3).unwrap();
    assert_eq!(a, b);
    let expect = 0.1 * (n * 3 / 4) as f64;
    assert!((a.len() as f64 - expect).abs() < 4.0 * expect.sqrt());
    assert_ne!(a, select_points(&chunk, 0..2, None, &thin, 4).unwrap());
    assert!(select_points(&chunk, 0..2, Some(&colors[1..]), &thin, 0).is_err());
}

#[test]
fn intrinsics_come_back_from_pointmaps() {
    let (w, h) = (12, 8);
    let (poses, points) = scene(3, w, h);
    let conf = vec![2.0; w * h];
    for (i, pose) in poses.iter().enumerate() {
        let k = estimate_intrinsics(&points[i * w * h..], &conf, pose, w, h).unwrap();
        // scene() uses f = w pixels, centre (w/2, h/2); the bump moves points along z only,
        // so compare on a flat copy.
        let flat: Vec<[f32; 3]> = points[i * w * h..(i + 1) * w * h]
            .iter()
            .map(|p| [p[0], p[1], 0.0])
            .collect();
        let k0 = estimate_intrinsics(&flat, &conf, pose, w, h).unwrap();
        for (got, want) in k0
            .iter()
            .zip([w as f64, w as f64, w as f64 / 2.0, h as f64 / 2.0])
        {
            assert!((got - want).abs() < 1e-3, "{k0:?}");
        }
        assert!(k.iter().all(|v| v.is_finite()));
    }
    let pose = poses[0];
    assert!(estimate_intrinsics(&[[0.0, 0.0, 0.0]; 2], &[1.0; 2], &pose, 2, 1).is_none());
}
