//! The synthetic world: a heightfield of land over a sea plane at ENU z = 0, built from an island
//! outline in lon/lat.
//!
//! The local frame is ENU at the outline's centroid (height 0 on the WGS 84 ellipsoid). Land is
//! every cell whose centre lies inside the outline (holes respected, even-odd rule). Land height
//! rises from the shore height at the coast to the peak height at the cell farthest from the
//! sea (a Euclidean distance transform), with smooth bumps; buildings and piers are boxes. A
//! neighbouring island is rasterised beside it the same way; a mainland is analytic
//! ([`super::surroundings`]).

use super::edt::squared_distance_to;
use super::noise::{rng_for, Stream, ValueNoise};
use super::surroundings::{place_neighbour, Mainland, Neighbour};
use super::{SynthError, WorldConfig};
use crate::method::geodesy::{Geodetic, LocalFrame};
use geo::{Area, BoundingRect, Centroid, Coord, LineString, MultiPolygon, Polygon, Rect};
use nalgebra::Vector3;
use rand::Rng;
use rayon::prelude::*;

/// Most heightfield cells a world may have (about 1 GiB of rasters).
pub const MAX_CELLS: usize = 150_000_000;
/// Side of a ray-marching block, cells.
pub(crate) const BLOCK: usize = 8;

/// What a heightfield cell is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[repr(u8)]
pub enum Label {
    /// Sea surface at z = 0.
    Sea = 0,
    /// Natural ground inside the outline.
    Land = 1,
    /// A box building on land.
    Building = 2,
    /// A pier over the sea, outside the outline.
    Pier = 3,
    /// Ground of a neighbouring island, outside the outline.
    Neighbour = 4,
    /// The mainland (analytic, never a raster cell), outside the outline.
    Mainland = 5,
}

impl Label {
    /// True for what an "island" mask covers: land, buildings, piers, a neighbouring island and
    /// the mainland (a segmenter prompted with "island" marks them all).
    pub fn is_island(self) -> bool {
        self != Label::Sea
    }
}

/// A raster of heights (metres above the sea) and labels over a rectangle of the ENU plane.
/// Outside the rectangle everything is sea at z = 0.
#[derive(Debug, Clone)]
pub struct Heightfield {
    /// ENU east and north of the rectangle's lower-left corner, metres.
    pub origin_m: [f64; 2],
    /// Cell side, metres.
    pub cell_size_m: f64,
    /// Cells along east.
    pub nx: usize,
    /// Cells along north.
    pub ny: usize,
    /// Row-major heights (row 0 is the southernmost), metres.
    pub heights: Vec<f32>,
    /// Row-major labels.
    pub labels: Vec<Label>,
    /// Highest cell, metres.
    pub max_height_m: f64,
    /// Maximum height per block of `BLOCK` × `BLOCK` cells, row-major.
    pub(crate) block_max: Vec<f32>,
    /// Blocks along east and north.
    pub(crate) block_dims: [usize; 2],
    /// Analytic mainland beyond the raster's columns, met by every ray that reaches it.
    pub mainland: Option<Mainland>,
}

impl Heightfield {
    /// A heightfield from rasters; `None` when the rasters do not have `nx · ny` cells.
    pub fn new(
        origin_m: [f64; 2],
        cell_size_m: f64,
        nx: usize,
        ny: usize,
        heights: Vec<f32>,
        labels: Vec<Label>,
    ) -> Option<Heightfield> {
        if heights.len() != nx * ny || labels.len() != nx * ny || nx == 0 || ny == 0 {
            return None;
        }
        let (bx, by) = (nx.div_ceil(BLOCK), ny.div_ceil(BLOCK));
        let mut block_max = vec![0.0f32; bx * by];
        for j in 0..ny {
            for i in 0..nx {
                let b = &mut block_max[(j / BLOCK) * bx + i / BLOCK];
                *b = b.max(heights[j * nx + i]);
            }
        }
        let max_height_m = f64::from(block_max.iter().copied().fold(0.0f32, f32::max));
        Some(Heightfield {
            origin_m,
            cell_size_m,
            nx,
            ny,
            heights,
            labels,
            max_height_m,
            block_max,
            block_dims: [bx, by],
            mainland: None,
        })
    }

