//! Voting over a whole orbit: frames in parallel, and several configurations fed by one
//! projection of the cloud.
//!
//! Each worker takes whole frames: it owns its z-buffers and counters, so pass 1 is plain loads
//! and stores, and it decodes its own masks while the others vote. The cloud is put in Z-order
//! first, so consecutive points project close together and blocks of them out of frame are
//! skipped whole. Pass 1 projects every point once and caches its pixel and depth (8 bytes a
//! point; where the workers' caches would not fit, pass 2 projects again instead, see
//! [`super::ProjectionReuse`]); with a per-pixel z-buffer among the configurations (the paper's pass) only that one
//! is lowered point by point and the coarser ones are reduced from its pixels. Each cell's
//! minimum then becomes a threshold, and pass 2 ([`super::pass2`]) tests every cached point
//! against each configuration's threshold. The workers' counters are summed at the end
//! (saturating addition is associative for non-negative counts, so the result does not depend on
//! which worker took which frame). [`VoteCounts::add_frame`](super::VoteCounts::add_frame) runs
//! the same per-frame code for one frame. Measured on 10 M points and 150 full-HD frames: see
//! docs/performance.md.

use super::blocks::{decide, DepthGroups, MaskTiles, Reach, HIDDEN, SUB};
use super::culling::{block_boxes, BlockBox};
use super::order::{restore_order, vote_order};
use super::pass1::lower_zbuffers;
use super::pass2::{pass2_range, reproject_blocks, BitMask, Test, OUTSIDE};
use super::tuning::FramesVoteConfig;
use super::zbuffer::{Projector, ZBuffer};
use super::{cell_side_px, visibility_growth, FrameStats, VoteConfig, VoteCounts, VoteError};
use crate::method::camera::Camera;
use crate::method::mask::Mask;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Largest image side the packed cache can hold, pixels.
pub const MAX_SIDE_PX: u32 = 65_534;

/// Most frames [`vote_frames`] takes: the counts are 16-bit.
pub const MAX_FRAMES: usize = u16::MAX as usize;

/// Why [`vote_frames`] stopped: the lowest-numbered frame that failed.
#[derive(Debug, thiserror::Error)]
pub enum FramesError<E: std::error::Error + 'static> {
    /// The frame's camera or mask could not be had.
    #[error("frame {frame}")]
    Load {
        /// Frame index.
        frame: usize,
        /// Why.
        #[source]
        source: E,
    },
    /// The frame could not be voted.
    #[error("voting on frame {frame}")]
    Vote {
        /// Frame index.
        frame: usize,
        /// Why.
        #[source]
        source: VoteError,
    },
}

impl<E: std::error::Error + 'static> FramesError<E> {
    fn frame(&self) -> usize {
        match self {
            FramesError::Load { frame, .. } | FramesError::Vote { frame, .. } => *frame,
        }
    }
}

/// Counts and per-frame statistics of one configuration over all frames.
#[derive(Debug, Clone, PartialEq)]
pub struct FramesVote {
    /// Votes and visibility per point.
    pub counts: VoteCounts,
    /// Statistics of each frame, in frame order.
    pub frame_stats: Vec<FrameStats>,
}

