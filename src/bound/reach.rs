//! Reachability proofs: a target whose hover disc (C7) cannot be visited on
//! the way from the start to the end within the N slots, at v_max (C10),
//! with its sensing slots spent hovering (C4, C6). Each proof ignores every
//! other target, so it names exactly the targets that are out of reach on
//! their own.

use super::relax::{up, Relaxed};
use super::tour::{min_tour_length, Disc};
use crate::scenario::Scenario;

/// The fewest slots in which a path of `len` m can be flown at ≤ v_max
/// (C10): ⌈len / (v_max·δt)⌉, rounded so that a float error can only lower it.
pub(crate) fn min_flying_slots(len: f64, v_max: f64, dt: f64) -> usize {
    if len <= 0.0 {
        return 0;
    }
    (len / (v_max * dt) * (1.0 - 1e-12)).ceil() as usize
}

/// One sentence per target (with n_e > 0 hover slots) that cannot be
/// reached: start → its hover disc → end is at least L_e m long (the
/// shortest such path, [`min_tour_length`] with one disc), which takes at
/// least ⌈L_e / (v_max·δt)⌉ flying slots, and with its n_e hover slots that
/// is more than N.
pub(crate) fn unreachable_targets(
    sc: &Scenario,
    rel: &Relaxed,
    hover_slots: &[usize],
) -> Vec<String> {
    let n = sc.n_slots();
    let dt = sc.dt();
    sc.targets
        .iter()
        .zip(hover_slots)
        .filter(|(_, &ne)| ne > 0)
        .filter_map(|(t, &ne)| {
            let disc: Disc = (t.position, up(t.hover_radius_m));
            let (len, _) = min_tour_length(sc.mission.start, sc.mission.end, &[disc]);
            let len = (len - rel.eps_dist).max(0.0);
            let slots = min_flying_slots(len, rel.v_max, dt);
            (slots + ne > n).then(|| {
                format!(
                    "target {} at {:?} is out of reach within T = {} s: start → its hover disc \
                     (radius {} m) → end is ≥ {len:.1} m, ≥ {slots} slots at v_max = {} m/s, \
                     plus {ne} sensing slot(s), N = {n} (C4, C7, C8, C10)",
                    t.name, t.position, sc.mission.duration_s, t.hover_radius_m, sc.uav.v_max_mps
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bound::relax::relaxed;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn min_flying_slots_rounds_up_but_not_on_exact_multiples() {
        // 30 m at 15 m/s in 1 s slots: exactly 2; 30.1 m: 3; 0 m: 0.
        assert_eq!(min_flying_slots(30.0, 15.0, 1.0), 2);
        assert_eq!(min_flying_slots(30.1, 15.0, 1.0), 3);
        assert_eq!(min_flying_slots(0.0, 15.0, 1.0), 0);
    }

    #[test]
    fn a_target_far_off_the_route_is_named_alone() {
        // t2 moved to (350, −800): start (50, 250) → disc → end (450, 250) is
        // at least √(300² + 1050²) + √(100² + 1050²) − 2·5 = 1092.0 + 1054.8 − 10
        // ≈ 2136.8 m: ≥ 143 slots at 15 m/s > 55 − 1.
        let mut sc = fig3();
        sc.targets[1].position = [350.0, -800.0];
        let rel = relaxed(&sc);
        let why = unreachable_targets(&sc, &rel, &[1, 1]);
        assert_eq!(why.len(), 1, "{why:?}");
        assert!(
            why[0].starts_with("target t2 at [350.0, -800.0] is out of reach within T = 55 s"),
            "{}",
            why[0]
        );
        assert!(why[0].contains("v_max = 15 m/s"), "{}", why[0]);
        // On paper-fig3 itself every target is within reach.
        let sc = fig3();
        assert!(unreachable_targets(&sc, &relaxed(&sc), &[1, 1]).is_empty());
    }

    #[test]
    fn a_target_with_no_hover_slot_is_never_named() {
        let mut sc = fig3();
        sc.targets[1].position = [350.0, -800.0];
        let rel = relaxed(&sc);
        assert!(unreachable_targets(&sc, &rel, &[1, 0]).is_empty());
    }
}
