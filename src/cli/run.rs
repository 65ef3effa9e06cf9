//! `atoll run SCENE --out DIR`: the main job on a scene folder laid out as `footage/` (the
//! tracking JSON and optionally frames), `reconstruction/` and `masks/`.

use super::measure::{measure_to, MeasureOptions, MeasurePaths};
use super::ui::Ui;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// Arguments of `atoll run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scene folder with footage/, reconstruction/ and masks/.
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,
    /// Output folder (created when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub options: MeasureOptions,
}

/// Runs `atoll run`.
pub fn run(args: RunArgs, ui: &Ui) -> Result<()> {
    let config = args.options.to_config()?;
    let export_config = args.options.to_export_config()?;
    if !args.scene.is_dir() {
        bail!(
            "{}: not a scene folder (expected footage/, reconstruction/ and masks/ inside)",
            args.scene.display()
        );
    }
    let tracking = find_tracking(&args.scene.join("footage"))?;
    let name = args
        .scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned());
    let paths = MeasurePaths {
        tracking: &tracking,
        reconstruction: &args.scene.join("reconstruction"),
        masks: &args.scene.join("masks"),
        out: &args.out,
        name,
    };
    measure_to(&paths, &config, export_config.as_ref(), ui)
        .with_context(|| format!("running scene {}", args.scene.display()))
}

/// The tracking JSON of a footage folder: `tracking.json`, or the only `.json` file there.
pub(crate) fn find_tracking(footage: &Path) -> Result<PathBuf> {
    let preferred = footage.join("tracking.json");
    if preferred.is_file() {
        return Ok(preferred);
    }
    let entries = std::fs::read_dir(footage)
        .with_context(|| format!("{}: cannot list the footage folder", footage.display()))?;
    let mut jsons: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("json"))
        })
        .collect();
    jsons.sort();
    match jsons.len() {
        1 => Ok(jsons.remove(0)),
        0 => bail!(
            "{}: no GES tracking JSON found (export it with \"3D Camera Tracking (JSON)\")",
            footage.display()
        ),
        n => bail!(
            "{}: {n} JSON files and no tracking.json; name the export tracking.json",
            footage.display()
        ),
    }
}
