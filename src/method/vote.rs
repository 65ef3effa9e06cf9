//! Multi-view back-projection voting: which cloud points are island.
//!
//! Every aligned point (local ENU metres) is projected into every frame whose intrinsics are at
//! the mask's size. A z-buffer keeps the nearest depth per cell of pixels, so that points hidden
//! behind nearer surfaces (water behind the island, ground behind buildings) do not count. In a
//! frame a point is
//!
//! - *in frame* when it is deeper than [`VoteConfig::min_depth_m`] and falls inside the image
//!   (pixel rule of [`crate::method::camera`]: `u = floor(fx·X/Z + cx)`, `v = floor(fy·Y/Z + cy)`);
//! - *visible* when in frame and its depth `Z ≤ zmin·(1 + slope_tolerance·s/f) + depth_tolerance_m`,
//!   with `zmin` the nearest depth in its z-buffer cell of `s` pixels and `f` the smaller focal
//!   length (see [`VoteConfig`]);
//! - *voted* when visible and the mask is set at its pixel.
//!
//! [`VoteCounts`] accumulates votes and visibility over frames; a [`VoteRule`] turns them into
//! island flags. The paper's step 4 is `ZBufferCell::Fixed(1)`, `slope_tolerance = 0`,
//! `VoteRule::paper()`.
//!
//! The projection runs in `f64` with the same operations as [`Camera::project`]. Pass 1 projects
//! every point once, caches its pixel and depth and lowers the cell minima, kept as the bit
//! patterns of positive `f32` depths rounded up; pass 2 compares each cached depth, rounded up
//! the same way, with its cell's minimum (so a point and its cell's nearest point are compared
//! at the same precision; the test is within one `f32` ulp, 0.25 mm at 3 km, of the `f64` one).
//! [`VoteCounts::add_frame`] votes one frame on one thread; [`vote_frames`] votes whole orbits,
//! frames in parallel, several configurations from one projection.

mod blocks;
mod culling;
mod frames;
#[cfg(test)]
mod frames_tests;
mod order;
mod pass1;
mod pass2;
mod roofline;
#[cfg(test)]
mod tests;
mod tuning;
mod zbuffer;

pub use frames::{
    vote_frames, vote_frames_in_place, FramesError, FramesVote, MAX_FRAMES, MAX_SIDE_PX,
};
pub use roofline::{projection_floor, Floor, KernelBytes};
pub use tuning::{FramesVoteConfig, ProjectionReuse, VotePlan};

use crate::method::camera::{Camera, Intrinsics};
use crate::method::mask::Mask;
use crate::setting::{check, non_negative, positive, ConfigError, Setting};
use rayon::prelude::*;
use zbuffer::{Projector, MAX_CELL_PX};

/// Side of the z-buffer's cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ZBufferCell {
    /// A fixed cell side in pixels; 1 is the paper's per-pixel z-buffer.
    Fixed(u32),
    /// Per frame, `ceil(sqrt(points_per_cell / ρ))` pixels clamped to `[1, 64]`, where `ρ` is the
    /// number of points projected into the frame per pixel.
    ///
    /// Why: a thinned cloud leaves most pixels without a point, so a per-pixel z-buffer lets a
    /// hidden point through wherever no nearer point happens to land on the same pixel. Cells
    /// holding `points_per_cell` projected points on average are covered by the nearest surface
    /// with probability about `1 − e^(−k)` for Poisson-like density (k the front-surface points
    /// per cell): 4 gives ≈ 98 % where the front surface carries all the points. Raise it for
    /// stronger occlusion, lower it to keep fine relief.
    ///
    /// `ρ` is estimated from a systematic sample of at most 65 536 points (every `n/65536`-th),
    /// exact for smaller clouds.
    Auto {
        /// Projected points per cell wanted (default 4).
        points_per_cell: f64,
    },
}

impl Default for ZBufferCell {
    fn default() -> ZBufferCell {
        ZBufferCell::Auto {
            points_per_cell: 4.0,
        }
    }
}

