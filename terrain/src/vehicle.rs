//! Vehicle model and planning policy (docs/design.md §3, Table II), loaded from TOML and validated.

use serde::Deserialize;
use std::collections::BTreeMap;

/// The shipped vehicle (`config/vehicle.toml`).
pub const DEFAULT_VEHICLE_TOML: &str = include_str!("../../config/vehicle.toml");
/// The shipped policies A, B, D, E, F (`config/policies.toml`).
pub const DEFAULT_POLICIES_TOML: &str = include_str!("../../config/policies.toml");

/// Standard gravity, m/s².
pub const GRAVITY_MPS2: f64 = 9.81;

/// Why a configuration was refused; names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The TOML could not be parsed.
    #[error("{what}: {message}")]
    Parse {
        /// Which configuration.
        what: String,
        /// Parser message (includes the line).
        message: String,
    },
    /// A field has an impossible value.
    #[error("{what}: field `{field}` {problem}")]
    Invalid {
        /// Which configuration.
        what: String,
        /// The offending field.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// A policy name that is not defined.
    #[error("unknown policy `{0}` (built-in: A, B, D, E, F; or a path to a TOML file)")]
    UnknownPolicy(String),
}

/// One wheel contact in the body frame.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Forward offset, m.
    pub x_m: f64,
    /// Left offset, m.
    pub y_m: f64,
    /// Relative static load (normalised over all contacts to η_j).
    #[serde(default = "one")]
    pub load: f64,
}

fn one() -> f64 {
    1.0
}

/// A TOML parse error as `line L, column C: message`, without the parser's echo
/// of the offending source line (file content must not reach the terminal), with
/// control characters escaped.
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg: String = e.message().escape_debug().collect();
    match e.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {col}: {msg}")
        }
        None => msg,
    }
}

/// Largest accepted body length or width, m (a large truck; the stencils and the
/// footprint checks grow with (body / resolution)², docs/design.md §11.1).
pub const MAX_BODY_M: f64 = 20.0;

/// Largest accepted safe clearance d_safe, m.
pub const MAX_D_SAFE_M: f64 = 10.0;

/// Largest accepted minimum turning radius, m: the turn primitives' arc length and
/// sample count grow with it.
pub const MAX_TURNING_RADIUS_M: f64 = 50.0;

/// Largest accepted policy weight (w_a, w_s, w_u, w_t): costs are summed in f32,
/// so larger weights would overflow to infinity and make every pair inadmissible.
pub const MAX_POLICY_WEIGHT: f64 = 1.0e6;

/// The vehicle model (Table II). Body frame: x forward, y left, origin at the body centre.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Body length L, m.
    pub body_length_m: f64,
    /// Body width W, m.
    pub body_width_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Wheel radius R, m.
    pub wheel_radius_m: f64,
    /// Wheel (contact) width b, m.
    pub wheel_width_m: f64,
    /// Minimum (Ackermann) turning radius, m.
    pub turning_radius_m: f64,
    /// Safe clearance d_safe around the body, m.
    pub d_safe_m: f64,
    /// Support residual limit ρ_max, m.
    pub rho_max_m: f64,
    /// Height departure limit δ_max, m.
    pub delta_max_m: f64,
    /// Nominal speed, m/s.
    pub v_nom_mps: f64,
    /// Acceleration bound a+, m/s².
    pub a_plus_mps2: f64,
    /// Braking bound a−, m/s².
    pub a_minus_mps2: f64,
    /// Lateral acceleration bound a_safe, m/s².
    pub a_safe_mps2: f64,
    /// Body height above the support, m (ours, not the paper's: the top of the
    /// body, roll cage or sensor mast). With [`BODY_BAND_MARGIN_M`] it bounds the
    /// body band of map making ([`Self::body_band_m`]). Optional in vehicle files;
    /// default [`DEFAULT_BODY_HEIGHT_M`].
    #[serde(default = "default_body_height_m")]
    pub body_height_m: f64,
    /// Wheel contacts (exactly four in protocol v1).
    #[serde(rename = "contact")]
    pub contacts: Vec<Contact>,
}

