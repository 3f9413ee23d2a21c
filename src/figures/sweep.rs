//! The sensing-SNR sweep of Fig. 3(c): the thresholds (`--snr-db
//! FROM:TO:STEP`) and the table of average powers it yields.

use std::fmt;
use std::str::FromStr;

use crate::error::Result;

/// Most points one sweep may have.
pub const MAX_SWEEP_POINTS: usize = 1000;

/// SNR_e^th values (C4) in dB: FROM, FROM+STEP, … up to and including TO
/// when TO is on the grid (within 1e-9 of a step), else the last grid point
/// below TO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnrSweep {
    /// The first threshold, dB.
    pub from_db: f64,
    /// The last threshold (when on the grid), dB.
    pub to_db: f64,
    /// The step, dB (> 0).
    pub step_db: f64,
}

impl Default for SnrSweep {
    /// The paper's Fig. 3(c): 0 to 12 dB in 2 dB steps.
    fn default() -> Self {
        SnrSweep {
            from_db: 0.0,
            to_db: 12.0,
            step_db: 2.0,
        }
    }
}

impl SnrSweep {
    /// Number of grid steps from FROM to the last point.
    fn steps(&self) -> usize {
        ((self.to_db - self.from_db) / self.step_db + 1e-9).floor() as usize
    }

    /// The thresholds in dB, each FROM + i·STEP rounded to 1e-9 dB (so
    /// 0:0.3:0.1 gives 0.3, not 0.30000000000000004).
    pub fn points(&self) -> Vec<f64> {
        (0..=self.steps())
            .map(|i| ((self.from_db + i as f64 * self.step_db) * 1e9).round() / 1e9)
            .collect()
    }
}

impl fmt::Display for SnrSweep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.from_db, self.to_db, self.step_db)
    }
}

impl FromStr for SnrSweep {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let [from, to, step] = parts.as_slice() else {
            return Err(format!(
                "`{s}` is not FROM:TO:STEP (three numbers of dB separated by ':', e.g. 0:12:2)"
            ));
        };
        let number = |what: &str, p: &str| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{what} `{p}` in `{s}` is not a finite number of dB"))
        };
        let sweep = SnrSweep {
            from_db: number("FROM", from)?,
            to_db: number("TO", to)?,
            step_db: number("STEP", step)?,
        };
        if sweep.step_db <= 0.0 {
            return Err(format!("STEP in `{s}` must be > 0 dB"));
        }
        if sweep.to_db < sweep.from_db {
            return Err(format!("TO in `{s}` must be >= FROM"));
        }
        let n = (sweep.to_db - sweep.from_db) / sweep.step_db + 1.0;
        if n > MAX_SWEEP_POINTS as f64 {
            return Err(format!(
                "`{s}` has {} points, more than {MAX_SWEEP_POINTS}",
                n.floor()
            ));
        }
        Ok(sweep)
    }
}

/// Average power (objective of P1, W) of each scheme at each threshold of a
/// sweep, or the short reason a point has no plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerSweep {
    /// The thresholds, dB.
    pub snr_db: Vec<f64>,
    /// The schemes' names, one column each.
    pub schemes: Vec<String>,
    /// `average_power_w[s][i]`: scheme `schemes[s]` at `snr_db[i]`.
    pub average_power_w: Vec<Vec<Result<f64, String>>>,
}

impl PowerSweep {
    /// The CSV of Fig. 3(c) (`shared/spec/cli.md`): header `snr_db` then one
    /// column per scheme; one row per threshold; average power in W; an
    /// empty cell where the scheme has no plan (infeasible or failed).
    pub fn csv_records(&self) -> Vec<Vec<String>> {
        let mut rows = vec![std::iter::once("snr_db".to_string())
            .chain(self.schemes.iter().cloned())
            .collect::<Vec<_>>()];
        for (i, db) in self.snr_db.iter().enumerate() {
            let mut row = vec![super::num(*db)];
            for col in &self.average_power_w {
                row.push(match col.get(i) {
                    Some(Ok(p)) => super::num(*p),
                    _ => String::new(),
                });
            }
            rows.push(row);
        }
        rows
    }

