//! Raster products on a projected grid: height map, footprint and orthophoto, plus the island
//! points in the same CRS: by default the UTM zone of the frame's origin, or the projected
//! metre CRS of [`RastersConfig::crs`].
//!
//! Every point and coastline vertex goes exactly from local ENU to WGS 84 (through ECEF,
//! [`LocalFrame::enu_to_geodetic`]) and then to the products' CRS ([`crate::method::utm`], or
//! [`crate::method::crs::Crs::from_lonlat`]: pure Rust or PROJ); no linear approximation. The grid is
//! aligned to whole multiples of the cell size in the CRS's metres and covers the coastline's
//! bounding box plus one cell on every side.
//!
//! - Footprint: 1 where the cell centre is inside the coastline (holes excluded), 0 elsewhere.
//! - Height: per footprint cell, the median of (ellipsoidal height − `height_datum_m`) of the
//!   points in it; footprint cells without points are filled by natural-neighbour interpolation
//!   (spade) of the occupied cells (nearest occupied cell outside their convex hull); cells
//!   outside the footprint are NaN. With the frame origin at height 0, the ellipsoidal height
//!   of a point equals its ENU z up to the Earth's curvature (d²/2R, 8 cm at 1 km), and a sea
//!   level observed as an ENU z near the origin is the right datum. That is the raw height map
//!   ([`Rasters::height_raw_m`]); [`Rasters::height_m`] is it smoothed within its noise by a
//!   robust local plane fit over island cells only ([`smooth`]).
//! - Orthophoto: mean colour of the points in each footprint cell, gaps filled the same way, black
//!   outside. Given the points' island vote shares, only points voted island by at least
//!   [`RastersConfig::color_min_vote_share`] of the frames seeing them lend their colour: sea
//!   points thrown over the shore by depth noise (blue speckles) do not, and a cell holding
//!   only such points takes its colour from its neighbours.

mod fill;
pub mod footprint;
pub mod smooth;
#[cfg(test)]
mod tests;

use crate::method::crs::{Crs, CrsError};
use crate::method::geodesy::LocalFrame;
use crate::method::raster::{GridSpec, Raster};
use crate::method::utm::zone_for;
use geo::{BoundingRect, MapCoords, MultiPolygon};
use nalgebra::Vector3;
use rayon::prelude::*;
use smooth::{smooth_heights, HeightSmoothConfig, HeightSmoothing, SmoothError};

/// Tuning of [`build_rasters`].
#[derive(Debug, Clone, PartialEq)]
pub struct RastersConfig {
    /// Side of a product cell in metres of the products' CRS (the caller passes its
    /// measurement cell).
    pub cell_size_m: f64,
    /// The products' CRS: a projected CRS in metres with an EPSG code
    /// ([`Crs::for_products`]); `None` takes the WGS 84 / UTM zone of the frame's origin.
    pub crs: Option<Crs>,
    /// Fill footprint cells without points by natural-neighbour interpolation (else nodata).
    pub fill_gaps: bool,
    /// Refuse grids with more cells than this (memory guard: 4 bytes per cell per f32 band).
    pub max_cells: usize,
    /// Smoothing of the height map within its noise ([`smooth`]); `None` keeps the raw cells
    /// (then [`Rasters::height_m`] equals [`Rasters::height_raw_m`]).
    pub smoothing: Option<HeightSmoothConfig>,
    /// With vote shares ([`RasterInput::vote_shares`]), only points that at least this share of
    /// the frames seeing them vote island give the orthophoto its colours; a cell without one
    /// takes its colour from its neighbours (default 0.9: on the Liberty Island sample 87 % of
    /// the sea-coloured island points are below it, 4.7 % of the others).
    pub color_min_vote_share: f64,
}

impl Default for RastersConfig {
    fn default() -> Self {
        RastersConfig {
            cell_size_m: 1.0,
            crs: None,
            fill_gaps: true,
            max_cells: 200_000_000,
            smoothing: Some(HeightSmoothConfig::default()),
            color_min_vote_share: 0.9,
        }
    }
}