/// Body height of a vehicle file that does not give one, m: a utility vehicle
/// with a roll cage (the Table II vehicle's class).
pub const DEFAULT_BODY_HEIGHT_M: f64 = 2.0;

/// Margin of the body band above the body height, m (docs/design.md §12.2).
pub const BODY_BAND_MARGIN_M: f64 = 0.3;

fn default_body_height_m() -> f64 {
    DEFAULT_BODY_HEIGHT_M
}

impl Default for VehicleParams {
    fn default() -> Self {
        match Self::from_toml(DEFAULT_VEHICLE_TOML) {
            Ok(v) => v,
            // Unreachable for the shipped file (pinned by a test); the literal
            // Table II values are the fallback.
            Err(_) => Self {
                body_length_m: 2.4,
                body_width_m: 1.4,
                mass_kg: 700.0,
                wheel_radius_m: 0.275,
                wheel_width_m: 0.20,
                turning_radius_m: 3.0,
                d_safe_m: 1.0,
                rho_max_m: 0.20,
                delta_max_m: 0.30,
                v_nom_mps: 2.0,
                a_plus_mps2: 1.6,
                a_minus_mps2: 1.6,
                a_safe_mps2: 1.0,
                body_height_m: DEFAULT_BODY_HEIGHT_M,
                contacts: [(0.96, 0.6), (0.96, -0.6), (-0.96, 0.6), (-0.96, -0.6)]
                    .into_iter()
                    .map(|(x_m, y_m)| Contact {
                        x_m,
                        y_m,
                        load: 1.0,
                    })
                    .collect(),
            },
        }
    }
}

impl VehicleParams {
    /// Number of wheel contacts supported by the query field.
    pub const CONTACTS: usize = 4;

    /// The body band of map making, m: returns higher than this above the support
    /// cannot touch the vehicle (docs/design.md §12.2): body height plus
    /// [`BODY_BAND_MARGIN_M`].
    pub fn body_band_m(&self) -> f64 {
        self.body_height_m + BODY_BAND_MARGIN_M
    }

