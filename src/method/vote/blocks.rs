//! Hierarchical pass 2: whole blocks of points decided at once.
//!
//! Most small blocks of spatially sorted points land far from every
//! mask edge and on one surface. Per frame, two summaries make that cheap to see:
//!
//! - [`MaskTiles`]: for 8 × 8-pixel tiles of the mask, summed-area tables of the tiles holding
//!   any island pixel and any water pixel, so a pixel rectangle is all island, all water or
//!   mixed in four lookups each;
//! - [`DepthGroups`]: for groups of z-buffer cells about 8 pixels wide, the least and greatest
//!   visibility threshold ([`ZBuffer::make_thresholds`]).
//!
//! Pass 1 records, per block of [`SUB`] points, the pixel rectangle and the depth-bit range of
//! its points ([`Reach`]). A block wholly in frame, on a rectangle of one mask value, whose
//! depth bits are all at most the least threshold of the cells its rectangle touches (all
//! visible) or all above the greatest (all hidden), gets the same counts for every point
//! without reading its cache or looking up any mask pixel or cell; a block with no point in
//! frame adds nothing. The rectangles and ranges are exact (of the points' own pixels and
//! depth bits, as pass 2 would test them), so the counts are the per-point ones exactly:
//! `frames_tests::block_decisions_match_per_point_counts` checks it.

use super::pass2::OUTSIDE;
use super::zbuffer::ZBuffer;
use crate::method::mask::Mask;

/// Points per decision block: an eighth of a culling block, so that a block's pixels are few
/// and its depth range is small.
pub(crate) const SUB: usize = 32;

/// Where the points of one decision block landed in pass 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Reach {
    /// No point in frame.
    #[default]
    None,
    /// Some in frame, some not.
    Some,
    /// Every point in frame.
    All(Footprint),
}

/// The pixels and depths of a block of points, all in frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Footprint {
    /// Lowest and highest pixel column of its points, inclusive.
    pub(crate) u: [u32; 2],
    /// Lowest and highest pixel row of its points, inclusive.
    pub(crate) v: [u32; 2],
    /// Lowest and highest depth bits of its points.
    pub(crate) depth_bits: [u32; 2],
}

impl Reach {
    /// Where the cached points `slots` (pass 1's packed pixel or [`OUTSIDE`], depth bits)
    /// landed.
    #[inline(always)]
    pub(crate) fn of(slots: &[[u32; 2]]) -> Reach {
        let (mut u, mut v, mut d) = ([u32::MAX, 0], [u32::MAX, 0], [u32::MAX, 0]);
        let mut outside = 0usize;
        for &[uv, bits] in slots {
            outside += usize::from(uv == OUTSIDE);
            let (pu, pv) = (uv & 0xffff, uv >> 16);
            u = [u[0].min(pu), u[1].max(pu)];
            v = [v[0].min(pv), v[1].max(pv)];
            d = [d[0].min(bits), d[1].max(bits)];
        }
        if outside == slots.len() {
            Reach::None
        } else if outside > 0 {
            Reach::Some
        } else {
            Reach::All(Footprint {
                u,
                v,
                depth_bits: d,
            })
        }
    }
}

/// Side of a mask tile, pixels.
const TILE_PX: u32 = 8;

/// Most groups of cells a block's rectangle may cover before it goes point by point.
const MAX_GROUPS: u32 = 64;

/// What every in-frame point of a decided block adds to a packed counter
/// (`visible | votes << 16`): hidden, visible on water, visible on island.
pub(crate) const HIDDEN: u32 = 0;
const SEEN: u32 = 1;
const SEEN_VOTED: u32 = 1 | 1 << 16;

/// Per 8 × 8-pixel tile of a mask: summed-area tables of "holds an island pixel" and "holds a
/// water pixel", `(tiles_x + 1) × (tiles_y + 1)` entries with a zero first row and column.
#[derive(Debug, Default, Clone)]
pub(crate) struct MaskTiles {
    tiles_x: usize,
    any_island: Vec<u32>,
    any_water: Vec<u32>,
    /// Scratch of one tile row: bit 0 island seen, bit 1 water seen.
    row: Vec<u8>,
}

