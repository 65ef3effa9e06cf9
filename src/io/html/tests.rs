use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An RGB PNG of `w × h` pixels from a pixel function.
fn png_rgb(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Vec<u8> {
    let mut data = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            data.extend_from_slice(&f(x, y));
        }
    }
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&data).unwrap();
    out
}

/// An island disc of radius 400 m with a 100 m lagoon, a 60 m islet, and images to match.
fn sample_report() -> HtmlReport {
    let circle = |cx: f64, cy: f64, r: f64, n: usize, ccw: bool| -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let t =
                    (i as f64 / n as f64) * std::f64::consts::TAU * if ccw { 1.0 } else { -1.0 };
                let wobble = 1.0 + 0.06 * (7.0 * t).sin();
                [cx + r * wobble * t.cos(), cy + r * wobble * t.sin()]
            })
            .collect()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut residuals_m: Vec<f64> = (0..48).map(|_| rng.gen_range(0.05..0.6)).collect();
    residuals_m[11] = 3.2;
    residuals_m[30] = 2.7;
    residuals_m[40] = f64::NAN;
    HtmlReport {
        island_name: "Motu <Ōne> & \"Two\"".into(),
        source_scene: "bora's scene".into(),
        atoll_version: "0.1.0".into(),
        area_m2: 512_345.6,
        area_interval_m2: Some([505_000.0, 519_800.0]),
        area_interval_level: Some(0.95),
        paper_area_m2: Some(498_765.0),
        coastline_length_m: Some(2_873.4),
        coastline_ruler_m: Some(5.0),
        geodesic_area_m2: Some(512_300.2),
        geodesic_perimeter_m: Some(2_901.7),
        alignment_rmse_m: Some(0.412),
        map: Some(HtmlMap {
            extent: MapExtent {
                min_x_m: -600.0,
                min_y_m: -500.0,
                max_x_m: 600.0,
                max_y_m: 500.0,
            },
            rings_m: vec![
                circle(0.0, 0.0, 400.0, 180, true),
                circle(80.0, 40.0, 100.0, 60, false),
                circle(480.0, -380.0, 60.0, 40, true),
            ],
            orthophoto_png: Some(png_rgb(240, 200, |x, y| {
                let (dx, dy) = (x as f64 - 120.0, y as f64 - 100.0);
                if (dx * dx + dy * dy).sqrt() < 80.0 {
                    [70 + (x % 30) as u8, 140, 60]
                } else {
                    [20, 60 + (y / 4) as u8, 140]
                }
            })),
            frame_label: "local ENU".into(),
        }),
        heightmap_png: Some(png_rgb(120, 100, |x, y| {
            let (dx, dy) = (x as f64 - 60.0, y as f64 - 50.0);
            let v = (255.0 - 3.0 * (dx * dx + dy * dy).sqrt()).max(0.0) as u8;
            [v, v, v]
        })),
        height_range_m: Some([0.0, 84.5]),
        height_legend: "height above mean sea level (m), 0.00-84.50".into(),
        height_datum: "the WGS 84 ellipsoid".into(),
        residuals_m,
        dropped_frames: vec![11, 30, 400],
        ruler_table: vec![
            (1.0, 3120.0),
            (2.0, 3040.0),
            (5.0, 2873.4),
            (10.0, 2760.0),
            (20.0, 2610.0),
            (50.0, 2390.0),
            (0.0, 9.0),
        ],
        fractal_dimension: Some(1.072),
        notes: Vec::new(),
    }
}

fn render(r: &HtmlReport) -> String {
    let mut out = Vec::new();
    write_report_html(&mut out, r, &HtmlConfig::default()).unwrap();
    String::from_utf8(out).unwrap()
}

/// Every `src="…"`, `href="…"` and `url(…)` value of the page.
fn references(page: &str) -> Vec<String> {
    let mut refs = Vec::new();
    for key in ["src=\"", "href=\"", "url("] {
        for part in page.split(key).skip(1) {
            let end = part.find(['"', ')']).unwrap_or(part.len());
            refs.push(part[..end].to_owned());
        }
    }
    refs
}

#[test]
fn page_is_self_contained() {
    let r = sample_report();
    let page = render(&r);
    if let Ok(path) = std::env::var("ATOLL_HTML_OUT") {
        std::fs::write(path, &page).unwrap();
    }
    let lower = page.to_ascii_lowercase();
    for bad in [
        "http://",
        "https://",
        "src=\"//",
        "href=\"//",
        "<link",
        "<script",
        "@import",
        "ftp://",
    ] {
        assert!(!lower.contains(bad), "external reference {bad}");
    }
    let refs = references(&page);
    // Two PNGs (orthophoto, height map); the rest are in-page fragments (gradient, hatch).
    assert_eq!(
        refs.iter().filter(|r| r.starts_with("data:")).count(),
        2,
        "{refs:?}"
    );
    for r in &refs {
        assert!(
            r.starts_with("data:image/png;base64,") || r.starts_with('#'),
            "{r}"
        );
    }
    // The embedded PNGs decode back to the bytes given.
    let ortho = r.map.as_ref().unwrap().orthophoto_png.clone().unwrap();
    let embedded: Vec<Vec<u8>> = refs
        .iter()
        .filter_map(|r| r.strip_prefix("data:image/png;base64,"))
        .map(|b| base64::engine::general_purpose::STANDARD.decode(b).unwrap())
        .collect();
    assert!(embedded.contains(&ortho));
    assert!(embedded.contains(r.heightmap_png.as_ref().unwrap()));
}

