//! The georeferencing stage: a [`Measurement`] → coastline polygons, WGS 84 geodesic figures and
//! UTM raster products, ready for the writers in [`crate::io`].
//!
//! ```text
//! Measurement ─coverage grid─trace→ Coastline (ENU) ─exact ENU→WGS 84→ lon/lat polygons, geodesic area
//!             ─island points + coastline─build_products→ UTM heights, footprint, orthophoto, points
//! ```
//!
//! Pure computation: nothing here touches a file.

use crate::coastline::{trace, Coastline, CoastlineConfig, CoastlineError};
use crate::geodesy::LocalFrame;
use crate::io::coastline_geojson::enu_polygon_to_lonlat;
use crate::measure::Measurement;
use crate::products::{build_products, Products, ProductsConfig, ProductsError};
use crate::raster::{GridSpec, Raster};
use geo::{GeodesicArea, Polygon};

/// Tuning of [`export`].
#[derive(Debug, Clone, Default)]
pub struct ExportConfig {
    /// Coastline tracing; its `target_area_m2` is set to the measurement's headline area.
    pub coastline: CoastlineConfig,
    /// Raster cell side in UTM metres; `None` takes the paper's adaptive cell
    /// `max(2·d_avg, 0.05 m)` rounded to the centimetre.
    pub raster_cell_size_m: Option<f64>,
    /// Fill gaps inside the coastline by natural-neighbour interpolation.
    pub no_fill: bool,
}

/// What can go wrong while georeferencing.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The coastline could not be traced.
    #[error("tracing the coastline")]
    Coastline(#[from] CoastlineError),
    /// The raster products could not be built.
    #[error("building the raster products")]
    Products(#[from] ProductsError),
}

/// The height datum of the products.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightDatum {
    /// Height of the datum above the WGS 84 ellipsoid at the origin, metres.
    pub offset_m: f64,
    /// Number of points it was measured on (0 when none qualified and the ellipsoid is used).
    pub points: usize,
}

/// Everything the GIS writers need.
#[derive(Debug, Clone)]
pub struct GisProducts {
    /// The coastline in local ENU metres.
    pub coastline: Coastline,
    /// Each island's polygon in lon/lat degrees (WGS 84), same order as `coastline.islands`.
    pub islands_lonlat: Vec<Polygon<f64>>,
    /// Geodesic area of all islands on the WGS 84 ellipsoid, m².
    pub geodesic_area_m2: f64,
    /// Geodesic length of all rings on the WGS 84 ellipsoid, metres.
    pub geodesic_perimeter_m: f64,
    /// The observed sea surface, the datum of the height products.
    pub datum: HeightDatum,
    /// UTM rasters and points.
    pub products: Products,
    /// Colours of the island points, in the order of `products.points_utm`.
    pub island_colors: Option<Vec<[u8; 3]>>,
}

/// Georeferences a measurement: traces the coastline on the robust area's coverage grid (at the
/// iso level whose area equals the headline area), converts it exactly to WGS 84, and builds the
/// UTM raster products with heights above the observed sea surface.
pub fn export(m: &Measurement, cfg: &ExportConfig) -> Result<GisProducts, ExportError> {
    let grid = &m.robust.grid;
    let field = Raster {
        spec: GridSpec {
            origin_x_m: grid.origin_x_m,
            origin_y_m: grid.origin_y_m,
            cell_size_m: grid.cell_size_m,
            cols: grid.cols,
            rows: grid.rows,
        },
        data: grid.coverage(),
    };
    let coastline_cfg = CoastlineConfig {
        target_area_m2: Some(m.robust.area_m2),
        ..cfg.coastline.clone()
    };
    let coastline = trace(&field, &coastline_cfg)?;
    let frame = LocalFrame::new(m.origin);
    let islands_lonlat: Vec<Polygon<f64>> = coastline
        .islands
        .iter()
        .map(|i| enu_polygon_to_lonlat(&i.polygon, &frame))
        .collect();
    let (mut geodesic_area_m2, mut geodesic_perimeter_m) = (0.0, 0.0);
    for p in &islands_lonlat {
        let (perimeter, area) = p.geodesic_perimeter_area_unsigned();
        geodesic_area_m2 += area;
        geodesic_perimeter_m += perimeter;
    }
    let datum = sea_surface(m);
    let island = m.aligned_cloud.select(&m.island);
    let cell = cfg
        .raster_cell_size_m
        .unwrap_or_else(|| (m.paper.cell_size_m * 100.0).round().max(5.0) / 100.0);
    let products = build_products(
        &island.positions,
        island.colors.as_deref(),
        &frame,
        &coastline.multipolygon(),
        datum.offset_m,
        &ProductsConfig {
            cell_size_m: cell,
            fill_gaps: !cfg.no_fill,
            ..ProductsConfig::default()
        },
    )?;
    Ok(GisProducts {
        coastline,
        islands_lonlat,
        geodesic_area_m2,
        geodesic_perimeter_m,
        datum,
        products,
        island_colors: island.colors,
    })
}

/// The observed sea surface: the median height of the points that no view marks as island but
/// at least three views see (open water), in ENU metres at the origin (≈ ellipsoidal height).
/// Falls back to the ellipsoid (0 m) when no point qualifies.
pub fn sea_surface(m: &Measurement) -> HeightDatum {
    let mut z: Vec<f32> = m
        .aligned_cloud
        .positions
        .iter()
        .zip(m.counts.votes.iter().zip(&m.counts.visible))
        .filter(|(_, (votes, visible))| **votes == 0 && **visible >= 3)
        .map(|(p, _)| p[2])
        .filter(|z| z.is_finite())
        .collect();
    if z.is_empty() {
        return HeightDatum {
            offset_m: 0.0,
            points: 0,
        };
    }
    let mid = z.len() / 2;
    let (_, median, _) = z.select_nth_unstable_by(mid, f32::total_cmp);
    HeightDatum {
        offset_m: f64::from(*median),
        points: z.len(),
    }
}
