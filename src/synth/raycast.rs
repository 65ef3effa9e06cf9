//! Exact ray casting against a [`Heightfield`] of flat-topped columns over the sea plane.
//!
//! Each cell is a box from z = 0 to its height. A ray is followed only between the heights
//! z = max height and z = 0, by a two-level grid walk (Amanatides & Woo): blocks of
//! `BLOCK` × `BLOCK` cells whose maximum lies below the ray are skipped whole; inside the others
//! the walk visits every cell the ray crosses. The hit is exact: a column's top or wall, or the
//! sea plane. A land column of height 0 (a beach's edge) is land where the ray meets the sea
//! plane. The mainland, when there is one, is met analytically beyond and over the raster.

use super::world::{Heightfield, Label, BLOCK};
use nalgebra::Vector3;

/// Where a ray meets the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit: the point is `origin + t · direction`.
    pub t: f64,
    /// What was hit.
    pub label: Label,
    /// The heightfield cell hit, or `None` for open sea outside the raster and for the mainland.
    pub cell: Option<usize>,
}

/// The first hit of the ray `origin + t·direction`, t ≥ 0, or `None` when it never reaches the
/// ground (it points at or above the horizon). Units: ENU metres.
///
/// ```
/// use atoll::synth::raycast::cast;
/// use atoll::synth::world::{Heightfield, Label};
/// use nalgebra::Vector3;
/// // A 10 m × 10 m raster at [0, 10]², one 5 m high column at cell (2, 3) (1 m cells).
/// let mut h = vec![0.0f32; 100];
/// let mut l = vec![Label::Sea; 100];
/// h[3 * 10 + 2] = 5.0;
/// l[3 * 10 + 2] = Label::Land;
/// let hf = Heightfield::new([0.0, 0.0], 1.0, 10, 10, h, l).unwrap();
/// let hit = cast(&hf, &Vector3::new(2.5, 3.5, 100.0), &Vector3::new(0.0, 0.0, -1.0)).unwrap();
/// assert_eq!((hit.t, hit.label), (95.0, Label::Land)); // the column's top, 95 m below
/// ```
pub fn cast(hf: &Heightfield, origin: &Vector3<f64>, direction: &Vector3<f64>) -> Option<Hit> {
    let hit = cast_raster(hf, origin, direction)?;
    match hf.mainland.and_then(|m| m.intersect(origin, direction)) {
        Some((t, _)) if t < hit.t => Some(Hit {
            t,
            label: Label::Mainland,
            cell: None,
        }),
        _ => Some(hit),
    }
}

/// The shaded colour of the surface that `hit` (of the ray `origin + t·direction`) met.
pub fn hit_color(
    hf: &Heightfield,
    hit: &Hit,
    origin: &Vector3<f64>,
    direction: &Vector3<f64>,
    peak_height_m: f64,
) -> [u8; 3] {
    if let (Label::Mainland, Some(m)) = (hit.label, hf.mainland) {
        if let Some((t, face)) = m.intersect(origin, direction) {
            let z = origin.z + t * direction.z;
            return Heightfield::ground_color(z, &m.face_normal(face), peak_height_m);
        }
    }
    hf.color(hit.cell, peak_height_m)
}

