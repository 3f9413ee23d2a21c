//! Cheap proofs that no plan is feasible, tried before anything expensive
//! (`check` and every scheme run them first; issue 18): linear in E, plus
//! one O(E²) spanning tree for E ≤ [`MAX_TREE_TARGETS`]. Each proof holds
//! for every plan the evaluator accepts (limits relaxed by [`SLACK`](super::SLACK),
//! as in the lower bound), and its message states it.
//!
//! 1. E > N: every target needs a sensing slot of its own (C4 with Γ_e = 0
//!    fails any threshold; C5: one target per slot).
//! 2. A target whose threshold needs more slots than `max_sensing_slots`
//!    at the best per-slot SNR that C3 and P_max allow (C4, C6), or
//!    Σ_e n_e > N (C5).
//! 3. The path: the N − Σ n_e flying slots cover at most (N − Σ n_e)·v_max·δt
//!    (C10; sensing slots hover), and the flight must pass through every
//!    target's hover disc (C7, C8): a target whose detour
//!    start → disc → end is longer, or a spanning tree of the gaps between
//!    start, discs and end longer than that (a Hamiltonian path is a
//!    spanning tree).

use super::relax::{down, relaxed, up};
use super::sensing::sensing_part;
use super::tour::{gap, spanning_tree, Disc};
use crate::scenario::Scenario;

/// The spanning tree of proof 3 is computed for at most this many targets
/// (16 million gap evaluations, some 50 ms).
pub const MAX_TREE_TARGETS: usize = 4000;

/// The first cheap proof that `sc` has no feasible plan (see the module
/// documentation), as the sentence the error states; `None` when none of
/// them applies (which proves nothing).
pub fn quick_infeasibility(sc: &Scenario) -> Option<String> {
    let (n, e) = (sc.n_slots(), sc.e());
    if e > n {
        return Some(format!(
            "the scenario has E = {e} targets and each needs a sensing slot of its own \
             (C4: a target never sensed has SNR 0; C5: one target per slot), but N = {n} slots"
        ));
    }
    let rel = relaxed(sc);
    let sensing = sensing_part(sc, &rel);
    for (i, t) in sc.targets.iter().enumerate() {
        let ne = sensing.hover_slots[i];
        if ne as i64 > t.max_sensing_slots {
            return Some(format!(
                "target {}: its SNR threshold {} dB needs {ne} sensing slots even at the best \
                 per-slot SNR that C3 and P_max allow (hovering straight above it), but \
                 max_sensing_slots = {} (C4, C6)",
                t.name, t.snr_min_db, t.max_sensing_slots
            ));
        }
    }
    let n_hover: usize = sensing.hover_slots.iter().sum();
    if n_hover > n {
        return Some(format!(
            "the targets need {n_hover} sensing slots in all at the best per-slot SNR that C3 \
             and P_max allow (C4), one target per slot (C5), but N = {n}"
        ));
    }
    path_out_of_reach(sc, n - n_hover, rel.v_max, rel.eps_dist)
}

