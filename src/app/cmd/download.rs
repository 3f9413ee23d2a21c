//! `isac-planner download --connect URL -o FILE`: read the vehicle's
//! mission and write it as `isac-mission/1` JSON.
//!
//! The file holds exactly what the vehicle holds (scenario "downloaded",
//! scheme "vehicle", home = ArduPilot's item 0, or the first positioned
//! item's latitude/longitude for PX4), with `current` normalised to 1 on seq
//! 0 only, so the file can be uploaded again. NaN params (PX4's "unused")
//! are written as JSON `null`, which the reader does not take back (a known
//! limit).

use super::vehicle::{block_on, link_config, transfer_config, Deadline};
use crate::app::args::DownloadArgs;
use crate::app::error::AppError;
use crate::app::progress::TransferBars;
use crate::link::{download_mission_with_progress, Link};
use crate::mission::{item_has_position, Autopilot, Finish, Mission, MissionFile, MissionItem};
use crate::scenario::Origin;
use crate::util::write_atomic;

/// Runs `download`.
pub fn run(a: &DownloadArgs, quiet: bool) -> Result<(), AppError> {
    let cfg = transfer_config(&a.link)?;
    let deadline = Deadline::start(&a.link, "download")?;
    block_on(deadline.run(async {
        let l = Link::connect(link_config(&a.link, a.autopilot)?).await?;
        let flavor = a.autopilot.or(l.vehicle().flavor);
        let mut bars = TransferBars::new(quiet);
        let r = download_mission_with_progress(&l, &cfg, &mut |p| bars.update(p)).await;
        bars.finish();
        let r = r?;
        let autopilot = flavor.unwrap_or(Autopilot::Px4);
        let file = downloaded_file(&r.items, autopilot, l.address().as_str());
        let mut text = serde_json::to_string_pretty(&file)
            .map_err(|e| AppError::internal(format!("mission JSON: {e}")))?;
        text.push('\n');
        write_atomic(&a.out, text.as_bytes())?;
        if !quiet {
            let line = format!(
                "downloaded {} items from vehicle {}/{} in {:.2} s; wrote {}",
                r.items.len(),
                l.vehicle().system_id,
                l.vehicle().component_id,
                r.elapsed.as_secs_f64(),
                a.out.display()
            );
            super::export::report(&a.out, &[line]);
        }
        Ok(())
    }))?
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
}
