//! The print layout of `atoll.qgs`: one A4 landscape page holding a title, the map (the
//! project's layers at the run's extent, north up) with a north arrow in its corner, a legend
//! following the layer panel and a metre scale bar beside it, so *Project → Layouts → atoll map → Export* gives a
//! finished map.
//!
//! The XML is the subset of what QGIS 3.22 writes for such a layout (made once in PyQGIS and
//! read back); QGIS fills every attribute left out with its default. Items are linked to the
//! map by fixed UUIDs.
//!
//! ```
//! let xml = atoll::io::qgis::layout::layouts_xml("Liberty Island", [0.0, 0.0, 400.0, 300.0]);
//! for item in ["65639", "65642", "65646", "65640", "65641"] {
//!     assert!(xml.contains(&format!("type=\"{item}\"")));
//! }
//! ```

use super::esc;

/// The layout's name in *Project → Layouts*.
pub const LAYOUT_NAME: &str = "atoll map";

/// QGIS's layout item types (`QgsLayoutItemRegistry`).
const PAGE: u32 = 65638;
const MAP: u32 = 65639;
const PICTURE: u32 = 65640;
const LABEL: u32 = 65641;
const LEGEND: u32 = 65642;
const SCALE_BAR: u32 = 65646;

/// The map item's UUID, which the legend, scale bar and north arrow name.
const MAP_UUID: &str = "{6a1d0c3e-0000-4000-8000-000000000003}";

/// A4 landscape, millimetres.
const PAGE_MM: [f64; 2] = [297.0, 210.0];
/// The largest map box: left and top margin, width and height, millimetres.
const MAP_BOX_MM: [f64; 4] = [10.0, 20.0, 190.0, 170.0];

/// The map item's size (millimetres) for an extent `w_m × h_m`: the largest box of the map
/// extent's shape inside [`MAP_BOX_MM`].
fn map_size_mm(w_m: f64, h_m: f64) -> [f64; 2] {
    let [_, _, bw, bh] = MAP_BOX_MM;
    if !(w_m > 0.0 && h_m > 0.0) {
        return [bw, bh];
    }
    if w_m / h_m >= bw / bh {
        [bw, bw * h_m / w_m]
    } else {
        [bh * w_m / h_m, bh]
    }
}

