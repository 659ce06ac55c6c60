//! The subcommands. Each module owns its clap arguments and its `run`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use weldcheck_record::{Refused, list_records};

use crate::error::CliError;

pub mod assess;
pub mod calibrate;
pub mod detect;
pub mod evaluate;
pub mod generate;
pub mod simulate;
pub mod train;
pub mod values;

#[derive(Debug, Parser)]
#[command(name = "weldcheck", version, about = "Find and judge defective rail welds from axle box acceleration")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a wheelset rolling over welds on both rails of a slab track.
    Simulate(simulate::Args),
    /// Sweep the solver and fit the master line and critical-speed law into a calibration file.
    Calibrate(calibrate::Args),
    /// Judge welds in records: max force, status, weld height, allowable speed, what to do.
    Assess(assess::Args),
    /// Make a synthetic training set: solver records with their labels and a manifest.
    Generate(generate::Args),
    /// Find the weld impact in records and name the defect class, side and weld height.
    Detect(detect::Args),
    /// Train the defect classifier on a generated set; print cross-validated accuracy.
    Train(train::Args),
    /// Score a model on a labelled generated set: accuracy, false alarms, δ error, confusion.
    Evaluate(evaluate::Args),
}

pub fn run(cli: Cli) -> Result<ExitCode, CliError> {
    match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Assess(args) => assess::run(args),
        Command::Generate(args) => generate::run(args),
        Command::Detect(args) => detect::run(args),
        Command::Train(args) => train::run(args),
        Command::Evaluate(args) => evaluate::run(args),
    }
}

/// The records a `detect` or `assess` PATH names.
pub struct Records {
    /// The record files to read, sorted.
    pub files: Vec<PathBuf>,
    /// A folder's `*.csv` entries that are not regular files (never opened).
    pub refused: Vec<Refused>,
    /// PATH is a folder: errors are counted per record instead of ending the run.
    pub folder: bool,
}

impl Records {
    /// Lists PATH. A file that is not a regular file (a FIFO, say) is the error itself.
    pub fn list(path: &Path) -> Result<Records, CliError> {
        let listing = list_records(path)?;
        let folder = path.is_dir();
        let mut refused = listing.refused;
        if !folder && !refused.is_empty() {
            return Err(refused.swap_remove(0).into());
        }
        Ok(Records { files: listing.records, refused, folder })
    }

    /// Prints each refused entry as one error line (and, with `json`, an `error` line on
    /// stdout); returns how many there were.
    pub fn print_refused(&self, command: &str, json: bool) -> usize {
        for r in &self.refused {
            crate::output::print_error(command, json, r.path.to_str(), r);
        }
        self.refused.len()
    }
}
