//! Where the measurement takes its masks from, and what it asks of each.

use crate::method::mask::Mask;

/// Masks by frame index, loaded on demand so that only one sits in memory.
pub trait MaskSource: Sync {
    /// Number of masks.
    fn len(&self) -> usize;
    /// True when there are no masks.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The mask of frame `index`.
    fn mask(&self, index: usize) -> Result<Mask, Box<dyn std::error::Error + Send + Sync>>;
    /// The mask of frame `index` where the orbit's point of interest projects to `prompt`
    /// (normalised image coordinates, 0..1 across and down; `None` when it does not project):
    /// a source of instance masks picks the island there. By default [`MaskSource::mask`].
    fn mask_at(
        &self,
        index: usize,
        _prompt: Option<[f64; 2]>,
    ) -> Result<Mask, Box<dyn std::error::Error + Send + Sync>> {
        self.mask(index)
    }
}

impl MaskSource for Vec<Mask> {
    fn len(&self) -> usize {
        <[Mask]>::len(self)
    }
    fn mask(&self, index: usize) -> Result<Mask, Box<dyn std::error::Error + Send + Sync>> {
        self.get(index)
            .cloned()
            .ok_or_else(|| format!("no mask for frame {index}").into())
    }
}

/// Whether `bits` has a set flag, and whether all its flags are set (false when empty). Scans
/// in blocks so the reductions vectorise, and stops once both a set and a clear flag were seen
/// (for a real mask, within its first rows of sea and first island pixel).
pub(super) fn island_extent(bits: &[bool]) -> (bool, bool) {
    let (mut any, mut all) = (false, !bits.is_empty());
    for block in bits.chunks(4096) {
        let (a, l) = block
            .iter()
            .fold((false, true), |(a, l), &b| (a | b, l & b));
        any |= a;
        all &= l;
        if any && !all {
            break;
        }
    }
    (any, all)
}
