//! Inline SVG figures of `report.html`: the map, the height legend, the Richardson plot and the
//! alignment residual bars. Every function returns one `<svg>` element as text, with no external
//! reference (no `xmlns`, no URL: inline SVG in HTML5 needs none).

use super::{escape, fmt_num, MapExtent};
use std::fmt::Write as _;

/// Pixels per plot side.
const PLOT_W: f64 = 720.0;
const PLOT_H: f64 = 320.0;
const MARGIN_L: f64 = 70.0;
const MARGIN_R: f64 = 20.0;
const MARGIN_T: f64 = 28.0;
const MARGIN_B: f64 = 48.0;

/// The largest 1-2-5 × 10^k not above `x` (x > 0).
pub(crate) fn nice_floor(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    let n = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    n * p
}

/// A length in metres as `"500 m"` or `"2 km"`.
pub(crate) fn fmt_length(m: f64) -> String {
    if m >= 1000.0 {
        format!(
            "{} km",
            fmt_num(m / 1000.0, if m % 1000.0 == 0.0 { 0 } else { 1 })
        )
    } else if m >= 1.0 {
        format!("{} m", fmt_num(m, 0))
    } else {
        format!("{} m", fmt_num(m, 2))
    }
}

/// Map: the orthophoto (base64 PNG data URI) under the coastline rings, all in map metres over
/// `extent`, with a scale bar and a grid-north arrow. Width `max_px` for a wide map, height
/// `max_px` for a tall one.
pub(crate) fn map_svg(
    extent: &MapExtent,
    rings_m: &[Vec<[f64; 2]>],
    image_data_uri: Option<&str>,
    max_px: f64,
) -> String {
    let (w_m, h_m) = (
        extent.max_x_m - extent.min_x_m,
        extent.max_y_m - extent.min_y_m,
    );
    if !(w_m.is_finite() && h_m.is_finite() && w_m > 0.0 && h_m > 0.0) {
        return "<p class=\"missing\">map extent is empty or not finite</p>".to_owned();
    }
    let s = max_px / w_m.max(h_m); // pixels per metre
    let (w, h) = (w_m * s, h_m * s);
    let px = |p: &[f64; 2]| ((p[0] - extent.min_x_m) * s, (extent.max_y_m - p[1]) * s);
    let mut out = String::new();
    let _ = write!(
        out,
        "<svg class=\"map\" viewBox=\"0 0 {w:.1} {h:.1}\" width=\"{w:.0}\" height=\"{h:.0}\" role=\"img\" aria-label=\"coastline map\">"
    );
    let _ = write!(
        out,
        "<rect x=\"0\" y=\"0\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"#dfe9f2\"/>"
    );
    if let Some(uri) = image_data_uri {
        let _ = write!(
            out,
            "<image class=\"ortho\" x=\"0\" y=\"0\" width=\"{w:.1}\" height=\"{h:.1}\" preserveAspectRatio=\"none\" href=\"{uri}\"/>"
        );
    }
    let mut d = String::new();
    for ring in rings_m.iter().filter(|r| r.len() >= 3) {
        let finite = ring.iter().filter(|p| p[0].is_finite() && p[1].is_finite());
        for (i, p) in finite.enumerate() {
            let (x, y) = px(p);
            let _ = write!(d, "{}{x:.2} {y:.2} ", if i == 0 { "M" } else { "L" });
        }
        d.push_str("Z ");
    }
    if !d.is_empty() {
        let _ = write!(
            out,
            "<path class=\"coast\" d=\"{}\" fill=\"rgba(255,90,0,0.18)\" fill-rule=\"evenodd\" stroke=\"#ff5a00\" stroke-width=\"2\" stroke-linejoin=\"round\"/>",
            d.trim_end()
        );
    }
    // Scale bar: a 1-2-5 length about a quarter of the map, in two halves.
    let bar_m = nice_floor(w_m / 4.0);
    let bar_px = bar_m * s;
    let (bx, by) = (16.0, h - 22.0);
    let _ = write!(
        out,
        "<g class=\"scalebar\"><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"30\" fill=\"white\" fill-opacity=\"0.8\"/>\
         <rect x=\"{bx:.1}\" y=\"{by:.1}\" width=\"{:.1}\" height=\"6\" fill=\"black\"/>\
         <rect x=\"{:.1}\" y=\"{by:.1}\" width=\"{:.1}\" height=\"6\" fill=\"white\" stroke=\"black\"/>\
         <text x=\"{bx:.1}\" y=\"{:.1}\" font-size=\"12\">0</text>\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"end\">{}</text></g>",
        bx - 8.0,
        by - 16.0,
        bar_px + 16.0 + 40.0,
        bar_px / 2.0,
        bx + bar_px / 2.0,
        bar_px / 2.0,
        by - 4.0,
        bx + bar_px + 40.0,
        by - 4.0,
        fmt_length(bar_m)
    );
    // Grid-north arrow, top right.
    let (ax, ay) = (w - 28.0, 14.0);
    let _ = write!(
        out,
        "<g class=\"north\"><circle cx=\"{ax:.1}\" cy=\"{:.1}\" r=\"16\" fill=\"white\" fill-opacity=\"0.8\"/>\
         <path d=\"M{ax:.1} {:.1} L{:.1} {:.1} L{ax:.1} {:.1} L{:.1} {:.1} Z\" fill=\"black\"/>\
         <text x=\"{ax:.1}\" y=\"{:.1}\" font-size=\"12\" font-weight=\"bold\" text-anchor=\"middle\">N</text></g>",
        ay + 18.0,
        ay + 4.0,
        ax + 7.0,
        ay + 28.0,
        ay + 22.0,
        ax - 7.0,
        ay + 28.0,
        ay + 44.0,
    );
    out.push_str("</svg>");
    out
}

