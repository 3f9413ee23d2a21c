//! The strict reader of a position `[east, north]`: exactly two numbers.
//! (serde's own `[f64; 2]` stops after two elements, and the TOML reader
//! then ignores the rest: `[50, 250, 999]` and `[150, 220, "junk", true]`
//! passed.)

use std::fmt;

use serde::de::{self, IgnoredAny, SeqAccess, Visitor};
use serde::Deserializer;

struct Pair;

impl<'de> Visitor<'de> for Pair {
    type Value = [f64; 2];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an array of exactly 2 numbers [east, north]")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; 2], A::Error> {
        let east = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::invalid_length(0, &self))?;
        let north = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::invalid_length(1, &self))?;
        let mut len = 2;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            len += 1;
        }
        if len > 2 {
            return Err(de::Error::invalid_length(len, &self));
        }
        Ok([east, north])
    }
}

/// `#[serde(deserialize_with)]` for a position: a sequence of exactly two
/// numbers, anything longer or shorter is an "invalid length" error.
pub(super) fn strict_pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    d.deserialize_seq(Pair)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    struct P {
        #[serde(deserialize_with = "strict_pair")]
        p: [f64; 2],
    }

    fn parse(v: &str) -> Result<[f64; 2], String> {
        toml::from_str::<P>(&format!("p = {v}"))
            .map(|x| x.p)
            .map_err(|e| e.message().to_string())
    }

    #[test]
    fn exactly_two_numbers() {
        assert_eq!(parse("[50, 250]").unwrap(), [50.0, 250.0]);
        assert_eq!(parse("[50.5, -2.5e1]").unwrap(), [50.5, -25.0]);
        assert_eq!(
            parse("[50, 250, 999]").unwrap_err(),
            "invalid length 3, expected an array of exactly 2 numbers [east, north]"
        );
        assert_eq!(
            parse("[150, 220, \"junk\", true]").unwrap_err(),
            "invalid length 4, expected an array of exactly 2 numbers [east, north]"
        );
        assert_eq!(
            parse("[1.0]").unwrap_err(),
            "invalid length 1, expected an array of exactly 2 numbers [east, north]"
        );
        assert!(parse("[]").is_err());
        assert!(parse("350.0").unwrap_err().contains("invalid type"));
        assert!(parse("[1.0, \"x\"]").unwrap_err().contains("invalid type"));
        // JSON (the plan's own pairs are serde's arrays; JSON refuses the extra
        // element there already), and here the same.
        let j: Result<P, _> = serde_json::from_str("{\"p\": [1, 2, 3]}");
        assert!(j.is_err());
    }
}
