//! `isac-planner upload PLAN.json|MISSION.json --connect URL`: upload a
//! mission over MAVLink and verify it by reading it back; also the upload
//! step of `plan --upload` and `fly` ([`send_mission`]).
//!
//! `--autopilot` is optional: without it the mission flavour is the file's
//! own (an `isac-mission/1` file) or the vehicle's (its heartbeat's
//! `autopilot`); a vehicle that announces neither ArduPilot nor PX4 needs
//! the flag.

use std::path::Path;

use super::vehicle::{block_on, link_config, transfer_config, vehicle_autopilot, Deadline};
use crate::app::args::{LinkOpts, UploadArgs};
use crate::app::error::AppError;
use crate::app::progress::TransferBars;
use crate::error::Error;
use crate::link::{
    flavor_of, upload_and_verify_with_progress, upload_mission_with_progress, Link, LinkAddress,
    LinkError, Operation, Progress, TransferConfig,
};
use crate::mission::{
    build_mission, load_mission, read_mission_json, Autopilot, Finish, Mission, MissionOptions,
    MISSION_FORMAT,
};
use crate::plan::Plan;
use crate::util::read_to_string_capped;

/// Runs `upload`: every check of the input before any network traffic.
pub fn run(a: &UploadArgs, quiet: bool) -> Result<(), AppError> {
    let cfg = transfer_config(&a.link)?;
    let deadline = Deadline::start(&a.link, "upload")?;
    let fixed = match a.autopilot {
        Some(ap) => Some(ap),
        None => file_autopilot(&a.plan)?,
    };
    let pre = match fixed {
        Some(ap) => Some(load_mission(&a.plan, &options(ap, a.finish))?),
        None => {
            Plan::from_path(&a.plan)?;
            None
        }
    };
    block_on(deadline.run(async {
        let l = Link::connect(link_config(&a.link, fixed)?).await?;
        let mission = match pre {
            Some(m) => m,
            None => load_mission(&a.plan, &options(vehicle_autopilot(l.vehicle())?, a.finish))?,
        };
        send_mission(&l, &mission, &cfg, !a.no_verify, quiet).await
    }))?
}

/// `plan ... --upload URL`: uploads and verifies `plan` with default link settings.
pub fn upload_plan(
    plan: &Plan,
    autopilot: Autopilot,
    address: &LinkAddress,
    quiet: bool,
) -> Result<(), AppError> {
    let opts = LinkOpts::with_address(address.clone());
    let cfg = transfer_config(&opts)?;
    let deadline = Deadline::start(&opts, "plan --upload")?;
    let mission = build_mission(plan, &MissionOptions::for_autopilot(autopilot))?;
    block_on(deadline.run(async {
        let l = Link::connect(link_config(&opts, Some(autopilot))?).await?;
        send_mission(&l, &mission, &cfg, true, quiet).await
    }))?
}

fn options(autopilot: Autopilot, finish: Finish) -> MissionOptions {
    MissionOptions {
        finish,
        ..MissionOptions::for_autopilot(autopilot)
    }
}

/// The autopilot an `isac-mission/1` file was made for (None for a plan).
fn file_autopilot(path: &Path) -> Result<Option<Autopilot>, AppError> {
    let text = read_to_string_capped(path, crate::plan::MAX_PLAN_BYTES, "a plan or mission file")?;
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
) -> Result<(), AppError> {
    let v = l.vehicle().clone();
    let announced = flavor_of(v.autopilot);
    if announced.is_some_and(|a| a != mission.autopilot) {
        tracing::warn!(
            "the vehicle announces {:?} but the mission is for {}",
            v.autopilot,
            mission.autopilot
        );
    }
    let mut bars = TransferBars::new(quiet);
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
        LinkError::Rejected {
            op: Operation::Upload,
            ..
        }
        | LinkError::Timeout {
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
            l.address().as_str(),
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
