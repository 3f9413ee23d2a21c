//! P2 solved end to end on small instances with closed-form answers.

use num_complex::Complex64;

use crate::decision::Decision;
use crate::error::{Error, SolverFailure};
use crate::model::channel::{sinr, user_channel};
use crate::model::sensing::desired_covariance;
use crate::model::{CMat, CVec};
use crate::observe::{Event, Observer, Silent};
use crate::optimize::p2::geometry::{forced_candidates, geometry};
use crate::optimize::p2::{solve_p2, P2Options};
use crate::optimize::termination::Termination;
use crate::scenario::Scenario;

fn scenario(users: &[([f64; 2], f64)], targets: bool, n: usize) -> Scenario {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/missions/paper-fig3.toml"
    ))
    .unwrap();
    let mut sc = Scenario::from_toml_str(&text, std::path::Path::new("paper-fig3.toml")).unwrap();
    sc.mission.duration_s = n as f64;
    sc.users = users
        .iter()
        .enumerate()
        .map(|(i, (p, r))| crate::scenario::User {
            name: format!("u{}", i + 1),
            position: *p,
            min_rate_bps_hz: *r,
        })
        .collect();
    if !targets {
        sc.targets.clear();
    }
    sc
}

/// A hovering "trajectory" at q for n slots with zero beams of M entries.
fn hover_decision(sc: &Scenario, q: [f64; 2], n: usize) -> Decision {
    let m = sc.m();
    Decision {
        positions: vec![q; n],
        velocities: vec![[0.0, 0.0]; n],
        sensing: vec![None; n],
        beams: vec![vec![CVec::from_element(m, Complex64::new(1e-4, 0.0)); sc.k()]; n],
        sensing_beams: vec![None; n],
    }
}

/// P2's options for the closed-form checks of the beams: the SCA stops on
/// the whole objective's relative change (1e-6 by default), and here the
/// transmit part is ~1e-8 of the hovering UAV's ~170 W, so a check of the
/// powers themselves needs a tolerance of ~1e-12 of the whole (~1e-4 of
/// the transmit part).
fn transmit_accurate() -> P2Options {
    P2Options {
        rel_tol: 1e-12,
        ..P2Options::default()
    }
}

#[test]
fn one_user_identical_slots_closed_form() {
    // One user, no interference, 4 identical slots at q: by concavity of log the
    // optimum spends equal power per slot with log2(1 + P‖h‖²/σ²) = R, so
    // P = (2^R − 1)·σ²/‖h‖². Here R = 1: P = σ²/‖h‖²; user at horizontal
    // distance 30 m, H = 40 → d = 50 m, ‖h‖² = M β₀²/d² = 6·1e-6/2500 = 2.4e-9,
    // σ² = 1e-14 W → P = 4.1667e-6 W per slot.
    let sc = scenario(&[([30.0, 0.0], 1.0)], false, 4);
    let d = hover_decision(&sc, [0.0, 0.0], 4);
    let r = solve_p2(&sc, &d, &transmit_accurate(), &Silent).unwrap();
    let want = (2f64.powf(1.0) - 1.0) * 1e-14 / 2.4e-9;
    for (n, ws) in r.covariances.iter().enumerate() {
        let p: f64 = (0..6).map(|i| ws[0][(i, i)].re).sum();
        assert!((p - want).abs() <= 1e-4 * want, "slot {n}: {p} vs {want}");
    }
    assert!(r.rank_one_worst_ratio > 0.999);
}

/// Trace of a complex matrix (real part).
fn tr(w: &CMat) -> f64 {
    (0..w.nrows()).map(|i| w[(i, i)].re).sum()
}

