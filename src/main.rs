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
