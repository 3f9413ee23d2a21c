//! The scenario (`missions/*.toml`, see `shared/spec/scenario-format.md`):
//! everything the planner needs for one ISAC mission, parsed strictly
//! (unknown keys are errors) and validated value by value.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Why a scenario file was rejected. Its message names the file, the key and,
/// for TOML syntax errors, the line and column.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The scenario file (as given on the command line).
    pub file: PathBuf,
    /// Dotted key path (`uav.v_max_mps`, `targets[1].rcs_m2`), when known.
    pub key: Option<String>,
    /// 1-based line and column of a syntax or type error.
    pub line_col: Option<(usize, usize)>,
    /// What is wrong, in words.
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
    /// Mission name, shown in summaries and exported files.
    pub name: String,
    /// T, total flying time in s.
    pub duration_s: f64,
    /// δt in s; N = T/δt must be an integer.
    pub slot_s: f64,
    /// H, fixed flight altitude above home.
    pub altitude_m: f64,
    /// q_I
    pub start: [f64; 2],
    /// q_F
    pub end: [f64; 2],
    /// Whether the UAV starts at rest (v\[0\] = 0); default true.
    #[serde(default = "yes")]
    pub start_at_rest: bool,
    /// Whether the UAV ends at rest (v\[N\] = 0); default true.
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
    /// Latitude of the local frame's origin, degrees (WGS84).
    pub lat_deg: f64,
    /// Longitude of the local frame's origin, degrees (WGS84).
    pub lon_deg: f64,
    /// Home altitude above mean sea level in m (default 0).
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
    /// V_max, the speed limit (C14) in m/s.
    pub v_max_mps: f64,
    /// a_max, the acceleration limit (C15) in m/s².
    pub a_max_mps2: f64,
    /// M, antennas of the uniform linear array.
    pub antennas: i64,
    /// Element spacing of the array in wavelengths (default ½).
    #[serde(default = "half")]
    pub antenna_spacing_wavelengths: f64,
    /// P_max, the transmit power limit (C5) in dBm.
    pub p_max_dbm: f64,
    /// The propulsion model's parameters.
    pub rotor: Rotor,
}

fn half() -> f64 {
    0.5
}

/// `[channel]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSection {
    /// β₀, the channel power gain at 1 m, in dB.
    pub beta0_db: f64,
    /// σ², the users' receiver noise power, in dBm.
    pub noise_dbm: f64,
}

/// `[sensing]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingSection {
    /// σ_s², the sensing receiver's noise power, in dBm.
    pub noise_dbm: f64,
    /// Power of the desired beampattern R_d towards the target, in dBm (C3).
    pub desired_power_dbm: f64,
    /// C3: ‖Σ_k W_k − R_d‖_F ≤ tolerance·‖R_d‖_F.
    pub beampattern_tolerance: f64,
}

/// `[[users]]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct User {
    /// The user's name (unique).
    pub name: String,
    /// Ground position (east, north) in m in the local frame.
    pub position: [f64; 2],
    /// R_min^k in bps/Hz, average over the mission (C2).
    pub min_rate_bps_hz: f64,
}

