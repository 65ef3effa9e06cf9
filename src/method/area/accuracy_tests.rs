//! Accuracy, thinning stability and interval coverage of the estimators on islands of known area.

use super::testkit::{disc, disc_with_pier, l_with_hole, sample, thin, Density, Island};
use super::*;
use std::time::Instant;

fn quick() -> AreaConfig {
    AreaConfig {
        bootstrap_replicates: 0,
        ..Default::default()
    }
}

fn rel_err(estimate: f64, truth: f64) -> f64 {
    estimate / truth - 1.0
}

/// Dense samples (peak 10 points/m², so 2.5–10 points/m² under the gradients): the robust area
/// is within 0.5 % of the truth on every shape and density field; the paper's rule is low by
/// more than 20 % (about 37 %: a cell of 2 · d_avg expects about one point, and `e^-1` of land
/// cells stay empty).
#[test]
fn dense_samples_are_accurate_and_the_paper_rule_is_low() {
    let islands = [disc(20_000.0), l_with_hole(), disc_with_pier()];
    for (k, island) in islands.iter().enumerate() {
        for (j, density) in [Density::Uniform, Density::EastRamp, Density::Radial]
            .into_iter()
            .enumerate()
        {
            let pts = sample(island, density, 10.0, (10 * k + j) as u64);
            let robust = robust_area(&pts, &quick()).unwrap();
            let err = rel_err(robust.area_m2, island.area_m2);
            assert!(
                err.abs() < 0.005,
                "{} {density:?}: robust off by {:.3} %",
                island.name,
                100.0 * err
            );
            let paper = paper_area(&pts, &PaperAreaConfig::default()).unwrap();
            let low = -rel_err(paper.area_m2, island.area_m2);
            assert!(
                low > 0.2 && low < 0.5,
                "{} {density:?}: paper low by {:.1} %",
                island.name,
                100.0 * low
            );
        }
    }
}

/// The same 60,000 m² island at 20 points/m² (1.2 million points) thinned at random to 10 % and
/// 1 % (12,000 points): the three robust areas agree within 1 % (observed: within 0.3 %), each
/// within 1 % of the truth.
#[test]
fn thinning_keeps_the_area() {
    let island = disc(60_000.0);
    let full = sample(&island, Density::Uniform, 20.0, 42);
    let areas: Vec<f64> = [1.0, 0.1, 0.01]
        .iter()
        .map(|&f| robust_area(&thin(&full, f, 7), &quick()).unwrap().area_m2)
        .collect();
    for a in &areas {
        assert!(rel_err(*a, island.area_m2).abs() < 0.01, "{areas:?}");
        for b in &areas {
            assert!(rel_err(*a, *b).abs() < 0.01, "{areas:?}");
        }
    }
}

/// A 4 × density ramp across an L-shaped island with a lagoon, thinned to 10 %: still within
/// 0.5 %, and the interval holds the truth.
#[test]
fn thinning_under_a_density_gradient_keeps_the_area() {
    let island = l_with_hole();
    let full = sample(&island, Density::EastRamp, 20.0, 5);
    let config = AreaConfig {
        bootstrap_replicates: 100,
        ..Default::default()
    };
    let dense = robust_area(&full, &quick()).unwrap();
    let thinned = robust_area(&thin(&full, 0.1, 3), &config).unwrap();
    assert!(
        rel_err(dense.area_m2, island.area_m2).abs() < 0.002,
        "{}",
        dense.area_m2
    );
    assert!(
        rel_err(thinned.area_m2, island.area_m2).abs() < 0.005,
        "{}",
        thinned.area_m2
    );
    let [lo, hi] = thinned.interval_m2;
    assert!(
        lo < island.area_m2 && island.area_m2 < hi,
        "{lo}..{hi} vs {}",
        island.area_m2
    );
}