/// Votes `points` (local ENU metres) in `frames` frames under each of `configs`, the same as
/// adding the frames one by one with [`VoteCounts::add_frame`] for each configuration. The
/// configurations must share `min_depth_m` (they share one projection).
///
/// `load(i)` gives frame `i`'s camera (same ENU frame, intrinsics at the mask's size) and
/// mask; it is called once per frame, from several threads. `progress(done)` is called after
/// each frame with the number of frames done. The first error, by frame index, stops the work.
///
/// ```
/// use atoll::method::camera::{Camera, Intrinsics, Pose};
/// use atoll::method::mask::Mask;
/// use atoll::method::vote::{vote_frames, FramesVoteConfig, VoteConfig, VoteCounts};
/// use nalgebra::{Matrix3, Vector3};
/// // Cameras at the ENU origin looking along +z, masks that are island everywhere.
/// let camera = Camera {
///     intrinsics: Intrinsics::from_vertical_fov(60.0, 64, 48),
///     pose: Pose { rotation: Matrix3::identity(), centre: Vector3::zeros() },
/// };
/// let points = [[0.0, 0.0, 10.0], [0.0, 0.0, 40.0], [3.0, 0.0, 12.0]]; // metres
/// let load = |_: usize| -> Result<(Camera, Mask), std::io::Error> {
///     Ok((camera, Mask::new(64, 48, vec![true; 64 * 48]).unwrap()))
/// };
/// let configs = [VoteConfig::default(), VoteConfig::paper()];
/// let out = vote_frames(&points, 4, &configs, &FramesVoteConfig::default(), load, &|_| {})
///     .unwrap();
/// assert_eq!(out[1].counts.votes, vec![4, 0, 4]); // the point behind is hidden in 4 frames
/// let mut one_by_one = VoteCounts::new(points.len());
/// for _ in 0..4 {
///     let (cam, mask) = load(0).unwrap();
///     one_by_one.add_frame(&points, &cam, &mask, &configs[0]).unwrap();
/// }
/// assert_eq!(out[0].counts, one_by_one);
/// ```
pub fn vote_frames<E, F>(
    points: &[[f32; 3]],
    frames: usize,
    configs: &[VoteConfig],
    tuning: &FramesVoteConfig,
    load: F,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<FramesVote>, FramesError<E>>
where
    E: std::error::Error + Send + 'static,
    F: Fn(usize) -> Result<(Camera, Mask), E> + Sync,
{
    validate(frames, configs)?;
    let order = vote_order(points, tuning.spatial_order);
    let sorted: Option<Vec<[f32; 3]>> = order
        .as_ref()
        .map(|o| o.par_iter().map(|&i| points[i as usize]).collect());
    let points = sorted.as_deref().unwrap_or(points);
    vote_ordered(
        points,
        order.as_deref(),
        frames,
        configs,
        tuning,
        load,
        progress,
    )
}

/// [`vote_frames`] holding one copy of the cloud while it votes (12 bytes a point less at the
/// peak): the points are put in spatial order in a new vector and the cloud's own is freed;
/// once the counts are in, the points go back to their own order, bit for bit, in `points`
/// (also on error), with half a copy of scratch. Points, cameras and counts as in [`vote_frames`] (local ENU metres); the
/// counts are the same (`frames_tests::matches_adding_frames_one_by_one` checks both).
pub fn vote_frames_in_place<E, F>(
    points: &mut Vec<[f32; 3]>,
    frames: usize,
    configs: &[VoteConfig],
    tuning: &FramesVoteConfig,
    load: F,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<FramesVote>, FramesError<E>>
where
    E: std::error::Error + Send + 'static,
    F: Fn(usize) -> Result<(Camera, Mask), E> + Sync,
{
    validate(frames, configs)?;
    let Some(order) = vote_order(points, tuning.spatial_order) else {
        return vote_ordered(points, None, frames, configs, tuning, load, progress);
    };
    // Sorted while the cloud's own order is still there (both held only here, before any
    // worker's scratch exists).
    let mut sorted: Vec<[f32; 3]> = order.par_iter().map(|&i| points[i as usize]).collect();
    *points = Vec::new();
    let voted = vote_ordered(
        &sorted,
        Some(&order),
        frames,
        configs,
        tuning,
        load,
        progress,
    );
    restore_order(&mut sorted, order);
    *points = sorted;
    voted
}

/// Refuses configurations that cannot be voted together, and too many frames.
fn validate<E: std::error::Error + 'static>(
    frames: usize,
    configs: &[VoteConfig],
) -> Result<(), FramesError<E>> {
    let invalid = |reason: String| FramesError::Vote {
        frame: 0,
        source: VoteError::InvalidConfig { reason },
    };
    for cfg in configs {
        cfg.validate().map_err(|e| FramesError::Vote {
            frame: 0,
            source: e.into(),
        })?;
    }
    if frames > MAX_FRAMES {
        return Err(invalid(format!(
            "{frames} frames: at most {MAX_FRAMES} can be voted (the counts are 16-bit); \
             use fewer frames"
        )));
    }
    // One projection serves every configuration, so they must agree on what is in frame.
    let min_depth_m = configs.first().map_or(0.0, |c| c.min_depth_m);
    if configs.iter().any(|c| c.min_depth_m != min_depth_m) {
        return Err(invalid(
            "configurations voted together must share min_depth_m".to_string(),
        ));
    }
    Ok(())
}

/// Votes `points`, which are the cloud's points in `order` (`points[j]` is the cloud's point
/// `order[j]`; `None`: the cloud's own order); the counts come back in the cloud's order.
fn vote_ordered<E, F>(
    points: &[[f32; 3]],
    order: Option<&[u32]>,
    frames: usize,
    configs: &[VoteConfig],
    tuning: &FramesVoteConfig,
    load: F,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<FramesVote>, FramesError<E>>
where
    E: std::error::Error + Send + 'static,
    F: Fn(usize) -> Result<(Camera, Mask), E> + Sync,
{
    let n = points.len();
    let boxes = block_boxes(points);
    let plan = tuning.plan(n, frames, configs.len());
    let workers = plan.workers;
    log::debug!(
        "vote: {workers} worker(s), projections {}",
        if plan.cached {
            "cached"
        } else {
            "recomputed in pass 2"
        }
    );
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let failure: Mutex<Option<FramesError<E>>> = Mutex::new(None);
    let stats: Mutex<Vec<Vec<FrameStats>>> =
        Mutex::new(vec![vec![FrameStats::default(); frames]; configs.len()]);
    let results: Mutex<Vec<Worker>> = Mutex::new(Vec::with_capacity(workers));
    let spent: Mutex<KernelSeconds> = Mutex::new(KernelSeconds::default());

    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| {
                let mut worker = Worker::new(n, configs.len());
                worker.scratch.recompute = !plan.cached;
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= frames {
                        break;
                    }
                    match worker.frame(points, &boxes, i, configs, tuning, &load) {
                        Ok(frame_stats) => {
                            let mut all = stats.lock().unwrap_or_else(|e| e.into_inner());
                            for (c, st) in frame_stats.into_iter().enumerate() {
                                all[c][i] = st;
                            }
                            drop(all);
                            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                        }
                        Err(err) => {
                            stop.store(true, Ordering::Relaxed);
                            let mut slot = failure.lock().unwrap_or_else(|e| e.into_inner());
                            if slot.as_ref().is_none_or(|f| err.frame() < f.frame()) {
                                *slot = Some(err);
                            }
                            break;
                        }
                    }
                }
                spent
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .add(&worker.scratch.seconds);
                worker.scratch = FrameScratch::default();
                results
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(worker);
            });
        }
    });
    if let Some(err) = failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(err);
    }
    let spent = spent.into_inner().unwrap_or_else(|e| e.into_inner());
    log::debug!(
        "vote: core seconds: masks {:.2}, pass 1 {:.2}, thresholds {:.2}, pass 2 {:.2}",
        spent.load,
        spent.pass1,
        spent.thresholds,
        spent.pass2
    );
    let mut workers = results.into_inner().unwrap_or_else(|e| e.into_inner());
    let stats = stats.into_inner().unwrap_or_else(|e| e.into_inner());
    Ok(stats
        .into_iter()
        .enumerate()
        .map(|(c, frame_stats)| FramesVote {
            counts: sum_counts(&mut workers, c, order, n),
            frame_stats,
        })
        .collect())
}