/// Horizontal colour bar of the products' height ramp (viridis, [`crate::io::height_ramp`])
/// from `min_m` to `max_m`, metres, ticked at both ends and the middle (centimetres, as in
/// QGIS's legend), captioned `legend` (the ramp's legend text) and, below it, `datum`.
pub(crate) fn ramp_legend_svg(min_m: f64, max_m: f64, legend: &str, datum: &str) -> String {
    use crate::io::height_ramp::VIRIDIS;
    let (w, bar_w) = (360.0, 300.0);
    let mid = 0.5 * (min_m + max_m);
    let mut stops = String::new();
    for (i, [r, g, b]) in VIRIDIS.iter().enumerate() {
        let _ = write!(
            stops,
            "<stop offset=\"{}\" stop-color=\"#{r:02x}{g:02x}{b:02x}\"/>",
            i as f64 / (VIRIDIS.len() - 1) as f64
        );
    }
    let mut out = format!(
        "<svg class=\"legend\" viewBox=\"0 0 {w} 66\" width=\"{w}\" height=\"66\" role=\"img\" aria-label=\"height legend\">\
         <defs><linearGradient id=\"height-ramp\" x1=\"0\" x2=\"1\" y1=\"0\" y2=\"0\">{stops}</linearGradient></defs>\
         <rect x=\"10\" y=\"4\" width=\"{bar_w}\" height=\"16\" fill=\"url(#height-ramp)\" stroke=\"#333\"/>"
    );
    for (x, v, anchor) in [
        (10.0, min_m, "start"),
        (10.0 + bar_w / 2.0, mid, "middle"),
        (10.0 + bar_w, max_m, "end"),
    ] {
        let _ = write!(
            out,
            "<line x1=\"{x}\" x2=\"{x}\" y1=\"20\" y2=\"25\" stroke=\"#333\"/><text x=\"{x}\" y=\"37\" font-size=\"12\" text-anchor=\"{anchor}\">{} m</text>",
            fmt_num(v, 2)
        );
    }
    let _ = write!(
        out,
        "<text class=\"legend-text\" x=\"10\" y=\"51\" font-size=\"12\">{}</text>\
         <text x=\"10\" y=\"64\" font-size=\"11\" fill=\"#555\">{}</text></svg>",
        escape(legend),
        escape(datum)
    );
    out
}