#[test]
fn two_orthogonal_users_decouple_into_single_user_answers() {
    // Half-wavelength ULA: a_m = exp(jπ m cosθ), m = 0..M−1, so
    // a₁ᴴa₂ = Σ_m exp(jπ m (c₂ − c₁)) = 0 iff M(c₂ − c₁)/2 is a non-zero
    // integer (mod M): with M = 6, c₂ − c₁ = −1/3 works. Hover at (0, 0),
    // H = 40: user 1 straight below (c₁ = 1, d₁ = 40 m), user 2 at
    // r = H·√(1/c₂² − 1) = 40·√(9/4 − 1) = 20√5 = 44.72 m (c₂ = 2/3, d₂ = 60 m).
    // With h₁ ⟂ h₂, W_k = P_k h_k h_kᴴ/‖h_k‖² causes no interference, and
    // interference only lowers an SINR, so each user needs exactly its
    // single-user power (2^R − 1)σ²/‖h_k‖² per slot (R = 1, σ² = 1e-14 W):
    // ‖h₁‖² = M β₀²/d₁² = 6e-6/1600 = 3.75e-9  → P₁ = 2.6667e-6 W,
    // ‖h₂‖² = 6e-6/3600 = 1.6667e-9            → P₂ = 6.0e-6 W.
    let r2 = 20.0 * 5f64.sqrt();
    let sc = scenario(&[([0.0, 0.0], 1.0), ([r2, 0.0], 1.0)], false, 4);
    let q = [0.0, 0.0];
    let h1 = user_channel(q, [0.0, 0.0], 40.0, 6, 0.5, sc.beta0());
    let h2 = user_channel(q, [r2, 0.0], 40.0, 6, 0.5, sc.beta0());
    let overlap = h1.dotc(&h2).norm() / (h1.norm() * h2.norm());
    assert!(overlap <= 1e-9, "channels not orthogonal: {overlap}");
    assert!((h1.norm_squared() - 3.75e-9).abs() <= 1e-9 * 3.75e-9);
    let d = hover_decision(&sc, q, 4);
    let r = solve_p2(&sc, &d, &transmit_accurate(), &Silent).unwrap();
    let want = [1e-14 * 1600.0 / 6e-6, 1e-14 * 3600.0 / 6e-6];
    for (n, ws) in r.covariances.iter().enumerate() {
        for (k, w) in ws.iter().enumerate() {
            let p = tr(w);
            assert!(
                (p - want[k]).abs() <= 1e-4 * want[k],
                "slot {n}, user {k}: {p} vs {want:?}"
            );
        }
    }
    // The extracted beams keep the users apart as well: each user's rate
    // in every slot is R = 1 (SINR 1) with its own power.
    for (n, bs) in r.decision.beams.iter().enumerate() {
        for (k, h) in [&h1, &h2].into_iter().enumerate() {
            let g = sinr(h, bs, k, None, 1e-14);
            assert!(g >= 1.0 - 1e-4, "slot {n}, user {k}: SINR {g}");
            let p = bs[k].norm_squared();
            assert!(
                (p - want[k]).abs() <= 1e-4 * want[k],
                "slot {n}, user {k}: {p}"
            );
        }
    }
}

#[test]
fn sensing_slot_meets_c3_and_c4() {
    // One slot hovering straight above target t1 (150, 150), sensing it
    // (α starts at 1, as the heuristic's hover slot), one user 30 m away
    // (R = 1). R_d = (P_d/M) a₀a₀ᴴ, P_d = 1 W, M = 6.
    // C3: min Tr(W) over ‖W − R_d‖_F ≤ 0.1·P_d, W ⪰ 0 is W = 0.9·R_d (R_d is
    // rank one, so any component off a₀ must be ⪰ 0 and only adds trace):
    // Tr = 0.9 W, ‖W − R_d‖_F = 0.1 W (C3 binds).
    // The user comes for free: |a₀ᴴa_u|² = (sin(0.6π)/sin(0.1π))² = 9.47 at
    // cos θ = 0.8, so its SNR from 0.9·R_d is 4e-10·0.15·9.47/1e-14 = 5.7e4 ≫ 1.
    // C4: SNR = 0.9·ϑβ₀² P_d M/(16π H⁴ σ_e²) = 0.9·4.66274 = 4.196 ≥ 1 (0 dB).
    // Expected: α = 1, Σ_k Tr W_k = 0.9 W (1e-4 relative),
    // ‖Σ_k W_k − R_d‖_F ≤ 0.1·P_d (1e-6 relative) and SNR ≥ 1, for the SDP's W
    // and for the extracted beams plus the sensing beam alike.
    let mut sc = scenario(&[([180.0, 150.0], 1.0)], true, 1);
    sc.targets.truncate(1);
    let q = sc.targets[0].position;
    let mut d = hover_decision(&sc, q, 1);
    d.sensing = vec![Some(0)];
    let r = solve_p2(&sc, &d, &P2Options::default(), &Silent).unwrap();
    assert_eq!(r.decision.sensing, vec![Some(0)]);
    let m = sc.m();
    let r_d = desired_covariance(m, 0.5, sc.p_d_w());
    let bound = 0.1 * sc.p_d_w() * (1.0 + 1e-6);
    let th = 1.0;
    let snr = |cov: &CMat| {
        crate::model::sensing::sensing_snr(
            q,
            q,
            40.0,
            m,
            0.5,
            1.0,
            sc.beta0(),
            sc.sensing_noise_w(),
            cov,
        )
    };
    let sdp: CMat = r.covariances[0]
        .iter()
        .fold(CMat::zeros(m, m), |acc, w| acc + w);
    let mut beams: CMat = r.decision.beams[0]
        .iter()
        .fold(CMat::zeros(m, m), |acc, w| acc + w * w.adjoint());
    if let Some(s) = &r.decision.sensing_beams[0] {
        beams += s * s.adjoint();
    }
    assert!((tr(&sdp) - 0.9).abs() <= 1e-4 * 0.9, "Tr ΣW = {}", tr(&sdp));
    for (what, cov) in [("SDP", &sdp), ("extracted", &beams)] {
        let dev = crate::model::sensing::frobenius(&(cov - &r_d));
        assert!(dev <= bound, "{what}: ‖ΣW − R_d‖_F = {dev} > {bound}");
        let g = snr(cov);
        assert!(g >= th * (1.0 - 1e-6), "{what}: SNR {g} < {th}");
    }
    assert!(r.randomised_slots.is_empty(), "{:?}", r.randomised_slots);
}