/// Sum of configuration `c`'s packed counters over the workers, in the cloud's order (`order`
/// as in [`vote_ordered`]).
///
/// The workers' counters are added into the first worker's, each freed once added, before
/// they are unpacked: so the sum never holds more than the workers' counters did while voting
/// (unpacking into the result beside every worker's counters was 4 bytes a point more, the
/// peak of a 100 M-point vote with two workers). Every frame adds at most one to each half
/// of a packed counter and at most [`MAX_FRAMES`] frames are voted, so neither half of the
/// sum overflows into the other: the same counts as adding each worker's halves separately.
fn sum_counts(workers: &mut [Worker], c: usize, order: Option<&[u32]>, n: usize) -> VoteCounts {
    let mut packed = workers
        .iter_mut()
        .filter_map(|w| w.counters.get_mut(c).map(std::mem::take));
    let mut total = packed.next().unwrap_or_default();
    for other in packed {
        total
            .par_iter_mut()
            .zip(other.par_iter())
            .with_min_len(1 << 14)
            .for_each(|(t, &o)| *t += o);
    }
    let mut votes = vec![0u16; n];
    let mut visible = vec![0u16; n];
    match order {
        None => add_packed(&mut votes, &mut visible, &total),
        Some(order) => {
            for (&i, &p) in order.iter().zip(&total) {
                let i = i as usize;
                visible[i] = (p & 0xffff) as u16;
                votes[i] = (p >> 16) as u16;
            }
        }
    }
    VoteCounts::from_parts(votes, visible)
}

