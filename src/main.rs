//! `isac-planner`: parses the command line and runs the command
//! ([`isac_planner::app`]); an error is printed with its causes and ends the
//! process with its exit code.

use clap::Parser;
use isac_planner::app::{progress::init_logging, run, Cli};

fn main() {
    let cli = Cli::parse();
    init_logging(cli.quiet, cli.verbose);
    if let Err(e) = run(&cli) {
        let mut msg = format!("error: {e}");
        let mut src = std::error::Error::source(&e);
        while let Some(s) = src {
            msg.push_str(&format!("\n  caused by: {s}"));
            src = s.source();
        }
        eprintln!("{msg}");
        std::process::exit(e.exit_code());
    }
}
