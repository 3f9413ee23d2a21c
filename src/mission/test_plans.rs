//! Plans for the mission tests: built from velocities, so their kinematics
//! chain exactly.

use crate::plan::{Plan, Slot, PLAN_FORMAT};
use crate::scenario::Origin;

/// A plan built from velocities: start, then one slot per entry
/// (velocity, sensing target).
pub(crate) fn plan_from(start: [f64; 2], slot_s: f64, steps: &[([f64; 2], Option<&str>)]) -> Plan {
    let mut q = start;
    let mut slots = Vec::new();
    for (i, (v, t)) in steps.iter().enumerate() {
        slots.push(Slot {
            n: i + 1,
            position: q,
            velocity: *v,
            sensing_target: t.map(|s| s.to_string()),
            transmit_power_w: 0.0,
            propulsion_power_w: 0.0,
            beamformers: vec![],
            sensing_beamformer: None,
        });
        q = [q[0] + v[0] * slot_s, q[1] + v[1] * slot_s];
    }
    Plan {
        format: PLAN_FORMAT.to_string(),
        scenario: "unit".to_string(),
        scheme: "heuristic".to_string(),
        slot_s,
        altitude_m: 40.0,
        origin: Origin {
            lat_deg: 49.573,
            lon_deg: 11.027,
            alt_amsl_m: 280.0,
        },
        start,
        end: q,
        average_power_w: 0.0,
        propulsion_power_w: 0.0,
        transmit_power_w: 0.0,
        energy_j: 0.0,
        lower_bound_w: None,
        gap_to_bound: None,
        feasible: true,
        violations: vec![],
        solve_seconds: 0.0,
        iterations: vec![],
        users: vec![],
        targets: vec![],
        slots,
        report: None,
    }
}

/// Straight flight east at 5 m/s (3 slots), a 4-slot sensing hover of t1,
/// then 2 slots at 5 m/s and 2 at 8 m/s.
pub(crate) fn small_plan() -> Plan {
    let mut steps: Vec<([f64; 2], Option<&str>)> = vec![([5.0, 0.0], None); 3];
    steps.extend(vec![([0.0, 0.0], Some("t1")); 4]);
    steps.extend(vec![([5.0, 0.0], None); 2]);
    steps.extend(vec![([8.0, 0.0], None); 2]);
    plan_from([50.0, 250.0], 1.0, &steps)
}

/// 2 items per slot with alternating speeds: 33 000 slots → 66 000 items.
pub(crate) fn huge_plan() -> Plan {
    let steps: Vec<([f64; 2], Option<&str>)> = (0..33_000)
        .map(|k| {
            let s = if k % 2 == 0 { 0.5 } else { 0.6 };
            (
                [s * ((k / 2000) as f64).cos(), s * ((k / 2000) as f64).sin()],
                None,
            )
        })
        .collect();
    plan_from([0.0, 0.0], 1.0, &steps)
}