#[test]
fn fractional_alpha_is_an_error_not_a_dropped_target() {
    // Two hover slots above t1 (one is enough: no presolve α = 1), and
    // the SCA starts from αᵗ = 0 (no sensing in the start point). C4
    // (SNR ≥ 1) then only needs Σα ≥ 1/(4.66274·1.1) = 0.195 (W̃ ⪯ W near
    // 1.1·α R_d), and the penalty τ(1 − 2αᵗ)α is positive for αᵗ < ½, so
    // every round keeps α at a fractional floor: P2 must say so, not
    // return a schedule without the target (α < ½ rounds to "not
    // sensed", breaking C4).
    let mut sc = scenario(&[([180.0, 150.0], 1.0)], true, 2);
    sc.targets.truncate(1);
    let d = hover_decision(&sc, sc.targets[0].position, 2);
    match solve_p2(&sc, &d, &P2Options::default(), &Silent) {
        Err(Error::Solver(SolverFailure::Forms { failures })) => {
            // Some form's failure is the fractional α of t1 (the forms
            // without the sensing slots' rate rows are infeasible here:
            // both slots may sense, so no slot carries a rate).
            let fractional: Vec<_> = failures
                .iter()
                .filter_map(|ff| match &ff.error {
                    Error::Solver(SolverFailure::FractionalSchedule { fractional, .. }) => {
                        Some(fractional)
                    }
                    _ => None,
                })
                .collect();
            assert!(!fractional.is_empty(), "{failures:?}");
            // Slot 2 at α ≈ 0.195 (the floor above), target t1 by name.
            for f in &fractional {
                assert!(!f.is_empty());
                for a in f.iter() {
                    assert_eq!(a.target, "t1", "{f:?}");
                    assert!(a.alpha > 1e-4 && a.alpha < 1.0 - 1e-4, "{f:?}");
                }
            }
        }
        other => panic!("expected a non-binary α error, got {other:?}"),
    }
}

#[test]
fn single_needed_candidate_is_forced_to_sense() {
    // One hover slot above t1, which needs one (hover_slots = 1): the
    // presolve fixes α = 1 even though the SCA starts from αᵗ = 0, so
    // the slot senses t1 and C4 holds (SNR ≥ 1 = 0 dB).
    let mut sc = scenario(&[([180.0, 150.0], 1.0)], true, 1);
    sc.targets.truncate(1);
    let d = hover_decision(&sc, sc.targets[0].position, 1);
    let geo = geometry(&sc, &d.positions, &d.velocities);
    assert_eq!(forced_candidates(&sc, &geo), vec![true]);
    let r = solve_p2(&sc, &d, &P2Options::default(), &Silent).unwrap();
    assert_eq!(r.decision.sensing, vec![Some(0)]);
    let (_, ev) = crate::decision::finish_plan(&sc, "test", &r.decision).unwrap();
    // A hover "trajectory" is no mission (start and end are elsewhere);
    // every other constraint holds.
    let other: Vec<_> = ev
        .violations
        .iter()
        .filter(|v| {
            !matches!(
                v.constraint,
                crate::evaluate::Constraint::Start | crate::evaluate::Constraint::End
            )
        })
        .collect();
    assert!(other.is_empty(), "{other:?}");
}

