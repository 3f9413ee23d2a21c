//! The scenario (`missions/*.toml`, see `shared/spec/scenario-format.md`):
//! everything the planner needs for one ISAC mission, parsed strictly
//! (unknown keys are errors, a position is exactly two numbers) and
//! validated value by value against documented limits ([`limits`]).
//!
//! - [`limits`]: the range of every key, the file size cap;
//! - `validate`: the checks, in file order (first offending key wins);
//! - `pair`: the strict `[east, north]` reader;
//! - `text`: line, column and dotted key of a TOML error.

pub mod limits;
mod pair;
mod text;
mod validate;

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use limits::MAX_SCENARIO_BYTES;
use pair::strict_pair;
use text::{key_at, line_col};
pub use validate::is_unprintable;

/// Why a scenario file was rejected. Its message names the file, the key and,
/// for TOML syntax errors, the line and column.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The scenario file.
    pub file: PathBuf,
    /// Dotted key path (`uav.v_max_mps`, `targets[1].rcs_m2`), when known.
    pub key: Option<String>,
    /// 1-based line and column of a syntax or type error.
    pub line_col: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.line_col {
            write!(f, ":{l}:{c}")?;
        }
        if let Some(k) = &self.key {
            write!(f, ": key `{k}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

/// `[mission]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSection {
    /// Free text, used in file names and reports (printable, see `limits::MAX_NAME_BYTES`).
    pub name: String,
    /// T, total flying time in s.
    pub duration_s: f64,
    /// δt in s; N = T/δt must be an integer.
    pub slot_s: f64,
    /// H, fixed flight altitude above home.
    pub altitude_m: f64,
    /// q_I
    #[serde(deserialize_with = "strict_pair")]
    pub start: [f64; 2],
    /// q_F
    #[serde(deserialize_with = "strict_pair")]
    pub end: [f64; 2],
    /// v = 0 before the first slot (default true).
    #[serde(default = "yes")]
    pub start_at_rest: bool,
    /// v = 0 after the last slot (default true).
    #[serde(default = "yes")]
    pub end_at_rest: bool,
}

fn yes() -> bool {
    true
}

/// `[origin]`: the WGS84 anchor of the local East/North frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// Latitude of the local frame's origin, WGS84 degrees.
    pub lat_deg: f64,
    /// Longitude of the local frame's origin, WGS84 degrees.
    pub lon_deg: f64,
    /// Home altitude above mean sea level, m (default 0).
    #[serde(default)]
    pub alt_amsl_m: f64,
}

/// `[uav.rotor]`: Zeng, Xu and Zhang's rotary-wing propulsion model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    /// P_o
    pub blade_profile_power_w: f64,
    /// P_i
    pub induced_power_w: f64,
    /// Ω (rad/s)
    pub blade_angular_velocity_rps: f64,
    /// r; U_tip = Ω r
    pub rotor_radius_m: f64,
    /// v_0
    pub mean_induced_velocity_mps: f64,
    /// r_0 (d_0 in Zeng's paper)
    pub fuselage_drag_ratio: f64,
    /// ρ
    pub air_density_kgpm3: f64,
    /// s (dimensionless)
    pub rotor_solidity: f64,
    /// A_r
    pub rotor_disc_area_m2: f64,
}

/// `[uav]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Uav {
    /// v_max (C10), m/s.
    pub v_max_mps: f64,
    /// a_max (C9), m/s².
    pub a_max_mps2: f64,
    /// M, antennas of the uniform linear array.
    pub antennas: i64,
    /// d̂/λ (default 0.5).
    #[serde(default = "half")]
    pub antenna_spacing_wavelengths: f64,
    /// P_max (C1), dBm.
    pub p_max_dbm: f64,
    /// The propulsion model.
    pub rotor: Rotor,
}

fn half() -> f64 {
    0.5
}

/// `[channel]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSection {
    /// β₀, the channel power gain at 1 m, dB.
    pub beta0_db: f64,
    /// σ_k² at every user, dBm.
    pub noise_dbm: f64,
}

