use super::*;
use crate::method::camera::{Intrinsics, Pose};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A camera at `centre` looking at `target`, image rows pointing down (world z up), OpenCV axes.
fn look_at(centre: Vector3<f64>, target: Vector3<f64>, intrinsics: Intrinsics) -> Camera {
    let z = (target - centre).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let y = z.cross(&x);
    Camera {
        intrinsics,
        pose: Pose {
            rotation: Matrix3::from_columns(&[x, y, z]),
            centre,
        },
    }
}

/// Ground with relief over 120 m × 120 m plus points scattered in the air above it.
pub(super) fn random_cloud(rng: &mut ChaCha8Rng, n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|_| {
            let x: f64 = rng.gen_range(-60.0..60.0);
            let y: f64 = rng.gen_range(-60.0..60.0);
            let z = if rng.gen_bool(0.7) {
                3.0 * (x / 10.0).sin() * (y / 13.0).cos()
            } else {
                rng.gen_range(0.0..25.0)
            };
            [x as f32, y as f32, z as f32]
        })
        .collect()
}

pub(super) fn random_camera(rng: &mut ChaCha8Rng, width: u32, height: u32) -> Camera {
    let k = Intrinsics::from_vertical_fov(rng.gen_range(35.0..75.0), width, height);
    let az: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
    let el: f64 = rng.gen_range(15f64..70.0).to_radians();
    // Some cameras sit inside the cloud, so that points behind them are culled.
    let dist = if rng.gen_bool(0.2) {
        rng.gen_range(5.0..30.0)
    } else {
        rng.gen_range(80.0..250.0)
    };
    let centre = Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), el.sin()) * dist;
    let target = Vector3::new(rng.gen_range(-20.0..20.0), rng.gen_range(-20.0..20.0), 0.0);
    look_at(centre, target, k)
}

pub(super) fn random_mask(rng: &mut ChaCha8Rng, width: u32, height: u32) -> Mask {
    let bits = (0..width * height).map(|_| rng.gen_bool(0.5)).collect();
    Mask::new(width, height, bits).unwrap()
}

/// One frame by brute force in f64: flags in frame, visible, voted, and "ambiguous" for points
/// within 1e-4 px of a pixel edge, 1e-4 m of the depth or tolerance boundary, or that such an
/// edge point could hide from a cell it might fall into.
struct Oracle {
    in_frame: Vec<bool>,
    visible: Vec<bool>,
    voted: Vec<bool>,
    ambiguous: Vec<bool>,
}

fn oracle(points: &[[f32; 3]], cam: &Camera, mask: &Mask, cfg: &VoteConfig, side: u32) -> Oracle {
    const EPS: f64 = 1e-4;
    let k = &cam.intrinsics;
    let cols = k.width.div_ceil(side) as i64;
    let cell_of = |u: i64, v: i64| -> Option<i64> {
        (u >= 0 && v >= 0 && u < i64::from(k.width) && v < i64::from(k.height))
            .then(|| (v / i64::from(side)) * cols + u / i64::from(side))
    };
    let n = points.len();
    let mut proj = vec![None; n];
    let mut ambiguous = vec![false; n];
    let mut shaky_cells: std::collections::HashMap<i64, f64> = std::collections::HashMap::new();
    for (i, p) in points.iter().enumerate() {
        let w = Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        proj[i] = cam.project(&w, cfg.min_depth_m);
        let c = cam.pose.world_to_camera(&w);
        if c.z <= 0.0 {
            continue;
        }
        let uf = k.fx * c.x / c.z + k.cx;
        let vf = k.fy * c.y / c.z + k.cy;
        let near_edge = (uf - uf.round()).abs() < EPS || (vf - vf.round()).abs() < EPS;
        if near_edge || (c.z - cfg.min_depth_m).abs() < EPS {
            ambiguous[i] = true;
            for du in [-EPS, EPS] {
                for dv in [-EPS, EPS] {
                    if let Some(cell) = cell_of((uf + du).floor() as i64, (vf + dv).floor() as i64)
                    {
                        let z = shaky_cells.entry(cell).or_insert(f64::INFINITY);
                        *z = z.min(c.z);
                    }
                }
            }
        }
    }
    let cells: Vec<Option<i64>> = proj
        .iter()
        .map(|p| p.and_then(|(u, v, _)| cell_of(i64::from(u), i64::from(v))))
        .collect();
    let focal = k.fx.min(k.fy);
    let growth = 1.0 + cfg.slope_tolerance * f64::from(side) / focal;
    let mut out = Oracle {
        in_frame: vec![false; n],
        visible: vec![false; n],
        voted: vec![false; n],
        ambiguous,
    };
    for i in 0..n {
        let (Some((u, v, z)), Some(cell)) = (proj[i], cells[i]) else {
            continue;
        };
        out.in_frame[i] = true;
        // The nearest depth among all points in the same cell.
        let mut zmin = f64::INFINITY;
        for j in 0..n {
            if cells[j] == Some(cell) {
                if let Some((_, _, zj)) = proj[j] {
                    zmin = zmin.min(zj);
                }
            }
        }
        let threshold = zmin * growth + cfg.depth_tolerance_m;
        out.visible[i] = z <= threshold;
        out.voted[i] = out.visible[i] && mask.get(u, v);
        let shaky = shaky_cells
            .get(&cell)
            .is_some_and(|zj| z > zj * growth + cfg.depth_tolerance_m - EPS);
        if (z - threshold).abs() < EPS || shaky {
            out.ambiguous[i] = true;
        }
    }
    out
}

