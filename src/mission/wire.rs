//! What must fit MAVLink's wire types (MISSION_ITEM_INT): params 1–4 and z
//! are float32, x/y int32 (degE7), seq and command uint16. A plan value
//! beyond float32's range (3.4e38) would go out as `inf`, which no ground
//! station or autopilot takes as the number meant; it is refused naming
//! the plan key instead (issue 18).

use super::error::MissionError;
use super::item::MissionItem;

/// Whether `v` is finite and stays finite as a float32.
pub fn fits_f32(v: f64) -> bool {
    v.is_finite() && (v as f32).is_finite()
}

/// [`MissionError::InvalidPlan`] for plan key `key` = `v` when it does not
/// fit float32 field `field`.
pub(crate) fn plan_f32(key: &str, v: f64, field: &str) -> Result<(), MissionError> {
    if fits_f32(v) {
        Ok(())
    } else {
        Err(MissionError::InvalidPlan(format!(
            "{key} = {v:e} does not fit MAVLink's float32 {field} (at most {:e} in magnitude)",
            f32::MAX
        )))
    }
}

/// The float32 fields of an item, by name.
fn f32_fields(it: &MissionItem) -> [(&'static str, f32); 5] {
    [
        ("param1", it.param1),
        ("param2", it.param2),
        ("param3", it.param3),
        ("param4", it.param4),
        ("z", it.z),
    ]
}

/// Every item's float32 fields are finite (NaN is allowed where `allow_nan`:
/// the protocol's "unused" of a downloaded item); else which is not.
pub fn check_item_floats(items: &[MissionItem], allow_nan: bool) -> Result<(), String> {
    for (i, it) in items.iter().enumerate() {
        for (name, v) in f32_fields(it) {
            if v.is_infinite() || (v.is_nan() && !allow_nan) {
                return Err(format!(
                    "item {i}: {name} is {v}, not a number MAVLink's float32 carries"
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float32_range() {
        // f32::MAX = 3.4028235e38: 3.4e38 fits, 3.5e38 and 1e308 round to inf.
        assert!(fits_f32(40.0) && fits_f32(3.4e38) && fits_f32(-3.4e38));
        assert!(!fits_f32(3.5e38) && !fits_f32(1e308) && !fits_f32(f64::NAN));
        let e = plan_f32("altitude_m", 1e308, "z").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.to_string(),
            "invalid plan: altitude_m = 1e308 does not fit MAVLink's float32 z (at most 3.4028235e38 in magnitude)"
        );
    }
}
