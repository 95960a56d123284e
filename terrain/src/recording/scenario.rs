//! The `vctp.scenario` metadata record: string keys ↔ [`ScenarioInfo`].

use super::RecordingError;
use crate::ScenarioInfo;
use std::collections::BTreeMap;

/// The metadata map of a scenario. Numbers use Rust's shortest round-trip format.
pub(crate) fn to_metadata(s: &ScenarioInfo) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("family".to_string(), s.family.clone());
    m.insert("variant".to_string(), s.variant.to_string());
    m.insert("start_x_m".to_string(), s.start_x_m.to_string());
    m.insert("start_y_m".to_string(), s.start_y_m.to_string());
    m.insert("start_psi_deg".to_string(), s.start_psi_deg.to_string());
    m.insert("goal_x_m".to_string(), s.goal_x_m.to_string());
    m.insert("goal_y_m".to_string(), s.goal_y_m.to_string());
    m
}

fn get<'a>(m: &'a BTreeMap<String, String>, key: &'static str) -> Result<&'a str, RecordingError> {
    m.get(key)
        .map(String::as_str)
        .ok_or(RecordingError::Scenario {
            key,
            problem: "missing".into(),
        })
}

fn finite(m: &BTreeMap<String, String>, key: &'static str) -> Result<f64, RecordingError> {
    let text = get(m, key)?;
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(RecordingError::Scenario {
            key,
            problem: format!("{text:?} is not a finite number"),
        }),
    }
}

/// Parses the metadata map of a `vctp.scenario` record. Extra keys are ignored.
pub(crate) fn from_metadata(m: &BTreeMap<String, String>) -> Result<ScenarioInfo, RecordingError> {
    let variant_text = get(m, "variant")?;
    let variant = variant_text
        .trim()
        .parse::<u32>()
        .map_err(|_| RecordingError::Scenario {
            key: "variant",
            problem: format!("{variant_text:?} is not an unsigned 32-bit integer"),
        })?;
    Ok(ScenarioInfo {
        family: get(m, "family")?.to_string(),
        variant,
        start_x_m: finite(m, "start_x_m")?,
        start_y_m: finite(m, "start_y_m")?,
        start_psi_deg: finite(m, "start_psi_deg")?,
        goal_x_m: finite(m, "goal_x_m")?,
        goal_y_m: finite(m, "goal_y_m")?,
    })
}
