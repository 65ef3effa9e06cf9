//! How [`super::vote_frames`] spends memory and cores: how many frames are voted at once, and
//! whether pass 2 reads each point's projection from a cache or projects it again.

/// Bytes a point a worker's projection cache takes (packed pixel and depth bits).
const CACHE_BYTES: usize = 8;

/// Bytes a point a worker's counters take per configuration (`visible | votes << 16`).
const COUNTER_BYTES: usize = 4;

/// What a recomputing worker costs per point and frame against a caching one: pass 2 projects
/// every block again. Measured on the 10 M-point, 150-frame bench scene with one worker
/// (docs/performance.md, "Projection recomputed in pass 2").
const RECOMPUTE_COST: f64 = 1.25;

/// Where pass 2 gets each point's pixel and depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProjectionReuse {
    /// Cached while every wanted worker's cache fits in the scratch budget; otherwise
    /// recomputed where that runs more workers in the same memory ([`FramesVoteConfig::plan`]).
    #[default]
    Auto,
    /// Pass 1 caches every point's projection (8 bytes a point a worker), pass 2 reads it.
    Cache,
    /// Pass 2 projects every block of points again: no per-point scratch but the counters.
    Recompute,
}

/// Tuning of [`super::vote_frames`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FramesVoteConfig {
    /// Workers (frames voted at once); `None` takes rayon's thread count. Always capped by the
    /// number of frames and by `scratch_budget_bytes`.
    pub workers: Option<usize>,
    /// Memory all workers' scratch may take together, bytes (default 1 GiB). A worker needs
    /// 4 bytes a point per configuration for its counters, and 8 bytes a point for its
    /// projection cache if it keeps one; at least one worker always runs, with its cache
    /// under [`ProjectionReuse::Auto`] ([`FramesVoteConfig::plan`]).
    pub scratch_budget_bytes: usize,
    /// Vote the points in a spatial (Z-order) order, for cache locality (default true). The
    /// counts come back in the cloud's order either way; off, the order is the cloud's.
    pub spatial_order: bool,
    /// Count whole blocks of spatially sorted points at once where they land on one mask
    /// value and one visibility verdict (module `vote::blocks`). The counts are the same either
    /// way; only the work differs. Default false: on the 1 M- and 10 M-point bench scenes the
    /// per-frame summaries cost more than the blocks they decide save (docs/performance.md).
    /// Only a caching worker decides blocks (they come from its cache).
    pub block_decisions: bool,
    /// Cached or recomputed projections (default [`ProjectionReuse::Auto`]). The counts are the
    /// same either way.
    pub projection: ProjectionReuse,
}

impl Default for FramesVoteConfig {
    fn default() -> FramesVoteConfig {
        FramesVoteConfig {
            workers: None,
            scratch_budget_bytes: 1 << 30,
            spatial_order: true,
            block_decisions: false,
            projection: ProjectionReuse::Auto,
        }
    }
}

/// How a vote runs: [`FramesVoteConfig::plan`]'s answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VotePlan {
    /// Frames voted at once.
    pub workers: usize,
    /// Whether each worker caches its projections (else pass 2 recomputes them).
    pub cached: bool,
}

impl FramesVoteConfig {
    /// Workers to run for `points` points, `frames` frames and `configs` configurations:
    /// [`FramesVoteConfig::plan`]'s.
    ///
    /// ```
    /// use atoll::method::vote::{FramesVoteConfig, ProjectionReuse};
    /// let cached = FramesVoteConfig {
    ///     workers: Some(8),
    ///     projection: ProjectionReuse::Cache,
    ///     ..FramesVoteConfig::default()
    /// };
    /// // 10 M points, 2 configurations: 160 MB a caching worker, so 6 fit in 1 GiB.
    /// assert_eq!(cached.workers_for(10_000_000, 150, 2), 6);
    /// assert_eq!(cached.workers_for(10_000_000, 3, 2), 3); // never more workers than frames
    /// // By default the 8 wanted run, recomputing (80 MB each): 8 > 6 × 1.25.
    /// let auto = FramesVoteConfig { workers: Some(8), ..FramesVoteConfig::default() };
    /// assert_eq!(auto.workers_for(10_000_000, 150, 2), 8);
    /// ```
    pub fn workers_for(&self, points: usize, frames: usize, configs: usize) -> usize {
        self.plan(points, frames, configs).workers
    }

