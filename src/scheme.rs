//! [`Scheme`]: which planner made (or is to make) a plan. At the bottom of
//! the layer order, beside [`crate::observe`], so that progress events and
//! plans can name it.

use serde::{Deserialize, Serialize};

/// A planning scheme; its [`Scheme::name`] is the plan's `scheme` string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// The paper's Algorithm 1: P2 and P4 alternated from the better initial point.
    Proposed,
    /// Baseline 1 of Section IV: fixed shortest path via users and targets, P2 beams.
    Baseline1,
    /// Baseline 2 of Section IV: v_max arcs, zero-forcing beams, dedicated sensing beam.
    Baseline2,
    /// The feasible heuristic plan: shortest path via the targets, hover, cruise.
    Heuristic,
    /// Algorithm 1 after an outer search over target order, hover slot counts
    /// and hover timing; never worse than proposed.
    Best,
}

impl Scheme {
    /// Every scheme, in the order the documentation lists them.
    pub const ALL: [Scheme; 5] = [
        Scheme::Proposed,
        Scheme::Baseline1,
        Scheme::Baseline2,
        Scheme::Heuristic,
        Scheme::Best,
    ];

    /// The paper's three schemes (`plan --scheme all`, the figures).
    pub const PAPER: [Scheme; 3] = [Scheme::Proposed, Scheme::Baseline1, Scheme::Baseline2];

    /// The name on the command line and in `plan.json` (`"proposed"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Proposed => "proposed",
            Scheme::Baseline1 => "baseline1",
            Scheme::Baseline2 => "baseline2",
            Scheme::Heuristic => "heuristic",
            Scheme::Best => "best",
        }
    }
}

impl std::fmt::Display for Scheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn names_agree_with_clap_and_serde() {
        for s in Scheme::ALL {
            let clap_name = s.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(clap_name, s.name());
            assert_eq!(
                serde_json::to_string(&s).unwrap(),
                format!("\"{}\"", s.name())
            );
        }
    }
}
