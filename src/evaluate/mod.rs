//! The exact evaluator: from a plan's slots alone (positions, velocities,
//! beamformers, sensing targets) recompute every figure and every constraint
//! of P1 (C1–C11), the kinematics, start and end.
//!
//! Every other part of the tool trusts this module, not the optimiser: the
//! optimiser's iterates are accepted only when [`evaluate`] finds them feasible.
//!
//! - [`tolerance`]: the relative tolerance of every check ([`REL_TOL`]);
//! - [`violation`]: [`Violation`] and the [`Constraint`] it names;
//! - [`beams`]: a slot's beamformers as vectors ([`beams_of`]);
//! - `motion` (C8, start, end, C9, C10), `transmit` (C1, C2), `sensing`
//!   (C3–C7, C11): the checks, each returning the figures it computes;
//! - [`figures`]: the recomputed [`Figures`];
//! - [`compare`]: the plan's stated figures against them ([`compare_figures`]).

pub mod beams;
pub mod compare;
pub mod figures;
mod motion;
mod sensing;
pub mod tolerance;
mod transmit;
pub mod violation;

pub use beams::{beams_of, SlotBeams};
pub use compare::compare_figures;
pub use figures::Figures;
pub use tolerance::{REL_TOL, SNR_DB_FLOOR};
pub use violation::{Constraint, Violation};

use crate::bound::{gap_to_bound, lower_bound};
use crate::error::{Error, Result};
use crate::plan::Plan;
use crate::scenario::Scenario;

/// The evaluator's verdict on one plan.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// What the slots give.
    pub figures: Figures,
    /// Every violated constraint, in the order checked.
    pub violations: Vec<Violation>,
    /// Stated figures of the plan that differ from the recomputed ones.
    pub mismatches: Vec<String>,
}

impl Evaluation {
    /// Every constraint holds.
    pub fn feasible(&self) -> bool {
        self.violations.is_empty()
    }
    /// Feasible and every stated figure matches.
    pub fn accepted(&self) -> bool {
        self.violations.is_empty() && self.mismatches.is_empty()
    }
}

/// The plan must have the scenario's N slots, δt and H (else [`Error::BadInput`]).
fn check_shape(plan: &Plan, sc: &Scenario) -> Result<()> {
    let n_slots = sc.n_slots();
    let dt = sc.dt();
    let h = sc.altitude();
    if plan.slots.len() != n_slots {
        return Err(Error::BadInput(format!(
            "plan has {} slots, scenario \"{}\" has N = {n_slots}",
            plan.slots.len(),
            sc.mission.name
        )));
    }
    if !tolerance::near(plan.slot_s, dt, dt) {
        return Err(Error::BadInput(format!(
            "plan slot_s {} != scenario slot_s {dt}",
            plan.slot_s
        )));
    }
    if !tolerance::near(plan.altitude_m, h, h) {
        return Err(Error::BadInput(format!(
            "plan altitude_m {} != scenario altitude_m {h}",
            plan.altitude_m
        )));
    }
    Ok(())
}

/// Recomputes every figure and constraint of `plan` against `scenario`.
///
/// A plan whose shape does not fit the scenario (N, K, M, δt, H) is an
/// [`Error::BadInput`]; everything else is reported as violations.
pub fn evaluate(plan: &Plan, sc: &Scenario) -> Result<Evaluation> {
    check_shape(plan, sc)?;
    let beams = plan
        .slots
        .iter()
        .map(|s| beams_of(s, sc.k(), sc.m()))
        .collect::<Result<Vec<_>>>()?;

    let mut v = Vec::new();
    motion::check_kinematics(plan, sc, &mut v);
    motion::check_speeds(plan, sc, &mut v);
    let power = transmit::check_power(plan, sc, &beams, &mut v);
    let rates = transmit::check_rates(plan, sc, &beams, &mut v);
    let sensed = sensing::check_sensing(plan, sc, &beams, &mut v);

    let n = plan.slots.len() as f64;
    let total_tx: f64 = power.transmit_w.iter().sum::<f64>() / n;
    let total_prop: f64 = power.propulsion_w.iter().sum::<f64>() / n;
    let avg = total_tx + total_prop;
    let bound = lower_bound(sc).lower_bound_w;
    let figures = Figures {
        average_power_w: avg,
        propulsion_power_w: total_prop,
        transmit_power_w: total_tx,
        energy_j: avg * sc.mission.duration_s,
        slot_transmit_w: power.transmit_w,
        slot_propulsion_w: power.propulsion_w,
        rates_bps_hz: rates,
        snr: sensed.snr,
        sensing_slots: sensed.slots,
        lower_bound_w: bound,
        gap_to_bound: gap_to_bound(avg, bound),
    };
    let mismatches = compare_figures(plan, sc, &figures, &v);
    Ok(Evaluation {
        figures,
        violations: v,
        mismatches,
    })
}