/// Frame of a plot: axes, title and axis labels.
fn plot_open(class: &str, title: &str, x_label: &str, y_label: &str) -> String {
    let (w, h) = (PLOT_W + MARGIN_L + MARGIN_R, PLOT_H + MARGIN_T + MARGIN_B);
    format!(
        "<svg class=\"{class}\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" role=\"img\" aria-label=\"{t}\">\
         <text x=\"{MARGIN_L}\" y=\"18\" font-size=\"14\" font-weight=\"bold\">{t}</text>\
         <rect x=\"{MARGIN_L}\" y=\"{MARGIN_T}\" width=\"{PLOT_W}\" height=\"{PLOT_H}\" fill=\"#fafafa\" stroke=\"#888\"/>\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>\
         <text x=\"14\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1})\">{}</text>",
        MARGIN_L + PLOT_W / 2.0,
        h - 8.0,
        escape(x_label),
        MARGIN_T + PLOT_H / 2.0,
        MARGIN_T + PLOT_H / 2.0,
        escape(y_label),
        t = escape(title),
    )
}

/// Tick positions of a log axis between 10^lo and 10^hi: 1, 2, 5 per decade, thinned to ≤ 12.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut t = Vec::new();
    let mut k = lo.floor() as i32;
    while (k as f64) <= hi.ceil() && t.len() < 200 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if v.log10() >= lo - 1e-9 && v.log10() <= hi + 1e-9 {
                t.push(v);
            }
        }
        k += 1;
    }
    if t.len() > 12 {
        t.retain(|v| (v.log10().fract().abs() < 1e-9) || (v.log10().fract().abs() > 1.0 - 1e-9));
    }
    if t.len() < 3 {
        // A narrow range (within a decade): evenly spaced 1-2-5 steps instead.
        let (a, b) = (10f64.powf(lo), 10f64.powf(hi));
        let step = nice_floor((b - a) / 4.0);
        let mut v = (a / step).ceil() * step;
        t.clear();
        while v <= b && t.len() < 12 {
            t.push(v);
            v += step;
        }
    }
    t
}