/// Proof 3 for `flying` slots at most `v_max` each; `eps` is the distance
/// the evaluator's tolerances can fake.
fn path_out_of_reach(sc: &Scenario, flying: usize, v_max: f64, eps: f64) -> Option<String> {
    let m = &sc.mission;
    let reach = flying as f64 * v_max * sc.dt();
    let fits = |len: f64| down(len - eps) <= reach;
    let tail = |len: f64| {
        format!(
            "is at least {len:.1} m, and at v_max = {} m/s the {flying} slots not spent sensing \
             cover at most {:.1} m (C7, C8, C10)",
            sc.uav.v_max_mps,
            flying as f64 * sc.uav.v_max_mps * sc.dt()
        )
    };
    let (s, t): (Disc, Disc) = ((m.start, 0.0), (m.end, 0.0));
    let discs: Vec<Disc> = sc
        .targets
        .iter()
        .map(|t| (t.position, up(t.hover_radius_m)))
        .collect();
    if discs.is_empty() {
        let len = gap(s, t);
        return (!fits(len)).then(|| {
            format!(
                "the end point {:?} is out of reach within T = {} s: the flight from the start {}",
                m.end,
                m.duration_s,
                tail(len)
            )
        });
    }
    for (i, d) in discs.iter().enumerate() {
        let len = gap(s, *d) + gap(*d, t);
        if !fits(len) {
            let tg = &sc.targets[i];
            return Some(format!(
                "target {} at {:?} is out of reach within T = {} s: the path start → its hover \
                 disc → end {}",
                tg.name,
                tg.position,
                m.duration_s,
                tail(len)
            ));
        }
    }
    if discs.len() <= MAX_TREE_TARGETS {
        let len = spanning_tree(s, t, &discs);
        if !fits(len) {
            return Some(format!(
                "the end point {:?} is out of reach within T = {} s: the shortest path from the \
                 start through the hover discs of all {} targets to the end (at least a \
                 minimum spanning tree of the gaps between them) {}",
                m.end,
                m.duration_s,
                discs.len(),
                tail(len)
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    fn many_targets(sc: &Scenario, e: usize) -> Scenario {
        let mut sc = sc.clone();
        let t0 = sc.targets[0].clone();
        sc.targets = (0..e)
            .map(|i| crate::scenario::Target {
                name: format!("t{i}"),
                position: [(i % 50) as f64 * 8.0, (i / 50) as f64 * 8.0],
                ..t0.clone()
            })
            .collect();
        sc
    }

    #[test]
    fn the_bundled_scenario_has_no_cheap_proof() {
        assert_eq!(quick_infeasibility(&fig3()), None);
        // Without targets either.
        assert_eq!(quick_infeasibility(&fig3().without_targets()), None);
    }

    #[test]
    fn more_targets_than_slots_is_proven_at_once() {
        // 2000 targets in N = 55 slots.
        let sc = many_targets(&fig3(), 2000);
        let t = std::time::Instant::now();
        let why = quick_infeasibility(&sc).expect("a proof");
        assert!(t.elapsed() < std::time::Duration::from_secs(1));
        assert!(
            why.contains("E = 2000 targets") && why.contains("N = 55"),
            "{why}"
        );
    }

    #[test]
    fn too_many_sensing_slots_in_all() {
        // 10 dB needs 2 slots each (⌈10/5.129⌉, see bound::tests); 30 targets
        // need 60 > 55 slots, though 30 ≤ 55.
        let mut sc = many_targets(&fig3(), 30);
        for t in &mut sc.targets {
            t.snr_min_db = 10.0;
        }
        let why = quick_infeasibility(&sc).expect("a proof");
        assert!(
            why.contains("need 60 sensing slots") && why.contains("N = 55"),
            "{why}"
        );
        // 30 dB needs ~195 slots per target, more than max_sensing_slots = 5.
        let mut sc = fig3();
        sc.targets[1].snr_min_db = 30.0;
        let why = quick_infeasibility(&sc).expect("a proof");
        assert!(
            why.starts_with("target t2: its SNR threshold 30 dB"),
            "{why}"
        );
        assert!(why.contains("max_sensing_slots = 5"), "{why}");
    }

    #[test]
    fn paths_out_of_reach() {
        // t2 moved to (350, −800): start → its disc → end ≥ 1087.0 + 1049.8 =
        // 2136.8 m; 53 flying slots at 15 m/s cover 795 m. t1 alone (447 m) fits.
        let mut sc = fig3();
        sc.targets[1].position = [350.0, -800.0];
        let why = quick_infeasibility(&sc).expect("a proof");
        assert!(
            why.starts_with("target t2 at [350.0, -800.0] is out of reach within T = 55 s"),
            "{why}"
        );
        assert!(
            why.contains("at least 2136.") && why.contains("at most 795.0 m"),
            "{why}"
        );
        // No target, the end 2 km away: 2000 m > 55 · 15 = 825 m.
        let mut sc = fig3().without_targets();
        sc.mission.end = [2050.0, 250.0];
        let why = quick_infeasibility(&sc).expect("a proof");
        assert!(
            why.contains("end point [2050.0, 250.0] is out of reach"),
            "{why}"
        );
        assert!(
            why.contains("at least 2000.0 m") && why.contains("825.0 m"),
            "{why}"
        );
        // 40 targets on a circle of radius 10 m around start = end, hover
        // radius 0.5 m: each detour is 2·9.5 = 19 m, but the spanning tree is
        // 9.5 + 39·(2·10·sin(π/40) − 1) = 31.7 m; 15 flying slots at 1.8 m/s
        // cover 27 m.
        let mut sc = many_targets(&fig3(), 40);
        sc.mission.start = [0.0, 0.0];
        sc.mission.end = [0.0, 0.0];
        sc.uav.v_max_mps = 1.8;
        for (i, t) in sc.targets.iter_mut().enumerate() {
            let a = std::f64::consts::TAU * i as f64 / 40.0;
            t.position = [10.0 * a.cos(), 10.0 * a.sin()];
            t.hover_radius_m = 0.5;
        }
        let why = quick_infeasibility(&sc).expect("a proof");
        assert!(
            why.contains("spanning tree") && why.contains("at least 31."),
            "{why}"
        );
        // At 2.2 m/s (33 m) nothing is proven.
        sc.uav.v_max_mps = 2.2;
        assert_eq!(quick_infeasibility(&sc), None);
    }
}
