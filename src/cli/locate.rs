//! `atoll locate` (being written).
use super::ui::Ui;

/// Arguments of `atoll locate`.
#[derive(Debug, clap::Args)]
pub struct LocateArgs {}

/// Runs `atoll locate`.
pub fn run(_args: LocateArgs, _ui: &Ui) -> anyhow::Result<()> {
    anyhow::bail!("atoll locate is not built yet")
}
