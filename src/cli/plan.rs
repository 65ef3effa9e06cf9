//! `atoll plan` (being written).
use super::ui::Ui;

/// Arguments of `atoll plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {}

/// Runs `atoll plan`.
pub fn run(_args: PlanArgs, _ui: &Ui) -> anyhow::Result<()> {
    anyhow::bail!("atoll plan is not built yet")
}