impl MaskTiles {
    /// Summarises `mask`.
    pub(crate) fn fill_from(&mut self, mask: &Mask) {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        let t = TILE_PX as usize;
        let (tx, ty) = (w.div_ceil(t), h.div_ceil(t));
        self.tiles_x = tx;
        let stride = tx + 1;
        self.any_island.clear();
        self.any_island.resize(stride * (ty + 1), 0);
        self.any_water.clear();
        self.any_water.resize(stride * (ty + 1), 0);
        let bits = mask.bits();
        for ty_i in 0..ty {
            self.row.clear();
            self.row.resize(tx, 0);
            for v in ty_i * t..((ty_i + 1) * t).min(h) {
                let line = &bits[v * w..(v + 1) * w];
                for (seen, chunk) in self.row.iter_mut().zip(line.chunks(t)) {
                    let ones = chunk.iter().filter(|&&b| b).count();
                    *seen |= u8::from(ones > 0) | u8::from(ones < chunk.len()) << 1;
                }
            }
            // Summed-area rows: entry (i + 1, j + 1) sums tiles (..=i, ..=j).
            let (mut run_i, mut run_w) = (0u32, 0u32);
            for (j, &seen) in self.row.iter().enumerate() {
                run_i += u32::from(seen & 1);
                run_w += u32::from(seen >> 1);
                let (up, here) = (ty_i * stride + j + 1, (ty_i + 1) * stride + j + 1);
                self.any_island[here] = self.any_island[up] + run_i;
                self.any_water[here] = self.any_water[up] + run_w;
            }
        }
    }

    /// The one mask value (`Some(true)` island) of every pixel in columns `u[0]..=u[1]` and rows
    /// `v[0]..=v[1]` (in the image), or `None` when it holds both or the rectangle is out of
    /// the summarised mask.
    fn uniform(&self, u: [u32; 2], v: [u32; 2]) -> Option<bool> {
        let [c0, c1] = u.map(|x| (x / TILE_PX) as usize);
        let [r0, r1] = v.map(|y| (y / TILE_PX) as usize);
        let stride = self.tiles_x + 1;
        let sum = |sat: &[u32]| -> Option<u32> {
            let at = |r: usize, c: usize| sat.get(r * stride + c).copied();
            if c1 >= self.tiles_x {
                return None;
            }
            Some(at(r1 + 1, c1 + 1)? + at(r0, c0)? - at(r0, c1 + 1)? - at(r1 + 1, c0)?)
        };
        match (sum(&self.any_island)?, sum(&self.any_water)?) {
            (_, 0) => Some(true),
            (0, _) => Some(false),
            _ => None,
        }
    }
}

/// Least and greatest threshold over groups of `group × group` cells of one z-buffer (after
/// [`ZBuffer::make_thresholds`]), each group about [`TILE_PX`] pixels wide.
#[derive(Debug, Default, Clone)]
pub(crate) struct DepthGroups {
    side: u32,
    group: u32,
    groups_x: usize,
    groups_y: usize,
    lo: Vec<u32>,
    hi: Vec<u32>,
}

impl DepthGroups {
    /// Summarises the thresholds of `zbuf`.
    pub(crate) fn fill_from(&mut self, zbuf: &ZBuffer) {
        let (cells, cols, _) = zbuf.layout();
        let cols = cols as usize;
        self.side = zbuf.side().max(1);
        self.group = TILE_PX.div_ceil(self.side).max(1);
        let g = self.group as usize;
        let rows = cells.len().checked_div(cols).unwrap_or(0);
        (self.groups_x, self.groups_y) = (cols.div_ceil(g), rows.div_ceil(g));
        let n = self.groups_x * self.groups_y;
        self.lo.clear();
        self.lo.resize(n, u32::MAX);
        self.hi.clear();
        self.hi.resize(n, 0);
        if cols == 0 {
            return;
        }
        for (r, row) in cells.chunks_exact(cols).enumerate() {
            let base = (r / g) * self.groups_x;
            let lo = &mut self.lo[base..base + self.groups_x];
            let hi = &mut self.hi[base..base + self.groups_x];
            for ((l, h), chunk) in lo.iter_mut().zip(hi.iter_mut()).zip(row.chunks(g)) {
                let (cl, ch) = chunk
                    .iter()
                    .fold((u32::MAX, 0), |(a, b), &c| (a.min(c), b.max(c)));
                *l = (*l).min(cl);
                *h = (*h).max(ch);
            }
        }
    }

