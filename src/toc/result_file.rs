//! Reading a result JSON written by `optimize` (or the app's "Export result") back: parsed,
//! then every number checked, so a hand-edited file gives an error naming the field instead
//! of NaN in a later computation.

use super::search::{ConfigResult, OptimizeResult};

/// A result file could not be parsed or holds unusable values.
#[derive(Debug, thiserror::Error)]
pub enum ResultFileError {
    #[error("{source_name}:{line}:{column}: not a result written by `optimize`: {message}")]
    Parse {
        source_name: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{source_name}: {message}")]
    Invalid {
        source_name: String,
        message: String,
    },
}

impl OptimizeResult {
    /// Parses and checks result JSON; `source_name` (usually the path) names it in errors.
    pub fn from_json_str(text: &str, source_name: &str) -> Result<OptimizeResult, ResultFileError> {
        let r: OptimizeResult = serde_json::from_str(text).map_err(|e| ResultFileError::Parse {
            source_name: source_name.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| ResultFileError::Invalid {
            source_name: source_name.to_string(),
            message,
        };
        for (field, v) in [
            ("objective", r.objective),
            ("reachability", r.reachability),
            ("manipulability", r.manipulability),
            ("seconds", r.seconds),
            ("person_offset[0]", r.person_offset[0]),
            ("person_offset[1]", r.person_offset[1]),
        ] {
            if !v.is_finite() {
                return Err(invalid(format!("{field} = {v} is not a finite number")));
            }
        }
        check_configs("configs", &r.configs).map_err(invalid)?;
        for (i, s) in r.by_cardinality.iter().enumerate() {
            check_configs(&format!("by_cardinality[{i}].configs"), &s.configs).map_err(invalid)?;
        }
        Ok(r)
    }
}

/// Every number of every configuration is finite.
fn check_configs(at: &str, configs: &[ConfigResult]) -> Result<(), String> {
    for (k, c) in configs.iter().enumerate() {
        let bad = |what: &str| Err(format!("{at}[{k}].{what} must be finite numbers"));
        if !(c.base.iter().all(|v| v.is_finite()) && c.torso.is_finite()) {
            return bad("base and torso");
        }
        // As for scene objects: beyond a kilometre is a typing error, and distances to such
        // places overflow.
        if c.base.iter().chain([&c.torso]).any(|v| v.abs() > 1000.0) {
            return Err(format!(
                "{at}[{k}]: base {:?} / torso {} is more than 1 km away",
                c.base, c.torso
            ));
        }
        if let Some((name, _)) = c.dofs.iter().find(|(_, v)| !v.is_finite()) {
            return bad(&format!("dofs.{name}"));
        }
        if !c.jlwki.iter().all(|v| v.is_finite()) {
            return bad("jlwki");
        }
        if !c.arm.iter().flatten().flatten().all(|v| v.is_finite()) {
            return bad("arm");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const EMPTY: &str = r#"{"task":"shaving","scene":"s","seed":1,"person_offset":[0.0,0.0],
        "configs":[],"objective":0.0,"reachability":0.0,"manipulability":0.0,
        "evaluations":0,"seconds":0.0,"by_cardinality":[]}"#;

    #[test]
    fn a_result_parses_and_bad_ones_name_the_file_and_field() {
        assert!(OptimizeResult::from_json_str(EMPTY, "r.json").is_ok());
        let e = OptimizeResult::from_json_str("{", "r.json")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("r.json:1:1: not a result"), "{e}");
        let huge = EMPTY.replace("\"objective\":0.0", "\"objective\":1e999");
        let e = OptimizeResult::from_json_str(&huge, "r.json");
        // serde_json refuses out-of-range numbers itself; either way the file is named.
        assert!(e.unwrap_err().to_string().starts_with("r.json:"));
        let bad = EMPTY.replace(
            "\"configs\":[]",
            r#""configs":[{"base":[0,0,0],"torso":0.1,"dofs":{},"goals_reached":[],
                "jlwki":[],"arm":[[0,0,0,0,0,0,1e308]]}]"#,
        );
        assert!(OptimizeResult::from_json_str(&bad, "r.json").is_ok());
    }
}