/// `[[targets]]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// The target's name (unique).
    pub name: String,
    /// Ground position (east, north) in m in the local frame.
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
    /// Most alternation rounds of Algorithm 1 (default 30).
    #[serde(default = "default_iters")]
    pub max_iterations: i64,
    /// Relative decrease of the objective below which the alternation stops (default 1e-3).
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
    /// `[mission]`.
    pub mission: MissionSection,
    /// `[origin]`.
    pub origin: Origin,
    /// `[uav]`.
    pub uav: Uav,
    /// `[channel]`.
    pub channel: ChannelSection,
    /// `[sensing]`.
    pub sensing: SensingSection,
    /// `[[users]]`, the K downlink users (at least one).
    pub users: Vec<User>,
    /// `[[targets]]`, the E sensing targets (may be empty).
    #[serde(default)]
    pub targets: Vec<Target>,
    /// `[solver]`, optional.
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
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.to_path_buf(),
            key: None,
            line_col: None,
            message: format!("cannot read the file: {e}"),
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

    /// Checks every value; returns the offending key and why.
    fn validate(&self) -> Result<(), (String, String)> {
        let m = &self.mission;
        positive("mission.duration_s", m.duration_s)?;
        positive("mission.slot_s", m.slot_s)?;
        positive("mission.altitude_m", m.altitude_m)?;
        point("mission.start", m.start)?;
        point("mission.end", m.end)?;
        if m.name.trim().is_empty() {
            return Err(("mission.name".into(), "must not be empty".into()));
        }
        let n = m.duration_s / m.slot_s;
        if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
            return Err((
                "mission.slot_s".into(),
                format!(
                    "duration_s / slot_s = {} / {} = {n} must be a whole number of slots (N >= 1)",
                    m.duration_s, m.slot_s
                ),
            ));
        }
        if n.round() > 100_000.0 {
            return Err((
                "mission.slot_s".into(),
                format!("N = {n} slots is more than 100000"),
            ));
        }
        let o = &self.origin;
        if !(o.lat_deg.is_finite() && (-90.0..=90.0).contains(&o.lat_deg)) {
            return Err((
                "origin.lat_deg".into(),
                format!("{} is not a latitude in [-90, 90]", o.lat_deg),
            ));
        }
        if !(o.lon_deg.is_finite() && (-180.0..=180.0).contains(&o.lon_deg)) {
            return Err((
                "origin.lon_deg".into(),
                format!("{} is not a longitude in [-180, 180]", o.lon_deg),
            ));
        }
        finite("origin.alt_amsl_m", o.alt_amsl_m)?;
        let u = &self.uav;
        positive("uav.v_max_mps", u.v_max_mps)?;
        positive("uav.a_max_mps2", u.a_max_mps2)?;
        if u.antennas < 1 || u.antennas > 64 {
            return Err((
                "uav.antennas".into(),
                format!("{} must be between 1 and 64", u.antennas),
            ));
        }
        positive(
            "uav.antenna_spacing_wavelengths",
            u.antenna_spacing_wavelengths,
        )?;
        finite("uav.p_max_dbm", u.p_max_dbm)?;
        let r = &u.rotor;
        positive("uav.rotor.blade_profile_power_w", r.blade_profile_power_w)?;
        positive("uav.rotor.induced_power_w", r.induced_power_w)?;
        positive(
            "uav.rotor.blade_angular_velocity_rps",
            r.blade_angular_velocity_rps,
        )?;
        positive("uav.rotor.rotor_radius_m", r.rotor_radius_m)?;
        positive(
            "uav.rotor.mean_induced_velocity_mps",
            r.mean_induced_velocity_mps,
        )?;
        non_negative("uav.rotor.fuselage_drag_ratio", r.fuselage_drag_ratio)?;
        positive("uav.rotor.air_density_kgpm3", r.air_density_kgpm3)?;
        positive("uav.rotor.rotor_solidity", r.rotor_solidity)?;
        positive("uav.rotor.rotor_disc_area_m2", r.rotor_disc_area_m2)?;
        finite("channel.beta0_db", self.channel.beta0_db)?;
        finite("channel.noise_dbm", self.channel.noise_dbm)?;
        let s = &self.sensing;
        finite("sensing.noise_dbm", s.noise_dbm)?;
        finite("sensing.desired_power_dbm", s.desired_power_dbm)?;
        positive("sensing.beampattern_tolerance", s.beampattern_tolerance)?;
        if s.desired_power_dbm > u.p_max_dbm {
            return Err((
                "sensing.desired_power_dbm".into(),
                format!(
                    "{} dBm exceeds uav.p_max_dbm = {} dBm: the desired beam R_d cannot be transmitted (C1)",
                    s.desired_power_dbm, u.p_max_dbm
                ),
            ));
        }
        if self.users.is_empty() {
            return Err((
                "users".into(),
                "at least one [[users]] entry is required (K >= 1)".into(),
            ));
        }
        let mut names = std::collections::HashSet::new();
        for (i, us) in self.users.iter().enumerate() {
            let p = format!("users[{i}]");
            if us.name.trim().is_empty() {
                return Err((format!("{p}.name"), "must not be empty".into()));
            }
            if !names.insert(us.name.clone()) {
                return Err((
                    format!("{p}.name"),
                    format!("duplicate name \"{}\"", us.name),
                ));
            }
            point(&format!("{p}.position"), us.position)?;
            non_negative(&format!("{p}.min_rate_bps_hz"), us.min_rate_bps_hz)?;
        }
        let mut tnames = std::collections::HashSet::new();
        for (i, t) in self.targets.iter().enumerate() {
            let p = format!("targets[{i}]");
            if t.name.trim().is_empty() {
                return Err((format!("{p}.name"), "must not be empty".into()));
            }
            if !tnames.insert(t.name.clone()) {
                return Err((
                    format!("{p}.name"),
                    format!("duplicate name \"{}\"", t.name),
                ));
            }
            point(&format!("{p}.position"), t.position)?;
            positive(&format!("{p}.rcs_m2"), t.rcs_m2)?;
            finite(&format!("{p}.snr_min_db"), t.snr_min_db)?;
            if t.max_sensing_slots < 1 {
                return Err((
                    format!("{p}.max_sensing_slots"),
                    format!("{} must be >= 1", t.max_sensing_slots),
                ));
            }
            positive(&format!("{p}.hover_radius_m"), t.hover_radius_m)?;
        }
        if self.solver.max_iterations < 1 {
            return Err((
                "solver.max_iterations".into(),
                format!("{} must be >= 1", self.solver.max_iterations),
            ));
        }
        positive("solver.tolerance", self.solver.tolerance)?;
        Ok(())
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

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// The dotted key (`uav.v_max_mps`, `targets[1].rcs_m2`) of the `key = value`
/// line that holds byte `offset`, found from the text: toml's short message
/// of a type error ("invalid type: string, expected f64") does not name it.
/// `None` when that line is not a plain `key = value` line.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].split('\n').next().unwrap_or("");
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    };
    let key = line.split_once('=')?.0.trim();
    if !bare(key) {
        return None;
    }
    // The table of the line: the last header above it; `[[x]]` counts entries.
    let mut table = String::new();
    let mut entries = std::collections::HashMap::<String, usize>::new();
    for l in text[..line_start].lines().map(str::trim) {
        if let Some(name) = l
            .strip_prefix("[[")
            .and_then(|r| r.split_once("]]"))
            .map(|(n, _)| n.trim())
        {
            if bare(name) {
                let i = entries.entry(name.to_string()).or_insert(0);
                table = format!("{name}[{i}]");
                *i += 1;
            }
        } else if let Some(name) = l
            .strip_prefix('[')
            .and_then(|r| r.split_once(']'))
            .map(|(n, _)| n.trim())
        {
            if bare(name) {
                table = name.to_string();
            }
        }
    }
    if table.is_empty() {
        Some(key.to_string())
    } else {
        Some(format!("{table}.{key}"))
    }
}

fn finite(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() {
        Ok(())
    } else {
        Err((key.into(), format!("{v} is not a finite number")))
    }
}

fn positive(key: &str, v: f64) -> Result<(), (String, String)> {
    finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("{v} must be > 0")))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), (String, String)> {
    finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("{v} must be >= 0")))
    }
}

fn point(key: &str, p: [f64; 2]) -> Result<(), (String, String)> {
    if p.iter().all(|x| x.is_finite() && x.abs() <= 1e6) {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("{p:?} is not a finite position within 1000 km of the origin"),
        ))
    }
}

#[cfg(test)]
mod variant_tests {
    use super::*;

    fn fig3() -> Scenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml");
        Scenario::from_path(&path).expect("paper-fig3 is valid")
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
