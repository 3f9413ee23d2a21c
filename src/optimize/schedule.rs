//! Beams by scheduling (issue 15): a feasible set of beams on a fixed
//! trajectory whenever serving the users in turn can reach their rates,
//! which maximum-ratio or zero-forcing beams for all K users in every slot
//! cannot when the users' channels are nearly parallel (far users under a
//! nadir ULA, cos θ = H/distance).
//!
//! - Leaders: every free slot (one without fixed beams) is given to one
//!   user, greedily by channel quality: the user whose supply is smallest
//!   against its need (Σ_n log2(1 + g_{k,n}P_max) over its slots against
//!   N·R_min^k less what the fixed slots give it) takes its best remaining
//!   slot, g_{k,n} = ‖h_k‖²/σ² = M·β₀²/(d²σ²) the array gain of
//!   maximum-ratio at full power.
//! - Companions ([`Grouping::ZeroForcing`]): the other users whose channels
//!   are separable from the slot's group (zero-forcing loses at most
//!   [`MAX_ZF_LOSS`] of any member's gain) join it, best gain first, up to M.
//! - Powers: zero-forcing among the slot's group (one user: maximum ratio),
//!   so SINR_k = c_{k,n}·p_{k,n} with c = 1/(σ²‖f_k‖²), and each user's powers
//!   water-filled over its slots, p = min(cap, (μ − 1/c)⁺), each member of a
//!   group of g capped at P_max/g (C1).

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::channel::{rate, sinr};
use crate::model::{CMat, CVec};
use crate::scenario::Scenario;

/// Largest gain loss of zero-forcing a companion may cause any member of a
/// slot's group: ‖f_k‖²‖h_k‖² ≤ 2 (3 dB; 1 for orthogonal channels).
pub const MAX_ZF_LOSS: f64 = 2.0;

/// Relative rate margin of the scheduled powers (the evaluator's check
/// holds after rounding; P2 from these beams removes it).
const RATE_MARGIN: f64 = 1e-4;

/// Which users share a slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grouping {
    /// One user per slot (time division), maximum-ratio at its power.
    Alone,
    /// The leader and its separable companions, zero-forcing among them.
    ZeroForcing,
}

/// The zero-forcing directions f_k at one position (columns of H(HᴴH)⁻¹),
/// None where the channels are (numerically) linearly dependent: the Gram
/// matrix's smallest eigenvalue below 1e-9 of its largest. (A ULA sees only
/// cos θ: two users at the same angle of departure have parallel channels.)
pub fn zf_directions(h: &[CVec]) -> Option<Vec<CVec>> {
    let m = h.first()?.len();
    let k = h.len();
    let hm = CMat::from_fn(m, k, |i, j| h[j][i]);
    let gram: DMatrix<Complex64> = hm.adjoint() * &hm;
    let eig = nalgebra::SymmetricEigen::new(gram.clone());
    let (lo, hi) = eig
        .eigenvalues
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
    if lo.is_nan() || lo <= 1e-9 * hi {
        return None;
    }
    let inv = gram.try_inverse()?;
    let f = &hm * inv;
    Some((0..k).map(|j| f.column(j).into_owned()).collect())
}

