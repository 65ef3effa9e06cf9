//! atoll: real-scale island area and coastline from a Google Earth Studio orbit, a Pi-Long
//! reconstruction and per-frame island masks.
//!
//! Data flows one way through typed stages:
//!
//! ```text
//! footage/ (GES tracking JSON) ─┐
//! reconstruction/ (Pi-Long)    ─┼→ Scene ─align→ aligned cloud ─vote→ island points ─area→ Measurement
//! masks/ (PNG per frame)       ─┘                        ─georef→ coastline, rasters → products
//! ```
//!
//! The house has four layers, each a module (docs/architecture.md draws them):
//!
//! - [`method`]: pure computation, one stage per module ([`method::align`], [`method::vote`],
//!   [`method::area`], [`method::georef`], …). It reads no file, writes none and runs no model;
//!   `tests/layers.rs` fails when a method module names [`io`], [`pipeline`], [`infer`] or
//!   `std::fs`.
//! - [`io`]: the formats, readers and writers generic over `Read`/`Write` where the format
//!   allows; [`infer`]: the ONNX Runtime sessions.
//! - [`pipeline`]: the library calls a front end makes (`measure_scene`, `atlas`, `bench`, …),
//!   each reading with [`io`], computing with [`method`], writing with [`io`].
//! - The vocabulary every layer shares: [`setting`] (configuration ranges), [`remedy`] (which
//!   setting changes an error's outcome), [`ATOLL_VERSION`]; and the tools beside the
//!   measurement, which do their own I/O: [`synth`] (scene generator: it writes the scenes it
//!   makes), [`gazetteer`] (place names: it reads the embedded and user gazetteers), [`atlas`]
//!   (manifests and summaries), [`inspect`] (a scene's checks), [`csv_records`].
//!
//! The binary (`src/main.rs`, `src/cli`) is glue: arguments to validated configurations, then one
//! [`pipeline`] call.

/// atoll's version, as every product and report states it (the crate's version).
///
/// ```
/// assert_eq!(atoll::ATOLL_VERSION, env!("CARGO_PKG_VERSION"));
/// ```
pub const ATOLL_VERSION: &str = env!("CARGO_PKG_VERSION");

pub mod atlas;
pub mod csv_records;
pub mod gazetteer;
pub mod infer;
pub mod inspect;
pub mod io;
pub mod method;
pub mod pipeline;
pub mod remedy;
pub mod setting;
pub mod synth;
