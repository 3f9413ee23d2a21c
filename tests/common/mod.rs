//! Helpers shared by the integration tests: run the built binary, find the
//! bundled scenario.

use std::path::{Path, PathBuf};
use std::process::Command;

pub const BIN: &str = env!("CARGO_BIN_EXE_isac-planner");

/// `missions/paper-fig3.toml`.
pub fn fig3_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml")
}

/// What one run of the binary did.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `isac-planner ARGS` (without RUST_LOG, so the default log levels apply).
pub fn run<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = Command::new(BIN)
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .expect("run isac-planner");
    Run {
        code: out.status.code().expect("exit code"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}
