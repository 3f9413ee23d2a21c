//! What the commands that talk to a vehicle share: the link and transfer
//! settings of [`LinkOpts`] (checked before any traffic), the signing key,
//! the mission flavour of a vehicle, and a tokio runtime per command.
//!
//! - `--signing-key FILE` holds the 32-byte secret itself (raw bytes, as
//!   pymavlink and MAVProxy's `signing setup` store it).
//! - A vehicle that requires MAVLink 2 signing and gets no key or a wrong key
//!   never answers (it drops our frames): that is a link failure, exit 4, and
//!   the message says that signing is the likely cause. Exit 5 is kept for a
//!   vehicle that hears us and refuses.

use std::future::Future;
use std::path::Path;
use std::time::Duration;

use crate::app::args::LinkOpts;
use crate::app::error::AppError;
use crate::link::{LinkConfig, LinkError, TransferConfig, VehicleInfo};
use crate::mission::Autopilot;
use crate::util::read_capped;

/// The transfer timings of `opts`, checked.
pub fn transfer_config(opts: &LinkOpts) -> Result<TransferConfig, AppError> {
    if opts.timeout_ms == 0 || opts.item_timeout_ms == 0 {
        return Err(AppError::bad_input(
            "--timeout-ms and --item-timeout-ms must be > 0",
        ));
    }
    Ok(TransferConfig {
        timeout: Duration::from_millis(opts.timeout_ms),
        item_timeout: Duration::from_millis(opts.item_timeout_ms),
        count_retries: opts.count_retries,
        item_retries: opts.item_retries,
        adaptive: !opts.fixed_timeouts,
        ..TransferConfig::default()
    })
}

/// The end of a link command's `--deadline`, counted from its creation.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    command: &'static str,
    secs: f64,
    at: tokio::time::Instant,
}

impl Deadline {
    /// `opts.deadline` seconds from now for `command`, checked (bad input, exit 2).
    pub fn start(opts: &LinkOpts, command: &'static str) -> Result<Deadline, AppError> {
        let secs = opts.deadline;
        if !secs.is_finite() || secs <= 0.0 || secs > 86_400.0 {
            return Err(AppError::bad_input(format!(
                "--deadline {secs}: must be a number of seconds in (0, 86400]"
            )));
        }
        Ok(Deadline {
            command,
            secs,
            at: tokio::time::Instant::now() + Duration::from_secs_f64(secs),
        })
    }

    /// Runs `f` until the deadline; past it, [`LinkError::Deadline`] (exit 4).
    pub async fn run<T>(
        &self,
        f: impl Future<Output = Result<T, AppError>>,
    ) -> Result<T, AppError> {
        match tokio::time::timeout_at(self.at, f).await {
            Ok(r) => r,
            Err(_) => Err(AppError::Link(LinkError::Deadline {
                command: self.command,
                secs: self.secs,
            })),
        }
    }
}

/// The link config of `opts` (reads the signing key file); `autopilot` is
/// the mission flavour when it is known before the vehicle answers.
pub fn link_config(opts: &LinkOpts, autopilot: Option<Autopilot>) -> Result<LinkConfig, AppError> {
    let t = opts.heartbeat_timeout;
    if !t.is_finite() || t <= 0.0 || t > 3600.0 {
        return Err(AppError::bad_input(format!(
            "--heartbeat-timeout {t}: must be a number of seconds in (0, 3600]"
        )));
    }
    let signing_key = match &opts.signing_key {
        Some(p) => Some(read_signing_key(p)?),
        None => None,
    };
    Ok(LinkConfig {
        target_system: opts.target_system,
        heartbeat_timeout: Duration::from_secs_f64(t),
        signing_key,
        flavor: autopilot,
        ..LinkConfig::new(opts.connect.clone())
    })
}

/// The size of a MAVLink 2 signing key file: the 32-byte secret itself.
/// Nothing beyond it is read (`--signing-key /dev/zero` stops at once).
pub const SIGNING_KEY_BYTES: u64 = 32;