    /// Cell index of the ENU point (x, y), or `None` outside the raster.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<usize> {
        let i = ((x - self.origin_m[0]) / self.cell_size_m).floor();
        let j = ((y - self.origin_m[1]) / self.cell_size_m).floor();
        if i < 0.0 || j < 0.0 || i >= self.nx as f64 || j >= self.ny as f64 {
            return None;
        }
        Some(j as usize * self.nx + i as usize)
    }

    /// ENU centre of cell `index`, metres.
    pub fn cell_centre(&self, index: usize) -> [f64; 2] {
        let (i, j) = (index % self.nx, index / self.nx);
        [
            self.origin_m[0] + (i as f64 + 0.5) * self.cell_size_m,
            self.origin_m[1] + (j as f64 + 0.5) * self.cell_size_m,
        ]
    }

    /// Area of the cells with a given label, m².
    pub fn area_m2(&self, label: Label) -> f64 {
        self.labels.iter().filter(|l| **l == label).count() as f64 * self.cell_size_m.powi(2)
    }

    /// Height of the cell at (i, j) clamped into the raster, metres.
    fn height_clamped(&self, i: isize, j: isize) -> f64 {
        let i = i.clamp(0, self.nx as isize - 1) as usize;
        let j = j.clamp(0, self.ny as isize - 1) as usize;
        f64::from(self.heights[j * self.nx + i])
    }

    /// Shaded sRGB colour of the surface of cell `index` (`None` = open sea outside the raster):
    /// sea blue, land green to tan with height, buildings grey, piers brown, lit by a low sun
    /// from the south-west.
    pub fn color(&self, index: Option<usize>, peak_height_m: f64) -> [u8; 3] {
        let Some(index) = index.filter(|i| *i < self.labels.len()) else {
            return [28, 72, 112];
        };
        let label = self.labels[index];
        let (i, j) = ((index % self.nx) as isize, (index / self.nx) as isize);
        let c = self.cell_size_m;
        let gx = (self.height_clamped(i + 1, j) - self.height_clamped(i - 1, j)) / (2.0 * c);
        let gy = (self.height_clamped(i, j + 1) - self.height_clamped(i, j - 1)) / (2.0 * c);
        let normal = Vector3::new(-gx, -gy, 1.0).normalize();
        let sun = SUN.normalize();
        let lambert = 0.45 + 0.55 * normal.dot(&sun).max(0.0);
        let h = f64::from(self.heights[index]);
        let base = match label {
            Label::Sea => [28.0, 72.0, 112.0],
            Label::Land | Label::Neighbour | Label::Mainland => ground_rgb(h, peak_height_m),
            Label::Building => [178.0, 176.0, 170.0],
            Label::Pier => [122.0, 98.0, 72.0],
        };
        let shade = if label == Label::Sea { 1.0 } else { lambert };
        shaded(base, shade)
    }

    /// Shaded sRGB colour of the mainland's ground at height `h_m` (metres) whose surface has
    /// the unit normal `normal` (ENU), lit like the raster's ground.
    pub fn ground_color(h_m: f64, normal: &Vector3<f64>, peak_height_m: f64) -> [u8; 3] {
        let lambert = 0.45 + 0.55 * normal.dot(&SUN.normalize()).max(0.0);
        shaded(ground_rgb(h_m, peak_height_m), lambert)
    }
}

/// Direction towards the sun (low, south-west), ENU, not normalised.
const SUN: Vector3<f64> = Vector3::new(-0.5, -0.6, 0.62);

/// Unshaded ground colour: green to tan with height.
fn ground_rgb(h: f64, peak_height_m: f64) -> [f64; 3] {
    let t = (h / peak_height_m.max(1e-6)).clamp(0.0, 1.0);
    [70.0 + 80.0 * t, 118.0 + 20.0 * t, 52.0 + 50.0 * t]
}

fn shaded(base: [f64; 3], shade: f64) -> [u8; 3] {
    base.map(|v| (v * shade).round().clamp(0.0, 255.0) as u8)
}