/// How votes and visibility make an island point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VoteRule {
    /// The paper: island when `votes ≥ min_votes` (3).
    MinVotes {
        /// Votes needed.
        min_votes: u16,
    },
    /// atoll's default: island when `votes ≥ min_votes` and `votes ≥ min_fraction · visible`,
    /// so that a point seen in many frames must be on the island in most of them, not just in
    /// three stray masks.
    Visibility {
        /// Fraction of the frames that see the point which must vote for it (default 0.5).
        min_fraction: f64,
        /// Votes needed in any case (default 3).
        min_votes: u16,
    },
}

impl VoteRule {
    /// The paper's rule: island when a point gets at least 3 votes.
    ///
    /// ```
    /// use atoll::method::vote::VoteRule;
    /// assert_eq!(VoteRule::paper(), VoteRule::MinVotes { min_votes: 3 });
    /// ```
    pub fn paper() -> VoteRule {
        VoteRule::MinVotes { min_votes: 3 }
    }

    /// Whether a point with `votes` votes out of `visible` frames that see it is island.
    ///
    /// ```
    /// use atoll::method::vote::VoteRule;
    /// let rule = VoteRule::default(); // votes ≥ 3 and votes ≥ 0.5 · visible
    /// assert!(rule.is_island(6, 10) && !rule.is_island(4, 10) && !rule.is_island(2, 2));
    /// ```
    pub fn is_island(&self, votes: u16, visible: u16) -> bool {
        match *self {
            VoteRule::MinVotes { min_votes } => votes >= min_votes,
            VoteRule::Visibility {
                min_fraction,
                min_votes,
            } => votes >= min_votes && f64::from(votes) >= min_fraction * f64::from(visible),
        }
    }
}

impl Default for VoteRule {
    fn default() -> VoteRule {
        VoteRule::Visibility {
            min_fraction: 0.5,
            min_votes: 3,
        }
    }
}

/// Tuning of the back-projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoteConfig {
    /// Points at or nearer than this depth along the optical axis are not in frame, metres
    /// (default 0.1).
    pub min_depth_m: f64,
    /// Depth margin behind a cell's nearest point within which a point still counts as visible,
    /// metres (default 2.0).
    pub depth_tolerance_m: f64,
    /// Extra depth margin per metre of cell footprint, for surfaces seen obliquely (default 2.0).
    ///
    /// A cell of `s` pixels at depth `zmin` covers `s·zmin/f` metres (`f` the smaller focal
    /// length, pixels); a surface tilted by θ from facing the camera changes depth by up to
    /// `tan θ` times that across the cell, so without this margin a coarse cell on ground seen
    /// at 60° would hide most of its own ground. The margin is
    /// `slope_tolerance · s · zmin / f`: 2.0 keeps surfaces up to ≈ 63° from facing;
    /// 0 gives the paper's fixed tolerance.
    pub slope_tolerance: f64,
    /// Z-buffer cell side.
    pub zbuffer: ZBufferCell,
    /// Island rule used by [`VoteCounts::classify`] in the pipeline.
    pub rule: VoteRule,
}

impl Default for VoteConfig {
    fn default() -> VoteConfig {
        VoteConfig {
            min_depth_m: 0.1,
            depth_tolerance_m: 2.0,
            slope_tolerance: 2.0,
            zbuffer: ZBufferCell::default(),
            rule: VoteRule::default(),
        }
    }
}

impl VoteConfig {
    /// The paper's step 4: per-pixel z-buffer, fixed 2 m tolerance, island at 3 votes.
    ///
    /// ```
    /// use atoll::method::vote::{VoteConfig, ZBufferCell};
    /// assert_eq!(VoteConfig::paper().zbuffer, ZBufferCell::Fixed(1));
    /// ```
    pub fn paper() -> VoteConfig {
        VoteConfig {
            slope_tolerance: 0.0,
            zbuffer: ZBufferCell::Fixed(1),
            rule: VoteRule::paper(),
            ..VoteConfig::default()
        }
    }