/// The least powers with Σ_n log2(1 + c_n p_n) ≥ `bits`, 0 ≤ p_n ≤ cap_n:
/// p_n = min(cap_n, (μ − 1/c_n)⁺) (KKT of the convex problem), μ by
/// bisection in log space. None when even every cap falls short.
pub fn capped_water_fill(c: &[f64], cap: &[f64], bits: f64) -> Option<Vec<f64>> {
    let alloc = |mu: f64| -> Vec<f64> {
        c.iter()
            .zip(cap)
            .map(|(ci, ki)| (mu - 1.0 / ci).clamp(0.0, *ki))
            .collect()
    };
    let got = |p: &[f64]| -> f64 { c.iter().zip(p).map(|(ci, pi)| (ci * pi).log2_1p()).sum() };
    if bits <= 0.0 {
        return Some(vec![0.0; c.len()]);
    }
    if got(cap) < bits {
        return None;
    }
    // μ ranges over [0, max(cap + 1/c)]; every cap is reached at the top.
    let top = c
        .iter()
        .zip(cap)
        .map(|(ci, ki)| ki + 1.0 / ci)
        .fold(0.0f64, f64::max);
    let (mut lo, mut hi) = (0.0f64, top);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if got(&alloc(mid)) >= bits {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(alloc(hi))
}

trait Log2OnePlus {
    fn log2_1p(self) -> f64;
}

impl Log2OnePlus for f64 {
    /// log2(1 + x), accurate for small x.
    fn log2_1p(self) -> f64 {
        self.ln_1p() / std::f64::consts::LN_2
    }
}

/// Each free slot's leader (see the module docs): `rates[n][k]` the rate
/// user k would have alone in slot n (None: a fixed slot), `need[k]` its
/// bits. The user with the smallest supply/need takes its best remaining
/// slot until every free slot has a leader; users that need nothing lead
/// none. Returns the leaders and each user's supply.
pub fn assign_leaders(rates: &[Option<Vec<f64>>], need: &[f64]) -> (Vec<Option<usize>>, Vec<f64>) {
    let k = need.len();
    let mut leader = vec![None; rates.len()];
    let mut supply = vec![0.0; k];
    let needy: Vec<usize> = (0..k).filter(|&u| need[u] > 0.0).collect();
    if needy.is_empty() {
        return (leader, supply);
    }
    // Each needy user's free slots, best first.
    let mut lists: Vec<Vec<usize>> = vec![Vec::new(); k];
    for &u in &needy {
        let mut l: Vec<usize> = (0..rates.len()).filter(|&n| rates[n].is_some()).collect();
        l.sort_by(|&a, &b| rate_of(rates, b, u).total_cmp(&rate_of(rates, a, u)));
        lists[u] = l;
    }
    let mut next = vec![0usize; k];
    let free = rates.iter().filter(|r| r.is_some()).count();
    for _ in 0..free {
        let Some(&u) = needy
            .iter()
            .min_by(|&&a, &&b| (supply[a] / need[a]).total_cmp(&(supply[b] / need[b])))
        else {
            break;
        };
        while leader[lists[u][next[u]]].is_some() {
            next[u] += 1;
        }
        let n = lists[u][next[u]];
        leader[n] = Some(u);
        supply[u] += rate_of(rates, n, u);
    }
    (leader, supply)
}

fn rate_of(rates: &[Option<Vec<f64>>], n: usize, u: usize) -> f64 {
    rates[n].as_ref().map_or(0.0, |r| r[u])
}

/// A slot's group: its members and their zero-forcing directions.
#[derive(Debug, Clone)]
struct Group {
    members: Vec<usize>,
    dirs: Vec<CVec>,
}

/// Slot `n`'s group: the leader, then (zero-forcing) each needy user by
/// descending gain whose joining keeps every member's zero-forcing loss
/// ‖f‖²‖h‖² within [`MAX_ZF_LOSS`], up to M members.
fn group_of(h: &[CVec], leader: usize, needy: &[usize], grouping: Grouping) -> Group {
    let alone = Group {
        members: vec![leader],
        dirs: vec![&h[leader] / Complex64::new(h[leader].norm_squared(), 0.0)],
    };
    if grouping == Grouping::Alone {
        return alone;
    }
    let m = h[leader].len();
    let mut others: Vec<usize> = needy.iter().copied().filter(|&u| u != leader).collect();
    others.sort_by(|&a, &b| h[b].norm_squared().total_cmp(&h[a].norm_squared()));
    let mut g = alone;
    for u in others {
        if g.members.len() >= m {
            break;
        }
        let mut members = g.members.clone();
        members.push(u);
        let hs: Vec<CVec> = members.iter().map(|&i| h[i].clone()).collect();
        let Some(dirs) = zf_directions(&hs) else {
            continue;
        };
        let ok = dirs
            .iter()
            .zip(&hs)
            .all(|(f, hi)| f.norm_squared() * hi.norm_squared() <= MAX_ZF_LOSS);
        if ok {
            g = Group { members, dirs };
        }
    }
    g
}

/// Beams by scheduling on a fixed trajectory (see the module docs):
/// `chans[n][k]` = h_k at slot n's position; `fixed[n]` the beams of a slot
/// that is not scheduled (a sensing slot's), whose rates count towards each
/// user's need. With [`Grouping::ZeroForcing`] a schedule whose powers do
/// not fit falls back to one user per slot. Every user meets R_min with a
/// small margin (C2) and every slot stays within P_max (C1); else
/// [`Error::NotFound`] names the user that falls short.
pub fn scheduled_beams(
    sc: &Scenario,
    chans: &[Vec<CVec>],
    fixed: &[Option<Vec<CVec>>],
    grouping: Grouping,
) -> Result<Vec<Vec<CVec>>> {
    let s = Schedule::new(sc, chans, fixed);
    if grouping == Grouping::ZeroForcing {
        if let Ok(b) = s.beams(Grouping::ZeroForcing) {
            return Ok(b);
        }
    }
    s.beams(Grouping::Alone)
}

/// What the schedule is built from.
struct Schedule<'a> {
    sc: &'a Scenario,
    chans: &'a [Vec<CVec>],
    fixed: &'a [Option<Vec<CVec>>],
    /// Bits each user still needs after the fixed slots.
    need: Vec<f64>,
    leader: Vec<Option<usize>>,
    supply: Vec<f64>,
}