/// The 95 % Poisson-bootstrap interval holds the true area in at least 16 of 20 independent
/// samples (about 9,000 points each, under a density ramp).
#[test]
fn intervals_cover_the_truth_in_most_seeds() {
    let island = disc_with_pier();
    let config = AreaConfig {
        bootstrap_replicates: 100,
        ..Default::default()
    };
    let mut hits = 0;
    let mut widths = Vec::new();
    for seed in 0..20 {
        let pts = sample(&island, Density::EastRamp, 0.3, 1000 + seed);
        let r = robust_area(&pts, &AreaConfig { seed, ..config }).unwrap();
        let [lo, hi] = r.interval_m2;
        assert!(lo <= r.area_m2 && r.area_m2 <= hi);
        widths.push((hi - lo) / island.area_m2);
        if lo <= island.area_m2 && island.area_m2 <= hi {
            hits += 1;
        }
    }
    assert!(
        hits >= 16,
        "{hits} of 20 intervals hold the truth; widths {widths:?}"
    );
    // Not vacuous: the intervals are a few per cent wide, not tens.
    assert!(widths.iter().all(|w| *w > 0.001 && *w < 0.1), "{widths:?}");
}

/// The coverage raster sees the pier and the lagoon, and its land cells add up to the area.
#[test]
fn the_coverage_raster_follows_the_shape() {
    let island = l_with_hole();
    let pts = sample(&island, Density::Radial, 5.0, 77);
    let r = robust_area(&pts, &quick()).unwrap();
    let g = &r.grid;
    assert_eq!(g.area_m2(), r.area_m2);
    assert_eq!(g.counts.len(), g.cols * g.rows);
    assert_eq!(g.expected.len(), g.cols * g.rows);
    assert!(g.expected.iter().all(|e| *e > 0.0));
    let occupied = g.occupied();
    let land_m2 = occupied.iter().filter(|o| **o).count() as f64 * g.cell_size_m.powi(2);
    assert!(rel_err(land_m2, island.area_m2).abs() < 0.03, "{land_m2}");
    let at = |x: f64, y: f64| {
        g.cell_of(x, y)
            .and_then(|(c, r)| g.index(c, r))
            .map(|i| occupied[i])
    };
    assert_eq!(at(60.0, 60.0), Some(false), "lagoon");
    assert_eq!(at(200.0, 200.0), Some(false), "notch");
    assert_eq!(at(200.0, 60.0), Some(true), "land");
    assert_eq!(at(1e4, 0.0), None, "outside the grid");
    // Cells agree with their counts: land cells hold points.
    for (o, n) in occupied.iter().zip(&g.counts) {
        assert!(!*o || *n > 0);
    }
    let interior = g.interior();
    assert_eq!(interior.iter().filter(|b| **b).count(), r.interior_cells);
    assert!(
        r.points_per_cell > 15.0 && r.points_per_cell < 25.0,
        "{}",
        r.points_per_cell
    );
}

/// Prints a table of errors (run by hand: `cargo test --release --lib area::accuracy -- --ignored
/// --nocapture survey`).
#[test]
#[ignore]
fn survey() {
    let islands: Vec<Island> = vec![disc(60_000.0), l_with_hole(), disc_with_pier()];
    for island in &islands {
        for density in [Density::Uniform, Density::EastRamp, Density::Radial] {
            for seed in 0..2 {
                let full = sample(island, density, 20.0, seed);
                let mut line = format!(
                    "{:15} {:9?} seed {seed} n {:8}:",
                    island.name,
                    density,
                    full.len()
                );
                for fraction in [1.0, 0.1, 0.01] {
                    let pts = thin(&full, fraction, 100 + seed);
                    let mean = robust_area(
                        &pts,
                        &AreaConfig {
                            linear_trend: false,
                            ..quick()
                        },
                    );
                    let r = robust_area(&pts, &quick()).unwrap();
                    line += &format!(
                        "  {fraction:4}: {:+.3}% / {:+.3}%",
                        100.0 * rel_err(mean.unwrap().area_m2, island.area_m2),
                        100.0 * rel_err(r.area_m2, island.area_m2),
                    );
                }
                let p = paper_area(&full, &PaperAreaConfig::default()).unwrap();
                line += &format!(
                    "  paper {:+.1}%",
                    100.0 * rel_err(p.area_m2, island.area_m2)
                );
                println!("{line}");
            }
        }
    }
}