    /// What every point of `fp` adds to its counter on a mask of value `island`: [`HIDDEN`],
    /// visible, or visible and voted; `None` when the points may differ.
    fn fate(&self, fp: &Footprint, island: bool) -> Option<u32> {
        let span = self.side * self.group;
        let [c0, c1] = fp.u.map(|x| (x / span) as usize);
        let [r0, r1] = fp.v.map(|y| (y / span) as usize);
        if c1 >= self.groups_x || r1 >= self.groups_y {
            return None;
        }
        if ((c1 - c0 + 1) * (r1 - r0 + 1)) as u32 > MAX_GROUPS {
            return None;
        }
        let (mut lo, mut hi) = (u32::MAX, 0u32);
        for r in r0..=r1 {
            let at = r * self.groups_x;
            for c in c0..=c1 {
                lo = lo.min(self.lo[at + c]);
                hi = hi.max(self.hi[at + c]);
            }
        }
        let [d_lo, d_hi] = fp.depth_bits;
        if d_hi <= lo {
            Some(if island { SEEN_VOTED } else { SEEN })
        } else if d_lo > hi {
            Some(HIDDEN)
        } else {
            None
        }
    }
}

/// The fate of a block under every configuration (`out[k]`, see [`DepthGroups::fate`]), or
/// `false` when some configuration needs it point by point.
pub(crate) fn decide(
    fp: &Footprint,
    mask: &MaskTiles,
    groups: &[DepthGroups],
    out: &mut [u32],
) -> bool {
    let Some(island) = mask.uniform(fp.u, fp.v) else {
        return false;
    };
    for (g, o) in groups.iter().zip(out.iter_mut()) {
        match g.fate(fp, island) {
            Some(f) => *o = f,
            None => return false,
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The tile summary's verdict on random rectangles agrees with the pixels.
    #[test]
    fn mask_tiles_match_pixels() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
        let mut tiles = MaskTiles::default();
        let (mut uniform, mut mixed) = (0, 0);
        for _ in 0..40 {
            let (w, h) = (rng.gen_range(1..90u32), rng.gen_range(1..70u32));
            // A disc: large uniform areas and an edge.
            let (cx, cy, r) = (
                rng.gen_range(0.0..f64::from(w)),
                rng.gen_range(0.0..f64::from(h)),
                rng.gen_range(1.0..60.0),
            );
            let bits = (0..w * h)
                .map(|p| {
                    let (u, v) = (f64::from(p % w), f64::from(p / w));
                    (u - cx).hypot(v - cy) < r
                })
                .collect();
            let mask = Mask::new(w, h, bits).unwrap();
            tiles.fill_from(&mask);
            for _ in 0..50 {
                let (a, b) = (rng.gen_range(0..w), rng.gen_range(0..w));
                let (c, d) = (rng.gen_range(0..h), rng.gen_range(0..h));
                let (u, v) = ([a.min(b), a.max(b)], [c.min(d), c.max(d)]);
                let got = tiles.uniform(u, v);
                let mut values = (u[0]..=u[1]).flat_map(|x| (v[0]..=v[1]).map(move |y| (x, y)));
                let first = mask.get(u[0], v[0]);
                let all_same = values.all(|(x, y)| mask.get(x, y) == first);
                if let Some(value) = got {
                    assert!(all_same && value == first, "{w}x{h} {u:?} {v:?}");
                    uniform += 1;
                } else {
                    mixed += 1;
                }
            }
        }
        assert!(
            uniform > 100 && mixed > 100,
            "{uniform} uniform, {mixed} mixed"
        );
    }
}
