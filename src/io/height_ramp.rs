//! The one height ramp of the products: the range it spans
//! ([`display_range`](crate::method::raster::display_range)), its colours
//! (viridis, [`VIRIDIS`], [`viridis`]) and its legend text ([`legend_text`]).
//!
//! `heightmap.qml` and `atoll.qgs`, the colours of `heightmap.png`, the colour bar of
//! `report.html`, `report.json`'s `products.height_display_range_m` and `stac.json`'s
//! `atoll:height_display_range_m` all take the range from `display_range`, computed once per
//! run, so a height has the same colour in every product and the legends state the same
//! numbers.
//!
//! ```
//! use atoll::io::height_ramp::{legend_text, viridis};
//! use atoll::method::raster::display_range;
//! let heights: Vec<f32> = (0..=100).map(|i| i as f32 / 10.0).collect(); // 0.0 ..= 10.0 m
//! let [lo, hi] = display_range(&heights).unwrap();
//! assert_eq!([lo, hi], [f64::from(0.2f32), f64::from(9.8f32)]);
//! assert_eq!(viridis(0.0), [68, 1, 84]);
//! assert_eq!(legend_text([lo, hi], 0.0), "height above mean sea level (m), 0.20-9.80");
//! ```

/// Viridis (matplotlib's, at 0, 1/16, …, 1), RGB: dark violet for the lowest heights, yellow
/// for the highest; perceptually uniform and readable in grey and by most colour-blind readers.
pub const VIRIDIS: [[u8; 3]; 17] = [
    [68, 1, 84],
    [72, 24, 106],
    [71, 45, 123],
    [66, 64, 134],
    [59, 82, 139],
    [51, 99, 141],
    [44, 114, 142],
    [38, 130, 142],
    [33, 145, 140],
    [31, 160, 136],
    [40, 174, 128],
    [63, 188, 115],
    [94, 201, 98],
    [132, 212, 75],
    [173, 220, 48],
    [216, 226, 25],
    [253, 231, 37],
];

/// The ramp's colour at `t` (0 at the range's low end, 1 at its high end; clamped), linear
/// between the [`VIRIDIS`] stops.
///
/// ```
/// use atoll::io::height_ramp::viridis;
/// assert_eq!(viridis(1.0), [253, 231, 37]);
/// assert_eq!(viridis(-3.0), viridis(0.0));
/// assert_eq!(viridis(0.5), [33, 145, 140]);
/// ```
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|k| {
        (f64::from(a[k]) + f * (f64::from(b[k]) - f64::from(a[k]))).round() as u8
    })
}

/// What the heights are measured from, in the legends' words: mean sea level at the GES datum
/// (`above_msl_m` 0), else the water level `above_msl_m` metres above it.
fn datum_words(above_msl_m: f64) -> String {
    if above_msl_m == 0.0 {
        "height above mean sea level (m)".to_string()
    } else {
        format!("height above the water level, {above_msl_m:+.2} m above mean sea level (m)")
    }
}

/// The legend of the ramp over `range_m`, the same in QGIS and `report.html`:
/// `height above mean sea level (m), <lo>-<hi>` (centimetres), or the water level's words when
/// the heights are measured from it (`above_msl_m` ≠ 0).
///
/// ```
/// use atoll::io::height_ramp::legend_text;
/// assert_eq!(legend_text([1.054, 13.24], 0.0), "height above mean sea level (m), 1.05-13.24");
/// assert!(legend_text([0.0, 5.0], 0.4).starts_with("height above the water level, +0.40 m"));
/// ```
pub fn legend_text(range_m: [f64; 2], above_msl_m: f64) -> String {
    format!(
        "{}, {:.2}-{:.2}",
        datum_words(above_msl_m),
        range_m[0],
        range_m[1]
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::raster::display_range;

    #[test]
    fn display_range_edges() {
        assert_eq!(display_range(&[]), None);
        assert_eq!(display_range(&[f32::NAN]), None);
        assert_eq!(display_range(&[3.0]), Some([3.0, 4.0]));
        // 1000 values 0..999: ranks 20 and 979.
        let v: Vec<f32> = (0..1000).rev().map(|i| i as f32).collect();
        assert_eq!(display_range(&v), Some([20.0, 979.0]));
    }

    #[test]
    fn viridis_passes_through_its_stops_and_rises_in_green() {
        for (i, c) in VIRIDIS.iter().enumerate() {
            assert_eq!(viridis(i as f64 / 16.0), *c);
        }
        let greens: Vec<u8> = (0..=100)
            .map(|i| viridis(f64::from(i) / 100.0)[1])
            .collect();
        assert!(greens.windows(2).all(|w| w[1] >= w[0]), "{greens:?}");
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
    }
}
