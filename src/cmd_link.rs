//! The commands that talk to a vehicle: `upload`, `download`, `clear` (and the
//! upload step of `plan --upload` and `fly`). Each opens a [`Link`], runs one
//! transfer of [`crate::link`] on a single-threaded tokio runtime and prints a
//! summary on stdout; progress (items sent / total) is an indicatif bar on
//! stderr, hidden by `-q`.
//!
//! Decisions:
//! - `--autopilot` is optional for `upload`: without it the mission flavour is
//!   the file's own (an `isac-mission/1` file) or the vehicle's (its heartbeat's
//!   `autopilot`); a vehicle that announces neither ArduPilot nor PX4 needs the flag.
//! - A vehicle that requires MAVLink 2 signing and gets no key or a wrong key
//!   never answers (it drops our frames): that is a link failure, exit 4, and the
//!   message says that signing is the likely cause. Exit 5 is kept for a vehicle
//!   that hears us and refuses.
//! - `--signing-key FILE` holds the 32-byte secret itself (raw bytes, as
//!   pymavlink and MAVProxy's `signing setup` store it).
//! - `download -o FILE` writes `isac-mission/1` JSON of exactly what the vehicle
//!   holds (scenario "downloaded", scheme "vehicle", home = ArduPilot's item 0, or
//!   the first positioned item's latitude/longitude for PX4), with `current`
//!   normalised to 1 on seq 0 only, so the file can be uploaded again. NaN
//!   params (PX4's "unused") are written as JSON `null`, which the reader
//!   does not take back (a known limit).

use std::future::Future;
use std::path::{Path, PathBuf};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::{Error, Result};
use crate::link::{
    clear_mission, download_mission_with_progress, flavor_of, upload_and_verify_with_progress,
    upload_mission_with_progress, Link, LinkAddress, LinkConfig, Operation, Progress,
    TransferConfig,
};
use crate::mission::{
    build_mission, item_has_position, load_mission, read_mission_json, Autopilot, Finish, Mission,
    MissionFile, MissionItem, MissionOptions, MISSION_FORMAT,
};
use crate::plan::Plan;
use crate::scenario::Origin;

/// How to reach the vehicle, shared by `upload`, `download`, `clear` and `fly`.
#[derive(Debug, Clone, clap::Args)]
pub struct LinkOpts {
    /// The vehicle's MAVLink URL: udpout:HOST:PORT (we send to it),
    /// udpin:HOST:PORT (we bind, it sends to us) or tcpout:HOST:PORT.
    #[arg(long, value_name = "URL", value_parser = clap::value_parser!(LinkAddress))]
    pub connect: LinkAddress,
    /// MAVLink 2 signing: a file holding the 32-byte secret key. Every outgoing
    /// message is signed; unsigned or wrongly signed incoming ones are dropped.
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// Only the vehicle with this MAVLink system id (default: the first one heard).
    #[arg(long, value_name = "N")]
    pub target_system: Option<u8>,
    /// Seconds to wait for the vehicle's first heartbeat.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub heartbeat_timeout: f64,
    /// Mission protocol: ms without an answer before the last message is resent
    /// (the mission spec's 1500 ms).
    #[arg(long, value_name = "MS", default_value_t = 1500)]
    pub timeout_ms: u64,
    /// Download: ms before a missing item is requested again (the spec's 250 ms).
    #[arg(long, value_name = "MS", default_value_t = 250)]
    pub item_timeout_ms: u64,
    /// Resends while opening a transfer (MISSION_COUNT, REQUEST_LIST, CLEAR_ALL).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub count_retries: u32,
    /// Resends without progress once items flow.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub item_retries: u32,
}

impl LinkOpts {
    /// The defaults, for `address` (what `plan --upload URL` uses).
    pub fn with_address(address: LinkAddress) -> LinkOpts {
        LinkOpts {
            connect: address,
            signing_key: None,
            target_system: None,
            heartbeat_timeout: 5.0,
            timeout_ms: 1500,
            item_timeout_ms: 250,
            count_retries: 5,
            item_retries: 10,
        }
    }

    /// The transfer timings, checked.
    pub fn transfer_config(&self) -> Result<TransferConfig> {
        if self.timeout_ms == 0 || self.item_timeout_ms == 0 {
            return Err(Error::BadInput(
                "--timeout-ms and --item-timeout-ms must be > 0".into(),
            ));
        }
        Ok(TransferConfig {
            timeout: Duration::from_millis(self.timeout_ms),
            item_timeout: Duration::from_millis(self.item_timeout_ms),
            count_retries: self.count_retries,
            item_retries: self.item_retries,
            ..TransferConfig::default()
        })
    }

