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
    for (workers, spatial_order) in [(1, true), (3, true), (2, false), (16, true)] {
        let tuning = FramesVoteConfig {
            workers: Some(workers),
            spatial_order,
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
                    "{workers} workers, order {spatial_order}"
                );
                assert_eq!(&got.frame_stats, stats);
            }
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