/// The raster products, all on `grid` (metres of `crs`, row 0 south).
#[derive(Debug, Clone, PartialEq)]
pub struct Rasters {
    /// The CRS of the grid, the coastline and the points: projected, metres, with an EPSG code.
    pub crs: Crs,
    /// The grid, easting/northing metres of `crs`.
    pub grid: GridSpec,
    /// Height above the datum, metres, smoothed within its noise ([`smooth`]; the raw cells
    /// when smoothing is off); NaN outside the coastline. `heightmap.tif`.
    pub height_m: Raster<f32>,
    /// The raw height above the datum, metres: each footprint cell's median point height, gaps
    /// filled; NaN outside the coastline. `heightmap_raw.tif`.
    pub height_raw_m: Raster<f32>,
    /// What the smoothing did (`None`: off).
    pub smoothing: Option<HeightSmoothing>,
    /// 1 inside the coastline, 0 outside.
    pub footprint: Raster<u8>,
    /// Mean point colour per cell (gaps filled), black outside; `None` when the points had no
    /// colours.
    pub ortho_rgb: Option<Raster<[u8; 3]>>,
    /// The coastline in metres of `crs` (its ENU vertices at height 0, converted exactly),
    /// polygons in the input's order.
    pub coastline_xy: MultiPolygon<f64>,
    /// Every input point in `crs`: easting, northing (metres) and height above the datum
    /// (ellipsoidal height − `height_datum_m`, metres), in input order.
    pub points_xy: Vec<[f64; 3]>,
    /// Footprint cells holding at least one point.
    pub occupied_cells: usize,
    /// Footprint cells filled by interpolation.
    pub filled_cells: usize,
    /// Footprint cells holding points whose orthophoto colour comes from their neighbours,
    /// because none of their points was voted island by enough frames
    /// ([`RastersConfig::color_min_vote_share`]).
    pub color_from_neighbours_cells: usize,
}

/// Why the products could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RastersError {
    /// The cell size is not a positive finite number.
    #[error("cell size {0} m is not a positive finite number; pass the measurement cell size")]
    BadCellSize(f64),
    /// Colours and points differ in number.
    #[error("{colors} colours for {points} points; pass one colour per point or none")]
    ColorCount {
        /// Points.
        points: usize,
        /// Colours.
        colors: usize,
    },
    /// The datum is NaN or infinite.
    #[error("height datum {0} m is not finite")]
    BadDatum(f64),
    /// The coastline has no vertex, or a non-finite one.
    #[error("the coastline is empty or has a non-finite vertex; trace a coastline first")]
    BadCoastline,
    /// The grid would be too large.
    #[error(
        "a {cols} × {rows} grid exceeds the limit of {max_cells} cells; use a larger cell size"
    )]
    GridTooLarge {
        /// Columns.
        cols: usize,
        /// Rows.
        rows: usize,
        /// The configured limit.
        max_cells: usize,
    },
    /// The configured CRS cannot hold the products.
    #[error("the products' CRS")]
    Crs(#[from] CrsError),
    /// A point or vertex the products' CRS cannot represent (outside its projection's domain).
    #[error("a point at {lon_deg:.6}°, {lat_deg:.6}° has no position in {crs}; choose a CRS whose area of use covers the island")]
    OutsideCrs {
        /// The CRS, in words.
        crs: String,
        /// Longitude, degrees.
        lon_deg: f64,
        /// Latitude, degrees.
        lat_deg: f64,
    },
    /// No point falls inside the coastline.
    #[error("no island point falls inside the coastline; check both are in the same ENU frame")]
    NoPointsInside,
    /// Vote shares and points differ in number.
    #[error("{shares} vote shares for {points} points; pass one share per point or none")]
    VoteShareCount {
        /// Points.
        points: usize,
        /// Vote shares.
        shares: usize,
    },
    /// The height map could not be smoothed.
    #[error("smoothing the height map")]
    Smooth(#[from] SmoothError),
}

/// Builds the projected products from island points and the coastline, both in the ENU metres of
/// `frame`; `height_datum_m` is subtracted from every height.
///
/// ```
/// use atoll::method::geodesy::{Geodetic, LocalFrame};
/// use atoll::method::georef::rasters::{build_rasters, RastersConfig};
/// use geo::{polygon, MultiPolygon};
/// let frame = LocalFrame::new(Geodetic { latitude_deg: -41.2583, longitude_deg: 174.8676, height_m: 0.0 });
/// // A 10 m square island (ENU metres) with points 3 m above a sea level of 1 m.
/// let coast = MultiPolygon(vec![polygon![(x: -5.0, y: -5.0), (x: 5.0, y: -5.0), (x: 5.0, y: 5.0), (x: -5.0, y: 5.0)]]);
/// let pts: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.5 - 4.75, (i / 20) as f32 * 0.5 - 4.75, 4.0]).collect();
/// let p = build_rasters(&pts, None, &frame, &coast, 1.0, &RastersConfig::default()).unwrap();
/// assert_eq!(p.crs.epsg(), Some(32760)); // WGS 84 / UTM zone 60S
/// let inside: Vec<f32> = p.height_m.data.iter().copied().filter(|h| h.is_finite()).collect();
/// assert!(inside.iter().all(|h| (h - 3.0).abs() < 0.01));
/// ```
pub fn build_rasters(
    points_enu: &[[f32; 3]],
    colors: Option<&[[u8; 3]]>,
    frame: &LocalFrame,
    coastline_enu: &MultiPolygon<f64>,
    height_datum_m: f64,
    cfg: &RastersConfig,
) -> Result<Rasters, RastersError> {
    let input = RasterInput {
        points_enu,
        colors,
        vote_shares: None,
        frame,
        coastline_enu,
        height_datum_m,
    };
    let (rasters, ()) = build_rasters_beside(&input, cfg, |_, _| ())?;
    Ok(rasters)
}

/// What [`build_rasters_beside`] builds the rasters from: the arguments of [`build_rasters`].
#[derive(Debug, Clone, Copy)]
pub struct RasterInput<'a> {
    /// Island points, ENU metres of `frame`.
    pub points_enu: &'a [[f32; 3]],
    /// One colour a point, or none.
    pub colors: Option<&'a [[u8; 3]]>,
    /// One island vote share a point (the share of the frames seeing it whose masks call it
    /// island, 0 to 1), or none: then every point's colour counts.
    pub vote_shares: Option<&'a [f32]>,
    /// The local frame of the points and the coastline.
    pub frame: &'a LocalFrame,
    /// The coastline, ENU metres of `frame`.
    pub coastline_enu: &'a MultiPolygon<f64>,
    /// Subtracted from every ellipsoidal height, metres.
    pub height_datum_m: f64,
}