    /// The link config (reads the signing key file).
    pub fn link_config(&self, autopilot: Option<Autopilot>) -> Result<LinkConfig> {
        let t = self.heartbeat_timeout;
        if !t.is_finite() || t <= 0.0 || t > 3600.0 {
            return Err(Error::BadInput(format!(
                "--heartbeat-timeout {t}: must be a number of seconds in (0, 3600]"
            )));
        }
        let signing_key = match &self.signing_key {
            Some(p) => Some(read_signing_key(p)?),
            None => None,
        };
        Ok(LinkConfig {
            target_system: self.target_system,
            heartbeat_timeout: Duration::from_secs_f64(t),
            signing_key,
            flavor: autopilot,
            ..LinkConfig::new(self.connect.clone())
        })
    }
}

/// Reads a 32-byte MAVLink 2 signing key.
pub fn read_signing_key(path: &Path) -> Result<[u8; 32]> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    <[u8; 32]>::try_from(bytes.as_slice()).map_err(|_| {
        Error::BadInput(format!(
            "{}: a MAVLink 2 signing key file holds exactly 32 bytes, this one has {}",
            path.display(),
            bytes.len()
        ))
    })
}

/// Runs a future on a fresh single-threaded tokio runtime.
pub fn block_on<F: Future>(f: F) -> Result<F::Output> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| Error::Internal(format!("tokio runtime: {e}")))?;
    Ok(rt.block_on(f))
}

/// The progress bars of one command: one bar per operation (upload, then the
/// verification download), on stderr; hidden with `-q` (and by indicatif when
/// stderr is not a terminal).
pub struct Bars {
    quiet: bool,
    current: Option<(Operation, ProgressBar)>,
}

impl Bars {
    pub fn new(quiet: bool) -> Bars {
        Bars {
            quiet,
            current: None,
        }
    }

    pub fn update(&mut self, p: Progress) {
        if self.current.as_ref().map(|(op, _)| *op) != Some(p.op) {
            self.finish();
            let bar = if self.quiet {
                ProgressBar::hidden()
            } else {
                ProgressBar::with_draw_target(Some(p.total as u64), ProgressDrawTarget::stderr())
            };
            bar.set_style(
                ProgressStyle::with_template("{msg:22} [{bar:30}] {pos}/{len} items {elapsed}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_message(p.op.to_string());
            self.current = Some((p.op, bar));
        }
        if let Some((_, bar)) = &self.current {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
        }
    }

    pub fn finish(&mut self) {
        if let Some((_, bar)) = self.current.take() {
            bar.finish();
        }
    }
}

/// `isac-planner upload PLAN.json|MISSION.json`.
pub fn upload_cmd(
    path: &Path,
    autopilot: Option<Autopilot>,
    finish: Finish,
    no_verify: bool,
    link: &LinkOpts,
    quiet: bool,
) -> Result<()> {
    let cfg = link.transfer_config()?;
    // Fail on bad input before touching the network.
    let fixed = match autopilot {
        Some(a) => Some(a),
        None => file_autopilot(path)?,
    };
    let pre = match fixed {
        Some(a) => Some(load_mission(path, &options(a, finish))?),
        None => {
            Plan::from_path(path)?;
            None
        }
    };
    block_on(async {
        let l = Link::connect(link.link_config(fixed)?).await?;
        let mission = match pre {
            Some(m) => m,
            None => {
                let a = l.vehicle().flavor.ok_or_else(|| {
                    Error::BadInput(format!(
                        "the vehicle announces autopilot {:?}: say which mission flavour it takes with --autopilot ardupilot|px4",
                        l.vehicle().autopilot
                    ))
                })?;
                load_mission(path, &options(a, finish))?
            }
        };
        send_mission(&l, &mission, &cfg, !no_verify, quiet).await
    })?
}

/// `plan ... --upload URL`: uploads and verifies `plan` with default link settings.
pub fn upload_plan(
    plan: &Plan,
    autopilot: Autopilot,
    address: &LinkAddress,
    quiet: bool,
) -> Result<()> {
    let opts = LinkOpts::with_address(address.clone());
    let cfg = opts.transfer_config()?;
    let mission = build_mission(plan, &MissionOptions::for_autopilot(autopilot))?;
    block_on(async {
        let l = Link::connect(opts.link_config(Some(autopilot))?).await?;
        send_mission(&l, &mission, &cfg, true, quiet).await
    })?
}

fn options(autopilot: Autopilot, finish: Finish) -> MissionOptions {
    MissionOptions {
        finish,
        ..MissionOptions::for_autopilot(autopilot)
    }
}

/// The autopilot an `isac-mission/1` file was made for (None for a plan).
fn file_autopilot(path: &Path) -> Result<Option<Autopilot>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::BadPlan {
        path: path.to_path_buf(),
        message: format!("line {} column {}: {e}", e.line(), e.column()),
    })?;
    if doc["format"].as_str() == Some(MISSION_FORMAT) {
        Ok(Some(read_mission_json(path)?.autopilot))
    } else {
        Ok(None)
    }
}

