//! Atlases of many islands: the pure parts of `atoll atlas` (manifest parsing, shard selection,
//! the per-island summary and the atlas pages). Files, threads, resume and partial folders are
//! the engine's, [`crate::pipeline::atlas`].

pub mod manifest;
pub mod shard;
pub mod summary;

pub use manifest::{parse_manifest, Entry, Manifest, ManifestError, ManifestFormat, Source};
pub use shard::{Shard, ShardError};
pub use summary::{fnv1a64, index_html, islands_geojson, summary_csv, IslandRow, Status};
