//! QGIS styles (`.qml`) for the product layers and a QGIS project (`atoll.qgs`) that opens them
//! all styled.
//!
//! QGIS loads `NAME.qml` beside a layer `NAME.tif` / `NAME.geojson` as its default style, so the
//! styles apply when a layer is dragged in alone; `atoll.qgs` (plain project XML, the content of
//! a `.qgz`) holds the same renderers inline, relative paths (`./heightmap.tif`), each layer's
//! CRS and the project CRS (the products' UTM zone), and opens zoomed to the rasters.
//!
//! - `heightmap.qml`: a pseudocolour ramp (viridis) over the products' one height range
//!   ([`crate::method::raster::display_range`], the 2nd to 98th percentile of the cells), so a
//!   few spikes do not wash the island out;
//! - `orthophoto.qml`: red, green and blue stretched from the bands' 2nd to 98th percentile
//!   inside the island ([`rgb_stretch`]), alpha from band 4;
//! - `footprint.qml`: paletted, 0 transparent, 1 a translucent green;
//! - `coastline.qml`: an outline without fill.
//!
//! `atoll.qgs` opens on the orthophoto and the coastline: the coastline in the group "Island"
//! on top, then the group "Rasters": the height map (off; half transparent when ticked), the
//! orthophoto, the footprint (off). Each layer carries metadata (an abstract with units, datum and source), and
//! the project holds a print layout ([`layout`]) with the map, a legend, a scale bar and a
//! north arrow.
//!
//! The XML is the subset QGIS 3.x reads (checked by loading it with PyQGIS 3.22 in
//! `tests/products.rs`); it is written here rather than templated because every value in it
//! (range, CRS, extent, file names) comes from the run.
//!
//! ```
//! use atoll::io::qgis::{heightmap_qml, write_project, ProjectLayer, QgisProject, Style};
//! let qml = heightmap_qml([2.0, 12.0]);
//! assert!(qml.contains("singlebandpseudocolor") && qml.contains("classificationMax=\"12\""));
//! let project = QgisProject {
//!     title: "Liberty Island".into(),
//!     epsg: 32618, // WGS 84 / UTM zone 18N
//!     extent_m: [580_465.0, 4_504_615.0, 580_901.0, 4_504_907.0],
//!     layers: vec![ProjectLayer::raster("heightmap", "heightmap.tif", 32618, Style::Heights([2.0, 12.0]))],
//!     layout_title: Some("Liberty Island".into()),
//! };
//! let mut xml = Vec::new();
//! write_project(&mut xml, &project).unwrap();
//! let xml = String::from_utf8(xml).unwrap();
//! assert!(xml.contains("<datasource>./heightmap.tif</datasource>") && xml.contains("<Layouts>"));
//! ```

pub mod layout;

use crate::io::height_ramp::VIRIDIS;
use crate::method::crs::{Crs, CrsError};
use std::fmt::Write as _;
use std::io::Write;

/// The coastline's outline colour (RGB) and width, millimetres.
const COAST_RGB: [u8; 3] = [230, 80, 20];
const COAST_WIDTH_MM: f64 = 0.6;

/// The footprint's colour (RGB) and opacity.
const FOOTPRINT_RGB: [u8; 3] = [44, 162, 95];
const FOOTPRINT_OPACITY: f64 = 0.35;

/// How a layer is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Heights in metres: a pseudocolour ramp (viridis) from `[lo, hi]`.
    Heights([f64; 2]),
    /// An RGBA image (bands 1–4), each of red, green and blue stretched from `min` (black) to
    /// `max` (full), band 4 the alpha.
    Rgb {
        /// The red, green and blue values drawn black.
        min: [u8; 3],
        /// The red, green and blue values drawn at full intensity.
        max: [u8; 3],
    },
    /// A 0/1 footprint: 1 translucent green, 0 transparent.
    Footprint,
    /// Polygons drawn as an outline without fill.
    Outline,
    /// QGIS's own default (an RGB(A) image: red, green, blue from bands 1–3).
    Default,
}

