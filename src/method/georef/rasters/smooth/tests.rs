//! Tests of the height map's smoothing on synthetic islands with known ground and noise.

use super::*;
use crate::method::raster::GridSpec;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A round island of radius 30 cells on a 1 m grid: a tilted plane plus a dome (metres), NaN
/// outside; returns the true heights and the raw heights with Gaussian noise of `sigma_m`.
fn island(sigma_m: f64, seed: u64) -> (Raster<f32>, Raster<f32>) {
    let spec = GridSpec {
        origin_x_m: 580_000.0,
        origin_y_m: 4_504_000.0,
        cell_size_m: 1.0,
        cols: 70,
        rows: 70,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma_m).unwrap();
    let (mut truth, mut raw) = (Vec::new(), Vec::new());
    for i in 0..spec.len() {
        let (x, y) = ((i % 70) as f64 - 35.0, (i / 70) as f64 - 35.0);
        let r2 = x * x + y * y;
        if r2 > 900.0 {
            truth.push(f32::NAN);
            raw.push(f32::NAN);
            continue;
        }
        let z = 5.0 + 0.05 * x - 0.03 * y + 8.0 * (1.0 - r2 / 900.0);
        truth.push(z as f32);
        raw.push((z + noise.sample(&mut rng)) as f32);
    }
    (Raster { spec, data: truth }, Raster { spec, data: raw })
}