/// [`build_rasters`], running `beside` on the projected points ([`Rasters::points_xy`]) and the
/// footprint while the cells' heights and colours are worked out and the gaps filled (whose
/// triangulation is built on one thread): the point classes of [`crate::method::georef`] are made there.
///
/// ```
/// use atoll::method::geodesy::{Geodetic, LocalFrame};
/// use atoll::method::georef::rasters::{build_rasters_beside, RasterInput, RastersConfig};
/// use geo::{polygon, MultiPolygon};
/// let frame = LocalFrame::new(Geodetic { latitude_deg: 40.6892, longitude_deg: -74.0445, height_m: 0.0 });
/// // A 10 m square island (ENU metres) and 400 points on it, 2 m above the datum.
/// let coast = MultiPolygon(vec![polygon![(x: -5.0, y: -5.0), (x: 5.0, y: -5.0), (x: 5.0, y: 5.0), (x: -5.0, y: 5.0)]]);
/// let pts: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.5 - 4.75, (i / 20) as f32 * 0.5 - 4.75, 2.0]).collect();
/// let input = RasterInput { points_enu: &pts, colors: None, vote_shares: None, frame: &frame, coastline_enu: &coast, height_datum_m: 0.0 };
/// let (p, inside) = build_rasters_beside(&input, &RastersConfig::default(), |xy, footprint| {
///     // Points in UTM zone 18N metres that fall in a footprint cell.
///     xy.iter().filter(|q| footprint.spec.cell_of(q[0], q[1]).and_then(|(c, r)| footprint.get(c, r)) == Some(&1)).count()
/// }).unwrap();
/// assert_eq!(p.crs.epsg(), Some(32618));
/// assert!(inside > 300);
/// ```
pub fn build_rasters_beside<R, F>(
    input: &RasterInput<'_>,
    cfg: &RastersConfig,
    beside: F,
) -> Result<(Rasters, R), RastersError>
where
    R: Send,
    F: FnOnce(&[[f64; 3]], &Raster<u8>) -> R + Send,
{
    let RasterInput {
        points_enu,
        colors,
        vote_shares,
        frame,
        coastline_enu,
        height_datum_m,
    } = *input;
    let s = cfg.cell_size_m;
    if !(s.is_finite() && s > 0.0) {
        return Err(RastersError::BadCellSize(s));
    }
    if let Some(c) = colors {
        if c.len() != points_enu.len() {
            return Err(RastersError::ColorCount {
                points: points_enu.len(),
                colors: c.len(),
            });
        }
    }
    if let Some(v) = vote_shares {
        if v.len() != points_enu.len() {
            return Err(RastersError::VoteShareCount {
                points: points_enu.len(),
                shares: v.len(),
            });
        }
    }
    if !height_datum_m.is_finite() {
        return Err(RastersError::BadDatum(height_datum_m));
    }
    let crs = match &cfg.crs {
        Some(c) => c.clone().for_products()?,
        None => Crs::Utm(zone_for(
            frame.origin.latitude_deg,
            frame.origin.longitude_deg,
        )),
    };
    let enu_to_xy = |x: f64, y: f64, z: f64| {
        let g = frame.enu_to_geodetic(&Vector3::new(x, y, z));
        let (e, n) = crs.from_lonlat(g.longitude_deg, g.latitude_deg);
        // A point without a position (NaN in, NaN out) falls in no cell, as before; a real
        // position the CRS cannot hold is an error.
        let no_position = !(g.longitude_deg.is_finite() && g.latitude_deg.is_finite());
        if no_position || (e.is_finite() && n.is_finite()) {
            Ok([e, n, g.height_m])
        } else {
            Err(RastersError::OutsideCrs {
                crs: crs.label(),
                lon_deg: g.longitude_deg,
                lat_deg: g.latitude_deg,
            })
        }
    };
    let coast_xy: MultiPolygon<f64> = coastline_enu.try_map_coords(|c| {
        let p = enu_to_xy(c.x, c.y, 0.0)?;
        Ok::<_, RastersError>(geo::Coord { x: p[0], y: p[1] })
    })?;
    let grid = grid_around(&coast_xy, s, cfg.max_cells)?;
    let points_xy: Vec<[f64; 3]> = points_enu
        .par_iter()
        .map(|p| {
            let [e, n, h] = enu_to_xy(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))?;
            Ok([e, n, h - height_datum_m])
        })
        .collect::<Result<_, RastersError>>()?;
    let footprint = footprint::rasterize(&coast_xy, grid);
    let cell_input = CellInput {
        points_xy: &points_xy,
        colors,
        vote_shares,
        footprint: &footprint,
        fill_gaps: cfg.fill_gaps,
        min_share: cfg.color_min_vote_share,
    };
    let (cells, beside) = rayon::join(
        || {
            let cells = cell_values(grid, &cell_input)?;
            let smoothed = cfg
                .smoothing
                .as_ref()
                .map(|sc| smooth_heights(&cells.height_m, Some(&cells.measured), sc))
                .transpose()?;
            Ok::<_, RastersError>((cells, smoothed))
        },
        || beside(&points_xy, &footprint),
    );
    let (cells, smoothed) = cells?;
    let (height_m, smoothing) = match smoothed {
        Some(s) => (s.height_m, Some(s.summary)),
        None => (cells.height_m.clone(), None),
    };
    Ok((
        Rasters {
            crs,
            grid,
            coastline_xy: coast_xy,
            height_m,
            height_raw_m: cells.height_m,
            smoothing,
            footprint,
            ortho_rgb: cells.ortho_rgb,
            points_xy,
            occupied_cells: cells.occupied,
            filled_cells: cells.filled,
            color_from_neighbours_cells: cells.color_from_neighbours,
        },
        beside,
    ))
}