    /// Workers and projection reuse for `points` points, `frames` frames and `configs`
    /// configurations.
    ///
    /// Under [`ProjectionReuse::Auto`] every worker caches when all the wanted workers' caches
    /// fit in the budget. Otherwise the memory allowed is the budget, or one caching worker's
    /// scratch where that is more (one worker always runs); recomputing workers are chosen
    /// when more of them fit in it and they vote faster together, though each costs about
    /// a quarter more a frame.
    ///
    /// ```
    /// use atoll::method::vote::{FramesVoteConfig, VotePlan};
    /// let cfg = FramesVoteConfig { workers: Some(2), ..FramesVoteConfig::default() };
    /// // 10 M points, 2 configurations: two caching workers fit in 1 GiB.
    /// assert_eq!(cfg.plan(10_000_000, 150, 2), VotePlan { workers: 2, cached: true });
    /// // 100 M points: one caching worker takes 1.6 GB; two recomputing ones take the same.
    /// assert_eq!(cfg.plan(100_000_000, 150, 2), VotePlan { workers: 2, cached: false });
    /// ```
    pub fn plan(&self, points: usize, frames: usize, configs: usize) -> VotePlan {
        let wanted = self
            .workers
            .unwrap_or_else(rayon::current_num_threads)
            .min(frames)
            .max(1);
        let counters = points.saturating_mul(COUNTER_BYTES * configs).max(1);
        let caching = counters.saturating_add(points.saturating_mul(CACHE_BYTES));
        let fit = |budget: usize, per_worker: usize| (budget / per_worker).min(wanted);
        let budget = self.scratch_budget_bytes;
        match self.projection {
            ProjectionReuse::Cache => VotePlan {
                workers: fit(budget, caching).max(1),
                cached: true,
            },
            ProjectionReuse::Recompute => VotePlan {
                workers: fit(budget, counters).max(1),
                cached: false,
            },
            ProjectionReuse::Auto => {
                let cached = fit(budget, caching).max(1);
                let recomputing = fit(budget.max(caching), counters);
                if cached < wanted && recomputing as f64 > cached as f64 * RECOMPUTE_COST {
                    VotePlan {
                        workers: recomputing,
                        cached: false,
                    }
                } else {
                    VotePlan {
                        workers: cached,
                        cached: true,
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_within_the_budget() {
        let auto = |workers: usize, budget: usize| FramesVoteConfig {
            workers: Some(workers),
            scratch_budget_bytes: budget,
            ..FramesVoteConfig::default()
        };
        let plan = |cfg: FramesVoteConfig, n: usize| cfg.plan(n, 150, 2);
        // Everything fits: cached, as many as wanted.
        assert_eq!(plan(auto(4, 1 << 30), 1_000_000).workers, 4);
        assert!(plan(auto(4, 1 << 30), 1_000_000).cached);
        // 100 M points, 2 configurations: a caching worker is 1.6 GB, a recomputing one 0.8 GB.
        let big = plan(auto(8, 1 << 30), 100_000_000);
        assert_eq!((big.workers, big.cached), (2, false));
        // 3 GB: one caching worker fits, three recomputing ones do: 3 > 1.25.
        let three = plan(auto(8, 3_000_000_000), 100_000_000);
        assert_eq!((three.workers, three.cached), (3, false));
        // 6 GB: three caching or seven recomputing workers (7 > 3 × 1.25).
        let six = plan(auto(8, 6_000_000_000), 100_000_000);
        assert_eq!((six.workers, six.cached), (7, false));
        // 5 GB: three caching workers; six recomputing ones are worth more (6 > 3.75).
        assert!(!plan(auto(8, 5_000_000_000), 100_000_000).cached);
        // One wanted worker: recomputing never helps.
        assert!(plan(auto(1, 1), 100_000_000).cached);
        // Five wanted: four caching workers, or five recomputing: not worth it (5 = 4 × 1.25).
        let close = plan(auto(5, 4 * 1_600_000_000), 100_000_000);
        assert_eq!((close.workers, close.cached), (4, true));
        // Forced modes keep at least one worker.
        let forced = |projection| FramesVoteConfig {
            projection,
            ..auto(2, 1)
        };
        assert_eq!(
            plan(forced(ProjectionReuse::Recompute), 10),
            VotePlan {
                workers: 1,
                cached: false
            }
        );
        assert_eq!(
            plan(forced(ProjectionReuse::Cache), 10),
            VotePlan {
                workers: 1,
                cached: true
            }
        );
    }
}