/// A round length (1, 2 or 5 × 10ⁿ metres) near `m`.
fn nice_m(m: f64) -> f64 {
    if !(m > 0.0 && m.is_finite()) {
        return 1.0;
    }
    let p = 10f64.powf(m.log10().floor());
    let f = m / p;
    p * if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// The attributes every layout item takes: type, UUID, id, position and size (millimetres),
/// z order.
fn item_attrs(kind: u32, n: u32, id: &str, at: [f64; 2], size: [f64; 2], z: u32) -> String {
    // The map is item 3 (MAP_UUID).
    let uuid = format!("{{6a1d0c3e-0000-4000-8000-{n:012}}}");
    format!(
        concat!(
            "type=\"{kind}\" uuid=\"{uuid}\" templateUuid=\"{uuid}\" id=\"{id}\" ",
            "position=\"{x},{y},mm\" positionOnPage=\"{x},{y},mm\" size=\"{w},{h},mm\" zValue=\"{z}\" ",
            "visibility=\"1\" opacity=\"1\" referencePoint=\"0\" itemRotation=\"0\" blendMode=\"0\" ",
            "positionLock=\"false\" excludeFromExports=\"0\" outlineWidthM=\"0.3,mm\" frameJoinStyle=\"miter\""
        ),
        kind = kind,
        uuid = uuid,
        id = esc(id),
        x = at[0],
        y = at[1],
        w = size[0],
        h = size[1],
        z = z
    )
}

/// The `<Layouts>` element of a project at `extent_m` (min x, min y, max x, max y, metres of
/// the project CRS), its page titled `title`.
pub fn layouts_xml(title: &str, extent_m: [f64; 4]) -> String {
    let [x0, y0, x1, y1] = extent_m;
    let [mx, my, _, _] = MAP_BOX_MM;
    let [mw, mh] = map_size_mm(x1 - x0, y1 - y0);
    // A two-segment bar about 40 mm long.
    let m_per_mm = if mw > 0.0 { (x1 - x0) / mw } else { 1.0 };
    let segment_m = nice_m(20.0 * m_per_mm);
    let segment_mm = if m_per_mm > 0.0 {
        segment_m / m_per_mm
    } else {
        20.0
    };
    let legend_x = mx + mw + 7.0;
    let page_fill = concat!(
        "<symbol alpha=\"1\" name=\"\" type=\"fill\" clip_to_extent=\"1\" force_rhr=\"0\">",
        "<layer class=\"SimpleFill\" pass=\"0\" enabled=\"1\" locked=\"0\"><Option type=\"Map\">",
        "<Option value=\"255,255,255,255\" name=\"color\" type=\"QString\"/>",
        "<Option value=\"no\" name=\"outline_style\" type=\"QString\"/>",
        "<Option value=\"solid\" name=\"style\" type=\"QString\"/>",
        "</Option></layer></symbol>"
    );
    let page = format!(
        "<PageCollection>{page_fill}<LayoutItem {} background=\"true\" frame=\"false\"/></PageCollection>",
        item_attrs(PAGE, 1, "", [0.0, 0.0], PAGE_MM, 0)
    );
    let label = format!(
        concat!(
            "<LayoutItem {} labelText=\"{text}\" htmlState=\"0\" halign=\"1\" valign=\"128\" marginX=\"0\" marginY=\"0\" ",
            "frame=\"false\" background=\"false\"><LabelFont description=\"Sans Serif,18,-1,5,75,0,0,0,0,0\" style=\"\"/>",
            "<FontColor red=\"0\" green=\"0\" blue=\"0\" alpha=\"255\"/></LayoutItem>"
        ),
        item_attrs(LABEL, 2, "title", [mx, 6.0], [PAGE_MM[0] - 2.0 * mx, 10.0], 5),
        text = esc(title)
    );
    let map = format!(
        concat!(
            "<LayoutItem {} keepLayerSet=\"false\" followPreset=\"false\" followPresetName=\"\" drawCanvasItems=\"true\" ",
            "mapRotation=\"0\" mapFlags=\"0\" labelMargin=\"0,mm\" isTemporal=\"0\" frame=\"true\" background=\"true\">",
            "<FrameColor red=\"60\" green=\"60\" blue=\"60\" alpha=\"255\"/>",
            "<BackgroundColor red=\"255\" green=\"255\" blue=\"255\" alpha=\"255\"/>",
            "<Extent xmin=\"{x0}\" ymin=\"{y0}\" xmax=\"{x1}\" ymax=\"{y1}\"/><LayerSet/>",
            "<AtlasMap margin=\"0.1\" atlasDriven=\"0\" scalingMode=\"2\"/></LayoutItem>"
        ),
        item_attrs(MAP, 3, "map", [mx, my], [mw, mh], 1),
        x0 = x0,
        y0 = y0,
        x1 = x1,
        y1 = y1
    );
    let legend = format!(
        concat!(
            "<LayoutItem {} title=\"Legend\" map_uuid=\"{MAP_UUID}\" resizeToContents=\"1\" columnCount=\"1\" ",
            "symbolWidth=\"7\" symbolHeight=\"4\" wrapChar=\"\" frame=\"false\" background=\"true\">",
            "<BackgroundColor red=\"255\" green=\"255\" blue=\"255\" alpha=\"255\"/><styles>",
            "<style name=\"title\" marginBottom=\"3\"><styleFont description=\"Sans Serif,12,-1,5,75,0,0,0,0,0\" style=\"\"/></style>",
            "<style name=\"group\" marginTop=\"2\"><styleFont description=\"Sans Serif,10,-1,5,75,0,0,0,0,0\" style=\"\"/></style>",
            "<style name=\"subgroup\" marginTop=\"2\"><styleFont description=\"Sans Serif,8,-1,5,50,0,0,0,0,0\" style=\"\"/></style>",
            "<style name=\"symbol\" marginTop=\"1.5\"><styleFont description=\"Sans Serif,8,-1,5,50,0,0,0,0,0\" style=\"\"/></style>",
            "<style name=\"symbolLabel\" marginLeft=\"2\" marginTop=\"1.5\"><styleFont description=\"Sans Serif,8,-1,5,50,0,0,0,0,0\" style=\"\"/></style>",
            "</styles></LayoutItem>"
        ),
        item_attrs(LEGEND, 4, "legend", [legend_x, my], [PAGE_MM[0] - legend_x - 5.0, 60.0], 2),
        MAP_UUID = MAP_UUID
    );
    let bar = format!(
        concat!(
            "<LayoutItem {} style=\"Single Box\" mapUuid=\"{MAP_UUID}\" unitType=\"meters\" unitLabel=\"m\" ",
            "numMapUnitsPerScaleBarUnit=\"1\" numUnitsPerSegment=\"{seg}\" numSegments=\"2\" numSegmentsLeft=\"0\" ",
            "segmentSizeMode=\"0\" segmentMillimeters=\"{seg_mm}\" height=\"3\" labelBarSpace=\"3\" boxContentSpace=\"1\" ",
            "alignment=\"0\" frame=\"false\" background=\"false\"/>"
        ),
        item_attrs(SCALE_BAR, 5, "scale bar", [legend_x, my + mh - 14.0], [2.0 * segment_mm + 12.0, 14.0], 3),
        MAP_UUID = MAP_UUID,
        seg = segment_m,
        seg_mm = segment_mm
    );
    let arrow = format!(
        concat!(
            "<LayoutItem {} file=\":/images/north_arrows/layout_default_north_arrow.svg\" mode=\"0\" ",
            "mapUuid=\"{MAP_UUID}\" northMode=\"0\" northOffset=\"0\" pictureRotation=\"0\" resizeMode=\"0\" ",
            "anchorPoint=\"0\" pictureWidth=\"12\" pictureHeight=\"15\" svgFillColor=\"255,255,255,255\" ",
            "svgBorderColor=\"0,0,0,255\" svgBorderWidth=\"0.2\" frame=\"false\" background=\"false\"/>"
        ),
        item_attrs(PICTURE, 6, "north arrow", [mx + mw - 17.0, my + 2.0], [15.0, 15.0], 4),
        MAP_UUID = MAP_UUID
    );
    format!(
        concat!(
            "<Layouts>\n<Layout name=\"{name}\" units=\"mm\" printResolution=\"300\" worldFileMap=\"\">",
            "{page}{map}{label}{legend}{bar}{arrow}</Layout>\n</Layouts>\n"
        ),
        name = LAYOUT_NAME,
        page = page,
        map = map,
        label = label,
        legend = legend,
        bar = bar,
        arrow = arrow
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_keeps_the_extent_shape_inside_its_box() {
        assert_eq!(map_size_mm(380.0, 170.0), [190.0, 85.0]);
        assert_eq!(map_size_mm(100.0, 200.0), [85.0, 170.0]);
        assert_eq!(map_size_mm(0.0, 5.0), [190.0, 170.0]);
    }

    #[test]
    fn scale_bar_segments_are_round() {
        assert_eq!(nice_m(37.0), 50.0);
        assert_eq!(nice_m(0.12), 0.1);
        assert_eq!(nice_m(2600.0), 2000.0);
        assert_eq!(nice_m(f64::NAN), 1.0);
        let xml = layouts_xml("x & y", [0.0, 0.0, 380.0, 170.0]);
        // 2 m per millimetre: 20 mm is 40 m, rounded to 50 m.
        assert!(xml.contains("numUnitsPerSegment=\"50\""), "{xml}");
        assert!(xml.contains("labelText=\"x &amp; y\""));
        // The map's uuid and templateUuid, and the three items tied to it.
        assert_eq!(xml.matches(MAP_UUID).count(), 5);
        let uuids: std::collections::BTreeSet<&str> =
            xml.split(" uuid=\"").skip(1).map(|s| &s[..38]).collect();
        assert_eq!(uuids.len(), 6, "{uuids:?}");
    }
}
