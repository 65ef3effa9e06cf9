//! `report.html`: one self-contained page a person reads.
//!
//! Everything is inline: CSS in a `<style>` element, figures as inline SVG, PNGs (orthophoto,
//! height map) as base64 `data:` URIs. The page references nothing outside itself, so it opens
//! offline and can be mailed as one file. All text is HTML-escaped.
//!
//! The input, [`HtmlReport`], is plain data so that this writer knows nothing of the stages
//! that made the figures.

mod svg;

use base64::Engine as _;
use std::fmt::Write as _;
use std::io::{self, Write};

/// Extent of the map, in map metres (x east, y north: local ENU or UTM).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MapExtent {
    /// Western edge, metres.
    pub min_x_m: f64,
    /// Southern edge, metres.
    pub min_y_m: f64,
    /// Eastern edge, metres.
    pub max_x_m: f64,
    /// Northern edge, metres.
    pub max_y_m: f64,
}

/// The map figure: coastline rings over the orthophoto.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HtmlMap {
    /// Extent covered by the orthophoto and the drawing, map metres.
    pub extent: MapExtent,
    /// Coastline rings (exteriors and holes of every island, any winding; drawn even-odd),
    /// map metres.
    pub rings_m: Vec<Vec<[f64; 2]>>,
    /// The orthophoto as PNG bytes, north up, covering `extent` exactly.
    pub orthophoto_png: Option<Vec<u8>>,
    /// What the map metres are, shown under the map, e.g. `"local ENU"` or `"UTM 5S (EPSG:32705)"`.
    pub frame_label: String,
}

/// Everything `report.html` shows, as data. Missing figures (`None`, empty vectors) are shown
/// as "not measured" or left out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HtmlReport {
    /// Island name, in the title.
    pub island_name: String,
    /// Scene the measurement comes from.
    pub source_scene: String,
    /// Version of atoll that wrote the page.
    pub atoll_version: String,
    /// Headline (density-normalised) area, m².
    pub area_m2: f64,
    /// Interval of the headline area, m² (low, high).
    pub area_interval_m2: Option<[f64; 2]>,
    /// Confidence level of the interval, e.g. 0.95.
    pub area_interval_level: Option<f64>,
    /// Area by the paper's rule, m².
    pub paper_area_m2: Option<f64>,
    /// Headline coastline length, metres.
    pub coastline_length_m: Option<f64>,
    /// Ruler at which the headline length is measured, metres.
    pub coastline_ruler_m: Option<f64>,
    /// Area of the WGS 84 polygon on the ellipsoid, m².
    pub geodesic_area_m2: Option<f64>,
    /// Perimeter of the WGS 84 polygon on the ellipsoid, metres.
    pub geodesic_perimeter_m: Option<f64>,
    /// Alignment RMSE of camera centres after the Sim(3) fit, metres.
    pub alignment_rmse_m: Option<f64>,
    /// The map, when there is one.
    pub map: Option<HtmlMap>,
    /// Height map preview as PNG bytes.
    pub heightmap_png: Option<Vec<u8>>,
    /// The height ramp's range, metres: the heights at its two ends
    /// ([`crate::method::raster::display_range`]).
    pub height_range_m: Option<[f64; 2]>,
    /// The height ramp's legend text ([`crate::io::height_ramp::legend_text`]), e.g.
    /// `"height above mean sea level (m), 1.05-13.24"`.
    pub height_legend: String,
    /// What the heights are, in words, e.g. `"height above mean sea level (Google Earth Studio
    /// altitude datum, EGM96 per Google)"`.
    pub height_datum: String,
    /// Alignment residual per frame (frame index = position), metres.
    pub residuals_m: Vec<f64>,
    /// Frames left out of the alignment fit (indices into `residuals_m`).
    pub dropped_frames: Vec<usize>,
    /// Richardson table: (ruler m, coastline length m), one row per ruler.
    pub ruler_table: Vec<(f64, f64)>,
    /// Fitted fractal dimension D (length ∝ ruler^(1 − D)).
    pub fractal_dimension: Option<f64>,
    /// "How each figure was made": (heading, text) pairs. Empty: [`default_method_notes`].
    pub notes: Vec<(String, String)>,
}

/// Tuning of the HTML writer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HtmlConfig {
    /// Longest side of the map, CSS pixels.
    pub map_max_px: f64,
}

impl Default for HtmlConfig {
    fn default() -> Self {
        HtmlConfig { map_max_px: 900.0 }
    }
}

