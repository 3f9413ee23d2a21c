//! The binary's orchestration (the last layer, which may use every other):
//! the command line ([`args`]), the error of a command with its exit code
//! ([`error`]), what is shown while a command works ([`progress`]) and one
//! body per command ([`cmd`]).

pub mod args;
pub mod cmd;
pub mod error;
pub mod progress;

pub use args::Cli;
pub use error::AppError;

use args::Command;

/// Runs the command of `cli`.
pub fn run(cli: &Cli) -> Result<(), AppError> {
    let quiet = cli.quiet;
    match &cli.command {
        Command::Check(a) => cmd::check::run(a),
        Command::Plan(a) => cmd::plan::run(a, quiet),
        Command::Export(a) => cmd::export::run(a, quiet),
        Command::Evaluate(a) => cmd::evaluate::run(a),
        Command::Figures(a) => cmd::figures::run(a, quiet),
        Command::Upload(a) => cmd::upload::run(a, quiet),
        Command::Download(a) => cmd::download::run(a, quiet),
        Command::Clear(a) => cmd::clear::run(a, quiet),
        Command::Fly(a) => cmd::fly::run(a, quiet),
        Command::Serve(a) => cmd::serve::run(a),
    }
}