impl<'a> Schedule<'a> {
    /// Each user's need and the leaders of the free slots.
    fn new(sc: &'a Scenario, chans: &'a [Vec<CVec>], fixed: &'a [Option<Vec<CVec>>]) -> Self {
        let (n, k) = (chans.len(), sc.k());
        let noise = sc.user_noise_w();
        let need: Vec<f64> = (0..k)
            .map(|u| {
                let credit: f64 = (0..n)
                    .filter_map(|i| {
                        fixed[i]
                            .as_ref()
                            .map(|b| rate(sinr(&chans[i][u], b, u, None, noise)))
                    })
                    .sum();
                let bits = n as f64 * sc.users[u].min_rate_bps_hz * (1.0 + RATE_MARGIN);
                if sc.users[u].min_rate_bps_hz > 0.0 {
                    (bits + 1e-9 - credit).max(0.0)
                } else {
                    0.0
                }
            })
            .collect();
        let rates: Vec<Option<Vec<f64>>> = (0..n)
            .map(|i| {
                fixed[i].is_none().then(|| {
                    (0..k)
                        .map(|u| (sc.p_max_w() * chans[i][u].norm_squared() / noise).log2_1p())
                        .collect()
                })
            })
            .collect();
        let (leader, supply) = assign_leaders(&rates, &need);
        Schedule {
            sc,
            chans,
            fixed,
            need,
            leader,
            supply,
        }
    }

    /// The beams with `grouping`, or which user falls short.
    fn beams(&self, grouping: Grouping) -> Result<Vec<Vec<CVec>>> {
        let (sc, k) = (self.sc, self.sc.k());
        let m = sc.m();
        if let Some(u) = (0..k).find(|&u| self.supply[u] < self.need[u]) {
            return Err(self.short(u, self.supply[u]));
        }
        let needy: Vec<usize> = (0..k).filter(|&u| self.need[u] > 0.0).collect();
        let groups: Vec<Option<Group>> = (0..self.chans.len())
            .map(|i| self.leader[i].map(|l| group_of(&self.chans[i], l, &needy, grouping)))
            .collect();
        let mut beams: Vec<Vec<CVec>> = (0..self.chans.len())
            .map(|i| {
                self.fixed[i]
                    .clone()
                    .unwrap_or_else(|| vec![CVec::zeros(m); k])
            })
            .collect();
        for &u in &needy {
            self.fill_user(u, &groups, &mut beams)?;
        }
        Ok(beams)
    }

    /// User u's water-filled powers over the slots whose group holds it,
    /// written into `beams` as √p·f/‖f‖.
    fn fill_user(&self, u: usize, groups: &[Option<Group>], beams: &mut [Vec<CVec>]) -> Result<()> {
        let noise = self.sc.user_noise_w();
        let mut slots = Vec::new();
        let (mut c, mut cap) = (Vec::new(), Vec::new());
        for (i, g) in groups.iter().enumerate() {
            let Some(g) = g else { continue };
            if let Some(j) = g.members.iter().position(|&x| x == u) {
                let f2 = g.dirs[j].norm_squared();
                slots.push((i, j));
                c.push(1.0 / (noise * f2));
                cap.push(self.sc.p_max_w() / g.members.len() as f64 * (1.0 - 1e-9));
            }
        }
        let Some(p) = capped_water_fill(&c, &cap, self.need[u]) else {
            let most: f64 = c.iter().zip(&cap).map(|(ci, ki)| (ci * ki).log2_1p()).sum();
            return Err(self.short(u, most));
        };
        for ((i, j), pi) in slots.into_iter().zip(p) {
            let g = groups[i].as_ref().expect("a scheduled slot has a group");
            let f = &g.dirs[j];
            beams[i][u] = f * Complex64::new((pi / f.norm_squared()).sqrt(), 0.0);
        }
        Ok(())
    }