#[test]
fn matches_brute_force_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let configs = [
        VoteConfig::paper(),
        VoteConfig {
            zbuffer: ZBufferCell::Fixed(3),
            ..VoteConfig::default()
        },
        VoteConfig::default(),
        VoteConfig {
            zbuffer: ZBufferCell::Auto {
                points_per_cell: 12.0,
            },
            slope_tolerance: 0.0,
            depth_tolerance_m: 0.5,
            ..VoteConfig::default()
        },
    ];
    let (mut checked, mut ambiguous, mut disagreements, mut occluded) =
        (0usize, 0usize, 0usize, 0usize);
    let mut sides = std::collections::BTreeSet::new();
    for (w, h) in [(160, 120), (48, 36)] {
        let points = random_cloud(&mut rng, 3000);
        for cfg in &configs {
            let mut counts = VoteCounts::new(points.len());
            for _ in 0..6 {
                let cam = random_camera(&mut rng, w, h);
                let mask = random_mask(&mut rng, w, h);
                let (votes0, visible0) = (counts.votes.clone(), counts.visible.clone());
                let stats = counts.add_frame(&points, &cam, &mask, cfg).unwrap();
                sides.insert(stats.zbuffer_cell_px);
                let o = oracle(&points, &cam, &mask, cfg, stats.zbuffer_cell_px);
                let mut frame_bad = 0;
                for i in 0..points.len() {
                    let dv = counts.visible[i] - visible0[i];
                    let dvo = counts.votes[i] - votes0[i];
                    checked += 1;
                    ambiguous += usize::from(o.ambiguous[i]);
                    occluded += usize::from(o.in_frame[i] && !o.visible[i]);
                    if (dv == 1) != o.visible[i] || (dvo == 1) != o.voted[i] {
                        assert!(
                            o.ambiguous[i],
                            "point {i} disagrees with the oracle ({cfg:?})"
                        );
                        disagreements += 1;
                        frame_bad += 1;
                    }
                }
                let count = |f: &[bool]| f.iter().filter(|b| **b).count();
                assert!(
                    stats.points_in_frame.abs_diff(count(&o.in_frame))
                        <= frame_bad + count(&o.ambiguous)
                );
                assert!(stats.points_visible.abs_diff(count(&o.visible)) <= frame_bad);
                assert!(stats.points_voted.abs_diff(count(&o.voted)) <= frame_bad);
            }
        }
    }
    eprintln!(
        "oracle: {checked} point-frames, {ambiguous} ambiguous, {disagreements} disagreements, \
         {occluded} occluded, cell sides {sides:?}"
    );
    assert!(
        ambiguous * 100 < checked,
        "too many ambiguous cases: {ambiguous} of {checked}"
    );
    assert!(
        occluded * 20 > checked,
        "the scenes should exercise occlusion"
    );
    assert!(sides.len() >= 3);
}

/// A camera at the origin looking north at a wall 50 m away; `n_wall` points on the wall and
/// `n_behind` points 20 m behind it, both spread beyond the view.
fn wall_scene(rng: &mut ChaCha8Rng, n_wall: usize, n_behind: usize) -> (Camera, Vec<[f32; 3]>) {
    let k = Intrinsics::from_vertical_fov(60.0, 320, 240);
    let cam = look_at(Vector3::zeros(), Vector3::new(0.0, 1.0, 0.0), k);
    let mut points = Vec::new();
    for (n, y) in [(n_wall, 50.0f32), (n_behind, 70.0)] {
        let spread = y / 50.0;
        for _ in 0..n {
            points.push([
                rng.gen_range(-45.0..45.0) * spread,
                y,
                rng.gen_range(-35.0..35.0) * spread,
            ]);
        }
    }
    (cam, points)
}

