//! `isac-planner clear --connect URL`: clear the vehicle's mission.

use super::vehicle::{block_on, link_config, transfer_config, Deadline};
use crate::app::args::ClearArgs;
use crate::app::error::AppError;
use crate::link::{clear_mission, Link};

/// Runs `clear`.
pub fn run(a: &ClearArgs, quiet: bool) -> Result<(), AppError> {
    let cfg = transfer_config(&a.link)?;
    let deadline = Deadline::start(&a.link, "clear")?;
    block_on(deadline.run(async {
        let l = Link::connect(link_config(&a.link, None)?).await?;
        clear_mission(&l, &cfg).await?;
        if !quiet {
            println!(
                "cleared the mission of vehicle {}/{}",
                l.vehicle().system_id,
                l.vehicle().component_id
            );
        }
        Ok(())
    }))?
}
