//! What the optimiser decides ([`Decision`]: trajectory, schedule, beams)
//! and its assembly into a [`Plan`] whose every figure the evaluator wrote
//! ([`finish_plan`]). Downstream of [`crate::evaluate`](mod@crate::evaluate), upstream of the
//! optimiser, which judges every candidate by the exact figures.

use crate::error::Result;
use crate::evaluate::{compare_figures, evaluate, Evaluation};
use crate::model::CVec;
use crate::plan::{Plan, Slot, TargetSummary, UserSummary, PLAN_FORMAT};
use crate::scenario::Scenario;

/// What the optimiser decides: the slots' trajectory, schedule and beams.
/// [`finish_plan`] turns it into a [`Plan`] with every figure recomputed.
#[derive(Debug, Clone)]
pub struct Decision {
    /// q\[n−1\] for n = 1..N.
    pub positions: Vec<[f64; 2]>,
    /// v\[n\].
    pub velocities: Vec<[f64; 2]>,
    /// Target index sensed in slot n, if any.
    pub sensing: Vec<Option<usize>>,
    /// w_k\[n\] for every slot.
    pub beams: Vec<Vec<CVec>>,
    /// Dedicated sensing beam per slot (baseline 2).
    pub sensing_beams: Vec<Option<CVec>>,
}

impl Decision {
    /// The positions implied by the start and the velocities (C8).
    pub fn from_velocities(
        sc: &Scenario,
        velocities: Vec<[f64; 2]>,
        sensing: Vec<Option<usize>>,
        beams: Vec<Vec<CVec>>,
    ) -> Decision {
        let dt = sc.dt();
        let mut q = sc.mission.start;
        let mut positions = Vec::with_capacity(velocities.len());
        for v in &velocities {
            positions.push(q);
            q = [q[0] + v[0] * dt, q[1] + v[1] * dt];
        }
        let n = velocities.len();
        Decision {
            positions,
            velocities,
            sensing,
            beams,
            sensing_beams: vec![None; n],
        }
    }
}

fn pairs(w: &CVec) -> Vec<[f64; 2]> {
    w.iter().map(|c| [c.re, c.im]).collect()
}

/// Builds the plan for `decision`: slots, then every summary figure from the
/// evaluator itself, so a plan's stated figures always match its slots.
pub fn finish_plan(sc: &Scenario, scheme: &str, d: &Decision) -> Result<(Plan, Evaluation)> {
    let slots: Vec<Slot> = (0..d.positions.len())
        .map(|i| Slot {
            n: i + 1,
            position: d.positions[i],
            velocity: d.velocities[i],
            sensing_target: d.sensing[i].map(|e| sc.targets[e].name.clone()),
            transmit_power_w: 0.0,
            propulsion_power_w: 0.0,
            beamformers: d.beams[i].iter().map(pairs).collect(),
            sensing_beamformer: d.sensing_beams[i].as_ref().map(pairs),
        })
        .collect();
    let mut plan = Plan {
        format: PLAN_FORMAT.to_string(),
        scenario: sc.mission.name.clone(),
        scheme: scheme.to_string(),
        slot_s: sc.dt(),
        altitude_m: sc.altitude(),
        origin: sc.origin.clone(),
        start: sc.mission.start,
        end: sc.mission.end,
        average_power_w: 0.0,
        propulsion_power_w: 0.0,
        transmit_power_w: 0.0,
        energy_j: 0.0,
        lower_bound_w: None,
        gap_to_bound: None,
        feasible: false,
        violations: vec![],
        solve_seconds: 0.0,
        iterations: vec![],
        users: vec![],
        targets: vec![],
        slots,
        report: None,
    };
    let mut ev = evaluate(&plan, sc)?;
    let f = &ev.figures;
    plan.average_power_w = f.average_power_w;
    plan.propulsion_power_w = f.propulsion_power_w;
    plan.transmit_power_w = f.transmit_power_w;
    plan.energy_j = f.energy_j;
    plan.lower_bound_w = Some(f.lower_bound_w);
    plan.gap_to_bound = Some(f.gap_to_bound);
    plan.feasible = ev.feasible();
    plan.violations = ev.violations.iter().map(|v| v.to_string()).collect();
    for (i, s) in plan.slots.iter_mut().enumerate() {
        s.transmit_power_w = f.slot_transmit_w[i];
        s.propulsion_power_w = f.slot_propulsion_w[i];
    }
    plan.users = sc
        .users
        .iter()
        .zip(&f.rates_bps_hz)
        .map(|(u, r)| UserSummary {
            name: u.name.clone(),
            rate_bps_hz: *r,
        })
        .collect();
    plan.targets = sc
        .targets
        .iter()
        .enumerate()
        .map(|(e, t)| TargetSummary {
            name: t.name.clone(),
            snr_db: f.snr_db(e),
            sensing_slots: f.sensing_slots[e].clone(),
        })
        .collect();
    // Measured against the plan as returned, not its blank draft.
    ev.mismatches = compare_figures(&plan, sc, &ev.figures, &ev.violations);
    Ok((plan, ev))
}
