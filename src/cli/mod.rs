//! Command-line glue: one file per subcommand. Each parses its clap arguments, turns them into a
//! validated library configuration, runs the library and reports.

pub mod locate;
pub mod measure;
pub mod plan;
pub mod products;
pub mod run;
pub mod synth;
pub mod ui;

/// A bad combination or value of arguments: exit code 2, like clap's own usage errors.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);
