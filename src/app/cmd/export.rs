//! `isac-planner export PLAN --format plan|wpl|json --autopilot A -o FILE
//! [--finish F] [--merge-tolerance M/S]`: write a plan's mission as a
//! QGroundControl `.plan`, a `QGC WPL 110` file or the items as JSON.

use crate::app::args::ExportArgs;
use crate::app::error::AppError;
use crate::mission::{export, load_mission, MissionOptions};

/// Converts the plan (or reads the mission file) and writes the export.
pub fn run(a: &ExportArgs, quiet: bool) -> Result<(), AppError> {
    let opts = MissionOptions {
        autopilot: a.autopilot,
        finish: a.finish,
        merge_tolerance: a.merge_tolerance,
        ..MissionOptions::for_autopilot(a.autopilot)
    };
    let m = load_mission(&a.plan, &opts)?;
    export(&m, a.format, &a.out)?;
    if !quiet {
        let mut lines = vec![format!(
            "wrote {} ({} items, {} flavour, largest deviation of merged legs {:.3} m)",
            a.out.display(),
            m.item_count(),
            a.autopilot,
            m.max_merge_deviation_m
        )];
        lines.extend(m.notes.iter().map(|n| format!("note: {n}")));
        report(&a.out, &lines);
    }
    Ok(())
}

/// The lines about a written file: on stdout, or on stderr when the file
/// itself went to stdout (`-o -`), so they never mix with its contents.
pub fn report(out: &std::path::Path, lines: &[String]) {
    let to_stdout = out.as_os_str() != "-";
    for l in lines {
        if to_stdout {
            println!("{l}");
        } else {
            eprintln!("{l}");
        }
    }
}