/// The synthetic world.
#[derive(Debug, Clone)]
pub struct World {
    /// The local ENU frame: origin at the outline's centroid, height 0.
    pub frame: LocalFrame,
    /// The outline in ENU metres (x east, y north).
    pub outline_enu: MultiPolygon<f64>,
    /// Terrain, buildings and piers.
    pub heightfield: Heightfield,
    /// Shore height used, metres.
    pub shore_height_m: f64,
    /// Peak ground height used (before bumps), metres.
    pub peak_height_m: f64,
    /// Buildings actually placed.
    pub buildings: usize,
    /// Piers actually placed.
    pub piers: usize,
    /// Largest distance from the ENU origin to the outline, metres.
    pub island_radius_m: f64,
    /// Highest surface of the island itself (land, buildings, piers), metres above the sea.
    pub island_max_height_m: f64,
    /// The neighbouring island, when there is one (its ground is labelled
    /// [`Label::Neighbour`]).
    pub neighbour: Option<Neighbour>,
}

impl World {
    /// Area of the cells labelled land or building, m² (the rendered land area).
    pub fn land_area_m2(&self) -> f64 {
        self.heightfield.area_m2(Label::Land) + self.heightfield.area_m2(Label::Building)
    }

    /// Planar area of the outline in the ENU plane, m².
    pub fn outline_area_m2(&self) -> f64 {
        self.outline_enu.unsigned_area()
    }