#[test]
fn unreachable_rate_is_infeasible_naming_the_user() {
    // u2 asks for 40 bps/Hz. Even all of P_max = 10 W on u2 alone, 30 m
    // from the hover point (d = 50 m, ‖h‖² = 6e-6/2500 = 2.4e-9), gives
    // log2(1 + 10·2.4e-9/1e-14) = log2(2.4e6 + 1) = 21.19 bps/Hz < 40:
    // Error::NotFound (this trajectory, not a proof) naming u2 (and not u1, whose 1 bps/Hz is reachable).
    let sc = scenario(&[([-30.0, 0.0], 1.0), ([30.0, 0.0], 40.0)], false, 3);
    let d = hover_decision(&sc, [0.0, 0.0], 3);
    match solve_p2(&sc, &d, &P2Options::default(), &Silent) {
        Err(Error::NotFound(msg)) => {
            assert!(msg.contains("user u2"), "{msg}");
            assert!(!msg.contains("u1"), "{msg}");
            assert!(msg.contains("21.19"), "{msg}");
        }
        other => panic!("expected Error::NotFound, got {other:?}"),
    }
}

/// Stops the solve after the first event it sees, and counts the events.
#[derive(Default)]
struct StopAfterFirst(std::sync::Mutex<Vec<Event>>);

impl Observer for StopAfterFirst {
    fn observe(&self, event: &Event) {
        self.0.lock().unwrap().push(event.clone());
    }
    fn should_stop(&self) -> bool {
        !self.0.lock().unwrap().is_empty()
    }
}

#[test]
fn cancelled_observer_stops_p2_with_cancelled() {
    // The instance of one_user_identical_slots_closed_form: its SCA needs
    // more than one round (the first round's change against ∞ never
    // converges). The observer asks to stop after round 1's event, so the
    // solve ends with Error::Cancelled (no other form is tried, no partial
    // result), having reported exactly that one round.
    let sc = scenario(&[([30.0, 0.0], 1.0)], false, 4);
    let d = hover_decision(&sc, [0.0, 0.0], 4);
    let obs = StopAfterFirst::default();
    match solve_p2(&sc, &d, &P2Options::default(), &obs) {
        Err(Error::Cancelled) => {}
        other => panic!("expected Error::Cancelled, got {other:?}"),
    }
    let seen = obs.0.lock().unwrap();
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert!(
        matches!(seen[0], Event::ScaRound { round: 1, residual, .. } if residual.is_infinite()),
        "{seen:?}"
    );
}

#[test]
fn rounds_are_reported_and_the_loop_says_why_it_stopped() {
    // The same instance without cancellation: one ScaRound event per
    // recorded round, in order, and the loop converged (the closed-form
    // optimum is reached well within 30 rounds).
    let sc = scenario(&[([30.0, 0.0], 1.0)], false, 4);
    let d = hover_decision(&sc, [0.0, 0.0], 4);
    let seen = std::sync::Mutex::new(Vec::new());
    let obs = crate::observe::FnObserver::new(|e: &Event| seen.lock().unwrap().push(e.clone()));
    let r = solve_p2(&sc, &d, &P2Options::default(), &obs).unwrap();
    assert_eq!(r.termination, Termination::Converged);
    let seen = seen.lock().unwrap();
    assert_eq!(seen.len(), r.rounds.len());
    for (i, (e, round)) in seen.iter().zip(&r.rounds).enumerate() {
        match e {
            Event::ScaRound {
                round: k,
                objective_w,
                ..
            } => {
                assert_eq!(*k, i + 1);
                assert_eq!(*objective_w, round.objective_w);
            }
            other => panic!("unexpected event {other:?}"),
        }
    }
}