/// Uploads (and verifies) a mission over an open link and prints the summary.
pub async fn send_mission(
    l: &Link,
    mission: &Mission,
    cfg: &TransferConfig,
    verify: bool,
    quiet: bool,
) -> Result<()> {
    let v = l.vehicle().clone();
    if flavor_of(v.autopilot).is_some_and(|a| a != mission.autopilot) {
        tracing::warn!(
            "the vehicle announces {:?} but the mission is for {}",
            v.autopilot,
            mission.autopilot
        );
    }
    let mut bars = Bars::new(quiet);
    let mut progress = |p: Progress| bars.update(p);
    let items = &mission.items;
    let result = if verify {
        upload_and_verify_with_progress(l, items, cfg, &mut progress)
            .await
            .map(|r| (r.upload, Some((r.compared, r.home_skipped))))
    } else {
        upload_mission_with_progress(l, items, cfg, &mut progress)
            .await
            .map(|r| (r, None))
    };
    bars.finish();
    if let Err(
        crate::link::LinkError::Rejected {
            op: Operation::Upload,
            ..
        }
        | crate::link::LinkError::Timeout {
            op: Operation::Upload,
            ..
        },
    ) = &result
    {
        if l.vehicle().flavor == Some(Autopilot::Ardupilot) {
            // ArduPilot writes items as they arrive (PX4 keeps the old mission
            // until the final ACK): say so next to the error.
            eprintln!(
                "warning: ArduPilot stores mission items as they arrive: after this failed upload \
                 the vehicle may hold a mix of the new and the old mission; upload again or clear it"
            );
        }
    }
    let (up, verified) = result?;
    if !quiet {
        println!(
            "uploaded {} items ({} flavour) to vehicle {}/{} at {} in {:.2} s ({} messages sent, {} resent, {} duplicate requests)",
            up.items,
            mission.autopilot,
            v.system_id,
            v.component_id,
            l.address(),
            up.elapsed.as_secs_f64(),
            up.stats.sent,
            up.stats.resends,
            up.stats.duplicates
        );
        match verified {
            Some((n, home)) => println!(
                "verified: the vehicle holds the same {n} items{}",
                if home {
                    " (item 0 is ArduPilot's home, which the vehicle rewrites: not compared)"
                } else {
                    ""
                }
            ),
            None => println!("not verified (--no-verify)"),
        }
    }
    Ok(())
}

/// `isac-planner download --connect URL -o FILE`.
pub fn download_cmd(
    out: &Path,
    autopilot: Option<Autopilot>,
    link: &LinkOpts,
    quiet: bool,
) -> Result<()> {
    let cfg = link.transfer_config()?;
    block_on(async {
        let l = Link::connect(link.link_config(autopilot)?).await?;
        let flavor = autopilot.or(l.vehicle().flavor);
        let mut bars = Bars::new(quiet);
        let r = download_mission_with_progress(&l, &cfg, &mut |p| bars.update(p)).await;
        bars.finish();
        let r = r?;
        let autopilot = flavor.unwrap_or(Autopilot::Px4);
        let file = downloaded_file(&r.items, autopilot, l.address().as_str());
        let mut text = serde_json::to_string_pretty(&file)
            .map_err(|e| Error::Internal(format!("mission JSON: {e}")))?;
        text.push('\n');
        crate::util::write_atomic(out, text.as_bytes())?;
        if !quiet {
            println!(
                "downloaded {} items from vehicle {}/{} in {:.2} s; wrote {}",
                r.items.len(),
                l.vehicle().system_id,
                l.vehicle().component_id,
                r.elapsed.as_secs_f64(),
                out.display()
            );
        }
        Ok(())
    })?
}