    /// One line per scheme and reason with the thresholds that have no plan,
    /// e.g. `baseline1: no plan at 14, 16 dB (infeasible)`.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        for (scheme, col) in self.schemes.iter().zip(&self.average_power_w) {
            let mut reasons: Vec<(&str, Vec<String>)> = Vec::new();
            for (db, r) in self.snr_db.iter().zip(col) {
                if let Err(why) = r {
                    match reasons.iter_mut().find(|(w, _)| *w == why.as_str()) {
                        Some((_, dbs)) => dbs.push(super::num(*db)),
                        None => reasons.push((why.as_str(), vec![super::num(*db)])),
                    }
                }
            }
            for (why, dbs) in reasons {
                notes.push(format!(
                    "{scheme}: no plan at {} dB ({why})",
                    dbs.join(", ")
                ));
            }
        }
        notes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::csv_bytes;

    fn parse(s: &str) -> Result<Vec<f64>, String> {
        s.parse::<SnrSweep>().map(|w| w.points())
    }

    #[test]
    fn default_is_the_papers_sweep() {
        // Fig. 3(c): 0, 2, …, 12 dB, seven points.
        assert_eq!(
            SnrSweep::default().points(),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
        );
        assert_eq!("0:12:2".parse::<SnrSweep>(), Ok(SnrSweep::default()));
        assert_eq!(SnrSweep::default().to_string(), "0:12:2");
    }

    #[test]
    fn grids_include_to_when_on_the_grid() {
        assert_eq!(parse("0:4:2"), Ok(vec![0.0, 2.0, 4.0]));
        // Negative thresholds and a single point.
        assert_eq!(parse("-4:0:2"), Ok(vec![-4.0, -2.0, 0.0]));
        assert_eq!(parse("6:6:1"), Ok(vec![6.0]));
        // TO off the grid: 0, 2, 4 (6 > 5).
        assert_eq!(parse("0:5:2"), Ok(vec![0.0, 2.0, 4.0]));
        // 0.1 steps: 3 · 0.1 = 0.30000000000000004 in f64, rounded to 0.3;
        // 0.3 / 0.1 = 2.9999999999999996 still counts as three steps.
        assert_eq!(parse("0:0.3:0.1"), Ok(vec![0.0, 0.1, 0.2, 0.3]));
        assert_eq!(parse(" 1 : 2 : 0.5 "), Ok(vec![1.0, 1.5, 2.0]));
    }

    #[test]
    fn bad_sweeps_say_what_is_wrong() {
        let err = |s: &str| parse(s).expect_err(s);
        assert!(err("0:12").contains("is not FROM:TO:STEP"));
        assert!(err("0:12:2:1").contains("is not FROM:TO:STEP"));
        assert!(err("").contains("is not FROM:TO:STEP"));
        assert!(err("a:12:2").contains("FROM `a`"));
        assert!(err("0:inf:2").contains("TO `inf`"));
        assert!(err("0:12:NaN").contains("STEP `NaN`"));
        assert!(err("0:12:0").contains("STEP in `0:12:0` must be > 0"));
        assert!(err("0:12:-2").contains("must be > 0"));
        assert!(err("12:0:2").contains("TO in `12:0:2` must be >= FROM"));
        // 0:1000:0.5 has 2001 points.
        assert!(err("0:1000:0.5").contains("2001 points, more than 1000"));
        // 0:999:1 has exactly 1000: allowed.
        assert_eq!(parse("0:999:1").map(|p| p.len()), Ok(1000));
    }

    fn table() -> PowerSweep {
        PowerSweep {
            snr_db: vec![0.0, 2.5, 80.0],
            schemes: vec!["proposed".into(), "baseline1".into()],
            average_power_w: vec![
                vec![Ok(126.5), Ok(127.25), Err("infeasible".into())],
                vec![
                    Ok(130.0),
                    Err("solver failed".into()),
                    Err("infeasible".into()),
                ],
            ],
        }
    }

    #[test]
    fn power_csv_has_snr_first_a_column_per_scheme_and_empty_cells() {
        let text = String::from_utf8(csv_bytes(&table().csv_records()).unwrap()).unwrap();
        assert_eq!(
            text,
            "snr_db,proposed,baseline1\n\
             0,126.5,130\n\
             2.5,127.25,\n\
             80,,\n"
        );
    }

    #[test]
    fn notes_group_missing_points_by_reason() {
        assert_eq!(
            table().notes(),
            vec![
                "proposed: no plan at 80 dB (infeasible)".to_string(),
                "baseline1: no plan at 2.5 dB (solver failed)".to_string(),
                "baseline1: no plan at 80 dB (infeasible)".to_string(),
            ]
        );
    }

    #[test]
    fn csv_quotes_a_field_with_a_comma() {
        // RFC 4180: a field holding ',' is quoted.
        let rec = vec![
            vec!["series".to_string(), "label".to_string()],
            vec!["proposed".to_string(), "a,b".to_string()],
        ];
        let text = String::from_utf8(csv_bytes(&rec).unwrap()).unwrap();
        assert_eq!(text, "series,label\nproposed,\"a,b\"\n");
    }
}