/// [`cast`] against the raster's columns and the sea plane only.
fn cast_raster(hf: &Heightfield, origin: &Vector3<f64>, direction: &Vector3<f64>) -> Option<Hit> {
    let (o, d) = (origin, direction);
    if d.z >= 0.0 || !d.iter().all(|v| v.is_finite()) {
        return None;
    }
    let t_sea = -o.z / d.z;
    if t_sea < 0.0 {
        // Below the sea plane already.
        return None;
    }
    let sea_hit = || {
        let (x, y) = (o.x + t_sea * d.x, o.y + t_sea * d.y);
        let cell = hf.cell_at(x, y);
        // A column of height 0 is met at the sea plane: a beach's edge stays land.
        let label = cell
            .filter(|k| hf.heights[*k] <= 0.0)
            .map_or(Label::Sea, |k| hf.labels[k]);
        Hit {
            t: t_sea,
            label,
            cell,
        }
    };
    let top = hf.max_height_m;
    let t_top = ((top - o.z) / d.z).max(0.0);
    if top <= 0.0 || t_top >= t_sea {
        return Some(sea_hit());
    }
    // Clip [t_top, t_sea] to the raster's rectangle (slabs in x and y).
    let size = [hf.nx as f64 * hf.cell_size_m, hf.ny as f64 * hf.cell_size_m];
    let (mut t0, mut t1) = (t_top, t_sea);
    for axis in 0..2 {
        let (oa, da) = (o[axis] - hf.origin_m[axis], d[axis]);
        if da == 0.0 {
            if oa < 0.0 || oa > size[axis] {
                return Some(sea_hit());
            }
        } else {
            let (a, b) = ((0.0 - oa) / da, (size[axis] - oa) / da);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    if t0 >= t1 {
        return Some(sea_hit());
    }
    let z = |t: f64| o.z + t * d.z;
    let block_size = hf.cell_size_m * BLOCK as f64;
    let [bx, by] = hf.block_dims;
    let mut found = None;
    let blocks = Grid2 {
        origin: hf.origin_m,
        cell: block_size,
        n: [bx, by],
    };
    let cells = Grid2 {
        origin: hf.origin_m,
        cell: hf.cell_size_m,
        n: [hf.nx, hf.ny],
    };
    walk(&blocks, &Ray { o, d }, [t0, t1], |bi, bj, ta, tb| {
        if z(tb) > f64::from(hf.block_max[bj * bx + bi]) {
            return false;
        }
        walk(&cells, &Ray { o, d }, [ta, tb], |i, j, ca, cb| {
            let k = j * hf.nx + i;
            let h = f64::from(hf.heights[k]);
            if z(cb) > h {
                return false;
            }
            // The column's wall when the ray enters below its top, else its top.
            let t = if z(ca) <= h { ca } else { (h - o.z) / d.z };
            found = Some(Hit {
                t,
                label: hf.labels[k],
                cell: Some(k),
            });
            true
        })
    });
    Some(found.unwrap_or_else(sea_hit))
}

/// A grid of square cells: lower-left corner `origin` (metres), side `cell`, `n` cells along
/// x and y.
#[derive(Debug, Clone, Copy)]
struct Grid2 {
    origin: [f64; 2],
    cell: f64,
    n: [usize; 2],
}

/// A ray `o + t·d`.
#[derive(Debug, Clone, Copy)]
struct Ray<'a> {
    o: &'a Vector3<f64>,
    d: &'a Vector3<f64>,
}

/// Visits the cells of `grid` crossed by `ray` over `[t_start, t_end]`, in order, with the ray
/// interval inside each; stops early and returns true when `visit` does.
fn walk(
    grid: &Grid2,
    ray: &Ray<'_>,
    [t_start, t_end]: [f64; 2],
    mut visit: impl FnMut(usize, usize, f64, f64) -> bool,
) -> bool {
    let Grid2 { origin, cell, n } = *grid;
    let Ray { o, d } = *ray;
    let n = [n[0] as isize, n[1] as isize];
    let mut idx = [0isize; 2];
    let mut step = [0isize; 2];
    let mut t_next = [f64::INFINITY; 2];
    let mut t_delta = [f64::INFINITY; 2];
    for a in 0..2 {
        let p = o[a] + t_start * d[a] - origin[a];
        idx[a] = ((p / cell).floor() as isize).clamp(0, n[a] - 1);
        if d[a] > 0.0 {
            step[a] = 1;
            t_next[a] = (origin[a] + (idx[a] + 1) as f64 * cell - o[a]) / d[a];
            t_delta[a] = cell / d[a];
        } else if d[a] < 0.0 {
            step[a] = -1;
            t_next[a] = (origin[a] + idx[a] as f64 * cell - o[a]) / d[a];
            t_delta[a] = -cell / d[a];
        }
    }
    let mut t = t_start;
    loop {
        let axis = usize::from(t_next[1] < t_next[0]);
        let t_out = t_next[axis].min(t_end).max(t);
        if visit(idx[0] as usize, idx[1] as usize, t, t_out) {
            return true;
        }
        if t_out >= t_end {
            return false;
        }
        idx[axis] += step[axis];
        if idx[axis] < 0 || idx[axis] >= n[axis] {
            return false;
        }
        t = t_out;
        t_next[axis] += t_delta[axis];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_field(rng: &mut ChaCha8Rng, nx: usize, ny: usize) -> Heightfield {
        let mut h = vec![0.0f32; nx * ny];
        let mut l = vec![Label::Sea; nx * ny];
        for k in 0..nx * ny {
            if rng.gen_bool(0.4) {
                h[k] = rng.gen_range(0.5..12.0);
                l[k] = Label::Land;
            }
        }
        Heightfield::new([-7.0, 3.0], 0.75, nx, ny, h, l).unwrap()
    }

    /// Brute force: the smallest t over every column's top, its four walls and the sea plane.
    fn brute(hf: &Heightfield, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<f64> {
        if d.z >= 0.0 {
            return None;
        }
        let mut best = -o.z / d.z;
        let c = hf.cell_size_m;
        for j in 0..hf.ny {
            for i in 0..hf.nx {
                let h = f64::from(hf.heights[j * hf.nx + i]);
                if h <= 0.0 {
                    continue;
                }
                let (x0, y0) = (hf.origin_m[0] + i as f64 * c, hf.origin_m[1] + j as f64 * c);
                // Ray-box slab test against [x0, x0+c] × [y0, y0+c] × [0, h].
                let (mut ta, mut tb) = (0.0f64, f64::INFINITY);
                for (a, lo, hi) in [(0usize, x0, x0 + c), (1, y0, y0 + c), (2, 0.0, h)] {
                    if d[a] == 0.0 {
                        if o[a] < lo || o[a] > hi {
                            ta = f64::INFINITY;
                        }
                    } else {
                        let (p, q) = ((lo - o[a]) / d[a], (hi - o[a]) / d[a]);
                        ta = ta.max(p.min(q));
                        tb = tb.min(p.max(q));
                    }
                }
                if ta <= tb && ta < best {
                    best = ta;
                }
            }
        }
        Some(best)
    }

    #[test]
    fn matches_brute_force_box_intersection() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let hf = random_field(&mut rng, 37, 29);
        for _ in 0..3000 {
            let o = Vector3::new(
                rng.gen_range(-40.0..60.0),
                rng.gen_range(-30.0..60.0),
                rng.gen_range(13.0..60.0),
            );
            let target = Vector3::new(
                rng.gen_range(-10.0..25.0),
                rng.gen_range(0.0..28.0),
                rng.gen_range(-5.0..10.0),
            );
            let d = target - o;
            let got = cast(&hf, &o, &d).map(|h| h.t);
            let want = brute(&hf, &o, &d);
            match (got, want) {
                (Some(g), Some(w)) => {
                    assert!((g - w).abs() < 1e-9 * w.max(1.0), "{o} {d}: {g} vs {w}")
                }
                (g, w) => assert_eq!(g, w),
            }
        }
        // Straight down, axis-parallel rays and upward rays.
        assert_eq!(
            cast(
                &hf,
                &Vector3::new(0.0, 0.0, 50.0),
                &Vector3::new(1.0, 0.0, 0.1)
            ),
            None
        );
        for _ in 0..500 {
            let o = Vector3::new(rng.gen_range(-8.0..22.0), rng.gen_range(2.0..26.0), 30.0);
            let d = Vector3::new(0.0, 0.0, -1.0);
            let got = cast(&hf, &o, &d).map(|h| h.t).unwrap();
            assert!((got - brute(&hf, &o, &d).unwrap()).abs() < 1e-9);
        }
    }

    #[test]
    fn labels_of_hits() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let hf = random_field(&mut rng, 16, 16);
        for _ in 0..500 {
            let o = Vector3::new(rng.gen_range(-7.0..5.0), rng.gen_range(3.0..15.0), 40.0);
            let hit = cast(&hf, &o, &Vector3::new(0.0, 0.0, -1.0)).unwrap();
            let k = hf.cell_at(o.x, o.y).unwrap();
            assert_eq!(hit.label, hf.labels[k]);
            assert_eq!(hit.t, 40.0 - f64::from(hf.heights[k]));
        }
        // Far outside the raster: open sea with no cell.
        let hit = cast(
            &hf,
            &Vector3::new(500.0, 500.0, 10.0),
            &Vector3::new(0.0, 0.0, -1.0),
        )
        .unwrap();
        assert_eq!((hit.label, hit.cell, hit.t), (Label::Sea, None, 10.0));
    }
}
