//! Oracle tests of [`vote_frames`]: the same counts and statistics as adding the frames one by
//! one with [`VoteCounts::add_frame`], whatever the workers, the order and the configurations.

use super::tests::{random_camera, random_cloud, random_mask};
use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn scene(seed: u64, n: usize, frames: usize) -> (Vec<[f32; 3]>, Vec<(Camera, Mask)>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let points = random_cloud(&mut rng, n);
    let views = (0..frames)
        .map(|_| {
            (
                random_camera(&mut rng, 160, 120),
                random_mask(&mut rng, 160, 120),
            )
        })
        .collect();
    (points, views)
}

#[test]
fn matches_adding_frames_one_by_one() {
    // Over SORT_MIN_POINTS points, so that the spatial order is exercised.
    let (points, views) = scene(21, 70_000, 7);
    let configs = [
        VoteConfig::default(),
        VoteConfig::paper(),
        VoteConfig {
            zbuffer: ZBufferCell::Fixed(5),
            ..VoteConfig::default()
        },
    ];
    let mut expected = Vec::new();
    for cfg in &configs {
        let mut counts = VoteCounts::new(points.len());
        let stats: Vec<FrameStats> = views
            .iter()
            .map(|(cam, mask)| counts.add_frame(&points, cam, mask, cfg).unwrap())
            .collect();
        assert!(counts.votes.iter().any(|&v| v > 0));
        expected.push((counts, stats));
    }
    let load = |i: usize| -> Result<(Camera, Mask), std::io::Error> { Ok(views[i].clone()) };
    let runs = [(1, true), (3, true), (2, false), (16, true)]
        .into_iter()
        .flat_map(|run| {
            [ProjectionReuse::Cache, ProjectionReuse::Recompute].map(|projection| (run, projection))
        });
    for ((workers, spatial_order), projection) in runs {
        let tuning = FramesVoteConfig {
            workers: Some(workers),
            spatial_order,
            projection,
            ..FramesVoteConfig::default()
        };
        // One, two (the fused path) and three configurations at once.
        for k in 1..=configs.len() {
            let out =
                vote_frames(&points, views.len(), &configs[..k], &tuning, load, &|_| {}).unwrap();
            assert_eq!(out.len(), k);
            for (got, (counts, stats)) in out.iter().zip(&expected) {
                assert_eq!(
                    &got.counts, counts,
                    "{workers} workers, order {spatial_order}, {projection:?}"
                );
                assert_eq!(&got.frame_stats, stats);
            }
            // In place: the same counts, and the cloud back in its own order bit for bit.
            let mut moved = points.clone();
            let in_place = vote_frames_in_place(
                &mut moved,
                views.len(),
                &configs[..k],
                &tuning,
                load,
                &|_| {},
            )
            .unwrap();
            assert_eq!(in_place, out, "in place, {workers} workers");
            assert!(moved
                .iter()
                .zip(&points)
                .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits)));
        }
    }
}

#[test]
fn reports_the_lowest_failing_frame() {
    let (points, views) = scene(22, 2_000, 9);
    let load = |i: usize| -> Result<(Camera, Mask), std::io::Error> {
        if i == 4 || i == 7 {
            Err(std::io::Error::other(format!("mask {i} is broken")))
        } else {
            Ok(views[i].clone())
        }
    };
    for workers in [1, 2, 4] {
        let tuning = FramesVoteConfig {
            workers: Some(workers),
            ..FramesVoteConfig::default()
        };
        let err =
            vote_frames(&points, 9, &[VoteConfig::default()], &tuning, load, &|_| {}).unwrap_err();
        assert!(matches!(err, FramesError::Load { frame: 4, .. }), "{err:?}");
    }
    // A mask of another size than the camera's is a vote error for that frame.
    let bad = |i: usize| -> Result<(Camera, Mask), std::io::Error> {
        let (cam, mask) = views[i].clone();
        Ok((cam, if i == 2 { Mask::empty(10, 10) } else { mask }))
    };
    let tuning = FramesVoteConfig::default();
    let err = vote_frames(&points, 9, &[VoteConfig::default()], &tuning, bad, &|_| {}).unwrap_err();
    assert!(matches!(
        err,
        FramesError::Vote {
            frame: 2,
            source: VoteError::SizeMismatch { .. }
        }
    ));
}

#[test]
fn in_place_gives_the_cloud_back_on_error() {
    // Over SORT_MIN_POINTS points, so that the cloud is sorted and restored.
    let (points, views) = scene(23, 70_000, 5);
    let load = |i: usize| -> Result<(Camera, Mask), std::io::Error> {
        if i == 3 {
            Err(std::io::Error::other("mask 3 is broken"))
        } else {
            Ok(views[i].clone())
        }
    };
    let mut moved = points.clone();
    let cfg = [VoteConfig::default()];
    let tuning = FramesVoteConfig::default();
    let err = vote_frames_in_place(&mut moved, views.len(), &cfg, &tuning, load, &|_| {});
    assert!(matches!(err, Err(FramesError::Load { frame: 3, .. })));
    let bits =
        |v: &[[f32; 3]]| -> Vec<[u32; 3]> { v.iter().map(|p| p.map(f32::to_bits)).collect() };
    assert_eq!(bits(&moved), bits(&points));
}

