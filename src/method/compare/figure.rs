//! An SVG overlay figure of a result and a reference outline (planar metres, north up).

use geo::{BoundingRect, MultiPolygon};
use std::fmt::Write as _;

/// Appearance of [`overlay_svg`].
#[derive(Debug, Clone, PartialEq)]
pub struct OverlayStyle {
    /// Width of the figure, pixels (the height follows the outlines' aspect).
    pub width_px: f64,
    /// Stroke colour of the result.
    pub result_color: String,
    /// Stroke colour of the reference.
    pub reference_color: String,
}

impl Default for OverlayStyle {
    fn default() -> Self {
        OverlayStyle {
            width_px: 640.0,
            result_color: "#d7301f".to_string(),
            reference_color: "#2171b5".to_string(),
        }
    }
}

/// An SVG document drawing both outlines (metres in one planar frame, x east, y north) at the
/// same scale, north up, with a legend and a scale bar.
///
/// ```
/// use atoll::method::compare::{overlay_svg, OverlayStyle};
/// use geo::{polygon, MultiPolygon};
/// let a = MultiPolygon(vec![polygon![(x: 0.0, y: 0.0), (x: 100.0, y: 0.0), (x: 0.0, y: 100.0)]]);
/// let svg = overlay_svg(&a, &a, &OverlayStyle::default()); // ENU metres
/// assert!(svg.starts_with("<svg") && svg.contains("reference"));
/// ```
pub fn overlay_svg(
    result: &MultiPolygon<f64>,
    reference: &MultiPolygon<f64>,
    style: &OverlayStyle,
) -> String {
    let both = MultiPolygon(result.0.iter().chain(&reference.0).cloned().collect());
    let (lo, hi) = match both.bounding_rect() {
        Some(r) => (r.min(), r.max()),
        None => (geo::coord! {x: 0.0, y: 0.0}, geo::coord! {x: 1.0, y: 1.0}),
    };
    let span_x = (hi.x - lo.x).max(1e-9);
    let span_y = (hi.y - lo.y).max(1e-9);
    let margin = 20.0;
    let width = style.width_px.max(100.0);
    let scale = (width - 2.0 * margin) / span_x;
    let height = (span_y * scale + 2.0 * margin + 30.0).min(4.0 * width);
    let scale = scale.min((height - 2.0 * margin - 30.0) / span_y);
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for (mp, color, label, dash) in [
        (reference, &style.reference_color, "reference", ""),
        (
            result,
            &style.result_color,
            "result",
            " stroke-dasharray=\"4 2\"",
        ),
    ] {
        let mut d = String::new();
        for p in &mp.0 {
            for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
                for (i, c) in ring.coords().enumerate() {
                    let x = margin + (c.x - lo.x) * scale;
                    let y = margin + (hi.y - c.y) * scale;
                    let _ = write!(d, "{}{x:.2},{y:.2} ", if i == 0 { "M" } else { "L" });
                }
                d.push_str("Z ");
            }
        }
        let _ = writeln!(
            svg,
            "<path class=\"{label}\" d=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\" fill-rule=\"evenodd\"{dash}/>",
            d.trim_end()
        );
    }
    // Scale bar: the largest 1-2-5 length under a quarter of the width.
    let target_m = (width - 2.0 * margin) / 4.0 / scale;
    let pow = 10f64.powf(target_m.log10().floor());
    let bar_m = [5.0, 2.0, 1.0]
        .iter()
        .map(|k| k * pow)
        .find(|&b| b <= target_m)
        .unwrap_or(pow);
    let y = height - 15.0;
    let _ = writeln!(
        svg,
        "<line x1=\"{margin}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"black\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" font-family=\"sans-serif\">{bar_m} m</text>",
        margin + bar_m * scale,
        margin + bar_m * scale + 6.0,
        y + 4.0
    );
    let _ = writeln!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" font-family=\"sans-serif\"><tspan fill=\"{}\">— reference</tspan> <tspan fill=\"{}\">- - result</tspan></text>\n</svg>",
        width - 190.0,
        y + 4.0,
        style.reference_color,
        style.result_color
    );
    svg
}