/// The height and colour rasters of [`build_rasters`] and their cell counts.
struct CellValues {
    /// Raw heights: each cell's median, gaps filled.
    height_m: Raster<f32>,
    /// Cells holding points (the ones whose differences measure the noise).
    measured: Vec<bool>,
    ortho_rgb: Option<Raster<[u8; 3]>>,
    occupied: usize,
    filled: usize,
    color_from_neighbours: usize,
}

/// What [`cell_values`] works from besides the grid: the projected points, their colours and
/// island vote shares, the footprint and the settings.
struct CellInput<'a> {
    points_xy: &'a [[f64; 3]],
    colors: Option<&'a [[u8; 3]]>,
    vote_shares: Option<&'a [f32]>,
    footprint: &'a Raster<u8>,
    fill_gaps: bool,
    min_share: f64,
}

/// Each footprint cell's median height and mean colour of `points_xy` (projected, heights above
/// the datum), gaps filled when `fill_gaps`; with vote shares, a cell's colour is the mean of
/// its points voted island by at least `min_share` of the frames that see them, and a cell
/// without such a point takes its colour from its neighbours like a gap.
fn cell_values(grid: GridSpec, input: &CellInput<'_>) -> Result<CellValues, RastersError> {
    let CellInput {
        points_xy,
        colors,
        vote_shares,
        footprint,
        fill_gaps,
        min_share,
    } = *input;
    // Counting sort of the points inside the footprint by cell, heights and colours alongside
    // (the cell of a point is worked out twice rather than stored: no array a point).
    let inside_cell = |p: &[f64; 3]| {
        grid.cell_of(p[0], p[1])
            .map(|(c, r)| grid.index(c, r))
            .filter(|&i| footprint.data.get(i) == Some(&1))
    };
    let mut start = vec![0usize; grid.len() + 1];
    for i in points_xy.iter().filter_map(inside_cell) {
        start[i + 1] += 1;
    }
    for i in 0..grid.len() {
        start[i + 1] += start[i];
    }
    let inside = start[grid.len()];
    let mut z_sorted = vec![0.0f64; inside];
    let mut c_sorted = colors.map(|_| vec![[0u8; 3]; inside]);
    // Whether each point's colour counts (voted island by enough of the frames).
    let voted =
        |k: usize| vote_shares.is_none_or(|v| v.get(k).is_some_and(|s| f64::from(*s) >= min_share));
    let mut v_sorted = vote_shares.map(|_| vec![false; inside]);
    // `start[i]` is cell i's write cursor; once filled it is where cell i ends, which is
    // where cell i + 1 begins.
    for (k, p) in points_xy.iter().enumerate() {
        let Some(i) = inside_cell(p) else { continue };
        let at = start[i];
        z_sorted[at] = p[2];
        if let (Some(sorted), Some(c)) = (c_sorted.as_mut(), colors.and_then(|c| c.get(k))) {
            sorted[at] = *c;
        }
        if let Some(v) = v_sorted.as_mut() {
            v[at] = voted(k);
        }
        start[i] += 1;
    }
    let cell_range = |i: usize| if i == 0 { 0 } else { start[i - 1] }..start[i];

    let mut height = Raster::filled(grid, f32::NAN);
    let mut ortho = c_sorted.as_ref().map(|_| Raster::filled(grid, [0u8; 3]));
    let mut known: Vec<(usize, f64, [f64; 3])> = Vec::new();
    // Occupied cells without a voted colour (known for their height only).
    let mut colorless: Vec<usize> = Vec::new();
    let mut gaps: Vec<usize> = Vec::new();
    for i in 0..grid.len() {
        if footprint.data[i] != 1 {
            continue;
        }
        let range = cell_range(i);
        let zs = &mut z_sorted[range.clone()];
        let n = zs.len();
        if n == 0 {
            gaps.push(i);
            continue;
        }
        let h = median(zs);
        height.data[i] = h as f32;
        let mut c = [0.0; 3];
        if let (Some(sorted), Some(o)) = (c_sorted.as_ref(), ortho.as_mut()) {
            let all = mean_color(sorted[range.clone()].iter());
            let chosen = match &v_sorted {
                None => Some(all),
                Some(v) => {
                    let picked = sorted[range.clone()]
                        .iter()
                        .zip(&v[range])
                        .filter(|(_, ok)| **ok)
                        .map(|(c, _)| c);
                    let n_voted = picked.clone().count();
                    (n_voted > 0).then(|| mean_color(picked))
                }
            };
            c = chosen.unwrap_or(all);
            if chosen.is_none() {
                colorless.push(i);
            }
            o.data[i] = c.map(to_u8);
        }
        known.push((i, h, c));
    }
    if known.is_empty() {
        return Err(RastersError::NoPointsInside);
    }
    let mut measured = vec![false; grid.len()];
    for &(i, _, _) in &known {
        measured[i] = true;
    }
    let mut filled_cells = 0;
    // Cells whose colour is taken from their neighbours' (voted) colours.
    let mut color_from_neighbours = 0;
    let colors_apart = !colorless.is_empty() && colorless.len() < known.len() && fill_gaps;
    if fill_gaps && !gaps.is_empty() {
        if let Some(values) = fill::natural_neighbour(grid, &known, &gaps) {
            for (&i, (h, c)) in gaps.iter().zip(values) {
                height.data[i] = h as f32;
                if let (Some(o), false) = (ortho.as_mut(), colors_apart) {
                    o.data[i] = c.map(to_u8);
                }
                filled_cells += 1;
            }
        }
    }
    if let (Some(o), true) = (ortho.as_mut(), colors_apart) {
        // The colours again, from the cells with a voted colour only: the gaps and the cells
        // whose points were all too weakly voted island (sea colours along the shore).
        let is_colorless = {
            let mut f = vec![false; grid.len()];
            for &i in &colorless {
                f[i] = true;
            }
            f
        };
        let with_color: Vec<(usize, f64, [f64; 3])> = known
            .iter()
            .copied()
            .filter(|k| !is_colorless[k.0])
            .collect();
        let mut targets: Vec<usize> = colorless.clone();
        targets.extend(gaps.iter().copied().filter(|&i| height.data[i].is_finite()));
        targets.sort_unstable();
        if let Some(values) = fill::natural_neighbour(grid, &with_color, &targets) {
            for (&i, (_, c)) in targets.iter().zip(values) {
                o.data[i] = c.map(to_u8);
            }
            color_from_neighbours = colorless.len();
        }
    }
    Ok(CellValues {
        height_m: height,
        measured,
        ortho_rgb: ortho,
        occupied: known.len(),
        filled: filled_cells,
        color_from_neighbours,
    })
}