/// Timing on 1, 3 and 10 million points (run by hand with `--ignored --nocapture timing`).
#[test]
#[ignore]
fn timing() {
    for (n, area) in [(1e6, 60_000.0), (3e6, 300_000.0), (1e7, 2_000_000.0)] {
        let island = disc(area);
        let pts = sample(&island, Density::Radial, 1.5 * n / area, 1);
        let t = Instant::now();
        let d = mean_nn_spacing_m(&pts).unwrap();
        let t_nn = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let p = paper_area(&pts, &PaperAreaConfig::default()).unwrap();
        let t_paper = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r0 = robust_area(&pts, &quick()).unwrap();
        let t_robust0 = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r = robust_area(&pts, &AreaConfig::default()).unwrap();
        let t_robust = t.elapsed().as_secs_f64();
        println!(
            "{} points: spacing {d:.3} m in {t_nn:.2} s; paper {:+.1}% in {t_paper:.2} s; robust \
             {:+.3}% in {t_robust0:.2} s without / {t_robust:.2} s with 200 replicates \
             ({} x {} cells), interval {:.3}%..{:.3}%",
            pts.len(),
            100.0 * rel_err(p.area_m2, area),
            100.0 * rel_err(r0.area_m2, area),
            r.grid.cols,
            r.grid.rows,
            100.0 * rel_err(r.interval_m2[0], area),
            100.0 * rel_err(r.interval_m2[1], area),
        );
    }
}

/// Compares estimator settings (run by hand with `--ignored --nocapture tuning`).
#[test]
#[ignore]
fn tuning() {
    let islands: Vec<Island> = vec![disc(60_000.0), l_with_hole(), disc_with_pier()];
    let mut samples = Vec::new();
    for island in &islands {
        for density in [Density::Uniform, Density::EastRamp, Density::Radial] {
            for seed in 0..3 {
                let full = sample(island, density, 20.0, seed);
                for fraction in [1.0, 0.1, 0.01] {
                    samples.push((
                        island.area_m2,
                        density,
                        fraction,
                        thin(&full, fraction, 100 + seed),
                    ));
                }
            }
        }
    }
    for target in [20.0] {
        for window_cells in [2] {
            for linear_trend in [true] {
                let config = AreaConfig {
                    target_points_per_cell: target,
                    window_cells,
                    linear_trend,
                    ..quick()
                };
                let mut line =
                    format!("target {target:2} window {window_cells} trend {linear_trend:5}:");
                for fraction in [1.0, 0.1, 0.01] {
                    for density in [Density::Uniform, Density::EastRamp, Density::Radial] {
                        let errs: Vec<f64> = samples
                            .iter()
                            .filter(|s| s.2 == fraction && s.1 == density)
                            .map(|s| {
                                100.0 * rel_err(robust_area(&s.3, &config).unwrap().area_m2, s.0)
                            })
                            .collect();
                        let bias = errs.iter().sum::<f64>() / errs.len() as f64;
                        let rms =
                            (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
                        line += &format!(" {:+.2}/{:.2}", bias, rms);
                    }
                    line += " |";
                }
                println!("{line}");
            }
        }
    }
}

/// Errors and intervals per seed (run by hand with `--ignored --nocapture coverage_table`).
#[test]
#[ignore]
fn coverage_table() {
    for (island, density, peak) in [
        (disc_with_pier(), Density::EastRamp, 0.3),
        (disc_with_pier(), Density::EastRamp, 1.0),
        (l_with_hole(), Density::EastRamp, 0.5),
        (l_with_hole(), Density::Radial, 0.5),
        (disc(20_000.0), Density::Radial, 1.0),
    ] {
        let config = AreaConfig {
            bootstrap_replicates: 100,
            ..Default::default()
        };
        let mut errs = Vec::new();
        let mut hits = 0;
        for seed in 0..20 {
            let pts = sample(&island, density, peak, 1000 + seed);
            let r = robust_area(&pts, &AreaConfig { seed, ..config }).unwrap();
            let [lo, hi] = r.interval_m2;
            errs.push(100.0 * rel_err(r.area_m2, island.area_m2));
            hits += usize::from(lo <= island.area_m2 && island.area_m2 <= hi);
            if seed < 3 {
                println!(
                    "  n {} err {:+.2}% interval {:+.2}..{:+.2}%",
                    pts.len(),
                    errs[errs.len() - 1],
                    100.0 * rel_err(lo, island.area_m2),
                    100.0 * rel_err(hi, island.area_m2)
                );
            }
        }
        let mean = errs.iter().sum::<f64>() / 20.0;
        let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / 19.0).sqrt();
        println!(
            "{} {density:?} {peak}: mean err {mean:+.2}% sd {sd:.2}% hits {hits}/20",
            island.name
        );
    }
}
