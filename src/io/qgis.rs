//! QGIS styles (`.qml`) for the product layers and a QGIS project (`atoll.qgs`) that opens them
//! all styled.
//!
//! QGIS loads `NAME.qml` beside a layer `NAME.tif` / `NAME.geojson` as its default style, so the
//! styles apply when a layer is dragged in alone; `atoll.qgs` (plain project XML, the content of
//! a `.qgz`) holds the same renderers inline, relative paths (`./heightmap.tif`), each layer's
//! CRS and the project CRS (the products' UTM zone), and opens zoomed to the rasters.
//!
//! - `heightmap.qml`: a pseudocolour ramp over the heights' robust range (the 2nd to 98th
//!   percentile of the cells, [`robust_range`]), so a few spikes do not wash the island out;
//! - `footprint.qml`: paletted, 0 transparent, 1 a translucent green;
//! - `coastline.qml`: an outline without fill.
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
//! };
//! let mut xml = Vec::new();
//! write_project(&mut xml, &project).unwrap();
//! assert!(String::from_utf8(xml).unwrap().contains("<datasource>./heightmap.tif</datasource>"));
//! ```

use crate::crs::{Crs, CrsError};
use std::fmt::Write as _;
use std::io::Write;

/// Colour stops of the height ramp (viridis at 0, ¼, ½, ¾, 1), RGB.
const HEIGHT_RAMP: [[u8; 3]; 5] = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
];

/// The coastline's outline colour (RGB) and width, millimetres.
const COAST_RGB: [u8; 3] = [230, 80, 20];
const COAST_WIDTH_MM: f64 = 0.6;

/// The footprint's colour (RGB) and opacity.
const FOOTPRINT_RGB: [u8; 3] = [44, 162, 95];
const FOOTPRINT_OPACITY: f64 = 0.35;

/// How a layer is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Heights in metres: a pseudocolour ramp from `[lo, hi]`.
    Heights([f64; 2]),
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
    /// The layers, top of the layer panel first.
    pub layers: Vec<ProjectLayer>,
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

/// The 2nd and 98th percentile of the finite values (nearest rank), or `None` when there are
/// none; a single value gives `[v, v + 1]` so a ramp still has a width.
///
/// ```
/// let v: Vec<f32> = (0..=100).map(|i| i as f32).chain([f32::NAN, 1e4]).collect();
/// // 0, 1, ..., 100 m and a 10 km spike: the spike does not stretch the range.
/// assert_eq!(atoll::io::qgis::robust_range(&v), Some([2.0, 99.0]));
/// ```
pub fn robust_range(values: &[f32]) -> Option<[f64; 2]> {
    let mut v: Vec<f32> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    let at = |q: f64| f64::from(v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]);
    let (lo, hi) = (at(0.02), at(0.98));
    Some(if hi > lo { [lo, hi] } else { [lo, lo + 1.0] })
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

/// The renderer XML of `style` (a raster `<pipe>` or a vector `<renderer-v2>`), `None` for
/// [`Style::Default`].
fn renderer_xml(style: Style) -> Option<String> {
    match style {
        Style::Heights([lo, hi]) => {
            let mut items = String::new();
            let mut stops = Vec::new();
            for (i, c) in HEIGHT_RAMP.iter().enumerate() {
                let t = i as f64 / (HEIGHT_RAMP.len() - 1) as f64;
                let value = lo + t * (hi - lo);
                let _ = write!(
                    items,
                    "<item alpha=\"255\" color=\"{}\" label=\"{value:.2} m\" value=\"{value}\"/>",
                    hex(*c)
                );
                if i > 0 && i + 1 < HEIGHT_RAMP.len() {
                    stops.push(format!("{t};{}", rgb(*c)));
                }
            }
            let ramp = [
                option("color1", &rgb(HEIGHT_RAMP[0])),
                option("color2", &rgb(HEIGHT_RAMP[HEIGHT_RAMP.len() - 1])),
                option("discrete", "0"),
                option("rampType", "gradient"),
                option("stops", &stops.join(":")),
            ]
            .concat();
            Some(format!(
                concat!(
                    "<pipe><rasterrenderer type=\"singlebandpseudocolor\" band=\"1\" opacity=\"1\" ",
                    "alphaBand=\"-1\" nodataColor=\"\" classificationMin=\"{lo}\" classificationMax=\"{hi}\">",
                    "<minMaxOrigin><limits>None</limits><extent>WholeRaster</extent>",
                    "<statAccuracy>Exact</statAccuracy><cumulativeCutLower>0.02</cumulativeCutLower>",
                    "<cumulativeCutUpper>0.98</cumulativeCutUpper><stdDevFactor>2</stdDevFactor></minMaxOrigin>",
                    "<rastershader><colorrampshader colorRampType=\"INTERPOLATED\" classificationMode=\"1\" ",
                    "clip=\"0\" minimumValue=\"{lo}\" maximumValue=\"{hi}\" labelPrecision=\"2\">",
                    "<colorramp name=\"[source]\" type=\"gradient\"><Option type=\"Map\">{ramp}</Option></colorramp>",
                    "{items}</colorrampshader></rastershader></rasterrenderer></pipe>"
                ),
                lo = lo,
                hi = hi,
                ramp = ramp,
                items = items
            ))
        }
        Style::Footprint => Some(format!(
            concat!(
                "<pipe><rasterrenderer type=\"paletted\" band=\"1\" opacity=\"{op}\" alphaBand=\"-1\" nodataColor=\"\">",
                "<colorPalette><paletteEntry value=\"0\" color=\"#000000\" alpha=\"0\" label=\"outside\"/>",
                "<paletteEntry value=\"1\" color=\"{c}\" alpha=\"255\" label=\"inside the coastline\"/>",
                "</colorPalette></rasterrenderer></pipe>"
            ),
            op = FOOTPRINT_OPACITY,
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
                    "<Option type=\"Map\">{props}</Option></layer></symbol></symbols></renderer-v2>"
                ),
                props = props
            ))
        }
        Style::Default => None,
    }
}

