//! `weldcheck-fuzz`: mutation fuzzing of the record reader and the calibration and model
//! loaders; prints each target's accepted and refused counts, or the first failing input.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use weldcheck_fuzz::{Target, run};

#[derive(Parser)]
#[command(about = "Fuzz weldcheck's record reader and calibration/model loaders")]
struct Args {
    /// Mutated inputs per target.
    #[arg(long, default_value_t = 10_000)]
    cases: u32,
    /// Seed of the mutations (the same seed gives the same inputs).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Targets to fuzz (record, calibration, model); default all.
    #[arg(long, value_delimiter = ',')]
    target: Vec<String>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let mut targets = Vec::new();
    for name in &args.target {
        match Target::ALL.iter().find(|t| t.name() == name) {
            Some(t) => targets.push(*t),
            None => {
                eprintln!("weldcheck-fuzz: error: --target {name}: expected record, calibration or model");
                return ExitCode::from(2);
            }
        }
    }
    if targets.is_empty() {
        targets = Target::ALL.to_vec();
    }
    for target in targets {
        let started = Instant::now();
        match run(target, args.cases, args.seed) {
            Ok(t) => println!(
                "{}: {} inputs, {} accepted, {} refused, no failure, {:.1} s",
                target.name(),
                t.accepted + t.refused,
                t.accepted,
                t.refused,
                started.elapsed().as_secs_f64()
            ),
            Err(f) => {
                eprintln!("weldcheck-fuzz: {f}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
