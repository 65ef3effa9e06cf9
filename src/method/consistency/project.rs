//! Tracking against the project the footage was rendered from. On a closed orbit, tracking
//! frames shifted by k against the images are a rotation of the whole scene that the Sim(3)
//! and the masks absorb alike (see the module above); what can see it is the Google Earth Studio
//! project (`.esp`): its frame i is the camera of image i. [`match_project`] compares the
//! tracking's camera positions with the project's, frame by frame and at every shift up to a
//! bound, and [`check_project`] refuses a tracking that fits the project only when shifted.
//! Pure computation, ENU metres.

use super::median;
use crate::method::geodesy::{Geodetic, LocalFrame};

/// How the tracking is compared with the project.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectCheckConfig {
    /// Frames fit when their median distance is at most this fraction of the project's median
    /// step between frames, or `min_tolerance_m`, whichever is larger. Default 0.25.
    pub tolerance_steps: f64,
    /// The smallest tolerance, metres. Default 0.5 (GES writes the project's own values).
    pub min_tolerance_m: f64,
    /// Largest shift tried, frames (also at most half the frames). Default 60.
    pub max_shift_frames: usize,
}

impl Default for ProjectCheckConfig {
    fn default() -> Self {
        ProjectCheckConfig {
            tolerance_steps: 0.25,
            min_tolerance_m: 0.5,
            max_shift_frames: 60,
        }
    }
}

/// How the tracking fits the project.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProjectMatch {
    /// Frames compared (the shorter of the two sequences).
    pub frames_compared: usize,
    /// Frames in the tracking and rendered by the project.
    pub frames: [usize; 2],
    /// Median distance between tracking frame i and project frame i, metres.
    pub median_distance_m: f64,
    /// Largest distance between tracking frame i and project frame i, metres.
    pub max_distance_m: f64,
    /// The project's median step between consecutive frames, metres.
    pub step_m: f64,
    /// The tolerance the medians were held to, metres.
    pub tolerance_m: f64,
    /// The shift (tracking frame i against project frame i + shift) that fits best; 0 when the
    /// frames fit as they are.
    pub best_shift_frames: i64,
    /// The median distance at that shift, metres.
    pub best_shift_distance_m: f64,
}

impl ProjectMatch {
    /// Whether tracking frame i is the project's frame i.
    pub fn fits(&self) -> bool {
        self.median_distance_m <= self.tolerance_m
    }

    /// Whether the tracking fits the project only when shifted.
    pub fn shifted(&self) -> bool {
        !self.fits()
            && self.best_shift_frames != 0
            && self.best_shift_distance_m <= self.tolerance_m
    }
}

/// The tracking is shifted against the project.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the tracking is shifted against the project the footage was rendered from: tracking frame \
     i is the project's frame i{:+} (there {:.2} m apart; frame for frame {:.1} m apart, {:.1} m \
     per frame along the orbit); the tracking export must list the frames of this render from \
     its first frame",
    found.best_shift_frames,
    found.best_shift_distance_m,
    found.median_distance_m,
    found.step_m
)]
pub struct TrackingShifted {
    /// What the comparison found.
    pub found: ProjectMatch,
}

