//! Reads one record file, whole (`read_record`) or as a stream (`RecordStream`), and prints its
//! sample count: a fixed workload for timing the readers and counting their instructions
//! (BENCHMARKS.md, "Reading records").
//!
//! `cargo run --release -p weldcheck-record --example read -- FILE.csv whole|stream`

use std::process::ExitCode;

use weldcheck_record::{ReadOptions, RecordError, RecordStream, read_record};

fn samples(path: &std::path::Path, stream: bool) -> Result<usize, RecordError> {
    let opts = ReadOptions::default();
    if !stream {
        return Ok(read_record(path, &opts)?.len());
    }
    let mut reader = RecordStream::open(path, &opts)?;
    let mut n = 0;
    while let Some(block) = reader.next_block(65_536)? {
        n += block.len();
    }
    Ok(n)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let stream = match args.get(1).map(String::as_str) {
        Some("whole") => false,
        Some("stream") => true,
        _ => {
            eprintln!("usage: read FILE.csv whole|stream");
            return ExitCode::from(2);
        }
    };
    match samples(std::path::Path::new(&args[0]), stream) {
        Ok(n) => {
            println!("{n} samples");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("read: error: {e}");
            ExitCode::from(2)
        }
    }
}
