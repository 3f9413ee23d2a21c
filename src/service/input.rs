//! A job's scenario as a request carries it (TOML text, or the same
//! structure as JSON), parsed and validated by the same function as the
//! command line's `plan` and `check` ([`Scenario::from_toml_str`]), so a bad
//! scenario gets the CLI's message; plus the service's problem-size caps.

use std::path::Path;

use crate::scenario::Scenario;

/// The name a request's scenario has in messages (as if `check` read a file
/// `scenario.toml` in the current directory).
pub const SCENARIO_NAME: &str = "scenario.toml";

/// The largest N, K and E a job may have (the mission protocol counts items
/// in a u16; more users or targets than this is not an ISAC mission).
pub const MAX_SLOTS: usize = u16::MAX as usize;
/// The most users of a job.
pub const MAX_USERS: usize = 64;
/// The most targets of a job.
pub const MAX_TARGETS: usize = 64;

/// A scenario parsed from a request with the TOML text the job keeps.
#[derive(Debug, Clone)]
pub struct ParsedScenario {
    /// The validated scenario.
    pub scenario: Scenario,
    /// Its TOML text (the request's, or the JSON written as TOML).
    pub toml: String,
}

/// Parses TOML text as `check` does; the error is the CLI's message without
/// its `error: ` prefix.
pub fn from_toml(text: &str) -> Result<ParsedScenario, String> {
    let scenario =
        Scenario::from_toml_str(text, Path::new(SCENARIO_NAME)).map_err(|e| e.to_string())?;
    caps(&scenario)?;
    Ok(ParsedScenario {
        scenario,
        toml: text.to_string(),
    })
}

/// Parses the JSON form (the TOML's structure): written as TOML, then
/// parsed as [`from_toml`] does.
pub fn from_json(value: &serde_json::Value) -> Result<ParsedScenario, String> {
    if !value.is_object() {
        return Err(format!(
            "{SCENARIO_NAME}: the scenario must be a JSON object"
        ));
    }
    let text = toml::to_string(value)
        .map_err(|e| format!("{SCENARIO_NAME}: cannot be written as TOML: {e}"))?;
    from_toml(&text)
}

fn caps(sc: &Scenario) -> Result<(), String> {
    let over = |what: &str, n: usize, max: usize| {
        Err(format!(
            "{SCENARIO_NAME}: {what} = {n} is more than the service plans ({max})"
        ))
    };
    if sc.n_slots() > MAX_SLOTS {
        return over("N", sc.n_slots(), MAX_SLOTS);
    }
    if sc.k() > MAX_USERS {
        return over("K", sc.k(), MAX_USERS);
    }
    if sc.e() > MAX_TARGETS {
        return over("E", sc.e(), MAX_TARGETS);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig3_text() -> String {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/paper-fig3.toml");
        std::fs::read_to_string(p).unwrap()
    }

    #[test]
    fn json_and_toml_give_the_same_scenario() {
        let t = from_toml(&fig3_text()).unwrap();
        let json = serde_json::to_value(&t.scenario).unwrap();
        let j = from_json(&json).unwrap();
        assert_eq!(j.scenario, t.scenario);
    }

    #[test]
    fn a_bad_value_gets_the_cli_message() {
        let text = fig3_text().replacen("v_max_mps = ", "v_max_mps = -", 1);
        let e = from_toml(&text).unwrap_err();
        assert!(
            e.starts_with("scenario.toml: key `uav.v_max_mps`: -"),
            "{e}"
        );
        assert!(from_json(&serde_json::json!([1])).is_err());
    }
}