/// `[sensing]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingSection {
    /// σ_e² at the UAV receiver, dBm.
    pub noise_dbm: f64,
    /// P_d, the power of R_d, dBm.
    pub desired_power_dbm: f64,
    /// C3: ‖Σ_k W_k − R_d‖_F ≤ tolerance·‖R_d‖_F.
    pub beampattern_tolerance: f64,
}

/// `[[users]]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct User {
    /// Free text, used in file names and reports (printable, see `limits::MAX_NAME_BYTES`).
    pub name: String,
    /// Position (east, north), m.
    #[serde(deserialize_with = "strict_pair")]
    pub position: [f64; 2],
    /// R_min^k in bps/Hz, average over the mission (C2).
    pub min_rate_bps_hz: f64,
}

/// `[[targets]]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// Free text, used in file names and reports (printable, see `limits::MAX_NAME_BYTES`).
    pub name: String,
    /// Position (east, north), m.
    #[serde(deserialize_with = "strict_pair")]
    pub position: [f64; 2],
    /// ϑ_e
    pub rcs_m2: f64,
    /// SNR_e^th in dB (C4).
    pub snr_min_db: f64,
    /// N_s^max (C6).
    pub max_sensing_slots: i64,
    /// D (C7).
    pub hover_radius_m: f64,
}

/// `[solver]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Outer alternating-optimisation rounds (default 30).
    #[serde(default = "default_iters")]
    pub max_iterations: i64,
    /// Relative objective change to stop (default 1e-3).
    #[serde(default = "default_tol")]
    pub tolerance: f64,
}

fn default_iters() -> i64 {
    30
}
fn default_tol() -> f64 {
    1e-3
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            max_iterations: default_iters(),
            tolerance: default_tol(),
        }
    }
}

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// `[mission]`
    pub mission: MissionSection,
    /// `[origin]`
    pub origin: Origin,
    /// `[uav]`
    pub uav: Uav,
    /// `[channel]`
    pub channel: ChannelSection,
    /// `[sensing]`
    pub sensing: SensingSection,
    /// `[[users]]`, K ≥ 1.
    pub users: Vec<User>,
    /// `[[targets]]`, E ≥ 0.
    #[serde(default)]
    pub targets: Vec<Target>,
    /// `[solver]`
    #[serde(default)]
    pub solver: SolverSection,
}

/// dBm → W.
pub fn dbm_to_w(dbm: f64) -> f64 {
    10f64.powf((dbm - 30.0) / 10.0)
}

