//! Pure computation: every stage of the measurement, one module each, knowing nothing of
//! files, command lines, ONNX Runtime or progress bars (`tests/layers.rs` checks that no module
//! here names `crate::io`, `crate::pipeline`, `crate::infer` or `std::fs`).
//!
//! In the order the data flows: [`geodesy`] and [`camera`] (frames and cameras), [`align`]
//! (Umeyama Sim(3)), [`drift`], [`consistency`] (the gates that refuse what does not fit),
//! [`vote`] (back-projection of the masks), [`area`] (grids and area estimates), [`interval`],
//! [`measure`] (all of the above on one scene), [`coastline`] (marching squares, smoothing),
//! [`shore`] (the band re-decided by the masks), [`raster`], [`georef`] (ENU → WGS 84 and the
//! products' CRS, [`crs`], [`utm`]), [`compare`] (against a reference outline); beside them
//! [`plan`] (orbits to render), [`reconstruct`] (chunk plans and merging of model outputs),
//! [`segment`] and [`prompt`] (masks from model outputs), [`mask`], [`cloud`], [`stage`].

pub mod align;
pub mod area;
pub mod camera;
pub mod cloud;
pub mod coastline;
pub mod compare;
pub mod consistency;
pub mod crs;
pub mod drift;
pub mod geodesy;
pub mod georef;
pub mod interval;
pub mod mask;
pub mod measure;
pub mod plan;
pub mod prompt;
pub mod raster;
pub mod reconstruct;
pub mod segment;
pub mod shore;
pub mod stage;
pub mod utm;
pub mod vote;
