//! `atoll compare` (being written).
use super::ui::Ui;

/// Arguments of `atoll compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {}

/// Runs `atoll compare`.
pub fn run(_args: CompareArgs, _ui: &Ui) -> anyhow::Result<()> {
    anyhow::bail!("atoll compare is not built yet")
}
