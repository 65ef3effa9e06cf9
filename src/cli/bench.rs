//! `atoll bench`: times the whole pipeline, stage by stage, on generated large scenes.
//! Argument glue over [`atoll::pipeline::bench`]; several sizes (`--points 1M,3M,10M`) show
//! how the cost grows.

use super::measure::MeasureOptions;
use super::ui::Ui;
use super::UsageError;
use anyhow::{Context, Result};
use atoll::pipeline::bench::{bench_scene, result_text, scaling_text, BenchConfig};
use std::path::PathBuf;

/// Arguments of `atoll bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Cloud sizes to time, comma-separated; `k` and `M` suffixes allowed (`1M,3M,10M`).
    #[arg(long, default_value = "10M", value_delimiter = ',', value_parser = parse_count)]
    pub points: Vec<u64>,
    /// Frames (masks) per scene.
    #[arg(long, default_value_t = BenchConfig::default().frames)]
    pub frames: usize,
    /// Frame size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1920x1080", value_parser = super::parse_size)]
    pub size: (u32, u32),
    /// Island outline (GeoJSON, WGS 84) the scenes are built around.
    #[arg(long, value_name = "FILE", default_value_os_t = BenchConfig::default().outline)]
    pub outline: PathBuf,
    /// Folder for the cached scenes and the outputs.
    #[arg(long, value_name = "DIR", default_value_os_t = BenchConfig::default().work)]
    pub work: PathBuf,
    /// Skip the roofline: the vote's projection-only floor, timed on the measured cloud.
    #[arg(long)]
    pub no_roofline: bool,
    /// Also write the results as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    pub options: MeasureOptions,
}

/// Parses `10000000`, `10M`, `2.5M` or `500k`.
fn parse_count(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, scale) = match t.chars().last() {
        Some('k' | 'K') => (&t[..t.len() - 1], 1e3),
        Some('m' | 'M') => (&t[..t.len() - 1], 1e6),
        _ => (t, 1.0),
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("{s:?} is not a point count such as 10M, 500k or 3000000"))?;
    let n = (v * scale).round();
    if !(1.0..=1e10).contains(&n) {
        return Err(format!("{s:?}: a point count must be between 1 and 10^10"));
    }
    Ok(n as u64)
}

/// Runs `atoll bench`.
pub fn run(args: BenchArgs, ui: &Ui) -> Result<()> {
    let config = args.options.to_run_config()?;
    if args.frames == 0 {
        return Err(UsageError("--frames must be at least 1".into()).into());
    }
    let cfg = BenchConfig {
        frames: args.frames,
        size: args.size,
        outline: args.outline,
        work: args.work,
        roofline: !args.no_roofline,
    };
    if !cfg.outline.is_file() {
        anyhow::bail!(
            "{}: no island outline there; give --outline FILE (a GeoJSON outline in WGS 84, \
             e.g. samples/liberty/outline.geojson from the atoll repository)",
            cfg.outline.display()
        );
    }
    let threads = rayon::current_num_threads();
    let mut results = Vec::new();
    for &n in &args.points {
        let result = bench_scene(&cfg, n, &config, &|line| ui.say(line))?;
        print!("{}", result_text(&result, threads));
        results.push(result);
    }
    if results.len() > 1 {
        print!("{}", scaling_text(&results));
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&serde_json::json!({
            "atoll_version": env!("CARGO_PKG_VERSION"),
            "threads": threads,
            "results": results,
        }))?;
        atoll::io::output::write_file_atomic(path, |w| w.write_all(text.as_bytes()))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_count;

    #[test]
    fn counts() {
        assert_eq!(parse_count("10M"), Ok(10_000_000));
        assert_eq!(parse_count("2.5m"), Ok(2_500_000));
        assert_eq!(parse_count("500k"), Ok(500_000));
        assert_eq!(parse_count("3000000"), Ok(3_000_000));
        assert!(parse_count("0").is_err() && parse_count("ten").is_err());
    }
}