/// The fixed "how each figure was made" text, used when [`HtmlReport::notes`] is empty.
///
/// ```
/// let notes = atoll::io::html::default_method_notes();
/// assert!(notes.iter().any(|(h, _)| h.contains("Alignment")));
/// ```
pub fn default_method_notes() -> Vec<(String, String)> {
    [
        ("Alignment", "The reconstruction's camera centres are fitted to the Google Earth Studio camera centres (local ENU metres) by a similarity transform (Umeyama's closed-form Sim(3): scale, rotation, translation), refitted after dropping frames whose residual is far beyond the median absolute deviation. The RMSE and the per-frame residual chart are of that fit."),
        ("Island points", "Every point of the aligned cloud is projected into every frame where it is visible (a per-cell depth buffer decides visibility); it is kept as island when the fraction of frames that see it and whose mask says island passes the vote threshold (visibility-normalised voting)."),
        ("Area", "The island points are dropped onto a horizontal grid in local ENU; each occupied cell counts by the points' local density (density-normalised area), and the coverage is traced into a first coastline. A band along it is then decided again by the masks themselves: every ground cell of a lattice as fine as a mask pixel is projected at sea level into the frames that look at it from the sea side, and it is island when most of them see it inside the mask. The area is that coastline's; its interval adds which frames voted (a jackknife over blocks of frames), the mask threshold (the vote share moved by 0.08) and the sea level's spread round the island."),
        ("Paper's area", "The same points measured by the paper's rule: a grid whose cell is set from the nearest-neighbour spacing, each occupied cell counted whole."),
        ("Coastline", "The occupancy grid is traced by marching squares into rings, smoothed under constraints (valid polygons, holes kept, area within 0.5%, no vertex moved more than a cell). Lengths are divider (Richardson) lengths: walking the ring with a fixed ruler; the headline length states its ruler, and the fractal dimension D is the slope fitted on the log–log plot."),
        ("Geodesic figures", "Every vertex is converted exactly from local ENU to WGS 84 through ECEF, and the area and perimeter of the resulting polygon are computed on the ellipsoid (Karney's geodesic algorithms)."),
    ]
    .into_iter()
    .map(|(h, t)| (h.to_owned(), t.to_owned()))
    .collect()
}

/// HTML-escapes text for element content and quoted attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number with `decimals` decimals and thin-space thousands groups (`12 345.6`), or `"—"`
/// when not finite.
pub(crate) fn fmt_num(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return "—".to_owned();
    }
    let s = format!("{:.*}", decimals, x.abs());
    let (int, frac) = s
        .split_once('.')
        .map_or((s.as_str(), None), |(i, f)| (i, Some(f)));
    let mut grouped = String::new();
    for (i, c) in int.chars().enumerate() {
        if i > 0 && (int.len() - i) % 3 == 0 {
            grouped.push('\u{202f}');
        }
        grouped.push(c);
    }
    let negative = x < 0.0 && s.chars().any(|c| c.is_ascii_digit() && c != '0');
    format!(
        "{}{grouped}{}",
        if negative { "−" } else { "" },
        frac.map(|f| format!(".{f}")).unwrap_or_default()
    )
}

/// An area as `"12 345 m² (0.0123 km²)"`.
fn fmt_area(m2: f64) -> String {
    if m2.abs() >= 1e5 {
        format!("{} m² ({} km²)", fmt_num(m2, 0), fmt_num(m2 / 1e6, 4))
    } else {
        format!("{} m² ({} ha)", fmt_num(m2, 0), fmt_num(m2 / 1e4, 3))
    }
}

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