    /// Parses and validates a vehicle TOML.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let v: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            what: "vehicle config".into(),
            message: toml_message(text, &e),
        })?;
        v.validate()?;
        Ok(v)
    }

    /// Rejects impossible values, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &str, problem: String| ConfigError::Invalid {
            what: "vehicle config".into(),
            field: field.into(),
            problem,
        };
        // (field, value, smallest, largest, unit): the documented ranges
        // (docs/design.md §11.1). Zero is excluded where the model divides by the value.
        let ranges = [
            ("body_length_m", self.body_length_m, 0.1, MAX_BODY_M, "m"),
            ("body_width_m", self.body_width_m, 0.1, MAX_BODY_M, "m"),
            ("mass_kg", self.mass_kg, 1.0, 1.0e5, "kg"),
            ("wheel_radius_m", self.wheel_radius_m, 0.01, 5.0, "m"),
            ("wheel_width_m", self.wheel_width_m, 0.01, 5.0, "m"),
            (
                "turning_radius_m",
                self.turning_radius_m,
                0.1,
                MAX_TURNING_RADIUS_M,
                "m",
            ),
            ("d_safe_m", self.d_safe_m, 0.0, MAX_D_SAFE_M, "m"),
            ("rho_max_m", self.rho_max_m, 1e-4, 10.0, "m"),
            ("delta_max_m", self.delta_max_m, 1e-4, 10.0, "m"),
            ("v_nom_mps", self.v_nom_mps, 0.01, 50.0, "m/s"),
            ("a_plus_mps2", self.a_plus_mps2, 0.01, 100.0, "m/s²"),
            ("a_minus_mps2", self.a_minus_mps2, 0.01, 100.0, "m/s²"),
            ("a_safe_mps2", self.a_safe_mps2, 0.01, 100.0, "m/s²"),
            ("body_height_m", self.body_height_m, 0.05, 20.0, "m"),
        ];
        for (field, value, lo, hi, unit) in ranges {
            if let Err(e) = ipc_types::bounds::check_f64(field, value, lo, hi, unit) {
                return Err(bad(
                    field,
                    format!("{} (got {})", e.reason, ipc_types::bounds::num(value)),
                ));
            }
        }
        if self.contacts.len() != Self::CONTACTS {
            return Err(bad(
                "contact",
                format!(
                    "exactly {} wheel contacts are supported, got {}",
                    Self::CONTACTS,
                    self.contacts.len()
                ),
            ));
        }
        let (hl, hw) = (self.body_length_m / 2.0, self.body_width_m / 2.0);
        for (k, c) in self.contacts.iter().enumerate() {
            if !(c.x_m.is_finite() && c.y_m.is_finite())
                || c.x_m.abs() > hl + 1e-9
                || c.y_m.abs() > hw + 1e-9
            {
                return Err(bad(
                    &format!("contact[{k}]"),
                    format!(
                        "offset ({}, {}) m lies outside the {}×{} m body",
                        c.x_m, c.y_m, self.body_length_m, self.body_width_m
                    ),
                ));
            }
            if !(c.load.is_finite() && c.load > 0.0 && c.load <= 1.0e6) {
                return Err(bad(
                    &format!("contact[{k}].load"),
                    format!("must be > 0 and at most 1000000, got {}", c.load),
                ));
            }
        }
        Ok(())
    }

    /// Load shares η_j = F_z,j / Σ F_z (sum 1).
    pub fn load_shares(&self) -> Vec<f64> {
        let total: f64 = self.contacts.iter().map(|c| c.load).sum();
        self.contacts.iter().map(|c| c.load / total).collect()
    }

    /// Static wheel loads F_z,j = m·g·η_j / 1000, kN.
    pub fn wheel_loads_kn(&self) -> Vec<f64> {
        self.load_shares()
            .into_iter()
            .map(|eta| self.mass_kg * GRAVITY_MPS2 * eta / 1000.0)
            .collect()
    }
}

/// A planning policy (Table II): attitude limits and cost weights.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Policy {
    /// Name (A, B, D, E, F or the file's).
    #[serde(default)]
    pub name: String,
    /// What the policy is for.
    #[serde(default)]
    pub description: String,
    /// Pitch limit α_max, degrees.
    pub pitch_max_deg: f64,
    /// Roll limit β_max, degrees.
    pub roll_max_deg: f64,
    /// Attitude weight w_a.
    pub w_a: f64,
    /// Surface weight w_s.
    pub w_s: f64,
    /// Unknown-evidence weight w_u.
    pub w_u: f64,
    /// Turning weight w_t (assessment only).
    pub w_t: f64,
}

impl Default for Policy {
    fn default() -> Self {
        Self::builtin("A").unwrap_or(Policy {
            name: "A".into(),
            description: String::new(),
            pitch_max_deg: 20.0,
            roll_max_deg: 15.0,
            w_a: 4.0,
            w_s: 4.0,
            w_u: 0.5,
            w_t: 1.0,
        })
    }
}

impl Policy {
    /// Pitch limit, rad.
    pub fn pitch_max_rad(&self) -> f64 {
        self.pitch_max_deg.to_radians()
    }
    /// Roll limit, rad.
    pub fn roll_max_rad(&self) -> f64 {
        self.roll_max_deg.to_radians()
    }

    /// A built-in policy by name (A, B, D, E, F).
    pub fn builtin(name: &str) -> Result<Self, ConfigError> {
        let all = Self::all_from_toml(DEFAULT_POLICIES_TOML, "config/policies.toml")?;
        all.into_iter()
            .find(|p| p.name == name)
            .ok_or_else(|| ConfigError::UnknownPolicy(name.to_string()))
    }