#[test]
fn refuses_inconsistent_configurations() {
    let (points, views) = scene(23, 100, 2);
    let load = |i: usize| -> Result<(Camera, Mask), std::io::Error> { Ok(views[i].clone()) };
    let tuning = FramesVoteConfig::default();
    let near = VoteConfig {
        min_depth_m: 5.0,
        ..VoteConfig::default()
    };
    let err = vote_frames(
        &points,
        2,
        &[VoteConfig::default(), near],
        &tuning,
        load,
        &|_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("voting on frame 0"));
    let too_many = vote_frames(&points, MAX_FRAMES + 1, &[near], &tuning, load, &|_| {});
    assert!(matches!(
        too_many,
        Err(FramesError::Vote {
            source: VoteError::InvalidConfig { .. },
            ..
        })
    ));
    // No frames: zero counts.
    let none = vote_frames(&points, 0, &[near], &tuning, load, &|_| {}).unwrap();
    assert!(none[0].counts.votes.iter().all(|&v| v == 0));
}

#[test]
fn culled_boxes_hold_no_point_in_frame() {
    use super::zbuffer::Projector;
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let (mut culled, mut kept) = (0, 0);
    for _ in 0..400 {
        let cam = random_camera(&mut rng, 160, 120);
        let proj = Projector::new(&cam, 0.1);
        let c: [f32; 3] = std::array::from_fn(|_| rng.gen_range(-150.0..150.0));
        let h: [f32; 3] = std::array::from_fn(|_| rng.gen_range(0.1..20.0));
        let lo = [c[0] - h[0], c[1] - h[1], c[2] - h[2]];
        let hi = [c[0] + h[0], c[1] + h[1], c[2] + h[2]];
        if !proj.box_outside(&lo, &hi) {
            kept += 1;
            continue;
        }
        culled += 1;
        // Corners, edge midpoints and random points of a culled box are all out of frame.
        for _ in 0..200 {
            let p: [f32; 3] = std::array::from_fn(|k| match rng.gen_range(0..3) {
                0 => lo[k],
                1 => hi[k],
                _ => rng.gen_range(lo[k]..=hi[k]),
            });
            assert!(proj.project(&p).is_none(), "{p:?} in frame in a culled box");
        }
    }
    assert!(culled > 50 && kept > 50, "culled {culled}, kept {kept}");
}

#[test]
fn block_projection_matches_scalar_projection() {
    use super::zbuffer::{depth_bits_up, Projector};
    let mut rng = ChaCha8Rng::seed_from_u64(25);
    for _ in 0..50 {
        let cam = random_camera(&mut rng, 160, 120);
        let proj = Projector::new(&cam, 0.1);
        let mut points = random_cloud(&mut rng, 1000);
        points[3] = [f32::NAN, 0.0, 0.0];
        points[7] = [f32::INFINITY, 1.0, 2.0];
        let mut out = vec![[0u32; 2]; points.len()];
        proj.project_block(&points, &mut out, u32::MAX);
        for (p, o) in points.iter().zip(&out) {
            let want = proj
                .project(p)
                .map_or([u32::MAX, 0], |(u, v, z)| [u | v << 16, depth_bits_up(z)]);
            assert_eq!(*o, want, "{p:?}");
        }
    }
}

/// Undulating ground with four towers standing on it (their roofs and walls hide the ground
/// behind them) and a few points in the air: large smooth surfaces, and depth edges.
fn towns_cloud(rng: &mut ChaCha8Rng, n: usize) -> Vec<[f32; 3]> {
    use rand::Rng;
    let towers = [(-30.0, -25.0), (20.0, -10.0), (-5.0, 30.0), (35.0, 35.0)];
    (0..n)
        .map(|_| {
            let x: f64 = rng.gen_range(-60.0..60.0);
            let y: f64 = rng.gen_range(-60.0..60.0);
            let ground = 3.0 * (x / 10.0).sin() * (y / 13.0).cos();
            let tower = towers
                .iter()
                .any(|&(tx, ty): &(f64, f64)| (x - tx).abs() < 6.0 && (y - ty).abs() < 6.0);
            let z = if tower {
                // Roof or wall.
                if rng.gen_bool(0.5) {
                    ground + 20.0
                } else {
                    ground + rng.gen_range(0.0..20.0)
                }
            } else if rng.gen_bool(0.005) {
                rng.gen_range(0.0..25.0)
            } else {
                ground
            };
            [x as f32, y as f32, z as f32]
        })
        .collect()
}

