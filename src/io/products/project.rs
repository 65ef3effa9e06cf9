//! The QGIS side of the products: the styles beside the layers and the project `atoll.qgs`.

use super::{ProductsMeta, WriteProductsError, WrittenProducts};
use crate::io::height_ramp::legend_text;
use crate::io::las::height_words;
use crate::io::output::StagedOutput;
use crate::io::qgis::{
    coastline_qml, footprint_qml, heightmap_qml, orthophoto_qml, rgb_stretch, write_project,
    ProjectLayer, QgisProject, Style,
};
use crate::method::georef::Products;
use crate::ATOLL_VERSION;

/// The orthophoto's stretch: the bands' 2nd to 98th percentile inside the island.
fn ortho_stretch(p: &Products) -> Option<[[u8; 3]; 2]> {
    let rgb = p.rasters.ortho_rgb.as_ref()?;
    let inside = &p.rasters.footprint.data;
    rgb_stretch(
        rgb.data
            .iter()
            .zip(inside)
            .filter(|(_, &f)| f == 1)
            .map(|(c, _)| *c),
    )
    .or(Some([[0; 3], [255; 3]]))
}

/// The QGIS styles beside the layers and `atoll.qgs`, which opens on the orthophoto under the
/// coastline, the height map (half transparent above the orthophoto) and the footprint off (the
/// LAZ cloud is left out: QGIS reads it only where it was built with PDAL).
pub(super) fn write_qgis(
    output: &mut StagedOutput,
    written: &mut WrittenProducts,
    p: &Products,
    meta: &ProductsMeta,
    range_m: [f64; 2],
    extent_m: [f64; 4],
) -> Result<(), WriteProductsError> {
    let epsg = p.epsg();
    let name = &meta.island_name;
    let stretch = ortho_stretch(p);
    written.put(output, p, "coastline.qml", coastline_qml().as_bytes())?;
    written.put(
        output,
        p,
        "heightmap.qml",
        heightmap_qml(range_m).as_bytes(),
    )?;
    if let Some(s) = stretch {
        written.put(output, p, "orthophoto.qml", orthophoto_qml(s).as_bytes())?;
    }
    written.put(output, p, "footprint.qml", footprint_qml().as_bytes())?;
    let source = format!(
        "Source: atoll {ATOLL_VERSION}, measured from the Google Earth Studio scene {}.",
        meta.source_scene
    );
    let crs = format!("EPSG:{epsg} ({})", p.crs().name());
    let legend = legend_text(range_m, p.sea_level.height_m);
    let mut layers =
        vec![
            ProjectLayer::vector("coastline", "coastline.geojson", 4326, Style::Outline)
                .in_group("Island")
                .described(&format!(
        "The coastline of {name}: one polygon per island, holes kept; WGS 84 longitude and \
         latitude (CRS84, degrees); attributes: area_m2 (m²), coastline_length_m (m, at ruler_m), \
         geodesic_area_m2 (m²), geodesic_perimeter_m (m). {source}"
    )),
        ];
    layers.push(
        ProjectLayer::raster("heightmap", "heightmap.tif", epsg, Style::Heights(range_m))
            .titled(&legend)
            .with_opacity(0.5)
            .hidden()
            .in_group("Rasters")
            .described(&format!(
                "Heights in metres (float32, NaN outside the island): {}; vertical CRS {}; \
                 horizontal CRS {crs}; smoothed within the cells' noise (the raw cells are in \
                 heightmap_raw.tif beside it). Drawn in viridis \
                 from {:.2} to {:.2} m (the 2nd to 98th percentile of the cells), half \
                 transparent over the orthophoto when ticked. {source}",
                height_words(p.sea_level.height_m),
                if p.sea_level.height_m == 0.0 {
                    "EGM96 height (EPSG:5773)"
                } else {
                    "user-defined (the water level)"
                },
                range_m[0],
                range_m[1]
            )),
    );
    if let Some([min, max]) = stretch {
        layers.push(
            ProjectLayer::raster("orthophoto", "orthophoto.tif", epsg, Style::Rgb { min, max })
                .in_group("Rasters")
                .described(&format!(
                    "Orthophoto: red, green, blue (uint8) from the mean colour of the points in each \
                     cell, band 4 alpha, transparent outside the coastline; {crs}. Red, \
                     green and blue stretched alike from {} to {} (the bands' 2nd to 98th percentile inside the \
                     island). {source}",
                    min[0], max[0]
                )),
        );
    }
    layers.push(
        ProjectLayer::raster("footprint", "footprint.tif", epsg, Style::Footprint)
            .in_group("Rasters")
            .hidden()
            .described(&format!(
                "Island footprint (uint8): 1 inside the coastline, 0 outside; {crs}. {source}"
            )),
    );
    let project = QgisProject {
        title: format!("atoll: {name}"),
        epsg,
        extent_m,
        layers,
        layout_title: Some(format!("{name}, measured by atoll {ATOLL_VERSION}")),
    };
    let mut xml = Vec::new();
    write_project(&mut xml, &project).map_err(WriteProductsError::Qgis)?;
    written.put(output, p, "atoll.qgs", &xml)?;
    Ok(())
}
