//! Command-line glue: one file per subcommand. Each parses its clap arguments, turns them into a
//! validated library configuration, runs the library and reports.

pub mod synth;
pub mod ui;