/// The PNG as a `data:` URI, or `None` when the bytes are not a PNG.
fn png_data_uri(png: &[u8]) -> Option<String> {
    png.starts_with(&PNG_SIGNATURE).then(|| {
        format!(
            "data:image/png;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(png)
        )
    })
}

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;max-width:980px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{margin-bottom:0.1em}.sub{color:#666;margin-top:0}h2{border-bottom:1px solid #ddd;padding-bottom:0.2em;margin-top:1.6em}\
table.figures{border-collapse:collapse;width:100%}table.figures th{text-align:left;font-weight:600;width:34%;vertical-align:top}\
table.figures td,table.figures th{padding:0.35em 0.6em;border-bottom:1px solid #eee}td.missing,p.missing{color:#999;font-style:italic}\
figure{margin:1em 0}figcaption{color:#555;font-size:0.9em}svg,img.heightmap{max-width:100%;height:auto}\
img.heightmap{image-rendering:pixelated;border:1px solid #ccc;width:640px;max-width:100%;height:auto}table.rulers{border-collapse:collapse}table.rulers td,table.rulers th{padding:0.2em 0.8em;text-align:right;border-bottom:1px solid #eee}\
dl.notes dt{font-weight:600;margin-top:0.8em}dl.notes dd{margin-left:1em}footer{color:#888;font-size:0.85em;margin-top:3em}";

fn figure_row(out: &mut String, label: &str, value: Option<String>) {
    match value {
        Some(v) => {
            let _ = write!(
                out,
                "<tr><th>{}</th><td>{}</td></tr>",
                escape(label),
                escape(&v)
            );
        }
        None => {
            let _ = write!(
                out,
                "<tr><th>{}</th><td class=\"missing\">not measured</td></tr>",
                escape(label)
            );
        }
    }
}

fn headline_table(out: &mut String, r: &HtmlReport) {
    out.push_str("<table class=\"figures\">");
    let interval = r.area_interval_m2.map(|[lo, hi]| {
        let level = r
            .area_interval_level
            .filter(|l| l.is_finite() && *l > 0.0 && *l < 1.0)
            .map(|l| format!("{} % ", fmt_num(l * 100.0, 0)))
            .unwrap_or_default();
        format!(
            "; {level}interval {} – {} m²",
            fmt_num(lo, 0),
            fmt_num(hi, 0)
        )
    });
    figure_row(
        out,
        "Area (density-normalised)",
        Some(format!(
            "{}{}",
            fmt_area(r.area_m2),
            interval.unwrap_or_default()
        )),
    );
    figure_row(
        out,
        "Area by the paper's rule",
        r.paper_area_m2.map(fmt_area),
    );
    let length = r.coastline_length_m.map(|l| match r.coastline_ruler_m {
        Some(ruler) => format!("{} m at a {} m ruler", fmt_num(l, 0), fmt_num(ruler, 2)),
        None => format!("{} m (ruler not stated)", fmt_num(l, 0)),
    });
    figure_row(out, "Coastline length", length);
    figure_row(
        out,
        "Fractal dimension D",
        r.fractal_dimension.map(|d| fmt_num(d, 3)),
    );
    figure_row(
        out,
        "Geodesic area (WGS 84)",
        r.geodesic_area_m2.map(fmt_area),
    );
    figure_row(
        out,
        "Geodesic perimeter (WGS 84)",
        r.geodesic_perimeter_m
            .map(|p| format!("{} m", fmt_num(p, 0))),
    );
    figure_row(
        out,
        "Alignment RMSE",
        r.alignment_rmse_m.map(|e| format!("{} m", fmt_num(e, 3))),
    );
    out.push_str("</table>");
}

fn map_section(out: &mut String, r: &HtmlReport, config: &HtmlConfig) {
    out.push_str("<h2>Map</h2>");
    let Some(map) = &r.map else {
        out.push_str("<p class=\"missing\">no map</p>");
        return;
    };
    let uri = map.orthophoto_png.as_deref().and_then(png_data_uri);
    let _ = write!(
        out,
        "<figure>{}<figcaption>Coastline (orange; holes unfilled) over the {}; map metres in {}, north up (grid north of that frame).</figcaption></figure>",
        svg::map_svg(&map.extent, &map.rings_m, uri.as_deref(), config.map_max_px.clamp(100.0, 4000.0)),
        if uri.is_some() { "orthophoto" } else { "background (no orthophoto)" },
        escape(&map.frame_label)
    );
}

fn heightmap_section(out: &mut String, r: &HtmlReport) {
    out.push_str("<h2>Height map</h2>");
    match r.heightmap_png.as_deref().and_then(png_data_uri) {
        Some(uri) => {
            let _ = write!(
                out,
                "<figure><img class=\"heightmap\" alt=\"height map of {}\" src=\"{uri}\">",
                escape(&r.island_name)
            );
            if let Some([lo, hi]) = r.height_range_m {
                out.push_str("<br>");
                out.push_str(&svg::ramp_legend_svg(
                    lo,
                    hi,
                    &r.height_legend,
                    &r.height_datum,
                ));
            }
            out.push_str("<figcaption>Viridis, the same ramp and range as heightmap.png and the QGIS styles: violet is lower, yellow higher; outside the island is transparent.</figcaption></figure>");
        }
        None => out.push_str("<p class=\"missing\">no height map</p>"),
    }
}

fn richardson_section(out: &mut String, r: &HtmlReport) {
    out.push_str("<h2>Coastline length against ruler</h2>");
    if r.ruler_table.is_empty() {
        out.push_str("<p class=\"missing\">no ruler table</p>");
        return;
    }
    let _ = write!(
        out,
        "<figure>{}<figcaption>Divider length at each ruler (points) and the fitted power law (dashed). A coastline's length depends on the ruler: always quote both.</figcaption></figure>",
        svg::richardson_svg(&r.ruler_table, r.fractal_dimension)
    );
    out.push_str("<table class=\"rulers\"><tr><th>ruler (m)</th><th>length (m)</th></tr>");
    for (ruler, len) in &r.ruler_table {
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{}</td></tr>",
            fmt_num(*ruler, 2),
            fmt_num(*len, 1)
        );
    }
    out.push_str("</table>");
}

fn residuals_section(out: &mut String, r: &HtmlReport) {
    out.push_str("<h2>Alignment residuals</h2>");
    if r.residuals_m.is_empty() {
        out.push_str("<p class=\"missing\">no residuals</p>");
        return;
    }
    let shown: Vec<usize> = r
        .dropped_frames
        .iter()
        .copied()
        .filter(|&i| i < r.residuals_m.len())
        .collect();
    let dropped_text = if shown.is_empty() {
        "No frame was dropped.".to_owned()
    } else {
        format!(
            "Dropped from the fit: frame{} {}.",
            if shown.len() > 1 { "s" } else { "" },
            shown
                .iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let _ = write!(
        out,
        "<figure>{}<figcaption>Distance between each reconstructed camera centre, after the Sim(3) fit, and the Google Earth Studio centre. {}</figcaption></figure>",
        svg::residuals_svg(&r.residuals_m, &shown, r.alignment_rmse_m),
        escape(&dropped_text)
    );
}

/// Writes `report.html` for `report`: title with the island name, headline figures, map,
/// height map with legend, Richardson plot, alignment residuals and the method notes. Areas in
/// m² (with km² or ha), lengths in metres. The page has no external reference.
///
/// ```
/// use atoll::io::html::{write_report_html, HtmlConfig, HtmlReport};
/// let report = HtmlReport {
///     island_name: "Île <Tromelin>".into(),
///     area_m2: 805_000.0, // m²
///     coastline_length_m: Some(3_700.0), // metres
///     coastline_ruler_m: Some(5.0),
///     ruler_table: vec![(1.0, 3900.0), (5.0, 3700.0), (20.0, 3400.0)],
///     fractal_dimension: Some(1.06),
///     ..Default::default()
/// };
/// let mut page = Vec::new();
/// write_report_html(&mut page, &report, &HtmlConfig::default()).unwrap();
/// let page = String::from_utf8(page).unwrap();
/// assert!(page.contains("Île &lt;Tromelin&gt;"));
/// assert!(!page.contains("http"));
/// ```
pub fn write_report_html<W: Write>(
    mut w: W,
    report: &HtmlReport,
    config: &HtmlConfig,
) -> io::Result<()> {
    let r = report;
    let name = escape(&r.island_name);
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{name} — atoll report</title><style>{CSS}</style></head><body>\
         <h1>{name}</h1><p class=\"sub\">Island measurement from scene <strong>{}</strong> · atoll {}</p>",
        escape(&r.source_scene),
        escape(&r.atoll_version)
    );
    out.push_str("<h2>Figures</h2>");
    headline_table(&mut out, r);
    map_section(&mut out, r, config);
    heightmap_section(&mut out, r);
    richardson_section(&mut out, r);
    residuals_section(&mut out, r);
    out.push_str("<h2>How each figure was made</h2><dl class=\"notes\">");
    let defaults;
    let notes = if r.notes.is_empty() {
        defaults = default_method_notes();
        &defaults
    } else {
        &r.notes
    };
    for (heading, text) in notes {
        let _ = write!(out, "<dt>{}</dt><dd>{}</dd>", escape(heading), escape(text));
    }
    let _ = writeln!(
        out,
        "</dl><footer>Written by atoll {}. This page is self-contained: no network access is needed to view it.</footer></body></html>",
        escape(&r.atoll_version)
    );
    w.write_all(out.as_bytes())
}

#[cfg(test)]
mod tests;
