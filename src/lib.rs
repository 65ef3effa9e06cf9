//! atoll: real-scale island area and coastline from a Google Earth Studio orbit, a Pi-Long
//! reconstruction and per-frame island masks.
//!
//! Data flows one way through typed stages, each in its own module:
//!
//! ```text
//! footage/ (GES tracking JSON) ─┐
//! reconstruction/ (Pi-Long)    ─┼→ Scene ─align→ aligned cloud ─vote→ island points ─area→ Measurement
//! masks/ (PNG per frame)       ─┘
//! ```
//!
//! Pure computation ([`geodesy`], [`align`], [`vote`], [`area`]) knows nothing of files;
//! [`io`] reads and writes the formats; the binary is glue.

/// atoll's version, as every product and report states it (the crate's version).
///
/// ```
/// assert_eq!(atoll::ATOLL_VERSION, env!("CARGO_PKG_VERSION"));
/// ```
pub const ATOLL_VERSION: &str = env!("CARGO_PKG_VERSION");

pub mod align;
pub mod area;
pub mod atlas;
pub mod camera;
pub mod cloud;
pub mod coastline;
pub mod compare;
pub mod consistency;
pub mod crs;
pub mod csv_records;
pub mod drift;
pub mod gazetteer;
pub mod geodesy;
pub mod georef;
pub mod infer;
pub mod inspect;
pub mod interval;
pub mod io;
pub mod mask;
pub mod measure;
pub mod pipeline;
pub mod plan;
pub mod prompt;
pub mod raster;
pub mod reconstruct;
pub mod remedy;
pub mod segment;
pub mod setting;
pub mod shore;
pub mod stage;
pub mod synth;
pub mod utm;
pub mod vote;