    /// The error for user u whose slots give at most `most` of its bits.
    fn short(&self, u: usize, most: f64) -> Error {
        let n = self.chans.len() as f64;
        let user = &self.sc.users[u];
        let credit = n * user.min_rate_bps_hz * (1.0 + RATE_MARGIN) - self.need[u];
        Error::NotFound(format!(
            "user {}: scheduled beams (its share of the slots, each at up to P_max = {} W) reach only {:.3} of {} bps/Hz on this trajectory",
            user.name,
            self.sc.p_max_w(),
            (most + credit.max(0.0)) / n,
            user.min_rate_bps_hz
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capped_water_fill_hand_values() {
        // c = 1, 1, cap 10, 10 bits 2: equal split, log2(1 + p) = 1 → p = 1 each.
        let p = capped_water_fill(&[1.0, 1.0], &[10.0, 10.0], 2.0).unwrap();
        assert!(
            (p[0] - 1.0).abs() < 1e-9 && (p[1] - 1.0).abs() < 1e-9,
            "{p:?}"
        );
        // c = 1, 1, cap 0.5 on the first, bits 2: p₁ = 0.5 gives log2 1.5 =
        // 0.58496, so log2(1 + p₂) = 1.41504, p₂ = 2^1.41504 − 1 = 1.66667 (= 4/1.5 − 1).
        let p = capped_water_fill(&[1.0, 1.0], &[0.5, 10.0], 2.0).unwrap();
        assert!(
            (p[0] - 0.5).abs() < 1e-9 && (p[1] - 5.0 / 3.0).abs() < 1e-9,
            "{p:?}"
        );
        // Caps 1, 1 give 2 bits at most: 3 bits is out of reach.
        assert!(capped_water_fill(&[1.0, 1.0], &[1.0, 1.0], 3.0).is_none());
        assert_eq!(capped_water_fill(&[1.0], &[1.0], 0.0), Some(vec![0.0]));
    }

    #[test]
    fn leaders_go_to_the_user_short_of_its_need() {
        // Three free slots, two users. Alone-rates: slot 0 (4, 1), slot 1
        // (3, 2), slot 2 (1, 1); needs 2 and 2. Both start at supply 0: user 0
        // (ties by index) takes slot 0 (4); user 1 (0/2) takes its best
        // remaining, slot 1 (2); then supply/need is 4/2 for user 0 and 2/2
        // for user 1: user 1 takes slot 2 (supply 3).
        let rates = vec![
            Some(vec![4.0, 1.0]),
            Some(vec![3.0, 2.0]),
            Some(vec![1.0, 1.0]),
            None,
        ];
        let (leader, supply) = assign_leaders(&rates, &[2.0, 2.0]);
        assert_eq!(leader, vec![Some(0), Some(1), Some(1), None]);
        assert_eq!(supply, vec![4.0, 3.0]);
        // Nobody needs anything: no leader.
        let (leader, _) = assign_leaders(&rates, &[0.0, 0.0]);
        assert!(leader.iter().all(Option::is_none));
    }

    fn c(re: f64) -> Complex64 {
        Complex64::new(re, 0.0)
    }

    #[test]
    fn groups_take_separable_companions_only() {
        // h0 = (1, 0), h1 = (0, 1) orthogonal: loss 1, joins. h2 = (1, 0.1)
        // nearly parallel to h0: with h0 alone, ZF of {h0, h2} gives
        // ‖f0‖²‖h0‖² = 1 + 1/0.01 = 101 > 2, so it stays out.
        let h = vec![
            CVec::from_vec(vec![c(1.0), c(0.0)]),
            CVec::from_vec(vec![c(0.0), c(1.0)]),
            CVec::from_vec(vec![c(1.0), c(0.1)]),
        ];
        let g = group_of(&h, 0, &[0, 2], Grouping::ZeroForcing);
        assert_eq!(g.members, vec![0]);
        // Alone: f = h/‖h‖², so hᴴf = 1.
        assert!((h[0].dotc(&g.dirs[0]).re - 1.0).abs() < 1e-12);
        let g = group_of(&h, 0, &[0, 1, 2], Grouping::ZeroForcing);
        assert_eq!(g.members, vec![0, 1]);
        let g = group_of(&h, 0, &[0, 1, 2], Grouping::Alone);
        assert_eq!(g.members, vec![0]);
    }

    #[test]
    fn zf_directions_are_biorthogonal() {
        // h1 = (1, 0), h2 = (1, 1): h_iᴴ f_k = δ_ik by construction.
        let h = vec![
            CVec::from_vec(vec![c(1.0), c(0.0)]),
            CVec::from_vec(vec![c(1.0), c(1.0)]),
        ];
        let f = zf_directions(&h).unwrap();
        for (i, hi) in h.iter().enumerate() {
            for (k, fk) in f.iter().enumerate() {
                let v = hi.dotc(fk);
                let want = if i == k { 1.0 } else { 0.0 };
                assert!((v.re - want).abs() < 1e-12 && v.im.abs() < 1e-12);
            }
        }
    }
}
