//! `atoll atlas MANIFEST --out DIR`: measure many islands, resumable and shardable, then
//! `atoll atlas merge SHARD_DIR... --out DIR` to join shards. Argument glue over
//! [`atoll::pipeline::atlas`], which documents the folder's layout; see docs/atlas.md.

use super::measure::MeasureOptions;
use super::ui::Ui;
use super::UsageError;
use anyhow::{bail, Result};
use atoll::atlas::{Entry, IslandRow, Shard, Status};
use atoll::pipeline::atlas::{
    merge_atlases, run_atlas, AtlasConfig, AtlasObserver, AtlasRecord, CompareReference,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Arguments of `atoll atlas`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct AtlasArgs {
    #[command(subcommand)]
    pub command: Option<AtlasCommand>,
    /// Manifest listing the islands (.toml with [[island]] tables, or .csv with a header row).
    #[arg(value_name = "MANIFEST", required = true)]
    pub manifest: Option<PathBuf>,
    /// Atlas folder (created when missing).
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Islands measured at the same time (each also uses the shared rayon pool; set
    /// RAYON_NUM_THREADS to bound the threads).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub jobs: usize,
    /// Run only slice K of N (1-based): the islands at 0-based manifest position i with
    /// i mod N = K-1.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Skip islands whose DONE.json marker matches their current inputs and options.
    #[arg(long)]
    pub resume: bool,
    /// Testing aid: sleep this long before each island.
    #[arg(long, hide = true, value_name = "MS")]
    pub test_delay_ms: Option<u64>,
    #[command(flatten)]
    pub options: MeasureOptions,
}

/// Sub-modes of `atoll atlas`.
#[derive(Debug, clap::Subcommand)]
pub enum AtlasCommand {
    /// Join the outputs of several shards into one atlas folder.
    Merge(MergeArgs),
}

/// Arguments of `atoll atlas merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Atlas folders written by `atoll atlas --shard K/N`.
    #[arg(value_name = "SHARD_DIR", required = true)]
    pub shards: Vec<PathBuf>,
    /// Merged atlas folder (created when missing; island folders are copied into it).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Progress of an atlas on the terminal.
struct Progress<'a> {
    ui: &'a Ui,
    shard: Shard,
    jobs: usize,
    dir: &'a Path,
}

impl AtlasObserver for Progress<'_> {
    fn started(&self, selected: usize, total: usize) {
        self.ui.say(&format!(
            "atlas: {selected} of {total} islands (shard {}), {} at a time, into {}",
            self.shard,
            self.jobs,
            self.dir.display()
        ));
    }
    fn island(&self, done: usize, selected: usize, entry: &Entry, row: &IslandRow, skipped: bool) {
        self.ui.say(&format!(
            "[{done}/{selected}] {}: {}{}",
            entry.name,
            row.outcome(),
            if skipped {
                " (already done, skipped)"
            } else {
                ""
            }
        ));
    }
}

/// The comparison with an island's reference outline, as `atoll compare` makes it.
struct Compare;

impl CompareReference for Compare {
    fn compare(
        &self,
        coastline: &Path,
        reference: &Path,
        out_dir: &Path,
    ) -> Result<(f64, f64), Box<dyn std::error::Error + Send + Sync>> {
        let (c, _) = atoll::pipeline::compare::compare_to(
            coastline,
            reference,
            &atoll::io::reference::ReferenceOptions::default(),
            &atoll::method::compare::CompareConfig::default(),
            out_dir,
            atoll::io::output::ReplacePolicy::default(),
        )
        .map_err(|e| super::compare::with_flags(e, false))?;
        Ok((c.iou, c.area_relative_error))
    }
}

/// Runs `atoll atlas`.
pub fn run(args: AtlasArgs, ui: &Ui) -> Result<()> {
    if let Some(AtlasCommand::Merge(m)) = args.command {
        return merge(&m, ui);
    }
    let (Some(manifest_path), Some(dir)) = (args.manifest, args.out) else {
        return Err(UsageError("give a MANIFEST and --out DIR".into()).into());
    };
    if args.jobs == 0 {
        return Err(UsageError("--jobs must be at least 1".into()).into());
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(|e| UsageError(e.to_string()))?,
        None => Shard::default(),
    };
    let config = AtlasConfig {
        run: args.options.to_run_config()?,
        options_key: format!("{} {:?}", atoll::ATOLL_VERSION, args.options),
        shard,
        jobs: args.jobs,
        resume: args.resume,
        delay_before_island: args.test_delay_ms.map(Duration::from_millis),
    };
    let progress = Progress {
        ui,
        shard,
        jobs: args.jobs,
        dir: &dir,
    };
    let record = run_atlas(&manifest_path, &dir, &config, Some(&Compare), &progress)?;
    finish(&dir, &record, ui)
}

/// Says how it went; an error (exit 1) when any island failed.
fn finish(dir: &Path, record: &AtlasRecord, ui: &Ui) -> Result<()> {
    ui.say(&format!(
        "atlas: {}; see {}",
        record.tally(),
        dir.join("index.html").display()
    ));
    let failed = record.failed();
    if !failed.is_empty() {
        bail!(
            "{} of {} islands failed ({}); the others are complete; see {} and islands/<slug>/FAILED.txt",
            failed.len(),
            record.islands.len(),
            failed.join(", "),
            dir.join("summary.csv").display()
        );
    }
    Ok(())
}

/// Runs `atoll atlas merge`.
fn merge(args: &MergeArgs, ui: &Ui) -> Result<()> {
    let record = merge_atlases(&args.shards, &args.out)?;
    ui.say(&format!(
        "merged {} islands from {} shards into {} ({} failed)",
        record.islands.len(),
        args.shards.len(),
        args.out.display(),
        record.count(Status::Failed)
    ));
    Ok(())
}
