//! `atoll inspect PATH`: what a project, tracking export, Pi-Long folder or scene folder holds,
//! and whether a scene's parts agree, before a long run. Argument glue over
//! [`atoll::pipeline::inspect`].

use anyhow::{Context, Result};
use atoll::method::consistency::ConsistencyConfig;
use atoll::pipeline::inspect::{inspect_path, inspection_text};
use std::path::PathBuf;

/// Arguments of `atoll inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// A Google Earth Studio project (.esp), tracking export (.json), Pi-Long folder or scene
    /// folder (footage/tracking.json, reconstruction/, masks/).
    #[arg(value_name = "PATH")]
    pub path: PathBuf,
    /// Print machine-readable JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `atoll inspect`: exit status 1 when a scene's parts disagree.
pub fn run(args: InspectArgs) -> Result<()> {
    let found = inspect_path(&args.path, &ConsistencyConfig::default())
        .with_context(|| format!("inspecting {}", args.path.display()))?;
    let text = if args.json {
        format!("{}\n", serde_json::to_string_pretty(&found)?)
    } else {
        inspection_text(&found)
    };
    super::emit(&text)?;
    let failed: Vec<&str> = found
        .checks
        .iter()
        .filter(|c| !c.ok)
        .map(|c| c.name)
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "{}: the scene's parts disagree ({}); fix them before `atoll run`",
            args.path.display(),
            failed.join(", ")
        )
    }
}