#[test]
fn figures_appear() {
    let page = render(&sample_report());
    for s in [
        "512\u{202f}346 m² (0.5123 km²)",
        "95 % interval 505\u{202f}000 – 519\u{202f}800 m²",
        "498\u{202f}765 m²",
        "2\u{202f}873 m at a 5.00 m ruler",
        "512\u{202f}300 m²",
        "2\u{202f}902 m",
        "0.412 m",
        "D = 1.072",
        "Dropped from the fit: frames 11, 30.",
        "84.50 m",
        "height above mean sea level (m), 0.00-84.50",
        "height-ramp",
        "Umeyama",
        "visibility-normalised",
        "density-normalised",
        "paper&#39;s rule",
    ] {
        assert!(page.contains(s), "missing {s:?}");
    }
    // Missing figures say so rather than vanish.
    let bare = render(&HtmlReport {
        island_name: "x".into(),
        area_m2: 10.0,
        ..Default::default()
    });
    assert!(
        bare.contains("not measured") && bare.contains("no map") && bare.contains("no height map")
    );
    assert!(bare.contains("10 m² (0.001 ha)"));
}

#[test]
fn text_is_escaped() {
    let mut r = sample_report();
    r.island_name = "<script>alert(\"x\")</script> & 'y'".into();
    r.notes = vec![("<b>".into(), "a < b && c > d".into())];
    r.map.as_mut().unwrap().frame_label = "\"><img src=x>".into();
    let page = render(&r);
    assert!(!page.contains("<script>") && !page.contains("<b>") && !page.contains("<img src=x>"));
    assert!(page.contains("&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &#39;y&#39;"));
    assert!(page.contains("<dt>&lt;b&gt;</dt><dd>a &lt; b &amp;&amp; c &gt; d</dd>"));
    // The title element carries the escaped name too.
    assert!(page.contains("<title>&lt;script&gt;"));
}

#[test]
fn plots_have_one_mark_per_datum() {
    let r = sample_report();
    let page = render(&r);
    let finite = r.residuals_m.iter().filter(|v| v.is_finite()).count();
    assert_eq!(page.matches("class=\"bar").count(), finite);
    assert_eq!(page.matches("class=\"bar dropped\"").count(), 2);
    assert_eq!(page.matches("class=\"dropmark\"").count(), 2); // frame 400 does not exist
    let valid_rulers = r
        .ruler_table
        .iter()
        .filter(|(a, b)| *a > 0.0 && *b > 0.0)
        .count();
    assert_eq!(page.matches("class=\"pt\"").count(), valid_rulers);
    assert_eq!(page.matches("class=\"fit\"").count(), 1);
    assert_eq!(page.matches("class=\"rmse\"").count(), 1);
    // One subpath per ring, and the ruler table lists every row.
    let path = page.split("class=\"coast\" d=\"").nth(1).unwrap();
    let d = &path[..path.find('"').unwrap()];
    assert_eq!(d.matches('M').count(), 3);
    assert_eq!(d.matches('Z').count(), 3);
    assert_eq!(page.matches("<tr><td>").count(), r.ruler_table.len());
    // Without D there is no fitted line.
    let no_d = render(&HtmlReport {
        fractal_dimension: None,
        ..r
    });
    assert_eq!(no_d.matches("class=\"fit\"").count(), 0);
}

#[test]
fn map_puts_north_up_and_scales_the_bar() {
    let r = sample_report();
    let page = render(&r);
    // 1200 m wide map at 900 px: 0.75 px/m; the first ring point (400, 0) m lands at
    // x = (400 + 600)·0.75, y = (500 − 0)·0.75 (y flipped: north up).
    let path = page.split("class=\"coast\" d=\"").nth(1).unwrap();
    let first = path.split(' ').take(2).collect::<Vec<_>>();
    assert_eq!(first, ["M750.00", "375.00"]);
    assert!(
        page.contains(">200 m</text>"),
        "scale bar of 200 m (1200 m / 4 → 200)"
    );
    assert!(page.contains(">N</text>"));
}

#[test]
fn not_a_png_is_left_out() {
    let mut r = sample_report();
    r.heightmap_png = Some(b"GIF89a".to_vec());
    r.map.as_mut().unwrap().orthophoto_png = Some(vec![]);
    let page = render(&r);
    assert!(!page.contains("data:image"));
    assert!(page.contains("no height map") && page.contains("background (no orthophoto)"));
}

#[test]
fn numbers_are_grouped() {
    assert_eq!(fmt_num(1234567.891, 2), "1\u{202f}234\u{202f}567.89");
    assert_eq!(fmt_num(-999.6, 0), "−1\u{202f}000");
    assert_eq!(fmt_num(-0.0004, 2), "0.00");
    assert_eq!(fmt_num(12.0, 0), "12");
    assert_eq!(fmt_num(f64::NAN, 2), "—");
    assert_eq!(escape("a<&>\"'"), "a&lt;&amp;&gt;&quot;&#39;");
}