/// Reads a 32-byte MAVLink 2 signing key (at most [`SIGNING_KEY_BYTES`] are
/// read; a longer file is refused).
pub fn read_signing_key(path: &Path) -> Result<[u8; 32], AppError> {
    let wrong = |has: String| {
        AppError::bad_input(format!(
            "{}: a MAVLink 2 signing key file holds exactly 32 bytes, this one has {has}",
            path.display(),
        ))
    };
    let bytes = match read_capped(path, SIGNING_KEY_BYTES, "a signing key") {
        Err(e) if e.is_too_large() => return Err(wrong("more (not read further)".into())),
        r => r?,
    };
    <[u8; 32]>::try_from(bytes.as_slice()).map_err(|_| wrong(bytes.len().to_string()))
}

/// The mission flavour of `vehicle`, or bad input (exit 2) when its
/// heartbeat announces neither ArduPilot nor PX4.
pub fn vehicle_autopilot(vehicle: &VehicleInfo) -> Result<Autopilot, AppError> {
    vehicle.flavor.ok_or_else(|| {
        AppError::bad_input(format!(
            "the vehicle announces autopilot {:?}: say which mission flavour it takes with --autopilot ardupilot|px4",
            vehicle.autopilot
        ))
    })
}

/// Runs a future on a fresh single-threaded tokio runtime.
pub fn block_on<F: Future>(f: F) -> Result<F::Output, AppError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| AppError::internal(format!("tokio runtime: {e}")))?;
    Ok(rt.block_on(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signing_key_must_be_32_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let ok = dir.path().join("ok.key");
        std::fs::write(&ok, [7u8; 32]).unwrap();
        assert_eq!(read_signing_key(&ok).unwrap(), [7u8; 32]);
        let short = dir.path().join("short.key");
        std::fs::write(&short, [7u8; 31]).unwrap();
        let e = read_signing_key(&short).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.to_string().contains("exactly 32 bytes, this one has 31"),
            "{e}"
        );
        // 33 bytes: refused after reading 33 (the cap is 32 + 1).
        let long = dir.path().join("long.key");
        std::fs::write(&long, [7u8; 33]).unwrap();
        let e = read_signing_key(&long).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("this one has more"), "{e}");
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn an_endless_key_file_is_refused_at_once() {
        // /dev/zero never ends: only 33 bytes are read.
        let e = read_signing_key(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("exactly 32 bytes"), "{e}");
    }

    #[test]
    fn link_options_checked() {
        let mut o = LinkOpts::with_address("udpout:127.0.0.1:14550".parse().unwrap());
        assert_eq!(transfer_config(&o).unwrap(), TransferConfig::default());
        o.heartbeat_timeout = f64::NAN;
        assert_eq!(link_config(&o, None).unwrap_err().exit_code(), 2);
        o.timeout_ms = 0;
        assert_eq!(transfer_config(&o).unwrap_err().exit_code(), 2);
        for bad in [0.0, -1.0, f64::INFINITY, 1e9] {
            o.deadline = bad;
            assert_eq!(Deadline::start(&o, "upload").unwrap_err().exit_code(), 2);
        }
    }

    #[test]
    fn deadline_ends_a_command_with_exit_4() {
        // 50 ms deadline, a future that never finishes: Deadline, exit 4,
        // naming the command and the seconds.
        let mut o = LinkOpts::with_address("udpout:127.0.0.1:14550".parse().unwrap());
        o.deadline = 0.05;
        let d = Deadline::start(&o, "download").unwrap();
        let e = block_on(d.run(std::future::pending::<Result<(), AppError>>()))
            .unwrap()
            .unwrap_err();
        assert_eq!(e.exit_code(), 4);
        assert!(
            e.to_string()
                .starts_with("download: not finished within the deadline of 0.05 s"),
            "{e}"
        );
        // Finishing in time passes the result through.
        o.deadline = 10.0;
        let d = Deadline::start(&o, "clear").unwrap();
        assert_eq!(block_on(d.run(async { Ok(7) })).unwrap().unwrap(), 7);
    }
}
