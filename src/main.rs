//! The `translucent` command: parse arguments, run the subcommand, print the error chain (a
//! broken pipe on standard output ends quietly with success).
//!
//! The command line lives here, in the binary; the library (`translucent`) holds the
//! renderer and knows nothing of it.

mod cli;

use std::io::Write as _;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // `translucent info x | head -1`: the reader has what it wanted.
        Err(e) if cli::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // Ignored when standard error cannot be written (a full disk): the exit code says it.
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            ExitCode::from(2)
        }
    }
}