#[test]
fn wall_occludes_points_behind_it_even_when_sparse() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (n_wall, n_behind) = (6000, 1000);
    let (cam, points) = wall_scene(&mut rng, n_wall, n_behind);
    let mask = Mask::new(320, 240, vec![true; 320 * 240]).unwrap();
    let leak = |cfg: &VoteConfig| {
        let mut c = VoteCounts::new(points.len());
        let s = c.add_frame(&points, &cam, &mask, cfg).unwrap();
        let hidden_in_frame =
            s.points_in_frame - c.visible[..n_wall].iter().filter(|v| **v == 1).count();
        let leaked = c.visible[n_wall..].iter().filter(|v| **v == 1).count();
        // Every in-frame wall point is the front surface: visible and voted.
        let wall_in_frame = (0..n_wall).filter(|&i| c.visible[i] == 1).count();
        assert_eq!(c.votes, c.visible);
        (leaked as f64 / hidden_in_frame as f64, wall_in_frame, s)
    };
    // The paper's per-pixel z-buffer: ~0.06 points per pixel, so nearly all hidden points leak.
    let (paper, wall_paper, _) = leak(&VoteConfig::paper());
    assert!(paper > 0.8, "per-pixel leak {paper}");
    // Auto cells (≈ 4 points per cell): a cell without a wall point is rare (≈ e^-3.5).
    let (auto, wall_auto, s) = leak(&VoteConfig::default());
    assert!(auto < 0.08, "auto leak {auto} with {s:?}");
    assert!(s.zbuffer_cell_px >= 6);
    assert_eq!(wall_auto, wall_paper);
    // More points per cell: none leak.
    let cfg = VoteConfig {
        zbuffer: ZBufferCell::Auto {
            points_per_cell: 16.0,
        },
        ..VoteConfig::default()
    };
    let (strict, wall_strict, _) = leak(&cfg);
    assert_eq!(strict, 0.0);
    assert_eq!(wall_strict, wall_paper);
    eprintln!(
        "wall leak: per-pixel {paper:.3}, auto {auto:.3} (cell {} px), 16/cell {strict}",
        s.zbuffer_cell_px
    );
}

#[test]
fn auto_cell_side_follows_density() {
    // n points all in frame over W×H pixels: side = ceil(sqrt(4·W·H/n)).
    let k = Intrinsics::from_vertical_fov(60.0, 320, 240);
    let cam = look_at(Vector3::zeros(), Vector3::new(0.0, 1.0, 0.0), k);
    let mask = Mask::empty(320, 240);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for (n, want) in [(4800, 8), (76_800, 2), (400_000, 1), (10, 64)] {
        let points: Vec<[f32; 3]> = (0..n)
            .map(|_| [rng.gen_range(-20.0..20.0), 50.0, rng.gen_range(-15.0..15.0)])
            .collect();
        let mut c = VoteCounts::new(n);
        let s = c
            .add_frame(&points, &cam, &mask, &VoteConfig::default())
            .unwrap();
        assert_eq!(s.points_in_frame, n);
        assert_eq!(s.zbuffer_cell_px, want, "n = {n}");
        assert_eq!(s.points_voted, 0);
    }
}

#[test]
fn classification_rules() {
    let c = VoteCounts::from_counts(
        vec![0, 2, 3, 3, 5, 10, 65535],
        vec![0, 10, 3, 10, 8, 30, 65535],
    )
    .unwrap();
    assert_eq!(
        c.classify(&VoteRule::paper()),
        vec![false, false, true, true, true, true, true]
    );
    assert_eq!(
        c.classify(&VoteRule::default()),
        vec![false, false, true, false, true, false, true]
    );
    let strict = VoteRule::Visibility {
        min_fraction: 0.9,
        min_votes: 1,
    };
    assert_eq!(
        c.classify(&strict),
        vec![false, false, true, false, false, false, true]
    );
    let any = VoteRule::MinVotes { min_votes: 0 };
    assert!(c.classify(&any).iter().all(|b| *b));
    assert!(VoteCounts::from_counts(vec![1], vec![]).is_err());
}

