//! Readers and writers of the real input and output formats. Readers are generic over
//! `Read`, writers over `Write`; the `*_file` helpers attach the path to every error.

pub mod coastline_geojson;
pub mod copc;
pub mod esp;
pub mod frames;
pub mod geotiff;
pub mod ges;
pub mod height_ramp;
pub mod html;
pub mod las;
pub mod masks;
pub mod outline;
pub mod output;
pub mod pilong;
pub mod ply;
pub mod preview;
pub mod products;
pub mod qgis;
pub mod reference;
pub mod report;
pub mod shown;
pub mod stac;
pub mod world_file;

use std::path::PathBuf;

/// An input file or folder that could not be read, with its path: the error every `*_file` and
/// `*_dir` reader returns. Displays as one line, `PATH: problem`.
///
/// ```
/// use atoll::io::{InputError, InputErrorKind};
/// let e = InputError::new(
///     "masks/frame_0001.png",
///     std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory"),
/// );
/// assert_eq!(e.to_string(), "masks/frame_0001.png: cannot read: No such file or directory");
/// assert!(matches!(e.kind, InputErrorKind::Io(_)));
/// ```
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct InputError {
    /// The file or folder concerned.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: InputErrorKind,
}

impl InputError {
    /// An error about `path`.
    pub fn new(path: impl Into<PathBuf>, kind: impl Into<InputErrorKind>) -> InputError {
        InputError {
            path: path.into(),
            kind: kind.into(),
        }
    }
}

/// What went wrong with an input file or folder.
#[derive(Debug, thiserror::Error)]
pub enum InputErrorKind {
    /// The operating system could not open or read it.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// A Google Earth Studio tracking export that is not valid.
    #[error("invalid Google Earth Studio tracking JSON: {0}")]
    Tracking(#[from] ges::GesError),
    /// A Google Earth Studio project that is not valid.
    #[error("invalid Google Earth Studio project (.esp): {0}")]
    Project(#[from] esp::EspError),
    /// A PLY point cloud that is not valid.
    #[error("invalid PLY point cloud: {0}")]
    Ply(#[from] ply::PlyError),
    /// A `camera_poses.txt` that is not valid.
    #[error("invalid camera poses: {0}")]
    Poses(#[from] pilong::PosesError),
    /// An `intrinsic.txt` that is not valid.
    #[error("invalid intrinsics: {0}")]
    Intrinsics(pilong::PosesError),
    /// A mask PNG that is not valid.
    #[error("invalid mask PNG: {0}")]
    Mask(#[from] masks::MaskError),
    /// A COCO run-length mask file is not valid.
    #[error("invalid COCO run-length masks: {0}")]
    CocoMask(#[from] masks::coco::CocoError),
    /// A folder was expected.
    #[error("not a folder (missing, or a file); give the path of an existing folder")]
    NotAFolder,
    /// A mask folder without masks.
    #[error(
        "no *.png, *.jpg, *.jpeg or COCO run-length *.json files in this folder; give the folder \
         holding one mask per frame"
    )]
    NoMasks,
    /// Two inputs disagree in number.
    #[error("found {found} {what}, expected {expected}")]
    CountMismatch {
        /// How many were found.
        found: usize,
        /// How many were expected.
        expected: usize,
        /// What was counted.
        what: &'static str,
    },
}
