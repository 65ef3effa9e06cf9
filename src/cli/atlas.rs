//! `atoll atlas` (being written).
use super::ui::Ui;

/// Arguments of `atoll atlas`.
#[derive(Debug, clap::Args)]
pub struct AtlasArgs {}

/// Runs `atoll atlas`.
pub fn run(_args: AtlasArgs, _ui: &Ui) -> anyhow::Result<()> {
    anyhow::bail!("atoll atlas is not built yet")
}