/// One layer of a [`QgisProject`].
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectLayer {
    /// Layer id and name shown in the layer panel.
    pub name: String,
    /// The file, relative to the project.
    pub file: String,
    /// `true` for a vector layer (OGR), `false` for a raster (GDAL).
    pub vector: bool,
    /// The layer's CRS (EPSG code: 4326 or a WGS 84 / UTM zone).
    pub epsg: u32,
    /// How it is drawn.
    pub style: Style,
    /// Whether it is shown when the project opens.
    pub visible: bool,
    /// The name shown in the layer panel and the legend (`name` is the layer's id).
    pub title: String,
    /// Opacity, 0 (invisible) to 1 (opaque).
    pub opacity: f64,
    /// The layer-panel group holding it; empty: the root.
    pub group: String,
    /// The metadata abstract: what the layer is, its units, datum and source.
    pub abstract_text: String,
}

impl ProjectLayer {
    /// A visible raster layer.
    ///
    /// ```
    /// use atoll::io::qgis::{ProjectLayer, Style};
    /// let l = ProjectLayer::raster("footprint", "footprint.tif", 32618, Style::Footprint);
    /// assert!(!l.vector && l.visible);
    /// ```
    pub fn raster(name: &str, file: &str, epsg: u32, style: Style) -> ProjectLayer {
        ProjectLayer {
            name: name.to_string(),
            file: file.to_string(),
            vector: false,
            epsg,
            style,
            visible: true,
            title: name.to_string(),
            opacity: 1.0,
            group: String::new(),
            abstract_text: String::new(),
        }
    }

    /// A visible vector layer.
    ///
    /// ```
    /// use atoll::io::qgis::{ProjectLayer, Style};
    /// let l = ProjectLayer::vector("coastline", "coastline.geojson", 4326, Style::Outline);
    /// assert!(l.vector);
    /// ```
    pub fn vector(name: &str, file: &str, epsg: u32, style: Style) -> ProjectLayer {
        ProjectLayer {
            vector: true,
            ..ProjectLayer::raster(name, file, epsg, style)
        }
    }

    /// The layer shown as `title` in the layer panel and the legend.
    pub fn titled(self, title: &str) -> ProjectLayer {
        ProjectLayer {
            title: title.to_string(),
            ..self
        }
    }

    /// The layer drawn at `opacity` (0 to 1).
    pub fn with_opacity(self, opacity: f64) -> ProjectLayer {
        ProjectLayer { opacity, ..self }
    }

    /// The layer in the layer-panel group `group`.
    ///
    /// ```
    /// use atoll::io::qgis::{ProjectLayer, Style};
    /// let l = ProjectLayer::raster("footprint", "footprint.tif", 32618, Style::Footprint)
    ///     .in_group("Rasters")
    ///     .hidden();
    /// assert!(l.group == "Rasters" && !l.visible);
    /// ```
    pub fn in_group(self, group: &str) -> ProjectLayer {
        ProjectLayer {
            group: group.to_string(),
            ..self
        }
    }

    /// The layer with `abstract_text` as its metadata abstract.
    pub fn described(self, abstract_text: &str) -> ProjectLayer {
        ProjectLayer {
            abstract_text: abstract_text.to_string(),
            ..self
        }
    }

    /// The layer off when the project opens.
    pub fn hidden(self) -> ProjectLayer {
        ProjectLayer {
            visible: false,
            ..self
        }
    }
}

/// A QGIS project: its layers, top first, in a projected CRS.
#[derive(Debug, Clone, PartialEq)]
pub struct QgisProject {
    /// The project title.
    pub title: String,
    /// The project CRS (a WGS 84 / UTM zone, EPSG 326zz / 327zz).
    pub epsg: u32,
    /// The extent it opens at: min x, min y, max x, max y in metres of `epsg`.
    pub extent_m: [f64; 4],
    /// The layers, top of the layer panel first (layers of one group next to each other).
    pub layers: Vec<ProjectLayer>,
    /// The title of the print layout "atoll map" (map, legend, scale bar, north arrow), `None`:
    /// no layout.
    pub layout_title: Option<String>,
}