/// dB → linear.
pub fn db_to_lin(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

/// linear → dB.
pub fn lin_to_db(x: f64) -> f64 {
    10.0 * x.log10()
}

impl Scenario {
    /// Reads, parses and validates a scenario file.
    /// At most [`MAX_SCENARIO_BYTES`] are read.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = crate::util::read_to_string_capped(path, MAX_SCENARIO_BYTES, "a scenario")
            .map_err(|e| ScenarioError {
                file: path.to_path_buf(),
                key: None,
                line_col: None,
                message: format!("cannot read the file: {}", e.source),
            })?;
        Scenario::from_toml_str(&text, path)
    }

    /// Parses and validates scenario text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| {
            let line_col = e.span().map(|s| line_col(text, s.start));
            let mut message = e.message().trim().to_string();
            if message.is_empty() {
                // toml has no words for a text that ends where a value belongs.
                let at_end = e
                    .span()
                    .and_then(|s| text.get(s.start..))
                    .is_some_and(|r| r.trim().is_empty());
                message = if at_end {
                    "invalid TOML: the file ends where a value should be"
                } else {
                    "invalid TOML"
                }
                .into();
            }
            ScenarioError {
                file: file.to_path_buf(),
                key: e.span().and_then(|s| key_at(text, s.start)),
                line_col,
                message,
            }
        })?;
        scenario
            .validate()
            .map_err(|(key, message)| ScenarioError {
                file: file.to_path_buf(),
                key: Some(key),
                line_col: None,
                message,
            })?;
        Ok(scenario)
    }

    /// N = T / δt.
    pub fn n_slots(&self) -> usize {
        (self.mission.duration_s / self.mission.slot_s).round() as usize
    }
    /// δt
    pub fn dt(&self) -> f64 {
        self.mission.slot_s
    }
    /// H
    pub fn altitude(&self) -> f64 {
        self.mission.altitude_m
    }
    /// M
    pub fn m(&self) -> usize {
        self.uav.antennas as usize
    }
    /// K
    pub fn k(&self) -> usize {
        self.users.len()
    }
    /// E
    pub fn e(&self) -> usize {
        self.targets.len()
    }
    /// β₀ (linear).
    pub fn beta0(&self) -> f64 {
        db_to_lin(self.channel.beta0_db)
    }
    /// σ_k² in W.
    pub fn user_noise_w(&self) -> f64 {
        dbm_to_w(self.channel.noise_dbm)
    }
    /// σ_e² in W.
    pub fn sensing_noise_w(&self) -> f64 {
        dbm_to_w(self.sensing.noise_dbm)
    }
    /// P_max in W.
    pub fn p_max_w(&self) -> f64 {
        dbm_to_w(self.uav.p_max_dbm)
    }
    /// P_d in W.
    pub fn p_d_w(&self) -> f64 {
        dbm_to_w(self.sensing.desired_power_dbm)
    }
    /// SNR_e^th (linear).
    pub fn snr_threshold(&self, e: usize) -> f64 {
        db_to_lin(self.targets[e].snr_min_db)
    }
    /// Index of a target by name.
    pub fn target_index(&self, name: &str) -> Option<usize> {
        self.targets.iter().position(|t| t.name == name)
    }

    /// A copy with no sensing targets (E = 0): C4–C7 vanish and only the
    /// users' rates (C2) remain, the "no sensing requirement" trajectory of
    /// the paper's Fig. 3(a). Validation accepts E = 0 (`targets` may be empty).
    pub fn without_targets(&self) -> Scenario {
        Scenario {
            targets: Vec::new(),
            ..self.clone()
        }
    }

    /// A copy with every target's SNR_e^th (C4) set to `db` dB, the x axis
    /// of the paper's Fig. 3(c). The threshold is stored per target
    /// (`targets[e].snr_min_db`); all of them take the one value.
    /// `db` must be finite, as validation requires of `snr_min_db`.
    pub fn with_snr_threshold_db(&self, db: f64) -> Scenario {
        let mut sc = self.clone();
        for t in &mut sc.targets {
            t.snr_min_db = db;
        }
        sc
    }
}

/// The bundled scenario `missions/NAME.toml`, for the unit tests.
#[cfg(test)]
pub(crate) fn bundled(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions")
        .join(format!("{name}.toml"));
    Scenario::from_path(&path).unwrap_or_else(|e| panic!("missions/{name}.toml: {e}"))
}

#[cfg(test)]
mod variant_tests {
    use super::*;

    fn fig3() -> Scenario {
        crate::scenario::bundled("paper-fig3")
    }

    #[test]
    fn without_targets_keeps_everything_else_and_validates() {
        let sc = fig3();
        let bare = sc.without_targets();
        // paper-fig3 has E = 2 targets; the copy has E = 0, the same K = 2 users.
        assert_eq!((sc.e(), bare.e()), (2, 0));
        assert_eq!(bare.users, sc.users);
        assert_eq!(bare.mission, sc.mission);
        // E = 0 passes the same validation as a file without [[targets]].
        assert_eq!(bare.validate(), Ok(()));
    }

    #[test]
    fn snr_threshold_is_set_on_every_target() {
        let sc = fig3().with_snr_threshold_db(8.0);
        // Both targets t1, t2 now require 8 dB (10^0.8 = 6.3096 linear).
        let th: Vec<f64> = sc.targets.iter().map(|t| t.snr_min_db).collect();
        assert_eq!(th, vec![8.0, 8.0]);
        assert!((sc.snr_threshold(1) - 6.309_573_444_801_933).abs() < 1e-12);
        // The file's own value (0 dB) gives back an equal scenario.
        assert_eq!(fig3().with_snr_threshold_db(0.0), fig3());
    }
}
