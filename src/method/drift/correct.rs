//! [`correct_points`]: each point moved by the mean correction of the frames that see it.
//!
//! The work is every point against every tried frame (10 M points × 38 frames on the bench
//! scene), so the points go in blocks of [`LANES`], each frame's test and correction computed
//! for the whole block in plain `f64` arrays the compiler vectorises (four points an
//! instruction with AVX2, chosen at run time). The arithmetic is nalgebra's, operation for
//! operation (a 3 × 3 product is `(m₀·x₀ + m₁·x₁) + m₂·x₂` a row, the sums in frame order), so
//! the points come out bit for bit as from the per-point version; an oracle test checks it.
//! Measured in docs/performance.md.

use crate::method::align::Sim3;
use crate::method::camera::Camera;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Points tested together against each frame.
const LANES: usize = 64;

/// One tried frame: its view test and its correction, as plain numbers.
#[derive(Debug, Clone, Copy)]
struct Frame {
    /// World-to-camera rotation, rows.
    w: [[f64; 3]; 3],
    centre: [f64; 3],
    /// fx, fy, cx, cy.
    k: [f64; 4],
    size: [f64; 2],
    scale: f64,
    /// Rotation of the correction, rows.
    r: [[f64; 3]; 3],
    t: [f64; 3],
}

impl Frame {
    fn new(c: &Camera, sim: &Sim3) -> Frame {
        let i = &c.intrinsics;
        let w = c.pose.rotation.transpose();
        let rows =
            |m: &nalgebra::Matrix3<f64>| [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]);
        let p = &c.pose.centre;
        Frame {
            w: rows(&w),
            centre: [p.x, p.y, p.z],
            k: [i.fx, i.fy, i.cx, i.cy],
            size: [f64::from(i.width), f64::from(i.height)],
            scale: sim.scale,
            r: rows(&sim.rotation),
            t: [sim.translation.x, sim.translation.y, sim.translation.z],
        }
    }
}

/// Moves every point by the mean correction of the frames it is in view of (`cameras`, the
/// aligned reconstruction cameras, one per `sims` entry), trying at most `max_frames` frames
/// spread evenly. Returns (points moved, mean shift, largest shift), metres.
pub fn correct_points(
    points: &mut [[f32; 3]],
    cameras: &[Camera],
    sims: &[Sim3],
    max_frames: usize,
) -> (usize, f64, f64) {
    let n = cameras.len().min(sims.len());
    if n == 0 {
        return (0, 0.0, 0.0);
    }
    let step = n.div_ceil(max_frames.max(1));
    let frames: Vec<Frame> = (0..n)
        .step_by(step)
        .map(|i| Frame::new(&cameras[i], &sims[i]))
        .collect();
    let (moved, sum, max) = points
        .par_chunks_mut(4096)
        .map(|chunk| {
            // The shifts summed in point order, as the per-point version did.
            let mut totals = (0usize, 0.0f64, 0.0f64);
            for block in chunk.chunks_mut(LANES) {
                correct_block(&frames, block, &mut totals);
            }
            totals
        })
        .reduce(
            || (0, 0.0, 0.0),
            |a, b| (a.0 + b.0, a.1 + b.1, a.2.max(b.2)),
        );
    (moved, if moved > 0 { sum / moved as f64 } else { 0.0 }, max)
}

/// [`correct_points`] of at most [`LANES`] points, adding to `totals` (moved, sum of shifts,
/// largest shift).
fn correct_block(frames: &[Frame], block: &mut [[f32; 3]], totals: &mut (usize, f64, f64)) {
    let mut acc = [[0.0f64; LANES]; 3];
    let mut seen_by = [0.0f64; LANES];
    let mut x = [[0.0f64; LANES]; 3];
    for (i, p) in block.iter().enumerate() {
        for a in 0..3 {
            x[a][i] = f64::from(p[a]);
        }
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { accumulate_avx2(frames, &x, &mut acc, &mut seen_by) };
    } else {
        accumulate(frames, &x, &mut acc, &mut seen_by);
    }
    #[cfg(not(target_arch = "x86_64"))]
    accumulate(frames, &x, &mut acc, &mut seen_by);
    let (moved, sum, max) = totals;
    for (i, p) in block.iter_mut().enumerate() {
        // A whole number of frames, exact in `f64`.
        let k = seen_by[i];
        if k == 0.0 {
            continue;
        }
        let x = Vector3::new(x[0][i], x[1][i], x[2][i]);
        let y = Vector3::new(acc[0][i], acc[1][i], acc[2][i]) / k;
        let shift = (y - x).norm();
        *p = [y.x as f32, y.y as f32, y.z as f32];
        *moved += 1;
        *sum += shift;
        *max = max.max(shift);
    }
}

/// [`accumulate`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accumulate_avx2(
    frames: &[Frame],
    x: &[[f64; LANES]; 3],
    acc: &mut [[f64; LANES]; 3],
    seen_by: &mut [f64; LANES],
) {
    accumulate(frames, x, acc, seen_by);
}

