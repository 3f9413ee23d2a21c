//! The plots of one plan (`plan ... --plots`): the trajectory map, speed and
//! propulsion power per slot, transmit power per slot.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::fig3::Trajectories;
use super::{scheme_color, speeds, write_svg_png, Draw, Run, StepPanel, StepSeries};
use crate::error::Result;
use crate::model::power::min_power_speed;
use crate::plan::Plan;
use crate::scenario::Scenario;

/// Writes `DIR/STEM-trajectory`, `DIR/STEM-speed-power` and
/// `DIR/STEM-transmit-power`, each `.svg` and `.png`; returns the paths.
pub fn write_plan_plots(
    sc: &Scenario,
    plan: &Plan,
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>> {
    let map = Trajectories {
        title: format!("{} plan for {}: trajectory", plan.scheme, plan.scenario),
        scenario: sc,
        runs: vec![Run {
            label: plan.scheme.clone(),
            plan: Ok(plan),
        }],
        dashed_last: false,
    };
    let sensing: Vec<usize> = plan
        .slots
        .iter()
        .filter(|s| s.sensing_target.is_some())
        .map(|s| s.n)
        .collect();
    let marked = Some((sensing, "sensing (hover) slots".to_string()));
    let (v_star, _) = min_power_speed(&sc.uav.rotor, sc.uav.v_max_mps);
    let color = scheme_color(0);
    let series = |label: &str, values: Vec<f64>| {
        vec![StepSeries {
            label: label.into(),
            color,
            values: Ok(values),
        }]
    };
    let speed_power = Stacked {
        size: (1000, 900),
        panels: vec![
            StepPanel {
                title: format!("{} plan: speed per slot", plan.scheme),
                y_desc: "speed |v[n]| (m/s)".into(),
                dt: plan.slot_s,
                series: series("speed", speeds(plan)),
                reference: Some((v_star, format!("min-power speed {v_star:.2} m/s"))),
                marked: marked.clone(),
                from_zero: true,
            },
            StepPanel {
                title: format!(
                    "{} plan: propulsion power per slot (average {:.2} W)",
                    plan.scheme, plan.propulsion_power_w
                ),
                y_desc: "propulsion power P(|v[n]|) (W)".into(),
                dt: plan.slot_s,
                series: series(
                    "propulsion power",
                    plan.slots.iter().map(|s| s.propulsion_power_w).collect(),
                ),
                reference: None,
                marked: marked.clone(),
                from_zero: true,
            },
        ],
    };
    let transmit = Stacked {
        size: (1000, 550),
        panels: vec![StepPanel {
            title: format!(
                "{} plan: transmit power per slot (average {:.4} W)",
                plan.scheme, plan.transmit_power_w
            ),
            y_desc: "transmit power (dBm)".into(),
            dt: plan.slot_s,
            series: series(
                "Σ_k ‖w_k[n]‖² (+ sensing beam)",
                plan.slots
                    .iter()
                    .map(|s| 10.0 * (s.transmit_power_w / 1e-3).log10())
                    .collect(),
            ),
            reference: Some((
                sc.uav.p_max_dbm,
                format!("P_max = {} dBm", sc.uav.p_max_dbm),
            )),
            marked,
            from_zero: false,
        }],
    };
    let mut files = write_svg_png(&map, dir, &format!("{stem}-trajectory"))?;
    files.extend(write_svg_png(
        &speed_power,
        dir,
        &format!("{stem}-speed-power"),
    )?);
    files.extend(write_svg_png(
        &transmit,
        dir,
        &format!("{stem}-transmit-power"),
    )?);
    Ok(files)
}

/// Panels stacked top to bottom, sharing the height equally.
struct Stacked {
    size: (u32, u32),
    panels: Vec<StepPanel>,
}

impl Draw for Stacked {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            panel.draw(area)?;
        }
        Ok(())
    }
}
