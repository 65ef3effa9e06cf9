//! The vote's floor on this machine: a projection-only loop over the same points and frames.
//!
//! An exact per-point vote must at least read every point that may be in frame and project it,
//! once a frame. [`projection_floor`] does only that, in the vote's own order (the same spatial
//! sort), the same culling of [`BLOCK`]-point boxes, the same branch-free projection and the
//! same frames-in-parallel workers, and counts what it projected; no z-buffer, no mask, no
//! counters. Its time a point and frame is the floor against which the vote's is judged
//! (`atoll bench` reports both, docs/performance.md "Roofline"). [`KernelBytes`] is the traffic
//! of each kernel's arrays, counted from the shares of points projected and in frame.

use super::culling::{block_boxes, culled, BLOCK};
use super::order::vote_order;
use super::pass2::OUTSIDE;
use super::tuning::{FramesVoteConfig, VotePlan};
use super::zbuffer::Projector;
use crate::method::camera::Camera;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What [`projection_floor`] measured.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Floor {
    /// Points in the cloud.
    pub points: usize,
    /// Frames projected.
    pub frames: usize,
    /// Frames projected at once (the vote's workers for the same cloud and frames).
    pub workers: usize,
    /// Wall time of the projection loop, seconds (the spatial sort before it not counted).
    pub seconds: f64,
    /// Points projected over all frames (those in blocks the culling kept).
    pub points_projected: u64,
    /// Points in frame over all frames.
    pub points_in_frame: u64,
}

impl Floor {
    /// Wall nanoseconds a point and frame.
    ///
    /// ```
    /// use atoll::method::vote::Floor;
    /// let f = Floor { points: 1000, frames: 10, workers: 2, seconds: 1e-5,
    ///                 points_projected: 6000, points_in_frame: 5000 };
    /// assert!((f.ns_per_point_frame() - 1.0).abs() < 1e-9);
    /// assert!((f.core_ns_per_point_frame() - 2.0).abs() < 1e-9);
    /// assert!((f.projected_share() - 0.6).abs() < 1e-12);
    /// ```
    pub fn ns_per_point_frame(&self) -> f64 {
        self.seconds * 1e9 / self.point_frames()
    }

    /// Core nanoseconds a point and frame: wall time times the workers.
    pub fn core_ns_per_point_frame(&self) -> f64 {
        self.ns_per_point_frame() * self.workers as f64
    }

    /// Share of point-frames projected (the rest were culled whole).
    pub fn projected_share(&self) -> f64 {
        self.points_projected as f64 / self.point_frames()
    }

    /// Share of point-frames in frame.
    pub fn in_frame_share(&self) -> f64 {
        self.points_in_frame as f64 / self.point_frames()
    }

    fn point_frames(&self) -> f64 {
        (self.points as f64 * self.frames as f64).max(1.0)
    }
}

/// Projects `points` (local ENU metres) into every one of `cameras` the way the vote's pass 1
/// does (in the vote's order, culled blocks skipped, `min_depth_m` as the vote's), `workers`
/// frames at once, and times it. Nothing is kept but the counts.
///
/// ```
/// use atoll::method::camera::{Camera, Intrinsics, Pose};
/// use atoll::method::vote::projection_floor;
/// use nalgebra::{Matrix3, Vector3};
/// // A camera at the ENU origin looking along +z; one point in front, one behind (metres).
/// let camera = Camera {
///     intrinsics: Intrinsics::from_vertical_fov(60.0, 64, 48),
///     pose: Pose { rotation: Matrix3::identity(), centre: Vector3::zeros() },
/// };
/// let floor = projection_floor(&[[0.0, 0.0, 10.0], [0.0, 0.0, -5.0]], &[camera; 3], 0.1, 2);
/// assert_eq!((floor.points_in_frame, floor.frames, floor.workers), (3, 3, 2));
/// ```
pub fn projection_floor(
    points: &[[f32; 3]],
    cameras: &[Camera],
    min_depth_m: f64,
    workers: usize,
) -> Floor {
    let order = vote_order(points, FramesVoteConfig::default().spatial_order);
    let sorted: Option<Vec<[f32; 3]>> = order
        .as_ref()
        .map(|o| o.iter().map(|&i| points[i as usize]).collect());
    drop(order);
    let points = sorted.as_deref().unwrap_or(points);
    let boxes = block_boxes(points);
    let workers = workers.clamp(1, cameras.len().max(1));
    let next = AtomicUsize::new(0);
    let totals = Mutex::new((0u64, 0u64));
    let start = Instant::now();
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| {
                let (mut projected, mut in_frame) = (0u64, 0u64);
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(camera) = cameras.get(i) else {
                        break;
                    };
                    let proj = Projector::new(camera, min_depth_m);
                    let (p, f) = project_frame(&proj, points, &boxes);
                    projected += p;
                    in_frame += f;
                }
                let mut t = totals.lock().unwrap_or_else(|e| e.into_inner());
                t.0 += projected;
                t.1 += in_frame;
            });
        }
    });
    let seconds = start.elapsed().as_secs_f64();
    let (points_projected, points_in_frame) =
        totals.into_inner().unwrap_or_else(|e| e.into_inner());
    Floor {
        points: points.len(),
        frames: cameras.len(),
        workers,
        seconds,
        points_projected,
        points_in_frame,
    }
}