/// A `.qml` style file holding `style`'s renderer (empty renderer for [`Style::Default`]).
fn qml(style: Style) -> String {
    format!(
        "<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n<qgis version=\"3.22.0\" styleCategories=\"Symbology\">\n{}\n</qgis>\n",
        renderer_xml(style).unwrap_or_default()
    )
}

/// `heightmap.qml`: a pseudocolour ramp over `[lo, hi]` metres (see [`robust_range`]).
///
/// ```
/// assert!(atoll::io::qgis::heightmap_qml([0.5, 9.0]).contains("minimumValue=\"0.5\""));
/// ```
pub fn heightmap_qml(range_m: [f64; 2]) -> String {
    qml(Style::Heights(range_m))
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
/// };
/// let mut out = Vec::new();
/// write_project(&mut out, &p).unwrap();
/// assert!(String::from_utf8(out).unwrap().contains("<authid>EPSG:32760</authid>"));
/// ```
pub fn write_project<W: Write>(mut w: W, project: &QgisProject) -> Result<(), QgisError> {
    let project_srs = spatialrefsys(project.epsg)?;
    let mut tree = String::new();
    let mut layers = String::new();
    for l in &project.layers {
        let name = esc(&l.name);
        // QGIS takes a layer id only if it is over 10 characters long (else makes up one, and
        // the layer tree loses its layers).
        let id = format!("{name}_atoll_layer");
        let source = esc(&format!("./{}", l.file));
        let provider = if l.vector { "ogr" } else { "gdal" };
        let _ = writeln!(
            tree,
            "<layer-tree-layer id=\"{id}\" name=\"{name}\" source=\"{source}\" providerKey=\"{provider}\" checked=\"{}\" expanded=\"1\"/>",
            if l.visible { "Qt::Checked" } else { "Qt::Unchecked" }
        );
        let kind = if l.vector {
            "type=\"vector\" geometry=\"Polygon\" wkbType=\"Polygon\""
        } else {
            "type=\"raster\""
        };
        let _ = writeln!(
            layers,
            "<maplayer {kind}><id>{id}</id><datasource>{source}</datasource><layername>{name}</layername><srs>{}</srs><provider>{provider}</provider>{}</maplayer>",
            spatialrefsys(l.epsg)?,
            renderer_xml(l.style).unwrap_or_default()
        );
    }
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
        layers = layers
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_range_edges() {
        assert_eq!(robust_range(&[]), None);
        assert_eq!(robust_range(&[f32::NAN]), None);
        assert_eq!(robust_range(&[3.0]), Some([3.0, 4.0]));
        // 1000 values 0..999: ranks 20 and 979.
        let v: Vec<f32> = (0..1000).rev().map(|i| i as f32).collect();
        assert_eq!(robust_range(&v), Some([20.0, 979.0]));
    }

    #[test]
    fn project_holds_every_layer_with_relative_paths_and_crs() {
        let p = QgisProject {
            title: "A & B <island>".into(),
            epsg: 32618,
            extent_m: [1.0, 2.0, 3.0, 4.0],
            layers: vec![
                ProjectLayer::vector("coastline", "coastline.geojson", 4326, Style::Outline),
                ProjectLayer {
                    visible: false,
                    ..ProjectLayer::raster("footprint", "footprint.tif", 32618, Style::Footprint)
                },
                ProjectLayer::raster(
                    "heightmap",
                    "heightmap.tif",
                    32618,
                    Style::Heights([1.0, 9.5]),
                ),
                ProjectLayer::raster("orthophoto", "orthophoto.tif", 32618, Style::Default),
            ],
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
        assert_eq!(xml.matches("<authid>EPSG:32618</authid>").count(), 5);
        assert_eq!(xml.matches("<authid>EPSG:4326</authid>").count(), 1);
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
        for q in [heightmap_qml([0.0, 10.0]), footprint_qml(), coastline_qml()] {
            assert!(q.starts_with("<!DOCTYPE qgis"));
            assert!(q.trim_end().ends_with("</qgis>"));
        }
        let h = heightmap_qml([0.0, 10.0]);
        assert_eq!(h.matches("<item ").count(), HEIGHT_RAMP.len());
        assert!(h.contains("value=\"5\"") && h.contains("label=\"10.00 m\""));
    }
}
