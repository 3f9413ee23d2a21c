//! A plan slot's beamformers as complex vectors, checked against the
//! scenario's K users and M antennas.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::CVec;
use crate::plan::Slot;

/// One slot's beams: the K beamformers w_k\[n\] and the dedicated sensing beam.
pub type SlotBeams = (Vec<CVec>, Option<CVec>);

/// The slot's K beamformers (and dedicated sensing beam) as vectors, checked
/// against the scenario's K and M. A wrong count or length, or a non-finite
/// entry, is an [`Error::BadInput`] naming the slot.
pub fn beams_of(slot: &Slot, k: usize, m: usize) -> Result<SlotBeams> {
    let vec_of = |v: &Vec<[f64; 2]>, what: &str| -> Result<CVec> {
        if v.len() != m {
            return Err(Error::BadInput(format!(
                "slot {}: {what} has {} entries, the scenario has M = {m} antennas",
                slot.n,
                v.len()
            )));
        }
        if v.iter().any(|c| !c[0].is_finite() || !c[1].is_finite()) {
            return Err(Error::BadInput(format!(
                "slot {}: {what} has a non-finite entry",
                slot.n
            )));
        }
        Ok(CVec::from_iterator(
            m,
            v.iter().map(|c| Complex64::new(c[0], c[1])),
        ))
    };
    if slot.beamformers.len() != k {
        return Err(Error::BadInput(format!(
            "slot {}: {} beamformers, the scenario has K = {k} users",
            slot.n,
            slot.beamformers.len()
        )));
    }
    let beams = slot
        .beamformers
        .iter()
        .enumerate()
        .map(|(i, b)| vec_of(b, &format!("beamformer {}", i + 1)))
        .collect::<Result<Vec<_>>>()?;
    let sb = match &slot.sensing_beamformer {
        Some(b) => Some(vec_of(b, "sensing beamformer")?),
        None => None,
    };
    Ok((beams, sb))
}
