//! `atoll synth` (being written).
use super::ui::Ui;

/// Arguments of `atoll synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {}

/// Runs `atoll synth`.
pub fn run(_args: SynthArgs, _ui: &Ui) -> anyhow::Result<()> {
    anyhow::bail!("atoll synth is not built yet")
}