/// The `isac-mission/1` document of a downloaded mission.
fn downloaded_file(items: &[MissionItem], autopilot: Autopilot, url: &str) -> MissionFile {
    let first_pos = items.iter().find(|i| item_has_position(i));
    let deg = |e7: i32| f64::from(e7) / 1e7;
    let home = match (autopilot, items.first()) {
        (Autopilot::Ardupilot, Some(h)) => Origin {
            lat_deg: deg(h.x),
            lon_deg: deg(h.y),
            alt_amsl_m: f64::from(h.z),
        },
        _ => first_pos.map_or(
            Origin {
                lat_deg: 0.0,
                lon_deg: 0.0,
                alt_amsl_m: 0.0,
            },
            |i| Origin {
                lat_deg: deg(i.x),
                lon_deg: deg(i.y),
                alt_amsl_m: 0.0,
            },
        ),
    };
    let altitude_m = items
        .iter()
        .find(|i| item_has_position(i) && i.frame == 3)
        .map_or(0.0, |i| f64::from(i.z));
    let m = Mission {
        autopilot,
        finish: Finish::Hold,
        scenario: "downloaded".into(),
        scheme: "vehicle".into(),
        home,
        altitude_m,
        slot_s: 0.0,
        cruise_speed_mps: 0.0,
        merge_tolerance_mps: None,
        speed_tolerance_mps: 0.0,
        acceptance_radius_m: 0.0,
        max_merge_deviation_m: 0.0,
        // `current` read back marks the vehicle's current item, not mission
        // content (verification ignores it too): normalised to the upload
        // convention (seq 0 only) so the file can be uploaded again.
        items: items
            .iter()
            .map(|i| MissionItem {
                current: u8::from(i.seq == 0),
                ..i.clone()
            })
            .collect(),
        item_slots: vec![None; items.len()],
        notes: vec![format!(
            "downloaded from {url}: the vehicle's items as stored; finish, slots and speeds are unknown"
        )],
    };
    MissionFile::from_mission(&m)
}

/// `isac-planner clear --connect URL`.
pub fn clear_cmd(link: &LinkOpts, quiet: bool) -> Result<()> {
    let cfg = link.transfer_config()?;
    block_on(async {
        let l = Link::connect(link.link_config(None)?).await?;
        clear_mission(&l, &cfg).await?;
        if !quiet {
            println!(
                "cleared the mission of vehicle {}/{}",
                l.vehicle().system_id,
                l.vehicle().component_id
            );
        }
        Ok(())
    })?
}

#[cfg(test)]
mod tests {
    use super::*;

    fn it(seq: u16, frame: u8, command: u16, x: i32, y: i32, z: f32, current: u8) -> MissionItem {
        MissionItem {
            seq,
            frame,
            command,
            current,
            autocontinue: 1,
            param1: 0.0,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x,
            y,
            z,
            mission_type: 0,
        }
    }

    #[test]
    fn downloaded_file_takes_home_and_normalises_current() {
        // ArduPilot: item 0 is home (49.573 N, 11.027 E, 280 m AMSL); the vehicle
        // marks item 2 as current, which the file does not keep.
        let items = vec![
            it(0, 0, 16, 495_730_000, 110_270_000, 280.0, 0),
            it(1, 3, 22, 495_731_000, 110_271_000, 40.0, 0),
            it(2, 3, 16, 495_732_000, 110_272_000, 40.0, 1),
        ];
        let f = downloaded_file(&items, Autopilot::Ardupilot, "udpout:h:1");
        assert_eq!(f.item_count, 3);
        assert_eq!(
            (f.home.lat_deg, f.home.lon_deg, f.home.alt_amsl_m),
            (49.573, 11.027, 280.0)
        );
        assert_eq!(f.altitude_m, 40.0);
        let cur: Vec<u8> = f.items.iter().map(|j| j.item.current).collect();
        assert_eq!(cur, [1, 0, 0]);
        assert!(f.into_mission().check().is_ok());
        // PX4: no home item; the first positioned item's lat/lon, altitude 0.
        let f = downloaded_file(&items[1..], Autopilot::Px4, "udpout:h:1");
        assert_eq!((f.home.lat_deg, f.home.lon_deg), (49.5731, 11.0271));
    }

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
    }

    #[test]
    fn link_options_checked() {
        let mut o = LinkOpts::with_address("udpout:127.0.0.1:14550".parse().unwrap());
        assert_eq!(o.transfer_config().unwrap(), TransferConfig::default());
        o.heartbeat_timeout = f64::NAN;
        assert_eq!(o.link_config(None).unwrap_err().exit_code(), 2);
        o.timeout_ms = 0;
        assert_eq!(o.transfer_config().unwrap_err().exit_code(), 2);
    }
}
