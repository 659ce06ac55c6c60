//! `weldcheck`: find and judge defective rail welds from axle box acceleration.
//!
//! `main` parses the command line once, hands the validated arguments to one command, and turns
//! any error into a single line on stderr and a non-zero exit code.

mod commands;
mod error;
mod output;
mod progress;
mod report;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // A closed pipe (`weldcheck detect DIR | head`) ends the process as for any Unix tool.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    keep_freed_work_arrays();
    on_interrupt_remove_unfinished_outputs();
    let cli = match commands::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // One line: clap's message without its usage block. A missing-argument message
            // lists the arguments on indented lines below its first: they join the line.
            let text = e.render().to_string();
            let mut lines = text.lines();
            let mut line = lines.next().unwrap_or("invalid arguments").trim_start_matches("error: ").to_string();
            let listed: Vec<&str> = lines.take_while(|l| l.starts_with(' ')).map(str::trim).collect();
            if !listed.is_empty() {
                line = format!("{line} {}", listed.join(", "));
            }
            eprintln!("weldcheck: error: {line} (see `weldcheck --help`)");
            return ExitCode::from(2);
        }
    };
    match commands::run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("weldcheck: error: {err}");
            ExitCode::from(2)
        }
    }
}

/// The exit status of a run ended by an interrupt: 128 + SIGINT's number, as shells report it.
const INTERRUPTED: i32 = 130;

/// On Ctrl-C, `kill` or a closed terminal, the outputs being written are not left as hidden
/// temporary files beside the finished ones (every output goes through a temporary file and a
/// rename: `weldcheck_record::AtomicFile`): they are removed, the outputs finished before stay
/// whole, and the process ends with [`INTERRUPTED`] and one line on stderr. A handler that
/// cannot be set (another already is) leaves the default: the process ends at once.
fn on_interrupt_remove_unfinished_outputs() {
    let _ = ctrlc::set_handler(|| {
        // Held to the end: no new temporary file is made after these are removed.
        let (n, _held) = weldcheck_record::remove_unfinished();
        let what = match n {
            0 => String::new(),
            1 => ": 1 unfinished output removed".to_string(),
            n => format!(": {n} unfinished outputs removed"),
        };
        eprintln!("weldcheck: interrupted{what}");
        std::process::exit(INTERRUPTED);
    });
}

/// glibc's allocator hands a large block (above its mmap threshold, which it raises as blocks
/// are freed) to the kernel when it is freed and returns the heap's free top above its trim
/// threshold: a stream's held stretches reallocate their work arrays (band-passed ABA,
/// envelopes, the matched trace; 0.1–4 MB each) stretch after stretch, and each came back as
/// fresh zeroed pages. Fixing the thresholds at the allocator's own 32 MiB ceiling for mmap and
/// 128 MiB for trimming keeps those arrays in the heap, for fewer page faults and a little more
/// resident memory (BENCHMARKS.md). Larger blocks (a whole record) are still mapped and returned.
fn keep_freed_work_arrays() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's parameters; called before any thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 128 << 20);
    }
}