/// The mean of some colours, per channel (0 for none).
fn mean_color<'a>(colors: impl Iterator<Item = &'a [u8; 3]>) -> [f64; 3] {
    let (mut sum, mut n) = ([0u64; 3], 0u64);
    for rgb in colors {
        for ch in 0..3 {
            sum[ch] += u64::from(rgb[ch]);
        }
        n += 1;
    }
    sum.map(|v| if n == 0 { 0.0 } else { v as f64 / n as f64 })
}

/// The grid aligned to whole multiples of `s` covering the bounding box plus one cell.
fn grid_around(
    coast_xy: &MultiPolygon<f64>,
    s: f64,
    max_cells: usize,
) -> Result<GridSpec, RastersError> {
    let finite = coast_xy
        .0
        .iter()
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .flat_map(|r| r.coords())
        .all(|c| c.x.is_finite() && c.y.is_finite());
    let bbox = coast_xy
        .bounding_rect()
        .filter(|_| finite)
        .ok_or(RastersError::BadCoastline)?;
    let x0 = (bbox.min().x / s).floor() * s - s;
    let y0 = (bbox.min().y / s).floor() * s - s;
    let cols_f = ((bbox.max().x - x0) / s).floor() + 2.0;
    let rows_f = ((bbox.max().y - y0) / s).floor() + 2.0;
    if cols_f * rows_f > max_cells as f64 {
        return Err(RastersError::GridTooLarge {
            cols: cols_f as usize,
            rows: rows_f as usize,
            max_cells,
        });
    }
    Ok(GridSpec {
        origin_x_m: x0,
        origin_y_m: y0,
        cell_size_m: s,
        cols: cols_f as usize,
        rows: rows_f as usize,
    })
}

/// Median of a non-empty slice (mean of the two middle values for an even count); reorders it.
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    let (lower, mid, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let hi = *mid;
    if n % 2 == 1 {
        return hi;
    }
    let lo = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo + hi) / 2.0
}

fn to_u8(v: f64) -> u8 {
    v.round().clamp(0.0, 255.0) as u8
}