/// Why a style or project could not be written.
#[derive(Debug, thiserror::Error)]
pub enum QgisError {
    /// A CRS this build does not know.
    #[error("a layer's CRS")]
    Crs(#[from] CrsError),
    /// Writing failed.
    #[error("writing the QGIS project")]
    Io(#[from] std::io::Error),
}

/// The orthophoto's stretch over `pixels`: from the lowest of red, green and blue's 2nd
/// percentiles to the highest of their 98th (a cumulative cut, by histogram), the same for the
/// three bands so colours keep their hue; `[min, max]` for [`Style::Rgb`], `None` without
/// pixels. A cut without width gets `max = min + 1`.
///
/// ```
/// // A dark picture: red 0..=120, green 40, blue 10..=20.
/// let px = (0..=120u8).map(|r| [r, 40, 10 + r % 11]);
/// let [min, max] = atoll::io::qgis::rgb_stretch(px).unwrap();
/// assert_eq!((min, max), ([2; 3], [118; 3]));
/// ```
pub fn rgb_stretch(pixels: impl IntoIterator<Item = [u8; 3]>) -> Option<[[u8; 3]; 2]> {
    let mut hist = [[0u64; 256]; 3];
    let mut n = 0u64;
    for px in pixels {
        for (h, v) in hist.iter_mut().zip(px) {
            h[usize::from(v)] += 1;
        }
        n += 1;
    }
    if n == 0 {
        return None;
    }
    // The value of nearest rank `q · (n − 1)`, as `display_range` takes a quantile.
    let at = |h: &[u64; 256], q: f64| {
        let rank = (q * (n - 1) as f64).round() as u64;
        let mut seen = 0;
        for (v, c) in h.iter().enumerate() {
            seen += c;
            if seen > rank {
                return v as u8;
            }
        }
        255
    };
    let lo = (0..3).map(|b| at(&hist[b], 0.02)).min().unwrap_or(0);
    let hi = (0..3).map(|b| at(&hist[b], 0.98)).max().unwrap_or(255);
    let (lo, hi) = match (lo, hi) {
        (255, _) => (254, 255),
        (lo, hi) if hi <= lo => (lo, lo + 1),
        other => other,
    };
    let (min, max) = ([lo; 3], [hi; 3]);
    Some([min, max])
}

/// Escapes text for XML attributes and content.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn rgb(c: [u8; 3]) -> String {
    format!("{},{},{},255", c[0], c[1], c[2])
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// One `<Option>` of a QGIS option map.
fn option(name: &str, value: &str) -> String {
    format!(
        "<Option name=\"{name}\" type=\"QString\" value=\"{}\"/>",
        esc(value)
    )
}

/// The renderer XML of `style` (a raster `<pipe>` or a vector `<renderer-v2>` with its
/// `<layerOpacity>`) drawn at `opacity`, `None` for [`Style::Default`].
fn renderer_xml(style: Style, opacity: f64) -> Option<String> {
    match style {
        Style::Heights([lo, hi]) => {
            let mut items = String::new();
            let mut stops = Vec::new();
            for (i, c) in VIRIDIS.iter().enumerate() {
                let t = i as f64 / (VIRIDIS.len() - 1) as f64;
                let value = lo + t * (hi - lo);
                let _ = write!(
                    items,
                    "<item alpha=\"255\" color=\"{}\" label=\"{value:.2} m\" value=\"{value}\"/>",
                    hex(*c)
                );
                if i > 0 && i + 1 < VIRIDIS.len() {
                    stops.push(format!("{t};{}", rgb(*c)));
                }
            }
            let ramp = [
                option("color1", &rgb(VIRIDIS[0])),
                option("color2", &rgb(VIRIDIS[VIRIDIS.len() - 1])),
                option("discrete", "0"),
                option("rampType", "gradient"),
                option("stops", &stops.join(":")),
            ]
            .concat();
            Some(format!(
                concat!(
                    "<pipe><rasterrenderer type=\"singlebandpseudocolor\" band=\"1\" opacity=\"{opacity}\" ",
                    "alphaBand=\"-1\" nodataColor=\"\" classificationMin=\"{lo}\" classificationMax=\"{hi}\">",
                    "<minMaxOrigin><limits>None</limits><extent>WholeRaster</extent>",
                    "<statAccuracy>Exact</statAccuracy><cumulativeCutLower>0.02</cumulativeCutLower>",
                    "<cumulativeCutUpper>0.98</cumulativeCutUpper><stdDevFactor>2</stdDevFactor></minMaxOrigin>",
                    "<rastershader><colorrampshader colorRampType=\"INTERPOLATED\" classificationMode=\"1\" ",
                    "clip=\"0\" minimumValue=\"{lo}\" maximumValue=\"{hi}\" labelPrecision=\"2\">",
                    "<colorramp name=\"[source]\" type=\"gradient\"><Option type=\"Map\">{ramp}</Option></colorramp>",
                    "{items}<rampLegendSettings minimumLabel=\"\" maximumLabel=\"\" prefix=\"\" suffix=\" m\" ",
                    "direction=\"0\" useContinuousLegend=\"1\" orientation=\"2\"><numericFormat id=\"basic\"><Option type=\"Map\">",
                    "<Option name=\"decimals\" type=\"int\" value=\"2\"/><Option name=\"show_trailing_zeros\" type=\"bool\" value=\"true\"/>",
                    "<Option name=\"show_thousand_separator\" type=\"bool\" value=\"false\"/></Option></numericFormat></rampLegendSettings>",
                    "</colorrampshader></rastershader></rasterrenderer></pipe>"
                ),
                lo = lo,
                hi = hi,
                ramp = ramp,
                items = items,
                opacity = opacity
            ))
        }
        Style::Rgb { min, max } => {
            let mut bands = String::new();
            for (colour, (lo, hi)) in ["red", "green", "blue"].iter().zip(min.iter().zip(max)) {
                let _ = write!(
                    bands,
                    concat!(
                        "<{c}ContrastEnhancement><minValue>{lo}</minValue><maxValue>{hi}</maxValue>",
                        "<algorithm>StretchToMinimumMaximum</algorithm></{c}ContrastEnhancement>"
                    ),
                    c = colour,
                    lo = lo,
                    hi = hi
                );
            }
            Some(format!(
                concat!(
                    "<pipe><rasterrenderer type=\"multibandcolor\" redBand=\"1\" greenBand=\"2\" blueBand=\"3\" ",
                    "alphaBand=\"4\" opacity=\"{opacity}\" nodataColor=\"\"><rasterTransparency/>",
                    "<minMaxOrigin><limits>CumulativeCut</limits><extent>WholeRaster</extent>",
                    "<statAccuracy>Exact</statAccuracy><cumulativeCutLower>0.02</cumulativeCutLower>",
                    "<cumulativeCutUpper>0.98</cumulativeCutUpper><stdDevFactor>2</stdDevFactor></minMaxOrigin>",
                    "{bands}</rasterrenderer></pipe>"
                ),
                opacity = opacity,
                bands = bands
            ))
        }
        Style::Footprint => Some(format!(
            concat!(
                "<pipe><rasterrenderer type=\"paletted\" band=\"1\" opacity=\"{op}\" alphaBand=\"-1\" nodataColor=\"\">",
                "<colorPalette><paletteEntry value=\"0\" color=\"#000000\" alpha=\"0\" label=\"outside\"/>",
                "<paletteEntry value=\"1\" color=\"{c}\" alpha=\"255\" label=\"inside the coastline\"/>",
                "</colorPalette></rasterrenderer></pipe>"
            ),
            op = FOOTPRINT_OPACITY * opacity,
            c = hex(FOOTPRINT_RGB)
        )),
        Style::Outline => {
            let props = [
                option("color", "0,0,0,0"),
                option("style", "no"),
                option("outline_color", &rgb(COAST_RGB)),
                option("outline_style", "solid"),
                option("outline_width", &COAST_WIDTH_MM.to_string()),
                option("outline_width_unit", "MM"),
                option("joinstyle", "round"),
            ]
            .concat();
            Some(format!(
                concat!(
                    "<renderer-v2 type=\"singleSymbol\" symbollevels=\"0\" enableorderby=\"0\" forceraster=\"0\">",
                    "<symbols><symbol type=\"fill\" name=\"0\" alpha=\"1\" clip_to_extent=\"1\" force_rhr=\"0\">",
                    "<layer class=\"SimpleFill\" enabled=\"1\" locked=\"0\" pass=\"0\">",
                    "<Option type=\"Map\">{props}</Option></layer></symbol></symbols></renderer-v2>",
                    "<layerOpacity>{opacity}</layerOpacity>"
                ),
                props = props,
                opacity = opacity
            ))
        }
        Style::Default => None,
    }
}

/// A `.qml` style file holding `style`'s renderer (empty renderer for [`Style::Default`]).
fn qml(style: Style) -> String {
    format!(
        "<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n<qgis version=\"3.22.0\" styleCategories=\"Symbology\">\n{}\n</qgis>\n",
        renderer_xml(style, 1.0).unwrap_or_default()
    )
}

/// `heightmap.qml`: a pseudocolour ramp (viridis) over `[lo, hi]` metres (see
/// [`crate::method::raster::display_range`]).
///
/// ```
/// assert!(atoll::io::qgis::heightmap_qml([0.5, 9.0]).contains("minimumValue=\"0.5\""));
/// ```
pub fn heightmap_qml(range_m: [f64; 2]) -> String {
    qml(Style::Heights(range_m))
}

/// `orthophoto.qml`: red, green and blue stretched from `min` to `max` ([`rgb_stretch`]), band
/// 4 the alpha.
///
/// ```
/// let q = atoll::io::qgis::orthophoto_qml([[3, 4, 5], [120, 110, 100]]);
/// assert!(q.contains("multibandcolor") && q.contains("<maxValue>110</maxValue>"));
/// ```
pub fn orthophoto_qml([min, max]: [[u8; 3]; 2]) -> String {
    qml(Style::Rgb { min, max })
}

/// `footprint.qml`: 1 translucent green, 0 transparent.
///
/// ```
/// assert!(atoll::io::qgis::footprint_qml().contains("paletted"));
/// ```
pub fn footprint_qml() -> String {
    qml(Style::Footprint)
}

/// `coastline.qml`: the polygons' outline without fill.
///
/// ```
/// assert!(atoll::io::qgis::coastline_qml().contains("SimpleFill"));
/// ```
pub fn coastline_qml() -> String {
    qml(Style::Outline)
}

/// The `<spatialrefsys>` of an EPSG code ([`Crs::from_epsg`]: the pure-Rust list, or any code
/// through PROJ with the `proj` feature; QGIS reads the WKT, the PROJ string may be empty).
fn spatialrefsys(epsg: u32) -> Result<String, QgisError> {
    let crs = Crs::from_epsg(epsg)?;
    let (wkt, proj4, description, geographic) = (
        crs.wkt(),
        crs.proj4().unwrap_or_default(),
        crs.name(),
        crs.is_geographic(),
    );
    Ok(format!(
        concat!(
            "<spatialrefsys><wkt>{wkt}</wkt><proj4>{proj4}</proj4><srid>{epsg}</srid>",
            "<authid>EPSG:{epsg}</authid><description>{desc}</description>",
            "<geographicflag>{geo}</geographicflag></spatialrefsys>"
        ),
        wkt = esc(&wkt),
        proj4 = esc(&proj4),
        epsg = epsg,
        desc = esc(&description),
        geo = geographic
    ))
}

/// Writes `project` as QGIS project XML (`.qgs`).
///
/// ```
/// use atoll::io::qgis::{write_project, ProjectLayer, QgisProject, Style};
/// let p = QgisProject {
///     title: "Wellington test".into(),
///     epsg: 32760, // WGS 84 / UTM zone 60S
///     extent_m: [313_000.0, 5_427_000.0, 316_000.0, 5_429_000.0],
///     layers: vec![ProjectLayer::vector("coastline", "coastline.geojson", 4326, Style::Outline)],
///     layout_title: None,
/// };
/// let mut out = Vec::new();
/// write_project(&mut out, &p).unwrap();
/// assert!(String::from_utf8(out).unwrap().contains("<authid>EPSG:32760</authid>"));
/// ```
pub fn write_project<W: Write>(mut w: W, project: &QgisProject) -> Result<(), QgisError> {
    let project_srs = spatialrefsys(project.epsg)?;
    let mut tree = String::new();
    let mut layers = String::new();
    let mut open_group: Option<&str> = None;
    for l in &project.layers {
        let id = layer_id(&l.name);
        let title = esc(&l.title);
        let source = esc(&format!("./{}", l.file));
        let provider = if l.vector { "ogr" } else { "gdal" };
        if open_group != Some(l.group.as_str()) {
            if open_group.is_some_and(|g| !g.is_empty()) {
                tree.push_str("</layer-tree-group>\n");
            }
            if !l.group.is_empty() {
                let _ = writeln!(
                    tree,
                    "<layer-tree-group name=\"{}\" checked=\"Qt::Checked\" expanded=\"1\">",
                    esc(&l.group)
                );
            }
            open_group = Some(l.group.as_str());
        }
        let _ = writeln!(
            tree,
            "<layer-tree-layer id=\"{id}\" name=\"{title}\" source=\"{source}\" providerKey=\"{provider}\" checked=\"{}\" expanded=\"1\"/>",
            if l.visible { "Qt::Checked" } else { "Qt::Unchecked" }
        );
        let kind = if l.vector {
            "type=\"vector\" geometry=\"Polygon\" wkbType=\"Polygon\""
        } else {
            "type=\"raster\""
        };
        let srs = spatialrefsys(l.epsg)?;
        let metadata = format!(
            concat!(
                "<resourceMetadata><identifier>{id}</identifier><parentidentifier></parentidentifier>",
                "<language></language><type>dataset</type><title>{title}</title>",
                "<abstract>{abs}</abstract><links/><fees></fees><encoding></encoding>",
                "<crs>{srs}</crs><extent/></resourceMetadata>"
            ),
            id = id,
            title = title,
            abs = esc(&l.abstract_text),
            srs = srs
        );
        let _ = writeln!(
            layers,
            "<maplayer {kind}><id>{id}</id><datasource>{source}</datasource><layername>{title}</layername><srs>{srs}</srs>{metadata}<provider>{provider}</provider>{}</maplayer>",
            renderer_xml(l.style, l.opacity).unwrap_or_default()
        );
    }
    if open_group.is_some_and(|g| !g.is_empty()) {
        tree.push_str("</layer-tree-group>\n");
    }
    let layouts = match &project.layout_title {
        Some(title) => layout::layouts_xml(title, project.extent_m),
        None => String::new(),
    };
    let [x0, y0, x1, y1] = project.extent_m;
    write!(
        w,
        concat!(
            "<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n",
            "<qgis projectname=\"{title}\" version=\"3.22.0\">\n",
            "<homePath path=\"\"/>\n<title>{title}</title>\n",
            "<projectCrs>{srs}</projectCrs>\n",
            "<layer-tree-group>\n{tree}</layer-tree-group>\n",
            "<mapcanvas name=\"theMapCanvas\" annotationsVisible=\"1\"><units>meters</units>",
            "<extent><xmin>{x0}</xmin><ymin>{y0}</ymin><xmax>{x1}</xmax><ymax>{y1}</ymax></extent>",
            "<rotation>0</rotation><destinationsrs>{srs}</destinationsrs><rendermaptile>0</rendermaptile></mapcanvas>\n",
            "<projectlayers>\n{layers}</projectlayers>\n",
            "{layouts}",
            "<properties><Paths><Absolute type=\"bool\">false</Absolute></Paths>",
            "<SpatialRefSys><ProjectionsEnabled type=\"int\">1</ProjectionsEnabled></SpatialRefSys></properties>\n",
            "</qgis>\n"
        ),
        title = esc(&project.title),
        srs = project_srs,
        tree = tree,
        x0 = x0,
        y0 = y0,
        x1 = x1,
        y1 = y1,
        layers = layers,
        layouts = layouts
    )?;
    Ok(())
}

/// The layer id of a layer named `name`: QGIS takes a layer id only if it is over 10
/// characters long (else makes up one, and the layer tree loses its layers).
fn layer_id(name: &str) -> String {
    format!("{}_atoll_layer", esc(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgb_stretch_edges() {
        assert_eq!(rgb_stretch([]), None);
        assert_eq!(rgb_stretch([[255, 255, 255]]), Some([[254; 3], [255; 3]]));
        assert_eq!(rgb_stretch([[9, 9, 9]]), Some([[9; 3], [10; 3]]));
        assert_eq!(rgb_stretch([[0, 200, 7]]), Some([[0; 3], [200; 3]]));
    }

    #[test]
    fn project_holds_every_layer_with_relative_paths_and_crs() {
        let p = QgisProject {
            title: "A & B <island>".into(),
            epsg: 32618,
            extent_m: [1.0, 2.0, 3.0, 4.0],
            layers: vec![
                ProjectLayer::vector("coastline", "coastline.geojson", 4326, Style::Outline),
                ProjectLayer::raster(
                    "heightmap",
                    "heightmap.tif",
                    32618,
                    Style::Heights([1.0, 9.5]),
                )
                .in_group("Rasters")
                .with_opacity(0.5)
                .described("heights <m>"),
                ProjectLayer::raster("orthophoto", "orthophoto.tif", 32618, Style::Default)
                    .in_group("Rasters"),
                ProjectLayer::raster("footprint", "footprint.tif", 32618, Style::Footprint)
                    .in_group("Rasters")
                    .hidden(),
            ],
            layout_title: None,
        };
        let mut out = Vec::new();
        write_project(&mut out, &p).unwrap();
        let xml = String::from_utf8(out).unwrap();
        assert!(xml.contains("<title>A &amp; B &lt;island&gt;</title>"));
        for f in [
            "coastline.geojson",
            "footprint.tif",
            "heightmap.tif",
            "orthophoto.tif",
        ] {
            assert!(
                xml.contains(&format!("<datasource>./{f}</datasource>")),
                "{f}"
            );
        }
        assert_eq!(xml.matches("<maplayer ").count(), 4);
        // The project, the canvas, and each layer's own and its metadata's.
        assert_eq!(xml.matches("<authid>EPSG:32618</authid>").count(), 8);
        assert_eq!(xml.matches("<authid>EPSG:4326</authid>").count(), 2);
        assert_eq!(xml.matches("<layer-tree-group name=\"Rasters\"").count(), 1);
        assert_eq!(xml.matches("</layer-tree-group>").count(), 2);
        assert!(xml.contains("<abstract>heights &lt;m&gt;</abstract>"));
        assert!(xml.contains("opacity=\"0.5\""));
        assert!(!xml.contains("<Layouts>"));
        assert!(xml.contains("checked=\"Qt::Unchecked\""));
        assert!(xml.contains("classificationMax=\"9.5\""));
        assert!(xml.contains("<Absolute type=\"bool\">false</Absolute>"));
        assert!(matches!(
            write_project(
                Vec::new(),
                &QgisProject {
                    epsg: 999_999,
                    ..p.clone()
                }
            ),
            Err(QgisError::Crs(_))
        ));
    }

    #[test]
    fn styles_are_complete_documents() {
        for q in [
            heightmap_qml([0.0, 10.0]),
            orthophoto_qml([[0; 3], [255; 3]]),
            footprint_qml(),
            coastline_qml(),
        ] {
            assert!(q.starts_with("<!DOCTYPE qgis"));
            assert!(q.trim_end().ends_with("</qgis>"));
        }
        let h = heightmap_qml([0.0, 10.0]);
        assert_eq!(h.matches("<item ").count(), VIRIDIS.len());
        assert!(h.contains("value=\"5\"") && h.contains("label=\"10.00 m\""));
    }
}
