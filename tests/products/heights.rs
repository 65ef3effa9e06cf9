//! The height map and the orthophoto of the shipped sample, read back (issue 29): heightmap.tif
//! is smoothed within its noise (heightmap_raw.tif keeps the raw cells), and the orthophoto
//! takes no sea colours from the shore.

use crate::common::{read_json, repo_root, Harness};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The shipped sample's products, made once.
fn sample_run() -> &'static PathBuf {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    CELL.get_or_init(|| {
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("products-heights");
        let _ = std::fs::remove_dir_all(&out);
        Harness::new().run_scene(&repo_root().join("samples/liberty"), &out, &[]);
        out
    })
}

/// The first image of a GeoTIFF: width, height, samples row-major (north row first).
fn read_tiff(path: &Path) -> (usize, usize, tiff::decoder::DecodingResult) {
    let bytes = std::fs::read(path).unwrap();
    let mut d = tiff::decoder::Decoder::new(std::io::Cursor::new(bytes)).unwrap();
    let (w, h) = d.dimensions().unwrap();
    (w as usize, h as usize, d.read_image().unwrap())
}

fn heights(path: &Path) -> (usize, Vec<f32>) {
    let (w, _, data) = read_tiff(path);
    let tiff::decoder::DecodingResult::F32(v) = data else {
        panic!("{}: Float32 heights", path.display())
    };
    (w, v)
}

/// Median and 90th percentile of the absolute differences of finite 4-neighbours, metres.
fn neighbour_differences(w: usize, v: &[f32]) -> [f64; 2] {
    let mut d = Vec::new();
    for i in 0..v.len() {
        for j in [i + 1, i + w] {
            let same_row = j != i + 1 || (i + 1) % w != 0;
            if j < v.len() && same_row && v[i].is_finite() && v[j].is_finite() {
                d.push(f64::from((v[i] - v[j]).abs()));
            }
        }
    }
    d.sort_by(f64::total_cmp);
    let q = |p: f64| d[((d.len() - 1) as f64 * p).round() as usize];
    [q(0.5), q(0.9)]
}

/// Before smoothing neighbouring cells of the sample differed by a median 0.99 m (90th
/// percentile 2.71 m): slope and hillshade showed the noise. The smoothed map keeps the island's
/// cells (and only them), is not shifted, and stays within its stated cap of the raw cells.
#[test]
fn the_sample_height_map_is_smoothed_within_its_noise_without_bias() {
    let out = sample_run();
    let (w, smooth) = heights(&out.join("heightmap.tif"));
    let (w_raw, raw) = heights(&out.join("heightmap_raw.tif"));
    assert_eq!((w, smooth.len()), (w_raw, raw.len()));
    let [raw_median, raw_p90] = neighbour_differences(w, &raw);
    let [median, p90] = neighbour_differences(w, &smooth);
    eprintln!("neighbour differences: raw {raw_median:.3} / {raw_p90:.3} m, smoothed {median:.3} / {p90:.3} m");
    assert!(raw_median > 0.8, "the raw cells are noisy: {raw_median}");
    assert!(
        median < raw_median / 4.0 && p90 < raw_p90 / 4.0,
        "{median} {p90}"
    );
    let report = read_json(&out.join("report.json"));
    let s = &report["products"]["height_smoothing"];
    let cap = s["max_change_m"].as_f64().unwrap();
    let (mut n, mut sum) = (0usize, 0.0f64);
    for (a, b) in raw.iter().zip(&smooth) {
        assert_eq!(a.is_finite(), b.is_finite(), "the same island cells");
        if a.is_finite() {
            let d = f64::from(b - a);
            assert!(d.abs() <= cap + 1e-3, "{a} → {b}, cap {cap}");
            sum += d;
            n += 1;
        }
    }
    let bias = sum / n as f64;
    assert!(bias.abs() < 0.05, "mean smoothed − raw {bias} m");
    assert!((s["mean_change_m"].as_f64().unwrap() - bias).abs() < 1e-3);
    assert!((s["smoothed"]["median_m"].as_f64().unwrap() - median).abs() < 0.01);
}

/// Before, 121 of the 44,150 island cells of the sample's orthophoto were sea-blue speckles
/// along the shore (sea points thrown over the island by depth noise, voted island by some of
/// the frames); only points voted island by 90 % of the frames seeing them now give colours.
#[test]
fn the_sample_orthophoto_has_few_sea_coloured_cells_inside_the_coastline() {
    let out = sample_run();
    let (_, _, data) = read_tiff(&out.join("orthophoto.tif"));
    let tiff::decoder::DecodingResult::U8(rgba) = data else {
        panic!("uint8 RGBA")
    };
    let (mut inside, mut blue) = (0usize, 0usize);
    for px in rgba.chunks_exact(4) {
        if px[3] == 0 {
            continue;
        }
        inside += 1;
        let [r, g, b] = [px[0], px[1], px[2]].map(i32::from);
        blue += usize::from(b > r + 10 && b > g);
    }
    eprintln!("{blue} of {inside} island cells blue-dominant");
    assert!(inside > 40_000, "{inside}");
    assert!(blue * 1000 < inside * 2, "{blue} of {inside} blue-dominant");
    let report = read_json(&out.join("report.json"));
    assert!(
        report["products"]["cells_color_from_neighbours"]
            .as_u64()
            .unwrap()
            > 0
    );
}