/// Richardson plot: coastline length against ruler on log–log axes, one point per ruler, and
/// the line of slope 1 − D through the points' centroid (least squares with the slope fixed).
pub(crate) fn richardson_svg(table: &[(f64, f64)], fractal_dimension: Option<f64>) -> String {
    let pts: Vec<(f64, f64)> = table
        .iter()
        .filter(|(r, l)| r.is_finite() && l.is_finite() && *r > 0.0 && *l > 0.0)
        .map(|(r, l)| (r.log10(), l.log10()))
        .collect();
    let title = match fractal_dimension {
        Some(d) if d.is_finite() => format!("Richardson plot, D = {}", fmt_num(d, 3)),
        _ => "Richardson plot".to_owned(),
    };
    let mut out = plot_open(
        "richardson",
        &title,
        "ruler (m, log scale)",
        "coastline length (m, log scale)",
    );
    if pts.is_empty() {
        out.push_str("</svg>");
        return out;
    }
    let range = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        let pad = ((hi - lo) * 0.08).max(0.05);
        (lo - pad, hi + pad)
    };
    let (x0, x1) = range(&mut pts.iter().map(|p| p.0));
    let (y0, y1) = range(&mut pts.iter().map(|p| p.1));
    let sx = |x: f64| MARGIN_L + (x - x0) / (x1 - x0) * PLOT_W;
    let sy = |y: f64| MARGIN_T + PLOT_H - (y - y0) / (y1 - y0) * PLOT_H;
    for v in log_ticks(x0, x1) {
        let x = sx(v.log10());
        let _ = write!(
            out,
            "<line x1=\"{x:.1}\" x2=\"{x:.1}\" y1=\"{MARGIN_T}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
            MARGIN_T + PLOT_H,
            MARGIN_T + PLOT_H + 15.0,
            fmt_num(v, if v < 1.0 { 2 } else { 0 })
        );
    }
    for v in log_ticks(y0, y1) {
        let y = sy(v.log10());
        let _ = write!(
            out,
            "<line x1=\"{MARGIN_L}\" x2=\"{:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>",
            MARGIN_L + PLOT_W,
            MARGIN_L - 4.0,
            y + 4.0,
            fmt_num(v, 0)
        );
    }
    if let Some(d) = fractal_dimension.filter(|d| d.is_finite()) {
        let slope = 1.0 - d;
        let n = pts.len() as f64;
        let (mx, my) = pts
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
        let fit = |x: f64| my + slope * (x - mx);
        let (xa, xb) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let _ = write!(
            out,
            "<line class=\"fit\" x1=\"{:.2}\" y1=\"{:.2}\" x2=\"{:.2}\" y2=\"{:.2}\" stroke=\"#1f5fbf\" stroke-width=\"2\" stroke-dasharray=\"6 4\"/>",
            sx(xa),
            sy(fit(xa)),
            sx(xb),
            sy(fit(xb))
        );
        let _ = write!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" fill=\"#1f5fbf\" text-anchor=\"end\">fit: L ∝ r^(1 − D), D = {}</text>",
            MARGIN_L + PLOT_W - 8.0,
            MARGIN_T + 16.0,
            fmt_num(d, 3)
        );
    }
    for &(x, y) in &pts {
        let _ = write!(
            out,
            "<circle class=\"pt\" cx=\"{:.2}\" cy=\"{:.2}\" r=\"4.5\" fill=\"#d33\"><title>ruler {} m: {} m</title></circle>",
            sx(x),
            sy(y),
            fmt_num(10f64.powf(x), 2),
            fmt_num(10f64.powf(y), 1)
        );
    }
    out.push_str("</svg>");
    out
}

