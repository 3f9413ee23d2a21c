//! A seeded generator of random scenarios (issue 15): K users, E targets,
//! N one-second slots, start, end, users and targets placed at random in a
//! square whose side grows with N (users up to one side beyond it, so some
//! stand far off the targets' path), rates and SNR thresholds drawn from
//! the issue's ranges; every other value is the paper's Section IV setting
//! (as in `missions/paper-fig3.toml`). The same seed gives the same text.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The ranges a scenario is drawn from (inclusive).
#[derive(Debug, Clone, Copy)]
pub struct Ranges {
    /// Users K.
    pub users: (usize, usize),
    /// Targets E.
    pub targets: (usize, usize),
    /// Slots N (δt = 1 s, so T = N s).
    pub slots: (usize, usize),
    /// Antennas M.
    pub antennas: (usize, usize),
    /// `solver.max_iterations`: Algorithm 1's rounds at most.
    pub max_iterations: usize,
}

/// The issue's ranges: K 1–8, E 0–8, N 30–200 (M 2–8).
pub const ISSUE: Ranges = Ranges {
    users: (1, 8),
    targets: (0, 8),
    slots: (30, 200),
    antennas: (2, 8),
    max_iterations: 30,
};

/// A generated scenario: its TOML text and its size.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The scenario file's text.
    pub toml: String,
    /// K, E, N, M.
    pub k: usize,
    /// Targets.
    pub e: usize,
    /// Slots.
    pub n: usize,
    /// Antennas.
    pub m: usize,
}

/// A point in [0, side]², rounded to 0.1 m.
fn point(rng: &mut StdRng, lo: f64, hi: f64) -> [f64; 2] {
    let mut c = || (rng.gen_range(lo..=hi) * 10.0).round() / 10.0;
    [c(), c()]
}

/// The scenario of `seed` within `r`: side = N·U(2, 5) m, start, end and
/// targets in [0, side]², users in [−side, 2·side]², rates U(0.5, 2) bps/Hz,
/// SNR thresholds U(0, 10) dB, hover radius 5 m, at most 5 sensing slots.
pub fn generate(seed: u64, r: Ranges) -> Generated {
    let mut rng = StdRng::seed_from_u64(seed);
    let k = rng.gen_range(r.users.0..=r.users.1);
    let e = rng.gen_range(r.targets.0..=r.targets.1);
    let n = rng.gen_range(r.slots.0..=r.slots.1);
    let m = rng.gen_range(r.antennas.0..=r.antennas.1);
    let side = n as f64 * rng.gen_range(2.0..5.0);
    let start = point(&mut rng, 0.0, side);
    let end = point(&mut rng, 0.0, side);
    let mut toml = header(seed, n, m, start, end);
    for u in 1..=k {
        let p = point(&mut rng, -side, 2.0 * side);
        let rate = (rng.gen_range(0.5..=2.0f64) * 100.0).round() / 100.0;
        toml.push_str(&format!(
            "[[users]]\nname = \"u{u}\"\nposition = [{:.1}, {:.1}]\nmin_rate_bps_hz = {rate}\n\n",
            p[0], p[1]
        ));
    }
    for t in 1..=e {
        let p = point(&mut rng, 0.0, side);
        let snr = (rng.gen_range(0.0..=10.0f64) * 10.0).round() / 10.0;
        toml.push_str(&format!(
            "[[targets]]\nname = \"t{t}\"\nposition = [{:.1}, {:.1}]\nrcs_m2 = 1.0\nsnr_min_db = {snr:.1}\nmax_sensing_slots = 5\nhover_radius_m = 5.0\n\n",
            p[0], p[1]
        ));
    }
    toml.push_str(&format!(
        "[solver]\nmax_iterations = {}\ntolerance = 1e-3\n",
        r.max_iterations
    ));
    Generated { toml, k, e, n, m }
}

/// Everything but the users and targets: the paper's Section IV values.
fn header(seed: u64, n: usize, m: usize, start: [f64; 2], end: [f64; 2]) -> String {
    format!(
        r#"[mission]
name = "generated-{seed}"
duration_s = {n}.0
slot_s = 1.0
altitude_m = 40.0
start = [{:.1}, {:.1}]
end = [{:.1}, {:.1}]
start_at_rest = true
end_at_rest = true

[origin]
lat_deg = 49.5730
lon_deg = 11.0270
alt_amsl_m = 280.0

[uav]
v_max_mps = 15.0
a_max_mps2 = 5.0
antennas = {m}
antenna_spacing_wavelengths = 0.5
p_max_dbm = 40.0

[uav.rotor]
blade_profile_power_w = 80.0
induced_power_w = 88.6
blade_angular_velocity_rps = 300.0
rotor_radius_m = 0.4
mean_induced_velocity_mps = 4.03
fuselage_drag_ratio = 0.6
air_density_kgpm3 = 1.225
rotor_solidity = 0.05
rotor_disc_area_m2 = 0.503

[channel]
beta0_db = -30.0
noise_dbm = -110.0

[sensing]
noise_dbm = -110.0
desired_power_dbm = 30.0
beampattern_tolerance = 0.1

"#,
        start[0], start[1], end[0], end[1]
    )
}

#[test]
fn the_same_seed_gives_the_same_scenario_within_the_ranges() {
    let a = generate(7, ISSUE);
    let b = generate(7, ISSUE);
    assert_eq!(a.toml, b.toml);
    assert!((1..=8).contains(&a.k) && a.e <= 8 && (30..=200).contains(&a.n));
    // The text is a valid scenario with the drawn sizes.
    let sc = isac_planner::scenario::Scenario::from_toml_str(&a.toml, "gen.toml".as_ref())
        .expect("a generated scenario parses");
    assert_eq!((sc.k(), sc.e(), sc.n_slots(), sc.m()), (a.k, a.e, a.n, a.m));
    assert_ne!(generate(8, ISSUE).toml, a.toml);
}