/// A mask of one or two discs: large uniform areas and curved edges.
fn disc_mask(rng: &mut ChaCha8Rng, w: u32, h: u32) -> Mask {
    use rand::Rng;
    let discs: Vec<(f64, f64, f64)> = (0..rng.gen_range(1..=2))
        .map(|_| {
            (
                rng.gen_range(0.0..f64::from(w)),
                rng.gen_range(0.0..f64::from(h)),
                rng.gen_range(20.0..f64::from(w) / 2.0),
            )
        })
        .collect();
    let bits = (0..w * h)
        .map(|p| {
            let (u, v) = (f64::from(p % w), f64::from(p / w));
            discs.iter().any(|&(x, y, r)| (u - x).hypot(v - y) < r)
        })
        .collect();
    Mask::new(w, h, bits).unwrap()
}

/// The block decisions give the per-point vote's counts exactly: frame by frame on seeded
/// scenes (both z-buffer settings, each alone and both together), and over whole orbits
/// through `vote_frames` with both island rules; and they decide many blocks every way.
#[test]
fn block_decisions_match_per_point_counts() {
    use super::blocks::HIDDEN;
    use super::culling::block_boxes;
    use super::frames::{vote_frame, FrameScratch};
    let (w, h) = (320, 240);
    let configs = [VoteConfig::default(), VoteConfig::paper()];
    let mut fates_seen = [0usize; 4]; // undecided, hidden or culled, seen, voted
    for seed in 0..3u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(40 + seed);
        let points = towns_cloud(&mut rng, 120_000);
        let views: Vec<(Camera, Mask)> = (0..6)
            .map(|_| (random_camera(&mut rng, w, h), disc_mask(&mut rng, w, h)))
            .collect();
        // Frame by frame, on the cloud in Z-order (as vote_frames votes it).
        let order = super::order::spatial_order(&points).unwrap();
        let sorted: Vec<[f32; 3]> = order.iter().map(|&i| points[i as usize]).collect();
        let boxes = block_boxes(&sorted);
        for (cam, mask) in &views {
            for set in [&configs[..1], &configs[1..], &configs[..]] {
                let vote = |decide: bool| {
                    let mut counters = vec![vec![0u32; sorted.len()]; set.len()];
                    let mut refs: Vec<&mut [u32]> =
                        counters.iter_mut().map(|c| c.as_mut_slice()).collect();
                    let mut scratch = FrameScratch::default();
                    scratch.decide_blocks = decide;
                    let stats =
                        vote_frame(&sorted, &boxes, cam, mask, set, &mut refs, &mut scratch)
                            .unwrap();
                    (counters, stats, scratch)
                };
                let (per_point, stats, _) = vote(false);
                let (blocks, block_stats, scratch) = vote(true);
                for (c, (a, b)) in per_point.iter().zip(&blocks).enumerate() {
                    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
                        panic!(
                            "seed {seed}, config {:?}, sorted point {i}: per point {:#x}, \
                             blocks {:#x}",
                            set[c], a[i], b[i]
                        );
                    }
                }
                assert_eq!(stats, block_stats);
                for fate in scratch.fates().chunks(set.len()) {
                    let decided = fate[0] != u32::MAX;
                    for &f in &fate[..if decided { fate.len() } else { 1 }] {
                        let kind = match f {
                            u32::MAX => 0,
                            HIDDEN => 1,
                            1 => 2,
                            _ => 3,
                        };
                        fates_seen[kind] += 1;
                    }
                }
            }
        }
        // Whole orbits, several workers, in the cloud's order again.
        let load = |i: usize| -> Result<(Camera, Mask), std::io::Error> { Ok(views[i].clone()) };
        let run = |block_decisions: bool| {
            let tuning = FramesVoteConfig {
                workers: Some(2),
                block_decisions,
                ..FramesVoteConfig::default()
            };
            vote_frames(&points, views.len(), &configs, &tuning, load, &|_| {}).unwrap()
        };
        let (per_point, blocks) = (run(false), run(true));
        assert_eq!(per_point, blocks, "seed {seed}");
        for rule in [VoteRule::default(), VoteRule::paper()] {
            for (a, b) in per_point.iter().zip(&blocks) {
                assert_eq!(a.counts.classify(&rule), b.counts.classify(&rule));
            }
        }
        assert!(per_point[1].counts.votes.iter().any(|&v| v >= 3));
    }
    eprintln!("block fates (undecided, hidden/culled, seen, voted): {fates_seen:?}");
    assert!(
        fates_seen.iter().all(|&k| k >= 200),
        "the scenes should exercise every fate: {fates_seen:?}"
    );
}