    /// Parses a file of named policy tables (`[A]`, `[B]`, …).
    pub fn all_from_toml(text: &str, what: &str) -> Result<Vec<Self>, ConfigError> {
        let map: BTreeMap<String, Policy> =
            toml::from_str(text).map_err(|e| ConfigError::Parse {
                what: what.into(),
                message: toml_message(text, &e),
            })?;
        map.into_iter()
            .map(|(name, mut p)| {
                p.name = name;
                p.validate(what)?;
                Ok(p)
            })
            .collect()
    }

    /// Parses a single-policy TOML (top-level fields).
    pub fn from_toml(text: &str, what: &str) -> Result<Self, ConfigError> {
        let mut p: Policy = toml::from_str(text).map_err(|e| ConfigError::Parse {
            what: what.into(),
            message: toml_message(text, &e),
        })?;
        if p.name.is_empty() {
            p.name = what.to_string();
        }
        p.validate(what)?;
        Ok(p)
    }

    /// Rejects impossible values, naming the field.
    pub fn validate(&self, what: &str) -> Result<(), ConfigError> {
        let bad = |field: &str, problem: String| ConfigError::Invalid {
            what: if what == self.name || what.is_empty() {
                format!("policy {}", self.name)
            } else {
                format!("{what} policy {}", self.name)
            },
            field: field.into(),
            problem,
        };
        for (field, v) in [
            ("pitch_max_deg", self.pitch_max_deg),
            ("roll_max_deg", self.roll_max_deg),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 90.0) {
                return Err(bad(field, format!("must be in (0, 90) degrees, got {v}")));
            }
        }
        for (field, v) in [
            ("w_a", self.w_a),
            ("w_s", self.w_s),
            ("w_u", self.w_u),
            ("w_t", self.w_t),
        ] {
            if !(v.is_finite() && (0.0..=MAX_POLICY_WEIGHT).contains(&v)) {
                return Err(bad(
                    field,
                    format!(
                        "must be between 0 and {MAX_POLICY_WEIGHT}, got {}",
                        ipc_types::bounds::num(v)
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_configs_match_table_iii() {
        let v = VehicleParams::from_toml(DEFAULT_VEHICLE_TOML).unwrap();
        assert_eq!(v.body_length_m, 2.4);
        assert_eq!(v.contacts.len(), 4);
        let loads = v.wheel_loads_kn();
        assert!((loads[0] - 1.717).abs() < 1e-3);
        let names: Vec<_> = Policy::all_from_toml(DEFAULT_POLICIES_TOML, "p")
            .unwrap()
            .into_iter()
            .map(|p| p.name)
            .collect();
        assert_eq!(names, ["A", "B", "D", "E", "F"]);
        let f = Policy::builtin("F").unwrap();
        assert_eq!(
            (f.pitch_max_deg, f.roll_max_deg, f.w_a, f.w_s),
            (5.0, 15.0, 4.0, 0.0)
        );
        let a = Policy::builtin("A").unwrap();
        assert_eq!((a.w_a, a.w_s, a.w_u, a.w_t), (4.0, 4.0, 0.5, 1.0));
        assert!(Policy::builtin("Z").is_err());
    }

    #[test]
    fn impossible_values_name_the_field() {
        let text = DEFAULT_VEHICLE_TOML.replace("wheel_radius_m = 0.275", "wheel_radius_m = -1.0");
        let e = VehicleParams::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("wheel_radius_m"), "{e}");
        let text = DEFAULT_VEHICLE_TOML.replacen("x_m = 0.96", "x_m = 1.5", 1);
        let e = VehicleParams::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("contact[0]"), "{e}");
        let e = VehicleParams::from_toml("body_length_m = 1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("vehicle config"), "{e}");
        let e = Policy::from_toml(
            "pitch_max_deg = 95\nroll_max_deg = 10\nw_a=1\nw_s=0\nw_u=0\nw_t=1",
            "x.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("pitch_max_deg"), "{e}");
    }
}