    /// Checks the settings' ranges (the first one outside names itself).
    ///
    /// ```
    /// use atoll::setting::Setting;
    /// use atoll::method::vote::{VoteConfig, ZBufferCell};
    /// let cfg = VoteConfig { zbuffer: ZBufferCell::Fixed(0), ..VoteConfig::default() };
    /// assert_eq!(cfg.validate().unwrap_err().setting, Setting::ZBufferCell);
    /// assert!(VoteConfig::paper().validate().is_ok());
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative(Setting::DepthTolerance, self.depth_tolerance_m)?;
        non_negative(Setting::MinDepth, self.min_depth_m)?;
        non_negative(Setting::SlopeTolerance, self.slope_tolerance)?;
        if let VoteRule::Visibility { min_fraction, .. } = self.rule {
            check(
                Setting::MinFraction,
                (0.0..=1.0).contains(&min_fraction),
                "in [0, 1]",
                min_fraction,
            )?;
        }
        match self.zbuffer {
            ZBufferCell::Fixed(px) => check(
                Setting::ZBufferCell,
                (1..=256).contains(&px),
                "auto or 1..256 pixels",
                format!("{:?}", px.to_string()),
            ),
            ZBufferCell::Auto { points_per_cell } => {
                positive(Setting::ZBufferPointsPerCell, Some(points_per_cell))
            }
        }
    }
}

/// What went wrong while voting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VoteError {
    /// The camera's intrinsics are for another image size than the mask.
    #[error(
        "the camera's intrinsics are for {camera_width}×{camera_height} pixels but the mask is \
         {mask_width}×{mask_height}: scale them with Intrinsics::scaled_to(mask width, height)"
    )]
    SizeMismatch {
        /// Intrinsics width, pixels.
        camera_width: u32,
        /// Intrinsics height, pixels.
        camera_height: u32,
        /// Mask width, pixels.
        mask_width: u32,
        /// Mask height, pixels.
        mask_height: u32,
    },
    /// The counts were made for another number of points.
    #[error(
        "the vote counts hold {counts} points but {points} points were given: use one \
         VoteCounts per cloud"
    )]
    CountMismatch {
        /// Points in the counts.
        counts: usize,
        /// Points given.
        points: usize,
    },
    /// A setting is out of range.
    #[error("invalid voting configuration: {0}")]
    Config(#[from] ConfigError),
    /// The frames or images cannot be voted at all (too many frames, images too large,
    /// configurations that cannot be voted together).
    #[error("cannot vote: {reason}")]
    InvalidConfig {
        /// Why.
        reason: String,
    },
}

/// What one frame contributed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct FrameStats {
    /// Points projected inside the image and deeper than the minimum depth.
    pub points_in_frame: usize,
    /// Points that passed the z-buffer test.
    pub points_visible: usize,
    /// Visible points on a mask pixel.
    pub points_voted: usize,
    /// Z-buffer cell side used, pixels.
    pub zbuffer_cell_px: u32,
}

impl std::ops::Add for FrameStats {
    type Output = FrameStats;
    fn add(self, o: FrameStats) -> FrameStats {
        FrameStats {
            points_in_frame: self.points_in_frame + o.points_in_frame,
            points_visible: self.points_visible + o.points_visible,
            points_voted: self.points_voted + o.points_voted,
            zbuffer_cell_px: self.zbuffer_cell_px.max(o.zbuffer_cell_px),
        }
    }
}

/// Votes and visibility per point, accumulated over frames (saturating at `u16::MAX`).
///
/// Holds a reusable z-buffer, so adding a frame allocates nothing once the buffer has grown to
/// the largest frame's size. Clones and comparisons ignore that scratch.
#[derive(Debug, Clone, Default)]
pub struct VoteCounts {
    /// Frames in which the point was visible and on a mask pixel.
    pub votes: Vec<u16>,
    /// Frames in which the point was visible.
    pub visible: Vec<u16>,
    scratch: frames::FrameScratch,
}