/// The same values, NaN included, bit for bit.
fn same_bits(a: &Raster<f32>, b: &Raster<f32>) -> bool {
    a.spec == b.spec
        && a.data
            .iter()
            .zip(&b.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

fn rms_error(a: &Raster<f32>, truth: &Raster<f32>) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for (x, t) in a.data.iter().zip(&truth.data) {
        if t.is_finite() {
            s += (f64::from(*x) - f64::from(*t)).powi(2);
            n += 1;
        }
    }
    (s / f64::from(n)).sqrt()
}

#[test]
fn noise_estimate_matches_the_noise_put_in() {
    let (_, raw) = island(1.0, 1);
    let sigma = height_noise_m(&raw, None).unwrap();
    // The terrain's own slope adds a little to the differences.
    assert!((sigma - 1.0).abs() < 0.08, "{sigma}");
}

#[test]
fn smoothing_removes_most_of_the_noise_without_bias() {
    let (truth, raw) = island(1.0, 2);
    let s = smooth_heights(&raw, None, &HeightSmoothConfig::default()).unwrap();
    let (before, after) = (
        neighbour_differences(&raw).unwrap(),
        neighbour_differences(&s.height_m).unwrap(),
    );
    assert!(before.median_m > 0.9, "{before:?}");
    assert!(
        after.median_m < before.median_m / 4.0,
        "{before:?} → {after:?}"
    );
    assert!(after.p90_m < before.p90_m / 4.0, "{before:?} → {after:?}");
    // Closer to the truth than the raw cells, and not shifted.
    let (e_raw, e_smooth) = (rms_error(&raw, &truth), rms_error(&s.height_m, &truth));
    assert!(e_smooth < e_raw / 2.0, "{e_raw} → {e_smooth}");
    assert!(
        s.summary.mean_change_m.abs() < 0.05,
        "{}",
        s.summary.mean_change_m
    );
    assert_eq!(
        s.summary.cells,
        truth.data.iter().filter(|v| v.is_finite()).count()
    );
}

#[test]
fn cells_outside_the_island_stay_nodata_and_inside_stay_finite() {
    let (_, raw) = island(0.5, 3);
    let s = smooth_heights(&raw, None, &HeightSmoothConfig::default()).unwrap();
    for (a, b) in raw.data.iter().zip(&s.height_m.data) {
        assert_eq!(a.is_finite(), b.is_finite());
    }
}

#[test]
fn no_cell_moves_more_than_the_cap_and_a_wall_survives() {
    // Two flat terraces 6 m apart with 0.3 m noise: the wall's cells keep their own side.
    let spec = GridSpec {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        cell_size_m: 1.0,
        cols: 30,
        rows: 30,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let noise = Normal::new(0.0, 0.3).unwrap();
    let data = (0..900)
        .map(|i| (if i % 30 < 15 { 2.0 } else { 8.0 }) + noise.sample(&mut rng) as f32)
        .collect();
    let raw = Raster { spec, data };
    let cfg = HeightSmoothConfig::default();
    let s = smooth_heights(&raw, None, &cfg).unwrap();
    let cap = cfg.max_change_sigma * s.summary.noise_m;
    for (i, (a, b)) in raw.data.iter().zip(&s.height_m.data).enumerate() {
        assert!(
            f64::from((b - a).abs()) <= cap + 1e-4,
            "cell {i}: {a} → {b}"
        );
        let side = if i % 30 < 15 { 2.0 } else { 8.0 };
        assert!(
            (b - side).abs() < 1.0,
            "cell {i}: {b} on the {side} m terrace"
        );
    }
}

#[test]
fn a_pier_one_cell_wide_is_smoothed_along_its_length() {
    // A row of cells (the rest sea) rising 0.1 m a cell with ±0.5 m alternating noise.
    let spec = GridSpec {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        cell_size_m: 1.0,
        cols: 40,
        rows: 5,
    };
    let data = (0..200)
        .map(|i| {
            let (c, r) = (i % 40, i / 40);
            if r == 2 {
                0.1 * c as f32 + if c % 2 == 0 { 0.5 } else { -0.5 }
            } else {
                f32::NAN
            }
        })
        .collect();
    let raw = Raster { spec, data };
    let s = smooth_heights(&raw, None, &HeightSmoothConfig::default()).unwrap();
    let row: Vec<f32> = (0..40).map(|c| s.height_m.data[80 + c]).collect();
    assert!(row.iter().all(|v| v.is_finite()));
    let d = neighbour_differences(&s.height_m).unwrap();
    assert!(d.median_m < 0.3, "{d:?}");
}

#[test]
fn measured_cells_alone_estimate_the_noise() {
    let (_, raw) = island(1.0, 5);
    // Flag only the black squares of a chequerboard: no pair left, no estimate, nothing changes.
    let measured: Vec<bool> = (0..raw.data.len())
        .map(|i| (i % 70 + i / 70) % 2 == 0)
        .collect();
    assert_eq!(height_noise_m(&raw, Some(&measured)), None);
    let s = smooth_heights(&raw, Some(&measured), &HeightSmoothConfig::default()).unwrap();
    assert_eq!(s.summary.noise_m, 0.0);
    assert!(same_bits(&s.height_m, &raw));
    assert_eq!(
        smooth_heights(&raw, Some(&[true]), &HeightSmoothConfig::default()),
        Err(SmoothError::MaskLength {
            found: 1,
            expected: raw.data.len()
        })
    );
}

#[test]
fn a_noiseless_surface_is_left_alone_and_bad_settings_are_refused() {
    let spec = GridSpec {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        cell_size_m: 1.0,
        cols: 8,
        rows: 8,
    };
    let flat = Raster::filled(spec, 3.0f32);
    let s = smooth_heights(&flat, None, &HeightSmoothConfig::default()).unwrap();
    assert!(same_bits(&s.height_m, &flat));
    for bad in [
        HeightSmoothConfig {
            radius_cells: 0,
            ..HeightSmoothConfig::default()
        },
        HeightSmoothConfig {
            tukey_c: f64::NAN,
            ..HeightSmoothConfig::default()
        },
        HeightSmoothConfig {
            max_change_sigma: 0.0,
            ..HeightSmoothConfig::default()
        },
    ] {
        assert!(smooth_heights(&flat, None, &bad).is_err(), "{bad:?}");
    }
}
