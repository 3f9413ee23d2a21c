//! [`Violation`] and the [`Constraint`] it breaks: the typed verdict of the
//! evaluator. The text (`Display`) is what `plan.json`'s `violations` and the
//! CLI print; code matches on [`Constraint`], never on the text.

use std::fmt;

/// A constraint of P1 (the paper's C1–C11, with errata) or of the plan's
/// frame (start, end), as the evaluator checks it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Constraint {
    /// C1: Σ_k ‖w_k\[n\]‖² ≤ P_max in every slot n.
    TransmitPower,
    /// C2: user `user`'s (0-based) average rate (1/N) Σ_n log2(1 + γ_k\[n\]) ≥ R_min^k.
    Rate {
        /// Index of the user in the scenario.
        user: usize,
    },
    /// C3: ‖Σ_k w_k w_kᴴ − R_d‖_F ≤ ε in a sensing slot (the beampattern).
    Beampattern,
    /// C4: target `target`'s (0-based) accumulated sensing SNR Γ_e ≥ SNR_e^th.
    SensingSnr {
        /// Index of the target in the scenario.
        target: usize,
    },
    /// C5: at most one target per slot (on the plan's stated schedule).
    OneTargetPerSlot,
    /// C6: target `target`'s (0-based) sensing slots ≤ N_s^max.
    SensingSlots {
        /// Index of the target in the scenario.
        target: usize,
    },
    /// C7: a sensing slot is within the hover radius D of its target
    /// (horizontal distance, erratum 6).
    HoverRadius,
    /// C8 and the slots' bookkeeping: q\[n\] = q\[n−1\] + v\[n\]·δt (erratum 7),
    /// slots numbered 1..N, finite positions and velocities, the plan's
    /// start/end equal to the scenario's.
    Kinematics,
    /// C9: ‖v\[n+1\] − v\[n\]‖ ≤ a_max·δt, and from / to rest when the scenario says so.
    Acceleration,
    /// C10: ‖v\[n\]‖ ≤ v_max.
    Speed,
    /// C10 in a sensing slot: (1 − Σ_e α_e,n)·v_max = 0, the UAV hovers (v = 0).
    HoverAtRest,
    /// C11: the sensing indicator names a target of the scenario.
    SensingIndicator,
    /// The first slot starts at the scenario's start q_I.
    Start,
    /// The last slot ends at the scenario's end q_F.
    End,
}

impl Constraint {
    /// The name the violation text starts with: `C1`..`C11`, `kinematics`,
    /// `start` or `end` (the same for every user or target).
    pub fn name(self) -> &'static str {
        match self {
            Constraint::TransmitPower => "C1",
            Constraint::Rate { .. } => "C2",
            Constraint::Beampattern => "C3",
            Constraint::SensingSnr { .. } => "C4",
            Constraint::OneTargetPerSlot => "C5",
            Constraint::SensingSlots { .. } => "C6",
            Constraint::HoverRadius => "C7",
            Constraint::Kinematics => "kinematics",
            Constraint::Acceleration => "C9",
            Constraint::Speed | Constraint::HoverAtRest => "C10",
            Constraint::SensingIndicator => "C11",
            Constraint::Start => "start",
            Constraint::End => "end",
        }
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One violated constraint.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Which constraint.
    pub constraint: Constraint,
    /// What is wrong, with the numbers.
    pub message: String,
}

impl Violation {
    /// A violation of `constraint`.
    pub fn new(constraint: Constraint, message: String) -> Violation {
        Violation {
            constraint,
            message,
        }
    }
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.constraint, self.message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_the_paper_name_then_the_message() {
        let v = Violation::new(
            Constraint::SensingSnr { target: 1 },
            "target t2: SNR -1.3 dB < 0 dB".into(),
        );
        assert_eq!(v.to_string(), "C4 target t2: SNR -1.3 dB < 0 dB");
        assert_eq!(Constraint::HoverAtRest.to_string(), "C10");
        assert_eq!(Constraint::Speed.to_string(), "C10");
        assert_eq!(Constraint::Kinematics.to_string(), "kinematics");
        assert_eq!(Constraint::Rate { user: 3 }.to_string(), "C2");
    }
}