    /// Mean height of the land cells, metres (0 when there are none).
    pub fn mean_land_height_m(&self) -> f64 {
        let hf = &self.heightfield;
        let (mut sum, mut n) = (0.0, 0usize);
        for (h, l) in hf.heights.iter().zip(&hf.labels) {
            if *l == Label::Land {
                sum += f64::from(*h);
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            sum / n as f64
        }
    }
}

/// Builds the world for an outline in lon/lat degrees (WGS 84, x = longitude, y = latitude).
///
/// ```
/// use atoll::synth::{build_world, WorldConfig};
/// use geo::{polygon, MultiPolygon};
/// // A square of about 220 m × 220 m at 40.69° N.
/// let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
///                   (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
/// let world = build_world(&MultiPolygon(vec![sq]), &WorldConfig::default(), 1).unwrap();
/// let rel = (world.land_area_m2() - world.outline_area_m2()).abs() / world.outline_area_m2();
/// assert!(rel < 0.02); // the raster's land area matches the outline's ENU area
/// assert!(world.heightfield.max_height_m >= 10.0); // metres above the sea
/// ```
pub fn build_world(
    outline_lonlat: &MultiPolygon<f64>,
    cfg: &WorldConfig,
    seed: u64,
) -> Result<World, SynthError> {
    let centroid = outline_lonlat.centroid().ok_or(SynthError::EmptyOutline)?;
    let frame = LocalFrame::new(Geodetic {
        latitude_deg: centroid.y(),
        longitude_deg: centroid.x(),
        height_m: 0.0,
    });
    let outline_enu = to_enu(outline_lonlat, &frame);
    let area = outline_enu.unsigned_area();
    let island_rect = outline_enu
        .bounding_rect()
        .ok_or(SynthError::EmptyOutline)?;
    if area.is_nan() || area <= 0.0 {
        return Err(SynthError::EmptyOutline);
    }
    let neighbour = match &cfg.neighbour {
        Some(n) => Some(place_neighbour(&outline_enu, n).ok_or(SynthError::EmptyOutline)?),
        None => None,
    };
    // The raster covers the island and its neighbour; cell size and margin follow the island.
    let rect = match neighbour
        .as_ref()
        .and_then(|n| n.outline_enu.bounding_rect())
    {
        Some(r) => Rect::new(
            Coord {
                x: r.min().x.min(island_rect.min().x),
                y: r.min().y.min(island_rect.min().y),
            },
            Coord {
                x: r.max().x.max(island_rect.max().x),
                y: r.max().y.max(island_rect.max().y),
            },
        ),
        None => island_rect,
    };
    let extent = island_rect.width().max(island_rect.height());
    let cell = cfg
        .cell_size_m
        .unwrap_or_else(|| (extent / 4000.0).max(0.5));
    let peak = cfg
        .peak_height_m
        .unwrap_or_else(|| (0.05 * area.sqrt()).clamp(10.0, 30.0))
        .max(cfg.shore_height_m);
    let pier_reach = if cfg.piers > 0 {
        cfg.pier_length()[1] + 10.0
    } else {
        0.0
    };
    let margin = 0.05 * extent + 10.0 + pier_reach;
    let origin = [rect.min().x - margin, rect.min().y - margin];
    let nx = ((rect.width() + 2.0 * margin) / cell).ceil() as usize;
    let ny = ((rect.height() + 2.0 * margin) / cell).ceil() as usize;
    if nx.saturating_mul(ny) > MAX_CELLS {
        return Err(SynthError::IslandTooLarge {
            cells: nx.saturating_mul(ny),
            cell_size_m: cell,
            max_cells: MAX_CELLS,
        });
    }
    let land = rasterize(&outline_enu, origin, cell, nx, ny);
    if !land.iter().any(|l| *l) {
        return Err(SynthError::InvalidConfig(format!(
            "the outline covers no {cell} m cell; choose a smaller cell size"
        )));
    }
    // The neighbour's cells (the island wins where both would be).
    let other: Vec<bool> = match &neighbour {
        Some(n) => rasterize(&n.outline_enu, origin, cell, nx, ny)
            .into_iter()
            .zip(&land)
            .map(|(o, l)| o && !l)
            .collect(),
        None => Vec::new(),
    };
    let is_other = |k: usize| other.get(k).copied().unwrap_or(false);
    // Distance of each land cell to the nearest sea cell, metres.
    let sea: Vec<bool> = (0..land.len()).map(|k| !land[k] && !is_other(k)).collect();
    let dist: Vec<f32> = squared_distance_to(&sea, nx, ny)
        .into_iter()
        .map(|d2| ((f64::from(d2).sqrt() - 0.5).max(0.0) * cell) as f32)
        .collect();
    // Each island's dome peaks at its own cell farthest from the sea.
    let farthest = |of: &dyn Fn(usize) -> bool| {
        let d = (0..dist.len()).filter(|k| of(*k)).map(|k| dist[k]);
        f64::from(d.fold(0.0f32, f32::max)).max(cell)
    };
    let dmax = farthest(&|k| land[k]);
    let dmax_other = farthest(&is_other);
    let mut rng = rng_for(seed, Stream::World, 0);
    let bumps = ValueNoise::new(
        &mut rng,
        nx as f64 * cell,
        ny as f64 * cell,
        (extent / 4.0).max(4.0 * cell),
    );
    let shore = cfg.shore_height_m;
    let bump_amp = cfg.bump_fraction * (peak - shore);
    let mut heights = vec![0.0f32; nx * ny];
    let mut labels = vec![Label::Sea; nx * ny];
    heights
        .par_chunks_mut(nx)
        .zip(labels.par_chunks_mut(nx))
        .enumerate()
        .for_each(|(j, (hrow, lrow))| {
            for i in 0..nx {
                let k = j * nx + i;
                let (label, dmax) = if land[k] {
                    (Label::Land, dmax)
                } else if is_other(k) {
                    (Label::Neighbour, dmax_other)
                } else {
                    continue;
                };
                let t = (f64::from(dist[k]) / dmax).clamp(0.0, 1.0);
                let dome = 1.0 - (1.0 - t) * (1.0 - t);
                let (x, y) = ((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell);
                let h = shore + (peak - shore) * dome + bump_amp * t.sqrt() * bumps.sample(x, y);
                hrow[i] = h.max(shore) as f32;
                lrow[i] = label;
            }
        });
    let mut grid = Grids {
        nx,
        ny,
        cell,
        heights,
        labels,
        dist,
    };
    let land_ha =
        grid.labels.iter().filter(|l| **l == Label::Land).count() as f64 * cell * cell / 10_000.0;
    let wanted = cfg.buildings + (cfg.buildings_per_ha * land_ha).round() as usize;
    let buildings = grid.place_buildings(&mut rng, wanted);
    let piers = grid.place_piers(&mut rng, cfg.piers, &PierShape::of(cfg));
    let island_max_height_m = f64::from(
        grid.heights
            .iter()
            .zip(&grid.labels)
            .filter(|(_, l)| matches!(l, Label::Land | Label::Building | Label::Pier))
            .map(|(h, _)| *h)
            .fold(0.0f32, f32::max),
    );
    let island_radius_m = outline_enu
        .iter()
        .flat_map(|p| p.exterior().coords())
        .map(|c| c.x.hypot(c.y))
        .fold(0.0, f64::max);
    let mut heightfield = Heightfield::new(origin, cell, nx, ny, grid.heights, grid.labels)
        .ok_or(SynthError::EmptyOutline)?;
    heightfield.mainland = cfg.mainland.map(|m| Mainland::new(&outline_enu, &m, shore));
    Ok(World {
        frame,
        outline_enu,
        heightfield,
        shore_height_m: shore,
        peak_height_m: peak,
        buildings,
        piers,
        island_radius_m,
        island_max_height_m,
        neighbour,
    })
}

/// The outline's vertices in the ENU plane (exact through ECEF; heights ignored).
fn to_enu(outline: &MultiPolygon<f64>, frame: &LocalFrame) -> MultiPolygon<f64> {
    let ring = |ls: &LineString<f64>| -> LineString<f64> {
        ls.coords()
            .map(|c| {
                let p = frame.geodetic_to_enu(&Geodetic {
                    latitude_deg: c.y,
                    longitude_deg: c.x,
                    height_m: 0.0,
                });
                Coord { x: p.x, y: p.y }
            })
            .collect()
    };
    MultiPolygon(
        outline
            .iter()
            .map(|p| Polygon::new(ring(p.exterior()), p.interiors().iter().map(ring).collect()))
            .collect(),
    )
}

/// Scanline fill: a cell is land when its centre is inside an odd number of rings.
fn rasterize(
    outline: &MultiPolygon<f64>,
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
) -> Vec<bool> {
    let edges: Vec<[f64; 4]> = outline
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .flat_map(|ring| {
            ring.lines()
                .map(|l| [l.start.x, l.start.y, l.end.x, l.end.y])
        })
        .collect();
    let mut land = vec![false; nx * ny];
    land.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
        let y = origin[1] + (j as f64 + 0.5) * cell;
        let mut xs: Vec<f64> = edges
            .iter()
            .filter(|e| (e[1] <= y) != (e[3] <= y))
            .map(|e| e[0] + (y - e[1]) / (e[3] - e[1]) * (e[2] - e[0]))
            .collect();
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            // Cells whose centre x lies in [pair[0], pair[1]).
            let a = ((pair[0] - origin[0]) / cell - 0.5).ceil().max(0.0) as usize;
            let b = ((pair[1] - origin[0]) / cell - 0.5)
                .ceil()
                .clamp(0.0, nx as f64) as usize;
            for v in row.iter_mut().take(b).skip(a) {
                *v = !*v;
            }
        }
    });
    land
}

