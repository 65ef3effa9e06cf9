//! Synthetic island scenes in the real input formats, with known ground truth.
//!
//! From an island outline in lon/lat this builds a [`World`] (a heightfield of land over a sea
//! plane in a local ENU frame at the outline's centroid), plans a Google-Earth-Studio-like
//! [`Orbit`], and renders what atoll reads: the GES tracking export, a Pi-Long-like reconstruction
//! in a random similarity frame, SAM3-like masks, and the [`Truth`]. The noise model and its
//! defaults are documented in `docs/synthetic.md`.
//!
//! Not a pure module: it builds the world and the frames in memory, and [`write_scene`]
//! (`synth::scene`) writes the scene folder it makes; it lives beside the measurement's layers,
//! not in [`crate::method`].
//!
//! Stages, each a pure function in its own file:
//! - [`world`]: [`build_world`], the outline rasterised (scanline) and a distance-to-shore dome;
//! - [`surroundings`]: a neighbouring island and a mainland round it (optional);
//! - [`orbit`]: [`plan_orbit`], cameras looking at the island centre, automatic framing;
//! - [`raycast`]: [`raycast::cast`], an exact two-level grid walk over the heightfield;
//! - [`cloud`]: [`cloud::reconstruct_frame`], pointmaps with drift, depth noise and thinning;
//! - [`masks`]: [`masks::render_frame`] and [`masks::noisy_mask`];
//! - [`scene`]: [`generate`] (in memory) and [`write_scene`] (streaming, one frame at a time).
//!
//! Every random draw comes from a per-stage, per-frame ChaCha8 stream of the one seed, so the same
//! seed gives byte-identical files whatever the number of threads.

pub mod cloud;
#[cfg(test)]
mod conditions_tests;
mod config;
pub mod edt;
pub mod masks;
pub mod noise;
pub mod orbit;
pub mod raycast;
pub mod scene;
pub mod surroundings;
pub mod truth;
pub mod world;

pub use config::{
    model_height, MainlandConfig, MaskNoiseConfig, NeighbourConfig, OrbitConfig, OrbitMode,
    ReconstructionConfig, SynthConfig, SynthProfile, WorldConfig,
};
pub use orbit::{plan_orbit, Orbit, OrbitGeometry};
pub use scene::{generate, write_scene, Stage, SynthScene};
pub use truth::{SimilarityRecord, Truth};
pub use world::{build_world, Heightfield, Label, World};

use std::path::PathBuf;

/// Why a synthetic scene could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The outline has no polygon with a positive area.
    #[error("the outline has no polygon with a positive area; give a Polygon or MultiPolygon in lon/lat degrees")]
    EmptyOutline,
    /// A parameter is out of range.
    #[error("invalid synthetic scene setting: {0}")]
    InvalidConfig(String),
    /// A setting is out of its range.
    #[error("invalid synthetic scene setting: {0}")]
    Config(#[from] crate::setting::ConfigError),
    /// The heightfield would be too large.
    #[error(
        "the island needs {cells} heightfield cells at {cell_size_m} m (at most {max_cells}); \
         choose a larger cell size"
    )]
    IslandTooLarge {
        /// Cells needed.
        cells: usize,
        /// Cell size used, metres.
        cell_size_m: f64,
        /// The limit.
        max_cells: usize,
    },
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
