//! The island among a frame's instance masks. Automatic mask generators (SAM's, SAM 2's) and
//! instance-id PNGs give every object of a frame its own mask: the island, its neighbours, boats,
//! waves, the whole sea. A GES orbit looks at its point of interest, so the island is the
//! instance that holds the point's projection ([`island_instance`]). Pure computation, pixels.

use super::Mask;

/// The instance of `instances` (masks of one frame, all of one size) that is the island: among
/// those holding the pixel at `prompt` (normalised image coordinates: 0..1 across the width and
/// down the height; the image centre when `None`), the largest that does not run along most of
/// the frame's border (that is the sea or the sky); `None` when no instance holds the prompt.
///
/// ```
/// use atoll::method::mask::{instance::island_instance, Mask};
/// let square = |u0: u32, u1: u32| {
///     let mut m = Mask::empty(40, 20);
///     for v in 5..15 { for u in u0..u1 { m.set(u, v, true); } }
///     m
/// };
/// // A neighbour on the left, the island in the middle (the orbit's point at the centre).
/// let found = island_instance(&[square(2, 8), square(15, 25)], None).unwrap();
/// assert_eq!(found, 1);
/// assert_eq!(island_instance(&[square(2, 8)], Some([0.5, 0.5])), None);
/// ```
pub fn island_instance(instances: &[Mask], prompt: Option<[f64; 2]>) -> Option<usize> {
    let first = instances.first()?;
    let (w, h) = (first.width(), first.height());
    if w == 0 || h == 0 {
        return None;
    }
    let [x, y] = prompt.unwrap_or([0.5, 0.5]);
    let u = ((x * f64::from(w)).floor() as i64).clamp(0, i64::from(w) - 1) as u32;
    let v = ((y * f64::from(h)).floor() as i64).clamp(0, i64::from(h) - 1) as u32;
    instances
        .iter()
        .enumerate()
        .filter(|(_, m)| m.width() == w && m.height() == h && m.get(u, v))
        .filter(|(_, m)| border_share(m) < 0.5)
        .max_by_key(|(_, m)| m.bits().iter().filter(|b| **b).count())
        .map(|(i, _)| i)
}

/// Share of the border pixels of `m` that are set.
fn border_share(m: &Mask) -> f64 {
    let (w, h) = (m.width(), m.height());
    let mut set = 0u64;
    let mut all = 0u64;
    for u in 0..w {
        for v in [0, h - 1] {
            all += 1;
            set += u64::from(m.get(u, v));
        }
    }
    for v in 1..h.saturating_sub(1) {
        for u in [0, w - 1] {
            all += 1;
            set += u64::from(m.get(u, v));
        }
    }
    set as f64 / all.max(1) as f64
}

/// The instance masks of an instance-id image: one mask per distinct non-zero value of `ids`
/// (row-major, `width × height`), in increasing id order.
///
/// ```
/// use atoll::method::mask::instance::split_ids;
/// let masks = split_ids(&[0, 3, 3, 7], 2, 2);
/// assert_eq!(masks.len(), 2);
/// assert_eq!(masks[0].bits(), [false, true, true, false]);
/// ```
pub fn split_ids(ids: &[u16], width: u32, height: u32) -> Vec<Mask> {
    let mut seen = [false; 65536];
    for &id in ids {
        seen[usize::from(id)] = true;
    }
    (1..65536usize)
        .filter(|&id| seen[id])
        .filter_map(|id| {
            Mask::new(
                width,
                height,
                ids.iter().map(|&x| usize::from(x) == id).collect(),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sea_holding_the_prompt_is_never_the_island_and_nested_masks_take_the_whole() {
        let (w, h) = (60, 30);
        let mut sea = Mask::new(w, h, vec![true; (w * h) as usize]).unwrap();
        let mut island = Mask::empty(w, h);
        let mut house = Mask::empty(w, h);
        for v in 8..22 {
            for u in 20..40 {
                sea.set(u, v, false);
                island.set(u, v, true);
            }
        }
        for v in 13..17 {
            for u in 28..32 {
                house.set(u, v, true);
            }
        }
        // SAM's automatic generator gives whole, part and sub-part: the island is the whole.
        let found = island_instance(&[house.clone(), island.clone(), sea.clone()], None);
        assert_eq!(found, Some(1));
        // A sea mask that also covers the centre is still the sea.
        let everything = Mask::new(w, h, vec![true; (w * h) as usize]).unwrap();
        assert_eq!(island_instance(&[everything, house], None), Some(1));
        // Prompts outside the frame are clamped to its edge.
        assert_eq!(island_instance(&[island], Some([2.0, -1.0])), None);
    }
}