impl PartialEq for VoteCounts {
    fn eq(&self, other: &VoteCounts) -> bool {
        self.votes == other.votes && self.visible == other.visible
    }
}

impl VoteCounts {
    /// Zero counts for `n_points` points.
    ///
    /// ```
    /// use atoll::method::vote::VoteCounts;
    /// let c = VoteCounts::new(3);
    /// assert_eq!((c.votes.len(), c.visible.len()), (3, 3));
    /// ```
    pub fn new(n_points: usize) -> VoteCounts {
        VoteCounts {
            votes: vec![0; n_points],
            visible: vec![0; n_points],
            scratch: frames::FrameScratch::default(),
        }
    }

    /// Counts made elsewhere (`votes[i] ≤ visible[i]` is expected but not required).
    ///
    /// ```
    /// use atoll::method::vote::{VoteCounts, VoteRule};
    /// let c = VoteCounts::from_counts(vec![1, 4], vec![9, 5]).unwrap();
    /// assert_eq!(c.classify(&VoteRule::paper()), vec![false, true]);
    /// ```
    pub fn from_counts(votes: Vec<u16>, visible: Vec<u16>) -> Result<VoteCounts, VoteError> {
        if votes.len() != visible.len() {
            return Err(VoteError::CountMismatch {
                counts: votes.len(),
                points: visible.len(),
            });
        }
        Ok(VoteCounts {
            votes,
            visible,
            scratch: frames::FrameScratch::default(),
        })
    }