/// Bar chart of the alignment residual per frame (metres); frames in `dropped` are drawn red
/// and hatched, a dashed line marks the RMSE when given. Non-finite residuals get no bar.
pub(crate) fn residuals_svg(residuals_m: &[f64], dropped: &[usize], rmse_m: Option<f64>) -> String {
    let mut out = plot_open(
        "residuals",
        "Alignment residual per frame",
        "frame",
        "camera centre residual (m)",
    );
    let n = residuals_m.len();
    if n == 0 {
        out.push_str("</svg>");
        return out;
    }
    let max = residuals_m
        .iter()
        .copied()
        .chain(rmse_m)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let step = nice_floor(if max > 0.0 { max / 4.0 } else { 0.25 });
    let top = ((max / step).ceil().max(1.0)) * step;
    let sy = |v: f64| MARGIN_T + PLOT_H - (v.clamp(0.0, top) / top) * PLOT_H;
    let mut k = 0.0;
    while k <= top + 1e-9 * top && k / step < 50.0 {
        let y = sy(k);
        let _ = write!(
            out,
            "<line x1=\"{MARGIN_L}\" x2=\"{:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>",
            MARGIN_L + PLOT_W,
            MARGIN_L - 4.0,
            y + 4.0,
            fmt_num(k, if step < 1.0 { 2 } else { 0 })
        );
        k += step;
    }
    out.push_str(
        "<defs><pattern id=\"hatch\" width=\"6\" height=\"6\" patternUnits=\"userSpaceOnUse\" patternTransform=\"rotate(45)\">\
         <rect width=\"6\" height=\"6\" fill=\"#e24\"/><line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"6\" stroke=\"#fff\" stroke-width=\"2\"/></pattern></defs>",
    );
    let slot = PLOT_W / n as f64;
    let bar_w = (slot * 0.8).max(0.5);
    for (i, &v) in residuals_m.iter().enumerate() {
        let x = MARGIN_L + i as f64 * slot + (slot - bar_w) / 2.0;
        let is_dropped = dropped.contains(&i);
        if v.is_finite() {
            let y = sy(v);
            let (class, fill) = if is_dropped {
                ("bar dropped", "url(#hatch)")
            } else {
                ("bar", "#4a7bd0")
            };
            let _ = write!(
                out,
                "<rect class=\"{class}\" x=\"{x:.2}\" y=\"{y:.2}\" width=\"{bar_w:.2}\" height=\"{:.2}\" fill=\"{fill}\"><title>frame {i}: {} m{}</title></rect>",
                MARGIN_T + PLOT_H - y,
                fmt_num(v, 3),
                if is_dropped { " (dropped)" } else { "" }
            );
        }
        if is_dropped {
            let _ = write!(
                out,
                "<text class=\"dropmark\" x=\"{:.2}\" y=\"{:.1}\" font-size=\"11\" fill=\"#e24\" text-anchor=\"middle\">×</text>",
                x + bar_w / 2.0,
                MARGIN_T + PLOT_H + 12.0
            );
        }
    }
    // Frame numbers: about ten labels.
    let every = (n as f64 / 10.0).ceil().max(1.0) as usize;
    for i in (0..n).step_by(every) {
        let _ = write!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{i}</text>",
            MARGIN_L + (i as f64 + 0.5) * slot,
            MARGIN_T + PLOT_H + 26.0
        );
    }
    if let Some(r) = rmse_m.filter(|r| r.is_finite()) {
        let y = sy(r);
        let _ = write!(
            out,
            "<line class=\"rmse\" x1=\"{MARGIN_L}\" x2=\"{:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#222\" stroke-dasharray=\"5 3\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\" paint-order=\"stroke\" stroke=\"white\" stroke-width=\"3\">RMSE {} m</text>",
            MARGIN_L + PLOT_W,
            MARGIN_L + PLOT_W - 4.0,
            y - 4.0,
            fmt_num(r, 3)
        );
    }
    if !dropped.is_empty() {
        let _ = write!(
            out,
            "<rect x=\"{:.1}\" y=\"8\" width=\"12\" height=\"12\" fill=\"url(#hatch)\"/><text x=\"{:.1}\" y=\"18\" font-size=\"12\">dropped from the fit (×)</text>",
            MARGIN_L + PLOT_W - 190.0,
            MARGIN_L + PLOT_W - 172.0
        );
    }
    out.push_str("</svg>");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_floor_is_1_2_5() {
        assert_eq!(nice_floor(7.3), 5.0);
        assert_eq!(nice_floor(250.0), 200.0);
        assert_eq!(nice_floor(0.013), 0.01);
        assert_eq!(nice_floor(1.0), 1.0);
        assert_eq!(nice_floor(f64::NAN), 1.0);
    }

    #[test]
    fn log_ticks_cover_the_range() {
        assert_eq!(
            log_ticks(0.0, 2.0),
            vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        );
        // 2390..3120 m: no 1-2-5 decade tick inside, so linear steps of 100 m.
        let narrow = log_ticks(2390f64.log10(), 3120f64.log10());
        assert_eq!(narrow.first(), Some(&2400.0));
        assert_eq!(narrow.len(), 8);
        let wide = log_ticks(-1.0, 6.0);
        assert!(wide.len() <= 12 && wide.contains(&1000.0));
    }

    #[test]
    fn degenerate_inputs_give_empty_plots_not_panics() {
        assert!(richardson_svg(&[(0.0, 1.0), (f64::NAN, 2.0)], Some(1.2)).ends_with("</svg>"));
        assert!(residuals_svg(&[], &[3], None).ends_with("</svg>"));
        let all_zero = residuals_svg(&[0.0, 0.0], &[], Some(0.0));
        assert_eq!(all_zero.matches("class=\"bar\"").count(), 2);
        let e = MapExtent {
            min_x_m: 0.0,
            min_y_m: 0.0,
            max_x_m: 0.0,
            max_y_m: 1.0,
        };
        assert!(map_svg(&e, &[], None, 800.0).contains("empty"));
    }
}