/// Adds packed counters (`visible | votes << 16` per point) to `votes` and `visible`,
/// saturating at `u16::MAX`.
pub(crate) fn add_packed(votes: &mut [u16], visible: &mut [u16], packed: &[u32]) {
    votes
        .par_iter_mut()
        .zip(visible.par_iter_mut())
        .zip(packed.par_iter())
        .with_min_len(1 << 14)
        .for_each(|((vo, vi), &p)| {
            *vi = vi.saturating_add((p & 0xffff) as u16);
            *vo = vo.saturating_add((p >> 16) as u16);
        });
}

/// A worker: its scratch and its counters, reused from frame to frame.
struct Worker {
    scratch: FrameScratch,
    /// Per configuration, per point: `visible | votes << 16` (a worker votes at most
    /// [`MAX_FRAMES`] frames, so neither half overflows).
    counters: Vec<Vec<u32>>,
}

impl Worker {
    fn new(n: usize, configs: usize) -> Worker {
        Worker {
            scratch: FrameScratch::default(),
            counters: (0..configs).map(|_| vec![0; n]).collect(),
        }
    }

    /// Loads and votes frame `i` under every configuration.
    fn frame<E, F>(
        &mut self,
        points: &[[f32; 3]],
        boxes: &[BlockBox],
        i: usize,
        configs: &[VoteConfig],
        tuning: &FramesVoteConfig,
        load: &F,
    ) -> Result<Vec<FrameStats>, FramesError<E>>
    where
        E: std::error::Error + 'static,
        F: Fn(usize) -> Result<(Camera, Mask), E>,
    {
        let t = Instant::now();
        let (camera, mask) = load(i).map_err(|source| FramesError::Load { frame: i, source })?;
        self.scratch.seconds.load += t.elapsed().as_secs_f64();
        let mut counters: Vec<&mut [u32]> =
            self.counters.iter_mut().map(|c| c.as_mut_slice()).collect();
        self.scratch.decide_blocks = tuning.block_decisions && !self.scratch.recompute;
        vote_frame(
            points,
            boxes,
            &camera,
            &mask,
            configs,
            &mut counters,
            &mut self.scratch,
        )
        .map_err(|source| FramesError::Vote { frame: i, source })
    }
}

/// Scratch of one frame, reused from frame to frame: the projection cache, a z-buffer per
/// configuration and the packed mask.
#[derive(Debug, Default, Clone)]
pub(crate) struct FrameScratch {
    /// Per point: packed pixel `u | v << 16` (or [`OUTSIDE`]) and depth bits rounded up.
    cache: Vec<[u32; 2]>,
    zbufs: Vec<ZBuffer>,
    /// The frame's mask, one bit a pixel (a full-HD mask is 259 KB: it stays in L2).
    bits: BitMask,
    /// Packed counters of one frame, for [`VoteCounts::add_frame`].
    pub(crate) packed: Vec<u32>,
    /// The mask's tile summary and each z-buffer's threshold groups, for block decisions.
    tiles: MaskTiles,
    groups: Vec<DepthGroups>,
    /// Per block, per configuration: what each point adds ([`UNDECIDED`] first: point by point).
    fates: Vec<u32>,
    /// Count decided blocks whole ([`FramesVoteConfig::block_decisions`]; only with a cache).
    pub(crate) decide_blocks: bool,
    /// No cache: pass 2 projects every block again ([`super::ProjectionReuse::Recompute`]).
    pub(crate) recompute: bool,
    /// Blocks of the last frame counted whole, [`SUB`] points each (in frame or not).
    pub(crate) blocks_decided: usize,
    /// Per block of [`SUB`] points, where pass 1 put them (empty without decisions).
    reach: Vec<Reach>,
    /// Time spent in each part, summed over frames.
    pub(crate) seconds: KernelSeconds,
}

/// Seconds a worker spent in each part of its frames (`log::debug` at the end of a vote).
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct KernelSeconds {
    /// Loading cameras and masks (mask decoding).
    pub(crate) load: f64,
    /// Pass 1: projection and z-buffers (the cell sides' samples included).
    pub(crate) pass1: f64,
    /// Thresholds and the packed mask.
    pub(crate) thresholds: f64,
    /// Pass 2 (block decisions included).
    pub(crate) pass2: f64,
}