/// Adds each frame's corrected position of every point it sees to `acc`, in frame order, and
/// counts the frames in `seen_by`. Branch-free over the lanes, with the view test as a bit mask
/// so every lane is an `f64` (lanes past the block's points hold zeros and are not read back):
/// an unseen frame leaves a sum's bits as they were, as skipping it did.
#[inline(always)]
fn accumulate(
    frames: &[Frame],
    x: &[[f64; LANES]; 3],
    acc: &mut [[f64; LANES]; 3],
    seen_by: &mut [f64; LANES],
) {
    let [x0, x1, x2] = x;
    let all = |c: bool| if c { u64::MAX } else { 0 };
    let add = |sum: f64, term: f64, mask: u64| {
        f64::from_bits(sum.to_bits() & !mask | (sum + term).to_bits() & mask)
    };
    for f in frames {
        let [a0, a1, a2] = &mut *acc;
        for i in 0..LANES {
            let (p0, p1, p2) = (x0[i], x1[i], x2[i]);
            let d = [p0 - f.centre[0], p1 - f.centre[1], p2 - f.centre[2]];
            let q = |r: &[f64; 3], v: &[f64; 3]| r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
            let (qx, qy, qz) = (q(&f.w[0], &d), q(&f.w[1], &d), q(&f.w[2], &d));
            let u = f.k[0] * qx / qz + f.k[2];
            let v = f.k[1] * qy / qz + f.k[3];
            let seen = all(qz > 0.0)
                & all(u >= 0.0)
                & all(u < f.size[0])
                & all(v >= 0.0)
                & all(v < f.size[1]);
            let p = [p0, p1, p2];
            let m = |r: usize| f.scale * q(&f.r[r], &p) + f.t[r];
            a0[i] = add(a0[i], m(0), seen);
            a1[i] = add(a1[i], m(1), seen);
            a2[i] = add(a2[i], m(2), seen);
            seen_by[i] = add(seen_by[i], 1.0, seen);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::camera::{Intrinsics, Pose};
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};

    /// The per-point version this module replaced: nalgebra, one point and one frame at a time.
    fn reference(points: &mut [[f32; 3]], cameras: &[Camera], sims: &[Sim3], max: usize) -> usize {
        let n = cameras.len().min(sims.len());
        let step = n.div_ceil(max.max(1));
        let mut moved = 0;
        for p in points.iter_mut() {
            let x = Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let (mut acc, mut k) = (Vector3::zeros(), 0usize);
            for i in (0..n).step_by(step) {
                let c = &cameras[i];
                let q = c.pose.rotation.transpose() * (x - c.pose.centre);
                if q.z <= 0.0 {
                    continue;
                }
                let ki = &c.intrinsics;
                let u = ki.fx * q.x / q.z + ki.cx;
                let v = ki.fy * q.y / q.z + ki.cy;
                if (0.0..f64::from(ki.width)).contains(&u)
                    && (0.0..f64::from(ki.height)).contains(&v)
                {
                    acc += sims[i].apply(&x);
                    k += 1;
                }
            }
            if k > 0 {
                let y = acc / k as f64;
                *p = [y.x as f32, y.y as f32, y.z as f32];
                moved += 1;
            }
        }
        moved
    }

    /// Bit for bit the per-point version, on seeded cameras round a cloud, with points in
    /// and out of view and at the frames' borders, and block sizes that are not multiples of
    /// the lanes.
    #[test]
    fn matches_the_per_point_version_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(61);
        for round in 0..6 {
            let frames = rng.gen_range(1..60);
            let cameras: Vec<Camera> = (0..frames)
                .map(|_| {
                    let yaw = rng.gen_range(0.0..std::f64::consts::TAU);
                    let centre = Vector3::new(800.0 * yaw.cos(), 800.0 * yaw.sin(), 300.0);
                    // Looking roughly at the origin, with some roll.
                    let forward = (-centre).normalize();
                    let rot = Rotation3::face_towards(&forward, &Vector3::z())
                        * Rotation3::from_euler_angles(0.0, 0.0, rng.gen_range(-0.2..0.2));
                    Camera {
                        intrinsics: Intrinsics::from_vertical_fov(
                            rng.gen_range(20.0..70.0),
                            1920,
                            1080,
                        ),
                        pose: Pose {
                            rotation: *rot.matrix(),
                            centre,
                        },
                    }
                })
                .collect();
            let sims: Vec<Sim3> = (0..frames)
                .map(|_| Sim3 {
                    scale: rng.gen_range(0.98..1.02),
                    rotation: *Rotation3::from_euler_angles(
                        rng.gen_range(-0.01..0.01),
                        rng.gen_range(-0.01..0.01),
                        rng.gen_range(-0.01..0.01),
                    )
                    .matrix(),
                    translation: Vector3::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
                })
                .collect();
            let n = rng.gen_range(1..20_000);
            let mut pts: Vec<[f32; 3]> = (0..n)
                .map(|_| std::array::from_fn(|_| rng.gen_range(-700.0..700.0f32)))
                .collect();
            pts.push([0.0, 0.0, 5000.0]); // behind or beside every camera
            let mut expected = pts.clone();
            let max = rng.gen_range(1..70);
            let expected_moved = reference(&mut expected, &cameras, &sims, max);
            let (moved, _, _) = correct_points(&mut pts, &cameras, &sims, max);
            assert_eq!(moved, expected_moved, "round {round}");
            let changed = expected
                .iter()
                .zip(&pts)
                .filter(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits))
                .count();
            assert_eq!(changed, 0, "round {round}: {changed} of {n} points differ");
            assert!(
                moved > 0 && moved < pts.len(),
                "round {round}: {moved} moved"
            );
        }
    }
}
