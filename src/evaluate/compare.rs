//! The plan's stated figures against the recomputed ones ([`compare_figures`]):
//! a plan is accepted only when everything it states is what its slots give.

use super::figures::Figures;
use super::tolerance::REL_TOL;
use super::violation::Violation;
use crate::plan::Plan;
use crate::scenario::Scenario;

/// Collects the mismatches, one line each.
struct Mismatches(Vec<String>);

impl Mismatches {
    /// `stated` against `actual` at [`REL_TOL`] relative (1e-12 absolute floor).
    fn number(&mut self, what: impl FnOnce() -> String, stated: f64, actual: f64) {
        if !(stated - actual)
            .abs()
            .le(&(REL_TOL * actual.abs().max(1e-12)))
        {
            self.0
                .push(format!("{}: stated {stated}, recomputed {actual}", what()));
        }
    }

    fn push(&mut self, line: String) {
        self.0.push(line);
    }
}

/// The plan-wide averages, the bound, and every slot's power figures.
fn compare_powers(plan: &Plan, f: &Figures, out: &mut Mismatches) {
    out.number(
        || "average_power_w".into(),
        plan.average_power_w,
        f.average_power_w,
    );
    out.number(
        || "propulsion_power_w".into(),
        plan.propulsion_power_w,
        f.propulsion_power_w,
    );
    out.number(
        || "transmit_power_w".into(),
        plan.transmit_power_w,
        f.transmit_power_w,
    );
    out.number(|| "energy_j".into(), plan.energy_j, f.energy_j);
    // Optional when read (not in plan-format.md), checked when stated.
    if let Some(b) = plan.lower_bound_w {
        out.number(|| "lower_bound_w".into(), b, f.lower_bound_w);
    }
    if let Some(g) = plan.gap_to_bound {
        out.number(|| "gap_to_bound".into(), g, f.gap_to_bound);
    }
    for (i, s) in plan.slots.iter().enumerate() {
        out.number(
            || format!("slot {} transmit_power_w", s.n),
            s.transmit_power_w,
            f.slot_transmit_w[i],
        );
        out.number(
            || format!("slot {} propulsion_power_w", s.n),
            s.propulsion_power_w,
            f.slot_propulsion_w[i],
        );
    }
}

/// The users' names and rates (C2).
fn compare_users(plan: &Plan, sc: &Scenario, f: &Figures, out: &mut Mismatches) {
    if plan.users.len() != sc.k() {
        out.push(format!(
            "users: {} listed, the scenario has {}",
            plan.users.len(),
            sc.k()
        ));
        return;
    }
    for (i, u) in plan.users.iter().enumerate() {
        if u.name != sc.users[i].name {
            out.push(format!(
                "users[{i}] is \"{}\", expected \"{}\"",
                u.name, sc.users[i].name
            ));
        }
        out.number(
            || format!("user {} rate_bps_hz", u.name),
            u.rate_bps_hz,
            f.rates_bps_hz[i],
        );
    }
}

/// The targets' names, SNRs (C4) and sensing slots.
fn compare_targets(plan: &Plan, sc: &Scenario, f: &Figures, out: &mut Mismatches) {
    if plan.targets.len() != sc.e() {
        out.push(format!(
            "targets: {} listed, the scenario has {}",
            plan.targets.len(),
            sc.e()
        ));
        return;
    }
    for (i, t) in plan.targets.iter().enumerate() {
        if t.name != sc.targets[i].name {
            out.push(format!(
                "targets[{i}] is \"{}\", expected \"{}\"",
                t.name, sc.targets[i].name
            ));
        }
        out.number(
            || format!("target {} snr_db", t.name),
            t.snr_db,
            f.snr_db(i),
        );
        if t.sensing_slots != f.sensing_slots[i] {
            out.push(format!(
                "target {} sensing_slots: stated {:?}, slots say {:?}",
                t.name, t.sensing_slots, f.sensing_slots[i]
            ));
        }
    }
}

/// The verdict (feasible, violation count) and what the plan belongs to
/// (scenario name, origin).
fn compare_identity(plan: &Plan, sc: &Scenario, violations: &[Violation], out: &mut Mismatches) {
    let feasible = violations.is_empty();
    if plan.feasible != feasible {
        out.push(format!(
            "feasible: stated {}, recomputed {feasible}",
            plan.feasible
        ));
    }
    if plan.violations.len() != violations.len() {
        out.push(format!(
            "violations: {} stated, {} recomputed",
            plan.violations.len(),
            violations.len()
        ));
    }
    if plan.scenario != sc.mission.name {
        out.push(format!(
            "scenario: plan is for \"{}\", this is \"{}\"",
            plan.scenario, sc.mission.name
        ));
    }
    // The origin anchors every waypoint on Earth (mission export); 1e-9
    // relative is a few mm, and survives a JSON round trip.
    let (po, so) = (&plan.origin, &sc.origin);
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    if !(same(po.lat_deg, so.lat_deg)
        && same(po.lon_deg, so.lon_deg)
        && same(po.alt_amsl_m, so.alt_amsl_m))
    {
        out.push(format!(
            "origin: plan {:?}, scenario {:?}",
            plan.origin, sc.origin
        ));
    }
}

/// Compares the plan's stated figures with the recomputed ones (1e-6
/// relative): one line per figure that differs, in plan order.
pub fn compare_figures(
    plan: &Plan,
    sc: &Scenario,
    f: &Figures,
    violations: &[Violation],
) -> Vec<String> {
    let mut out = Mismatches(Vec::new());
    compare_powers(plan, f, &mut out);
    compare_users(plan, sc, f, &mut out);
    compare_targets(plan, sc, f, &mut out);
    compare_identity(plan, sc, violations, &mut out);
    out.0
}