/// Size and height of the pier decks, metres.
struct PierShape {
    width_m: f64,
    length_m: [f64; 2],
    deck_m: f64,
}

impl PierShape {
    fn of(cfg: &WorldConfig) -> PierShape {
        PierShape {
            width_m: cfg.pier_width(),
            length_m: cfg.pier_length(),
            deck_m: cfg.pier_deck(),
        }
    }
}

/// Mutable rasters while boxes are placed.
struct Grids {
    nx: usize,
    ny: usize,
    cell: f64,
    heights: Vec<f32>,
    labels: Vec<Label>,
    dist: Vec<f32>,
}

impl Grids {
    /// Places up to `n` axis-aligned box buildings (8–24 m sides, 6–20 m tall) wholly on land at
    /// least 2 m from the shore; returns how many fitted.
    fn place_buildings(&mut self, rng: &mut impl Rng, n: usize) -> usize {
        let mut placed = 0;
        let land_cells: Vec<usize> = (0..self.labels.len())
            .filter(|k| self.labels[*k] == Label::Land && self.dist[*k] >= 6.0)
            .collect();
        if land_cells.is_empty() {
            return 0;
        }
        for _ in 0..n * 50 {
            if placed == n {
                break;
            }
            let centre = land_cells[rng.gen_range(0..land_cells.len())];
            let (wx, wy) = (rng.gen_range(8.0..24.0), rng.gen_range(8.0..24.0));
            let tall: f64 = rng.gen_range(6.0..20.0);
            let (ci, cj) = ((centre % self.nx) as f64, (centre / self.nx) as f64);
            let (hx, hy) = (0.5 * wx / self.cell, 0.5 * wy / self.cell);
            let i0 = (ci - hx).floor().max(0.0) as usize;
            let i1 = ((ci + hx).ceil() as usize).min(self.nx - 1);
            let j0 = (cj - hy).floor().max(0.0) as usize;
            let j1 = ((cj + hy).ceil() as usize).min(self.ny - 1);
            let cells: Vec<usize> = (j0..=j1)
                .flat_map(|j| (i0..=i1).map(move |i| (i, j)))
                .map(|(i, j)| j * self.nx + i)
                .collect();
            let fits = cells
                .iter()
                .all(|k| self.labels[*k] == Label::Land && self.dist[*k] >= 2.0);
            if !fits {
                continue;
            }
            let ground = cells
                .iter()
                .map(|k| self.heights[*k])
                .fold(0.0f32, f32::max);
            for k in cells {
                self.heights[k] = ground + tall as f32;
                self.labels[k] = Label::Building;
            }
            placed += 1;
        }
        placed
    }