impl KernelSeconds {
    fn add(&mut self, o: &KernelSeconds) {
        self.load += o.load;
        self.pass1 += o.pass1;
        self.thresholds += o.thresholds;
        self.pass2 += o.pass2;
    }
}

impl FrameScratch {
    /// The last frame's block fates, one per configuration per block (empty without
    /// decisions).
    #[cfg(test)]
    pub(crate) fn fates(&self) -> &[u32] {
        &self.fates
    }
}

/// Fate of a block that goes point by point.
const UNDECIDED: u32 = u32::MAX;

/// Refuses a frame whose mask is not the camera's size, whose images are too large to vote or
/// whose counters are not one per point.
fn check_frame(
    points: &[[f32; 3]],
    camera: &Camera,
    mask: &Mask,
    counters: &[&mut [u32]],
) -> Result<(), VoteError> {
    let k = &camera.intrinsics;
    if (k.width, k.height) != (mask.width(), mask.height()) {
        return Err(VoteError::SizeMismatch {
            camera_width: k.width,
            camera_height: k.height,
            mask_width: mask.width(),
            mask_height: mask.height(),
        });
    }
    if k.width > MAX_SIDE_PX || k.height > MAX_SIDE_PX {
        return Err(VoteError::InvalidConfig {
            reason: format!(
                "images of {}×{} pixels are too large to vote (at most {MAX_SIDE_PX} a side)",
                k.width, k.height
            ),
        });
    }
    if let Some(c) = counters.iter().find(|c| c.len() != points.len()) {
        return Err(VoteError::CountMismatch {
            counts: c.len(),
            points: points.len(),
        });
    }
    Ok(())
}

/// Votes one frame under each of `configs` (sharing `min_depth_m`, validated by the caller),
/// skipping the blocks of [`BLOCK`](super::culling::BLOCK) points whose bounding box (`boxes`, empty for none) is out
/// of frame and, with `scratch.decide_blocks`, counting whole the blocks that [`super::blocks`] decides,
/// adding to the packed counters `counters[c]` (`visible | votes << 16` per point, each as long
/// as `points`; the caller keeps both halves below 2¹⁶ by voting at most [`MAX_FRAMES`] frames
/// into them).
pub(crate) fn vote_frame(
    points: &[[f32; 3]],
    boxes: &[BlockBox],
    camera: &Camera,
    mask: &Mask,
    configs: &[VoteConfig],
    counters: &mut [&mut [u32]],
    scratch: &mut FrameScratch,
) -> Result<Vec<FrameStats>, VoteError> {
    check_frame(points, camera, mask, counters)?;
    let k = &camera.intrinsics;
    let Some(first) = configs.first() else {
        return Ok(Vec::new());
    };
    let proj = Projector::new(camera, first.min_depth_m);
    let t = Instant::now();
    let FrameScratch {
        cache,
        zbufs,
        bits,
        tiles,
        groups,
        fates,
        blocks_decided,
        reach,
        decide_blocks,
        recompute,
        seconds,
        ..
    } = scratch;
    let (recompute, decide_blocks) = (*recompute, *decide_blocks && !*recompute);
    zbufs.resize_with(configs.len(), ZBuffer::default);
    let mut out = Vec::with_capacity(configs.len());
    let mut tests = Vec::with_capacity(configs.len());
    for (cfg, zb) in configs.iter().zip(zbufs.iter_mut()) {
        let side = cell_side_px(cfg, &proj, points, k.width, k.height);
        zb.reset(k.width, k.height, side);
        tests.push((visibility_growth(cfg, k, side), cfg.depth_tolerance_m));
        out.push(FrameStats {
            zbuffer_cell_px: side,
            ..FrameStats::default()
        });
    }
    // Without a cache (empty), pass 1 projects each block into a block's scratch.
    if recompute {
        *cache = Vec::new();
    } else {
        cache.resize(points.len(), [OUTSIDE, 0]);
    }
    reach.clear();
    if decide_blocks {
        reach.resize(points.len().div_ceil(SUB), Reach::None);
    }
    let in_frame = lower_zbuffers(&proj, points, boxes, cache, reach, zbufs);
    seconds.pass1 += t.elapsed().as_secs_f64();
    let t = Instant::now();
    bits.fill_from(mask);
    for (zb, (growth, tolerance_m)) in zbufs.iter_mut().zip(tests) {
        zb.make_thresholds(growth, tolerance_m);
    }
    seconds.thresholds += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let nc = configs.len();
    fates.clear();
    *blocks_decided = 0;
    if decide_blocks {
        tiles.fill_from(mask);
        groups.resize_with(nc, DepthGroups::default);
        for (g, zb) in groups.iter_mut().zip(zbufs.iter()) {
            g.fill_from(zb);
        }
        fates.resize(reach.len() * nc, UNDECIDED);
        for (r, fate) in reach.iter().zip(fates.chunks_exact_mut(nc)) {
            let decided = match r {
                Reach::None => {
                    fate.fill(HIDDEN);
                    true
                }
                Reach::Some => false,
                Reach::All(fp) => decide(fp, tiles, groups, fate),
            };
            if decided {
                *blocks_decided += 1;
            } else {
                fate[0] = UNDECIDED;
            }
        }
    }
    let mut tests: Vec<Test<'_>> = zbufs
        .iter()
        .zip(counters.iter_mut())
        .map(|(zbuf, packed)| Test {
            zbuf,
            packed,
            visible_n: 0,
            voted_n: 0,
        })
        .collect();
    let fates = Fates {
        fates,
        stride: nc,
        offset: 0,
    };
    match (recompute, tests.as_mut_slice()) {
        (true, tests) => reproject_blocks(&proj, points, boxes, |slots, r| match &mut *tests {
            [a] => pass2_range(slots, bits, &mut [a], r),
            [a, b] => pass2_range(slots, bits, &mut [a, b], r),
            many => {
                for t in many.iter_mut() {
                    pass2_range(slots, bits, &mut [t], r.clone());
                }
            }
        }),
        (false, [a]) => pass2_blocks(cache, bits, [a], &fates),
        (false, [a, b]) => pass2_blocks(cache, bits, [a, b], &fates),
        (false, many) => {
            for (k, t) in many.iter_mut().enumerate() {
                pass2_blocks(cache, bits, [t], &Fates { offset: k, ..fates });
            }
        }
    }
    seconds.pass2 += t.elapsed().as_secs_f64();
    for (st, t) in out.iter_mut().zip(&tests) {
        st.points_in_frame = in_frame;
        st.points_visible = t.visible_n;
        st.points_voted = t.voted_n;
    }
    Ok(out)
}

