//! Which setting changes the outcome of an error: the library says what is wrong, and names the
//! [`Remedy`] (a configuration setting); a front end says how its user changes that setting
//! (the command line's flags).
//!
//! The lookup lives here, once: [`remedy`] walks an error's chain of sources, and for each
//! error asks [`remedy_of`], which knows the library's error types, including those that wrap
//! another transparently (their inner error is not in the chain of sources).

use crate::infer::InferError;
use crate::io::output::{OutputError, OutputRefusal};
use crate::method::area::AreaError;
use crate::method::consistency::ConsistencyError;
use crate::method::measure::MeasureError;
use crate::method::reconstruct::MergeError;
use crate::pipeline::reconstruct::ReconstructRunError;
use crate::pipeline::segment::SegmentRunError;
use std::error::Error;

/// A setting that changes the outcome of an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    /// [`ConsistencyConfig::accept_poor_alignment`](crate::method::consistency::ConsistencyConfig):
    /// measure although the reconstruction does not fit the tracked cameras.
    AcceptPoorAlignment,
    /// [`ReplacePolicy::Any`](crate::io::output::ReplacePolicy): replace an output folder
    /// atoll did not write.
    ReplaceOutput,
    /// [`AgreementConfig::accept_poor_masks`](crate::method::consistency::agreement::AgreementConfig):
    /// measure although the masks do not agree through the cloud.
    AcceptPoorMasks,
    /// The vote rule's `min_votes`: the votes an island point needs.
    MinVotes,
    /// [`Device::Cpu`](crate::infer::Device): run the model on the CPU.
    CpuDevice,
    /// [`MergeConfig::overlap_frames`](crate::method::reconstruct::MergeConfig): the frames two chunks
    /// share.
    ChunkOverlap,
}

/// The remedy of the first error in `err`'s chain (itself, then its sources) that has one.
///
/// ```
/// use atoll::method::area::AreaError;
/// use atoll::remedy::{remedy, Remedy};
/// let err = AreaError::TooFewPoints { found: 2, needed: 3 };
/// assert_eq!(remedy(&err), Some(Remedy::MinVotes));
/// assert_eq!(remedy(&std::io::Error::other("disk full")), None);
/// ```
pub fn remedy(err: &(dyn Error + 'static)) -> Option<Remedy> {
    std::iter::successors(Some(err), |&e| e.source()).find_map(remedy_of)
}

/// The remedy of `err` itself (not of its sources), when it is a library error that has one.
pub fn remedy_of(err: &(dyn Error + 'static)) -> Option<Remedy> {
    if let Some(e) = err.downcast_ref::<ConsistencyError>() {
        return consistency(e);
    }
    if let Some(e) = err.downcast_ref::<MeasureError>() {
        return match e {
            MeasureError::Inconsistent(c) => consistency(c),
            MeasureError::PoorMasks(_) => Some(Remedy::AcceptPoorMasks),
            _ => None,
        };
    }
    if let Some(e) = err.downcast_ref::<OutputError>() {
        return match e.refusal() {
            Some(OutputRefusal::NotAtollFolder { .. }) => Some(Remedy::ReplaceOutput),
            _ => None,
        };
    }
    if let Some(AreaError::TooFewPoints { .. }) = err.downcast_ref::<AreaError>() {
        return Some(Remedy::MinVotes);
    }
    if let Some(e) = err.downcast_ref::<InferError>() {
        return infer(e);
    }
    if let Some(e) = err.downcast_ref::<MergeError>() {
        return merge(e);
    }
    if let Some(e) = err.downcast_ref::<ReconstructRunError>() {
        return match e {
            ReconstructRunError::Infer(i) => infer(i),
            ReconstructRunError::Merge(m) => merge(m),
            _ => None,
        };
    }
    match err.downcast_ref::<SegmentRunError>() {
        Some(SegmentRunError::Infer(i)) => infer(i),
        _ => None,
    }
}

fn consistency(e: &ConsistencyError) -> Option<Remedy> {
    match e {
        ConsistencyError::PoorAlignment { .. } | ConsistencyError::RotationsDisagree { .. } => {
            Some(Remedy::AcceptPoorAlignment)
        }
        ConsistencyError::FieldOfView { .. } => None,
    }
}

fn infer(e: &InferError) -> Option<Remedy> {
    matches!(e, InferError::NoCuda { .. }).then_some(Remedy::CpuDevice)
}

fn merge(e: &MergeError) -> Option<Remedy> {
    matches!(
        e,
        MergeError::TooFewCorrespondences { .. } | MergeError::Degenerate
    )
    .then_some(Remedy::ChunkOverlap)
}