    /// Counts of equal length (checked by the caller).
    fn from_parts(votes: Vec<u16>, visible: Vec<u16>) -> VoteCounts {
        debug_assert_eq!(votes.len(), visible.len());
        VoteCounts {
            votes,
            visible,
            scratch: frames::FrameScratch::default(),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.votes.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.votes.is_empty()
    }

    /// Projects `points` (local ENU metres, after alignment) into one frame and adds its votes
    /// and visibility. `camera` is in the same ENU frame, with intrinsics at the mask's size.
    ///
    /// ```
    /// use atoll::method::camera::{Camera, Intrinsics, Pose};
    /// use atoll::method::mask::Mask;
    /// use atoll::method::vote::{VoteConfig, VoteCounts, ZBufferCell};
    /// use nalgebra::{Matrix3, Vector3};
    /// // A camera at the ENU origin looking along +z, a mask that is island everywhere.
    /// let camera = Camera {
    ///     intrinsics: Intrinsics::from_vertical_fov(60.0, 64, 48),
    ///     pose: Pose { rotation: Matrix3::identity(), centre: Vector3::zeros() },
    /// };
    /// let mask = Mask::new(64, 48, vec![true; 64 * 48]).unwrap();
    /// // A near point, one 30 m behind it on the same ray (hidden), one behind the camera.
    /// let points = [[0.0, 0.0, 10.0], [0.0, 0.0, 40.0], [0.0, 0.0, -5.0]]; // metres
    /// let mut counts = VoteCounts::new(points.len());
    /// let cfg = VoteConfig { zbuffer: ZBufferCell::Fixed(1), ..VoteConfig::default() };
    /// let stats = counts.add_frame(&points, &camera, &mask, &cfg).unwrap();
    /// assert_eq!(counts.votes, vec![1, 0, 0]);
    /// assert_eq!((stats.points_in_frame, stats.points_visible), (2, 1));
    /// ```
    pub fn add_frame(
        &mut self,
        points: &[[f32; 3]],
        camera: &Camera,
        mask: &Mask,
        cfg: &VoteConfig,
    ) -> Result<FrameStats, VoteError> {
        cfg.validate()?;
        if points.len() != self.votes.len() {
            return Err(VoteError::CountMismatch {
                counts: self.votes.len(),
                points: points.len(),
            });
        }
        let VoteCounts {
            votes,
            visible,
            scratch,
        } = self;
        let mut packed = std::mem::take(&mut scratch.packed);
        packed.clear();
        packed.resize(points.len(), 0);
        let stats = frames::vote_frame(
            points,
            &[],
            camera,
            mask,
            std::slice::from_ref(cfg),
            &mut [packed.as_mut_slice()],
            scratch,
        );
        if stats.is_ok() {
            frames::add_packed(votes, visible, &packed);
        }
        scratch.packed = packed;
        let stats = stats?;
        Ok(stats.first().copied().unwrap_or_default())
    }

    /// Island flags under `rule`, one per point.
    ///
    /// ```
    /// use atoll::method::vote::{VoteCounts, VoteRule};
    /// let c = VoteCounts::from_counts(vec![3, 3], vec![4, 10]).unwrap();
    /// assert_eq!(c.classify(&VoteRule::paper()), vec![true, true]);
    /// assert_eq!(c.classify(&VoteRule::default()), vec![true, false]); // 3 of 10 is too few
    /// ```
    pub fn classify(&self, rule: &VoteRule) -> Vec<bool> {
        self.votes
            .par_iter()
            .zip(&self.visible)
            .map(|(&v, &s)| rule.is_island(v, s))
            .collect()
    }
}

/// The z-buffer cell side of one frame under `cfg`, pixels.
fn cell_side_px(
    cfg: &VoteConfig,
    proj: &Projector,
    points: &[[f32; 3]],
    width: u32,
    height: u32,
) -> u32 {
    match cfg.zbuffer {
        ZBufferCell::Fixed(side) => side.clamp(1, width.max(height).max(1)),
        ZBufferCell::Auto { points_per_cell } => {
            auto_cell_px(proj, points, width, height, points_per_cell)
        }
    }
}

/// The factor on a cell's nearest depth in the visibility test
/// `z ≤ zmin·(1 + slope·s/f) + tolerance`.
fn visibility_growth(cfg: &VoteConfig, k: &Intrinsics, side: u32) -> f64 {
    let focal = k.fx.abs().min(k.fy.abs());
    if focal > 0.0 {
        1.0 + cfg.slope_tolerance * f64::from(side) / focal
    } else {
        1.0
    }
}

/// The Auto cell side for one frame: `ceil(sqrt(points_per_cell / ρ))` clamped to `[1, 64]`,
/// with `ρ` the in-frame points per pixel estimated from a systematic sample.
fn auto_cell_px(
    proj: &Projector,
    points: &[[f32; 3]],
    width: u32,
    height: u32,
    points_per_cell: f64,
) -> u32 {
    const SAMPLE: usize = 1 << 16;
    const BATCH: usize = 256;
    let stride = points.len().div_ceil(SAMPLE).max(1);
    // The sample is projected in batches by the branch-free `project_block` (the same
    // decisions as `project`, two to four points an instruction).
    let (mut sampled, mut hits) = (0usize, 0usize);
    let mut batch = [[0f32; 3]; BATCH];
    let mut out = [[0u32; 2]; BATCH];
    let mut picks = points.iter().step_by(stride).peekable();
    while picks.peek().is_some() {
        let n = batch
            .iter_mut()
            .zip(&mut picks)
            .map(|(b, p)| *b = *p)
            .count();
        proj.project_block(&batch[..n], &mut out[..n], u32::MAX);
        sampled += n;
        hits += out[..n].iter().filter(|o| o[0] != u32::MAX).count();
    }
    let pixels = f64::from(width) * f64::from(height);
    if hits == 0 || sampled == 0 || pixels == 0.0 {
        return MAX_CELL_PX;
    }
    let in_frame = hits as f64 * points.len() as f64 / sampled as f64;
    let density = in_frame / pixels;
    let side = (points_per_cell / density).sqrt().ceil();
    if side.is_finite() {
        side.clamp(1.0, f64::from(MAX_CELL_PX)) as u32
    } else {
        MAX_CELL_PX
    }
}