/// Block fates of one frame: configuration `offset + k` of block `b` at `b·stride + offset + k`
/// (empty: every block point by point).
#[derive(Clone, Copy)]
struct Fates<'a> {
    fates: &'a [u32],
    stride: usize,
    offset: usize,
}

impl Fates<'_> {
    fn undecided(&self, block: usize) -> bool {
        self.fates
            .get(block * self.stride)
            .is_none_or(|&f| f == UNDECIDED)
    }

    fn get(&self, block: usize, k: usize) -> u32 {
        self.fates[block * self.stride + self.offset + k]
    }
}

/// Pass 2 of one frame under the `N` tests: decided blocks of [`SUB`] points get their fate's counts whole, the
/// runs of undecided blocks go point by point through [`pass2`].
fn pass2_blocks<const N: usize>(
    cache: &[[u32; 2]],
    bits: &BitMask,
    mut tests: [&mut Test<'_>; N],
    fates: &Fates<'_>,
) {
    let (n, blocks) = (cache.len(), cache.len().div_ceil(SUB));
    let range = |from: usize, to: usize| from * SUB..(to * SUB).min(n);
    let mut b = 0;
    while b < blocks {
        if !fates.undecided(b) {
            let r = range(b, b + 1);
            for (k, t) in tests.iter_mut().enumerate() {
                let add = fates.get(b, k);
                if add != HIDDEN {
                    t.packed[r.clone()].iter_mut().for_each(|c| *c += add);
                    t.visible_n += r.len();
                    t.voted_n += if add >> 16 != 0 { r.len() } else { 0 };
                }
            }
            b += 1;
            continue;
        }
        let start = b;
        while b < blocks && fates.undecided(b) {
            b += 1;
        }
        let r = range(start, b);
        pass2_range(&cache[r.clone()], bits, &mut tests, r);
    }
}
