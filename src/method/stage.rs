//! The names of the pipeline's stages, shared by progress reports, timings and benchmarks.

/// One stage of `atoll run`, in pipeline order.
///
/// ```
/// use atoll::method::stage::Stage;
/// assert_eq!(Stage::Vote.name(), "vote");
/// assert_eq!(Stage::ALL.len(), 6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Reading tracking, reconstruction and masks.
    Read,
    /// The Sim(3) alignment and its application to cloud and poses.
    Align,
    /// Loading masks and voting (one step per frame).
    Vote,
    /// The area estimates on their grids.
    Grid,
    /// Tracing and georeferencing the coastline, building the rasters.
    Contour,
    /// Encoding and writing the product files.
    Products,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 6] = [
        Stage::Read,
        Stage::Align,
        Stage::Vote,
        Stage::Grid,
        Stage::Contour,
        Stage::Products,
    ];

    /// The stage's name in reports and benchmarks.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Read => "read",
            Stage::Align => "align",
            Stage::Vote => "vote",
            Stage::Grid => "grid",
            Stage::Contour => "contour",
            Stage::Products => "products",
        }
    }
}