/// Compares tracked camera positions with the project's, frame by frame and at every shift up
/// to the configured bound; `None` with fewer than 3 common frames.
///
/// ```
/// use atoll::method::consistency::project::{match_project, ProjectCheckConfig};
/// use atoll::method::geodesy::Geodetic;
/// // 40 frames round a circle of about 500 m; the tracking starts 5 frames late.
/// let orbit: Vec<Geodetic> = (0..40).map(|i| {
///     let a = i as f64 * std::f64::consts::TAU / 40.0;
///     Geodetic { latitude_deg: 40.69 + 0.0045 * a.sin(), longitude_deg: -74.04 + 0.006 * a.cos(),
///                height_m: 350.0 }
/// }).collect();
/// let shifted: Vec<Geodetic> = orbit.iter().cycle().skip(5).take(40).copied().collect();
/// let cfg = ProjectCheckConfig::default();
/// assert!(match_project(&orbit, &orbit, &cfg).unwrap().fits());
/// let m = match_project(&shifted, &orbit, &cfg).unwrap();
/// assert!(m.shifted() && m.best_shift_frames == 5);
/// ```
pub fn match_project(
    tracked: &[Geodetic],
    project: &[Geodetic],
    config: &ProjectCheckConfig,
) -> Option<ProjectMatch> {
    let n = tracked.len().min(project.len());
    if n < 3 {
        return None;
    }
    let frame = LocalFrame::new(project[0]);
    let t: Vec<_> = tracked.iter().map(|g| frame.geodetic_to_enu(g)).collect();
    let p: Vec<_> = project.iter().map(|g| frame.geodetic_to_enu(g)).collect();
    let mut steps: Vec<f64> = p.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let step_m = median(&mut steps);
    let tolerance_m = (config.tolerance_steps * step_m).max(config.min_tolerance_m);
    // Median distance of tracking frame i from project frame i + shift, over the overlap.
    let at_shift = |shift: i64| -> (f64, f64) {
        let mut d: Vec<f64> = (0..t.len())
            .filter_map(|i| {
                let j = usize::try_from(i as i64 + shift).ok()?;
                Some((t[i] - p.get(j)?).norm())
            })
            .collect();
        let max = d.iter().copied().fold(0.0, f64::max);
        (median(&mut d), max)
    };
    let (median_distance_m, max_distance_m) = at_shift(0);
    let bound = config.max_shift_frames.min(n / 2) as i64;
    let (best_shift_frames, best_shift_distance_m) = (-bound..=bound)
        .map(|s| (s, at_shift(s).0))
        .filter(|(_, d)| d.is_finite())
        // Ties go to the smaller shift, so a frame-for-frame fit is reported as shift 0.
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.abs().cmp(&b.0.abs())))
        .unwrap_or((0, median_distance_m));
    Some(ProjectMatch {
        frames_compared: n,
        frames: [tracked.len(), project.len()],
        median_distance_m,
        max_distance_m,
        step_m,
        tolerance_m,
        best_shift_frames,
        best_shift_distance_m,
    })
}

/// Refuses a tracking that fits the project only when shifted. A tracking that fits at no
/// shift is not refused here (a project edited after the render, or eased keyframes atoll
/// interpolates otherwise): the caller warns.
pub fn check_project(found: &ProjectMatch) -> Result<(), TrackingShifted> {
    if found.shifted() {
        return Err(TrackingShifted {
            found: found.clone(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orbit(n: usize) -> Vec<Geodetic> {
        (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                Geodetic {
                    latitude_deg: -41.26 + 0.004 * a.sin(),
                    longitude_deg: 174.87 + 0.005 * a.cos(),
                    height_m: 400.0,
                }
            })
            .collect()
    }

    #[test]
    fn shifts_either_way_are_found_and_a_fit_is_shift_zero() {
        let o = orbit(90);
        let cfg = ProjectCheckConfig::default();
        let m = match_project(&o, &o, &cfg).unwrap();
        assert!(m.fits() && m.best_shift_frames == 0 && m.median_distance_m < 1e-6);
        assert!(check_project(&m).is_ok());
        for s in [1usize, 5, 30, 85] {
            let shifted: Vec<Geodetic> = o.iter().cycle().skip(s).take(90).copied().collect();
            let m = match_project(&shifted, &o, &cfg).unwrap();
            let expect = if s > 45 { s as i64 - 90 } else { s as i64 };
            assert_eq!(m.best_shift_frames, expect, "shift {s}");
            let e = check_project(&m).unwrap_err();
            assert!(e.to_string().contains(&format!("frame i{expect:+}")), "{e}");
        }
    }

    #[test]
    fn another_project_is_no_shift_and_a_short_one_compares_its_overlap() {
        let o = orbit(60);
        let other: Vec<Geodetic> = orbit(60)
            .into_iter()
            .map(|g| Geodetic {
                height_m: 900.0,
                ..g
            })
            .collect();
        let m = match_project(&o, &other, &ProjectCheckConfig::default()).unwrap();
        assert!(!m.fits() && !m.shifted());
        assert!(check_project(&m).is_ok());
        let m = match_project(&o, &o[..40], &ProjectCheckConfig::default()).unwrap();
        assert_eq!((m.frames_compared, m.frames), (40, [60, 40]));
        assert!(m.fits());
        assert!(match_project(&o[..2], &o, &ProjectCheckConfig::default()).is_none());
    }
}