/// One frame of the floor: points projected and points in frame.
fn project_frame(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[super::culling::BlockBox],
) -> (u64, u64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { project_frame_avx2(proj, points, boxes) };
    }
    project_frame_portable(proj, points, boxes)
}

/// [`project_frame`] compiled for AVX2, as the vote's pass 1 is.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn project_frame_avx2(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[super::culling::BlockBox],
) -> (u64, u64) {
    project_frame_portable(proj, points, boxes)
}

/// [`project_frame`] for any CPU.
#[inline(always)]
fn project_frame_portable(
    proj: &Projector,
    points: &[[f32; 3]],
    boxes: &[super::culling::BlockBox],
) -> (u64, u64) {
    let mut scratch = [[OUTSIDE, 0]; BLOCK];
    let (mut projected, mut in_frame) = (0u64, 0u64);
    for (b, pts) in points.chunks(BLOCK).enumerate() {
        if culled(proj, boxes, b) {
            continue;
        }
        let slots = &mut scratch[..pts.len()];
        proj.project_block(pts, slots, OUTSIDE);
        projected += pts.len() as u64;
        in_frame += slots.iter().filter(|s| s[0] != OUTSIDE).count() as u64;
    }
    (projected, in_frame)
}

/// Bytes a point and frame a kernel's arrays move (read plus written), counted from what it
/// touches, not measured (the build machine exposes no memory counters): the points (12 bytes
/// each), the projection cache (8), the packed counters (4 a configuration, read and written)
/// and the z-buffer cell of each point in frame (4, read and written; a per-pixel buffer of a
/// full-HD frame is 8 MB, so these are random accesses beyond L2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KernelBytes {
    /// Streamed in order: points, cache, counters.
    pub streamed: f64,
    /// Random accesses: the z-buffer cells.
    pub zbuffer: f64,
}

impl KernelBytes {
    /// The floor's: the projected points, read once.
    ///
    /// ```
    /// use atoll::method::vote::KernelBytes;
    /// assert_eq!(KernelBytes::floor(0.5).streamed, 6.0);
    /// ```
    pub fn floor(projected_share: f64) -> KernelBytes {
        KernelBytes {
            streamed: 12.0 * projected_share,
            zbuffer: 0.0,
        }
    }

    /// The vote's under `plan` with `configs` configurations. Pass 1 reads the projected points
    /// and, when caching, writes every point's cache entry (culled blocks too); pass 2 reads the
    /// cache (or the projected points again) and reads and writes the counters of the points in
    /// frame (groups of eight out of frame are skipped; counted as the in-frame share). Only one
    /// z-buffer is lowered point by point (a per-pixel one among several is reduced into the
    /// others), and pass 2 reads one threshold a configuration.
    ///
    /// ```
    /// use atoll::method::vote::{KernelBytes, VotePlan};
    /// let b = KernelBytes::vote(VotePlan { workers: 2, cached: true }, 2, 1.0, 1.0);
    /// assert_eq!((b.streamed, b.zbuffer), (12.0 + 8.0 + 8.0 + 16.0, 8.0 + 8.0));
    /// ```
    pub fn vote(
        plan: VotePlan,
        configs: usize,
        projected_share: f64,
        in_frame_share: f64,
    ) -> KernelBytes {
        let points = 12.0 * projected_share;
        let counters = 8.0 * configs as f64 * in_frame_share;
        let streamed = if plan.cached {
            points + 8.0 + 8.0 + counters
        } else {
            2.0 * points + counters
        };
        KernelBytes {
            streamed,
            zbuffer: (8.0 + 4.0 * configs as f64) * in_frame_share,
        }
    }

    /// Both together.
    pub fn total(&self) -> f64 {
        self.streamed + self.zbuffer
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::vote::tests::{random_camera, random_cloud};
    use rand::SeedableRng;

    /// The floor projects what the vote's pass 1 would: its in-frame count over all frames is
    /// the sum of the frames' in-frame points by the scalar projection.
    #[test]
    fn floor_counts_the_points_in_frame() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(30);
        let points = random_cloud(&mut rng, 70_000);
        let cameras: Vec<Camera> = (0..5).map(|_| random_camera(&mut rng, 160, 120)).collect();
        let want: u64 = cameras
            .iter()
            .map(|c| {
                let proj = Projector::new(c, 0.1);
                points.iter().filter(|p| proj.project(p).is_some()).count() as u64
            })
            .sum();
        assert!(want > 0);
        for workers in [1, 2, 8] {
            let f = projection_floor(&points, &cameras, 0.1, workers);
            assert_eq!(f.points_in_frame, want, "{workers} workers");
            assert!(f.points_projected >= want && f.points_projected <= 5 * 70_000);
            assert_eq!(f.workers, workers.min(5));
        }
    }
}
