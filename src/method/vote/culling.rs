//! Culling: blocks of spatially sorted points whose bounding box is out of a frame are skipped
//! whole, in both passes.

use super::zbuffer::Projector;
use rayon::prelude::*;

/// Points per culling block.
pub(crate) const BLOCK: usize = 256;

/// The bounding box of [`BLOCK`] consecutive points, world metres.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockBox {
    lo: [f32; 3],
    hi: [f32; 3],
    /// False when a coordinate is not finite: such a block is always projected.
    finite: bool,
}

/// The box of every block of [`BLOCK`] points, in order. Spatially sorted points make tight
/// boxes, so whole blocks outside a frame are skipped without projecting their points. A block
/// holding a non-finite coordinate is never culled.
pub(crate) fn block_boxes(points: &[[f32; 3]]) -> Vec<BlockBox> {
    points
        .par_chunks(BLOCK)
        .map(|block| {
            let mut b = BlockBox {
                lo: [f32::INFINITY; 3],
                hi: [f32::NEG_INFINITY; 3],
                finite: true,
            };
            for p in block {
                for (k, &c) in p.iter().enumerate() {
                    b.finite &= c.is_finite();
                    b.lo[k] = b.lo[k].min(c);
                    b.hi[k] = b.hi[k].max(c);
                }
            }
            b
        })
        .collect()
}

/// True when block `b`'s box (`boxes`, empty for none) is out of frame.
#[inline(always)]
pub(crate) fn culled(proj: &Projector, boxes: &[BlockBox], b: usize) -> bool {
    boxes
        .get(b)
        .is_some_and(|bb| bb.finite && proj.box_outside(&bb.lo, &bb.hi))
}
