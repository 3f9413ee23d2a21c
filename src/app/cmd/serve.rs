//! `isac-planner serve`: checks the flags, reads the vehicles' signing keys
//! (32-byte files of mode 0600), runs [`crate::service::run`] and prints the
//! start line `LISTENING http://HOST:PORT` (flushed) once it accepts
//! connections.

use std::io::Write;
use std::path::Path;
use std::time::Duration;

use super::vehicle::read_signing_key;
use crate::app::args::ServeArgs;
use crate::app::error::AppError;
use crate::link::LinkAddress;
use crate::service::error::ServiceError;
use crate::service::jobs::JobsConfig;
use crate::service::vehicles::VehicleSpec;
use crate::service::{check_listen, run as run_service, ServeConfig};

/// Runs `serve` until SIGINT/SIGTERM.
pub fn run(a: &ServeArgs) -> Result<(), AppError> {
    check_listen(&a.listen, a.allow_remote).map_err(|e| AppError::bad_input(e.to_string()))?;
    let t = a.job_time_limit;
    if !t.is_finite() || t <= 0.0 {
        return Err(AppError::bad_input(format!(
            "--job-time-limit {t}: must be a positive number of seconds"
        )));
    }
    let workers = a.workers.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    if workers == 0 || workers > 256 || a.queue == 0 || a.queue > 100_000 {
        return Err(AppError::bad_input(
            "--workers must be in 1..=256 and --queue in 1..=100000",
        ));
    }
    let tiles = match &a.tiles {
        Some(t) => Some(crate::service::page::tiles::parse(t).map_err(AppError::bad_input)?),
        None => None,
    };
    let cfg = ServeConfig {
        listen: a.listen,
        allow_remote: a.allow_remote,
        allow_hosts: a.allow_hosts.clone(),
        data: a.data.clone(),
        vehicles: vehicles(a)?,
        jobs: JobsConfig {
            workers,
            queue: a.queue,
            time_limit: Duration::from_secs_f64(t),
        },
        tiles,
    };
    run_service(cfg, |addr| {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "LISTENING http://{addr}");
        let _ = out.flush();
    })
    .map_err(|e| match e {
        ServiceError::Config(m) => AppError::bad_input(m),
        e => AppError::internal(e.to_string()),
    })
}

fn split_pair<'a>(flag: &str, s: &'a str) -> Result<(&'a str, &'a str), AppError> {
    match s.split_once('=') {
        Some((n, v)) if !n.is_empty() && !v.is_empty() => Ok((n, v)),
        _ => Err(AppError::bad_input(format!(
            "{flag} {s:?}: expected NAME=VALUE"
        ))),
    }
}

/// The `--vehicle NAME=URL` list with their `--vehicle-key NAME=FILE`.
fn vehicles(a: &ServeArgs) -> Result<Vec<VehicleSpec>, AppError> {
    let mut out: Vec<VehicleSpec> = Vec::new();
    for v in &a.vehicles {
        let (name, url) = split_pair("--vehicle", v)?;
        if !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(AppError::bad_input(format!(
                "--vehicle {v:?}: a name is letters, digits, - and _"
            )));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(AppError::bad_input(format!(
                "--vehicle {name}: given twice"
            )));
        }
        let address: LinkAddress = url
            .parse()
            .map_err(|e| AppError::bad_input(format!("--vehicle {v:?}: {e}")))?;
        out.push(VehicleSpec {
            name: name.to_string(),
            address,
            signing_key: None,
        });
    }
    for k in &a.vehicle_keys {
        let (name, file) = split_pair("--vehicle-key", k)?;
        let spec = out.iter_mut().find(|o| o.name == name).ok_or_else(|| {
            AppError::bad_input(format!("--vehicle-key {name}: no --vehicle {name}=URL"))
        })?;
        spec.signing_key = Some(private_key(Path::new(file))?);
    }
    Ok(out)
}

/// A signing key from a file nobody else may read (mode 0600 or stricter).
fn private_key(path: &Path) -> Result<[u8; 32], AppError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let meta = std::fs::metadata(path)
            .map_err(|e| AppError::bad_input(format!("{}: {e}", path.display())))?;
        let mode = meta.permissions().mode() & 0o777;
        if mode & 0o077 != 0 {
            return Err(AppError::bad_input(format!(
                "{}: a signing key file must be private (mode 0600), this one is {mode:04o}",
                path.display()
            )));
        }
    }
    read_signing_key(path)
}