#[test]
fn counts_saturate() {
    let k = Intrinsics::from_vertical_fov(60.0, 8, 8);
    let cam = look_at(Vector3::zeros(), Vector3::new(0.0, 1.0, 0.0), k);
    let mask = Mask::new(8, 8, vec![true; 64]).unwrap();
    let mut c = VoteCounts::from_counts(vec![u16::MAX], vec![u16::MAX]).unwrap();
    let s = c
        .add_frame(&[[0.0, 10.0, 0.0]], &cam, &mask, &VoteConfig::default())
        .unwrap();
    assert_eq!(
        (s.points_voted, c.votes[0], c.visible[0]),
        (1, u16::MAX, u16::MAX)
    );
}

#[test]
fn errors_on_mismatch_and_bad_config() {
    let k = Intrinsics::from_vertical_fov(60.0, 64, 48);
    let cam = look_at(Vector3::zeros(), Vector3::new(0.0, 1.0, 0.0), k);
    let points = [[0.0f32, 10.0, 0.0]; 3];
    let cfg = VoteConfig::default();
    let mut c = VoteCounts::new(3);
    let e = c
        .add_frame(&points, &cam, &Mask::empty(32, 24), &cfg)
        .unwrap_err();
    assert!(matches!(
        e,
        VoteError::SizeMismatch {
            camera_width: 64,
            mask_width: 32,
            ..
        }
    ));
    assert!(e.to_string().contains("scaled_to"));
    let e = c
        .add_frame(&points[..2], &cam, &Mask::empty(64, 48), &cfg)
        .unwrap_err();
    assert_eq!(
        e,
        VoteError::CountMismatch {
            counts: 3,
            points: 2
        }
    );
    for bad in [
        VoteConfig {
            zbuffer: ZBufferCell::Fixed(0),
            ..cfg
        },
        VoteConfig {
            zbuffer: ZBufferCell::Auto {
                points_per_cell: f64::NAN,
            },
            ..cfg
        },
        VoteConfig {
            depth_tolerance_m: -1.0,
            ..cfg
        },
        VoteConfig {
            min_depth_m: f64::INFINITY,
            ..cfg
        },
    ] {
        let e = c
            .add_frame(&points, &cam, &Mask::empty(64, 48), &bad)
            .unwrap_err();
        assert!(matches!(e, VoteError::Config(_)), "{bad:?}");
    }
    assert_eq!(c.visible, vec![0; 3]);
    // Non-finite points are simply never in frame.
    let odd = [
        [f32::NAN, 10.0, 0.0],
        [0.0, f32::INFINITY, 0.0],
        [0.0, 10.0, 0.0],
    ];
    let s = c.add_frame(&odd, &cam, &Mask::empty(64, 48), &cfg).unwrap();
    assert_eq!((s.points_in_frame, c.visible.clone()), (1, vec![0, 0, 1]));
}

/// Throughput on a 1920×1080 frame; run with
/// `cargo test --release --lib vote::tests::throughput -- --ignored --nocapture`.
#[test]
#[ignore]
fn throughput() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    // ATOLL_BENCH_POINTS overrides the cloud size (a small cloud shows the compute-bound rate).
    let n = std::env::var("ATOLL_BENCH_POINTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4_000_000);
    let shuffled = random_cloud(&mut rng, n);
    // Reconstructions come out in image order, so neighbours in the list are near in space:
    // also time the cloud sorted along a 2 m grid (rows of cells, cells in row order).
    let mut sorted = shuffled.clone();
    sorted.sort_by_key(|p| ((p[1] / 2.0).floor() as i32, (p[0] / 2.0).floor() as i32));
    let k = Intrinsics::from_vertical_fov(50.0, 1920, 1080);
    let mask = random_mask(&mut rng, 1920, 1080);
    for (order, points, cfg) in [
        ("shuffled", &shuffled, VoteConfig::default()),
        ("shuffled", &shuffled, VoteConfig::paper()),
        ("sorted", &sorted, VoteConfig::default()),
        ("sorted", &sorted, VoteConfig::paper()),
    ] {
        let mut c = VoteCounts::new(n);
        let frames = (32_000_000 / n).clamp(8, 400);
        let t = std::time::Instant::now();
        let mut s = FrameStats::default();
        for f in 0..frames {
            let a = f as f64 * 0.7;
            let cam = look_at(
                Vector3::new(150.0 * a.cos(), 150.0 * a.sin(), 90.0),
                Vector3::zeros(),
                k,
            );
            s = c.add_frame(points, &cam, &mask, &cfg).unwrap();
        }
        let ns = t.elapsed().as_secs_f64() * 1e9 / (n * frames) as f64;
        eprintln!(
            "{order} {:?}: {ns:.1} ns per point per frame on {} threads (last frame {s:?})",
            cfg.zbuffer,
            rayon::current_num_threads()
        );
    }
}