    /// Places up to `n` piers (decks of `shape`, 4 m wide, 20–50 m long at 0.75 × the shore
    /// height by default), from a random shore cell straight away from the land's centroid, over
    /// sea cells only.
    fn place_piers(&mut self, rng: &mut impl Rng, n: usize, shape: &PierShape) -> usize {
        let shore: Vec<usize> = (0..self.labels.len())
            .filter(|k| self.labels[*k] == Label::Land && self.dist[*k] < self.cell as f32)
            .collect();
        if shore.is_empty() || n == 0 {
            return 0;
        }
        let (mut sx, mut sy, mut count) = (0.0, 0.0, 0.0);
        for (k, l) in self.labels.iter().enumerate() {
            if matches!(l, Label::Land | Label::Building) {
                sx += (k % self.nx) as f64;
                sy += (k / self.nx) as f64;
                count += 1.0;
            }
        }
        let (gx, gy) = (sx / count, sy / count);
        let deck = shape.deck_m as f32;
        let [short, long] = shape.length_m;
        let mut placed = 0;
        for _ in 0..n {
            let start = shore[rng.gen_range(0..shore.len())];
            let (si, sj) = ((start % self.nx) as f64, (start / self.nx) as f64);
            let (dx, dy) = (si - gx, sj - gy);
            let norm = dx.hypot(dy);
            if norm == 0.0 {
                continue;
            }
            let (ux, uy) = (dx / norm, dy / norm);
            let length = (if long > short {
                rng.gen_range(short..long)
            } else {
                short
            }) / self.cell;
            let half_width = 0.5 * shape.width_m / self.cell;
            let mut any = false;
            let steps = (length * 2.0).ceil() as usize;
            let wsteps = (half_width * 2.0).ceil() as isize;
            for s in 0..=steps {
                let along = s as f64 * 0.5;
                for w in -wsteps..=wsteps {
                    let across = w as f64 * 0.5;
                    let x = si + 0.5 + ux * along - uy * across;
                    let y = sj + 0.5 + uy * along + ux * across;
                    if x < 0.0 || y < 0.0 || x >= self.nx as f64 || y >= self.ny as f64 {
                        continue;
                    }
                    let k = y as usize * self.nx + x as usize;
                    if self.labels[k] == Label::Sea {
                        self.labels[k] = Label::Pier;
                        self.heights[k] = deck;
                        any = true;
                    }
                }
            }
            placed += usize::from(any);
        }
        placed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    fn ring_lonlat() -> MultiPolygon<f64> {
        // About 300 m × 200 m with a 100 m × 60 m hole, near Wellington.
        let d_lat = 1.0 / 111_000.0;
        let d_lon = d_lat / (41.26f64.to_radians().cos());
        let (lon0, lat0) = (174.86, -41.26);
        let p = |x: f64, y: f64| Coord {
            x: lon0 + x * d_lon,
            y: lat0 + y * d_lat,
        };
        let outer = LineString::from(vec![
            p(-150.0, -100.0),
            p(150.0, -100.0),
            p(150.0, 100.0),
            p(-150.0, 100.0),
            p(-150.0, -100.0),
        ]);
        let hole = LineString::from(vec![
            p(-50.0, -30.0),
            p(50.0, -30.0),
            p(50.0, 30.0),
            p(-50.0, 30.0),
            p(-50.0, -30.0),
        ]);
        MultiPolygon(vec![Polygon::new(outer, vec![hole])])
    }

    #[test]
    fn land_area_respects_holes_and_matches_outline() {
        let w = build_world(&ring_lonlat(), &WorldConfig::default(), 3).unwrap();
        let expected = 300.0 * 200.0 - 100.0 * 60.0;
        assert!(
            (w.outline_area_m2() - expected).abs() / expected < 0.01,
            "{}",
            w.outline_area_m2()
        );
        assert!((w.land_area_m2() - w.outline_area_m2()).abs() / expected < 0.01);
        // The hole's centre is sea (the centroid of the ring is inside the hole).
        let hf = &w.heightfield;
        let k = hf.cell_at(0.0, 0.0).unwrap();
        assert_eq!(hf.labels[k], Label::Sea);
        assert_eq!(hf.heights[k], 0.0);
    }

    #[test]
    fn heights_rise_from_the_shore() {
        let sq = polygon![(x: -74.046, y: 40.688), (x: -74.0434, y: 40.688),
                          (x: -74.0434, y: 40.690), (x: -74.046, y: 40.690)];
        let cfg = WorldConfig {
            bump_fraction: 0.0,
            ..WorldConfig::default()
        };
        let w = build_world(&MultiPolygon(vec![sq]), &cfg, 1).unwrap();
        let hf = &w.heightfield;
        for (h, l) in hf.heights.iter().zip(&hf.labels) {
            match l {
                Label::Sea => assert_eq!(*h, 0.0),
                _ => assert!(f64::from(*h) >= w.shore_height_m - 1e-6),
            }
        }
        // Near the centre the ground is near the peak.
        let c = hf.heights[hf.cell_at(0.0, 0.0).unwrap()];
        assert!(f64::from(c) > 0.9 * w.peak_height_m, "{c}");
        // Raster land cells equal the scanline fill brute force (point in polygon).
        use geo::Contains;
        for k in (0..hf.labels.len()).step_by(97) {
            let [x, y] = hf.cell_centre(k);
            let inside = w.outline_enu.contains(&geo::Point::new(x, y));
            assert_eq!(inside, hf.labels[k] == Label::Land, "cell {k} at {x},{y}");
        }
    }

    #[test]
    fn buildings_and_piers_are_placed() {
        let cfg = WorldConfig {
            buildings: 5,
            piers: 2,
            ..WorldConfig::default()
        };
        let w = build_world(&ring_lonlat(), &cfg, 11).unwrap();
        assert_eq!(w.buildings, 5);
        assert!(w.piers >= 1);
        assert!(w.heightfield.area_m2(Label::Building) > 5.0 * 64.0 * 0.9);
        assert!(w.heightfield.area_m2(Label::Pier) > 0.0);
        assert!(w.heightfield.max_height_m > w.peak_height_m);
    }

    #[test]
    fn empty_outline_is_an_error() {
        let e = build_world(&MultiPolygon(vec![]), &WorldConfig::default(), 1);
        assert!(matches!(e, Err(SynthError::EmptyOutline)));
    }
}
