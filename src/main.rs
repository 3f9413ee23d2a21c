//! `isac-planner`: parses the command line and calls the library.

use clap::Parser;
use isac_planner::cli::{run, Cli};

fn main() {
    let cli = Cli::parse();
    init_tracing(cli.quiet, cli.verbose);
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

fn init_tracing(quiet: bool, verbose: u8) {
    let default = if quiet {
        "error"
    } else {
        match verbose {
            0 => "info",
            1 => "debug",
            _ => "trace",
        }
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
}
