//! The surface catalogue (docs/design.md §9) and the Bekker-inspired sinkage cost (Eq. 3).

use serde::Deserialize;

/// Largest surface ID a map cell or catalogue entry may carry (255 is reserved,
/// so that a cell of all-ones bytes is refused rather than read as a surface).
pub const MAX_SURFACE_ID: u8 = 254;

/// The catalogue shipped with VCTP (`config/surfaces.toml`).
pub const DEFAULT_CATALOGUE_TOML: &str = include_str!("../../config/surfaces.toml");

/// One surface class with its Bekker coefficients.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// Surface ID as stored in the map (1 to [`MAX_SURFACE_ID`]).
    pub id: u8,
    /// Human name.
    pub name: String,
    /// Rigid surface: sinkage 0 (n, k_c, k_φ unused).
    #[serde(default)]
    pub rigid: bool,
    /// Sinkage exponent n (dimensionless).
    #[serde(default)]
    pub n: f64,
    /// Cohesive modulus k_c, kN/m^(n+1).
    #[serde(default)]
    pub k_c: f64,
    /// Frictional modulus k_φ, kN/m^(n+2).
    #[serde(default)]
    pub k_phi: f64,
    /// No published values: an engineering placeholder.
    #[serde(default)]
    pub placeholder: bool,
    /// Where the values come from.
    pub source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogueFile {
    surface: Vec<Surface>,
}

/// Why a catalogue was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CatalogueError {
    /// The TOML could not be parsed.
    #[error("surface catalogue: {0}")]
    Parse(String),
    /// An entry is invalid.
    #[error("surface catalogue entry id {id} ({name}): {problem}")]
    Invalid {
        /// Entry ID.
        id: u8,
        /// Entry name.
        name: String,
        /// What is wrong.
        problem: String,
    },
}

/// Surfaces indexed by ID.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceCatalogue {
    by_id: Vec<Option<Surface>>,
}

impl SurfaceCatalogue {
    /// Parses and validates a catalogue in the `config/surfaces.toml` format.
    pub fn from_toml(text: &str) -> Result<Self, CatalogueError> {
        let file: CatalogueFile = toml::from_str(text)
            .map_err(|e| CatalogueError::Parse(crate::vehicle::toml_message(text, &e)))?;
        let mut by_id: Vec<Option<Surface>> = vec![None; 256];
        for s in file.surface {
            let bad = |problem: &str| CatalogueError::Invalid {
                id: s.id,
                name: s.name.clone(),
                problem: problem.to_string(),
            };
            if s.id > MAX_SURFACE_ID {
                return Err(bad("IDs above 254 are reserved"));
            }
            if s.id == 0 {
                return Err(bad("ID 0 is reserved for 'no surface'"));
            }
            if !s.rigid {
                if !(s.n.is_finite() && s.n > -0.5) {
                    return Err(bad("n must be finite and > -0.5"));
                }
                if !(s.k_c.is_finite() && s.k_phi.is_finite() && s.k_c >= 0.0 && s.k_phi >= 0.0) {
                    return Err(bad("k_c and k_phi must be finite and >= 0"));
                }
                if s.k_c + s.k_phi <= 0.0 {
                    return Err(bad(
                        "k_c and k_phi cannot both be 0 for a deformable surface",
                    ));
                }
            }
            let slot = &mut by_id[s.id as usize];
            if slot.is_some() {
                return Err(bad("duplicate ID"));
            }
            *slot = Some(s);
        }
        Ok(Self { by_id })
    }

    /// The shipped catalogue.
    pub fn builtin() -> Self {
        match Self::from_toml(DEFAULT_CATALOGUE_TOML) {
            Ok(c) => c,
            // The shipped file is checked by a unit test; an empty catalogue (every
            // surface unlabelled) is the safe fallback should it ever be broken.
            Err(_) => Self {
                by_id: vec![None; 256],
            },
        }
    }

    /// The surface of an ID, if catalogued.
    pub fn get(&self, id: u8) -> Option<&Surface> {
        self.by_id[id as usize].as_ref()
    }

    /// All catalogued surfaces, by ID.
    pub fn iter(&self) -> impl Iterator<Item = &Surface> {
        self.by_id.iter().flatten()
    }
}

/// Bekker sinkage z = [F_z / ((k_c/b + k_φ)·b·√(2R))]^(1/(n + 1/2)), m (Eq. 3).
///
/// `load_kn` in kN, `wheel_radius_m` R and `wheel_width_m` b in m. Rigid surfaces
/// give 0.
pub fn sinkage_m(surface: &Surface, load_kn: f64, wheel_radius_m: f64, wheel_width_m: f64) -> f64 {
    if surface.rigid || load_kn <= 0.0 {
        return 0.0;
    }
    let b = wheel_width_m;
    let denom = (surface.k_c / b + surface.k_phi) * b * (2.0 * wheel_radius_m).sqrt();
    (load_kn / denom).powf(1.0 / (surface.n + 0.5))
}

/// Normalised sinkage cost c = clip(z/R, 0, 1) (Eq. 3).
pub fn sinkage_cost(
    surface: &Surface,
    load_kn: f64,
    wheel_radius_m: f64,
    wheel_width_m: f64,
) -> f64 {
    (sinkage_m(surface, load_kn, wheel_radius_m, wheel_width_m) / wheel_radius_m).clamp(0.0, 1.0)
}

/// What one surface means for one vehicle: the load-share-weighted sinkage and cost
/// of its contacts, i.e. the T of Eq. 3 when every contact stands on this surface
/// (fully confident label), and the heaviest-loaded contact's values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleSinkage {
    /// Σ_j η_j z_j, m.
    pub z_m: f64,
    /// Σ_j η_j c_j (dimensionless, in [0, 1]).
    pub c: f64,
    /// z of the most heavily loaded contact, m.
    pub z_max_m: f64,
    /// c of the most heavily loaded contact.
    pub c_max: f64,
}

/// The sinkage of `surface` under every contact of `vehicle` (see [`VehicleSinkage`]).
pub fn vehicle_sinkage(surface: &Surface, vehicle: &crate::VehicleParams) -> VehicleSinkage {
    let (r, b) = (vehicle.wheel_radius_m, vehicle.wheel_width_m);
    let mut out = VehicleSinkage {
        z_m: 0.0,
        c: 0.0,
        z_max_m: 0.0,
        c_max: 0.0,
    };
    for (eta, load) in vehicle
        .load_shares()
        .into_iter()
        .zip(vehicle.wheel_loads_kn())
    {
        let z = sinkage_m(surface, load, r, b);
        let c = sinkage_cost(surface, load, r, b);
        out.z_m += eta * z;
        out.c += eta * c;
        out.z_max_m = out.z_max_m.max(z);
        out.c_max = out.c_max.max(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const FZ_KN: f64 = 700.0 * 9.81 / 4.0 / 1000.0;

    #[test]
    fn builtin_parses_with_all_eight_surfaces() {
        let c = SurfaceCatalogue::from_toml(DEFAULT_CATALOGUE_TOML).unwrap();
        assert_eq!(c.iter().count(), 8);
        for id in [2, 4, 8] {
            assert!(c.get(id).unwrap().placeholder, "id {id}");
        }
        assert!(!c.get(5).unwrap().placeholder);
        assert!(c.get(0).is_none());
    }

    #[test]
    fn spec_values() {
        let c = SurfaceCatalogue::builtin();
        assert!((FZ_KN - 1.717).abs() < 1e-3);
        let sand = c.get(5).unwrap();
        let z = sinkage_m(sand, FZ_KN, 0.275, 0.20);
        assert!((z - 0.047).abs() < 0.0005, "dry sand z = {z}");
        assert!((sinkage_cost(sand, FZ_KN, 0.275, 0.20) - 0.17).abs() < 0.005);
        let snow = sinkage_cost(c.get(7).unwrap(), FZ_KN, 0.275, 0.20);
        assert!((snow - 0.90).abs() < 0.01, "snow c = {snow}");
        assert_eq!(sinkage_cost(c.get(1).unwrap(), FZ_KN, 0.275, 0.20), 0.0);
        // Literature values kept: dirt (sandy loam, 11 %) and mud (clayey soil, 55 %).
        let dirt = sinkage_cost(c.get(3).unwrap(), FZ_KN, 0.275, 0.20);
        assert!((dirt - 0.119).abs() < 0.001, "dirt c = {dirt}");
        let mud = sinkage_cost(c.get(6).unwrap(), FZ_KN, 0.275, 0.20);
        assert!((mud - 0.069).abs() < 0.001, "mud c = {mud}");
    }

    /// The calibrated placeholders (config/surfaces.toml, docs/scenarios.md): gravel
    /// against the contact-placement Baseline row (0.137: c = 0.147), grass against the
    /// joint-bank Center surface row (0.0830); the compacted two-track keeps the old
    /// stiff placeholder's values.
    #[test]
    fn calibrated_placeholders_give_the_paper_scale() {
        let c = SurfaceCatalogue::builtin();
        let cost = |id| sinkage_cost(c.get(id).unwrap(), FZ_KN, 0.275, 0.20);
        assert!((cost(2) - 0.147).abs() < 0.001, "gravel c = {}", cost(2));
        assert!((cost(4) - 0.083).abs() < 0.001, "grass c = {}", cost(4));
        assert!((cost(8) - 0.012).abs() < 0.001, "two-track c = {}", cost(8));
        // The unfavourable strip of surface avoidance (snow) costs more than its field
        // (dirt); the two-track less than the gravel around it.
        assert!(cost(7) > 5.0 * cost(3) && cost(8) < 0.1 * cost(2));
        let v = crate::VehicleParams::default();
        let s = vehicle_sinkage(c.get(2).unwrap(), &v);
        assert!((s.c - cost(2)).abs() < 1e-12 && (s.c_max - s.c).abs() < 1e-12);
        assert!((s.z_m - 0.0405).abs() < 0.0005, "gravel z = {}", s.z_m);
        assert_eq!(vehicle_sinkage(c.get(1).unwrap(), &v).c, 0.0);
    }

    #[test]
    fn rejects_bad_entries() {
        let bad = "[[surface]]\nid = 0\nname = \"x\"\nrigid = true\nsource = \"s\"\n";
        assert!(SurfaceCatalogue::from_toml(bad).is_err());
        let bad =
            "[[surface]]\nid = 3\nname = \"x\"\nn = 1.0\nk_c = -1.0\nk_phi = 1.0\nsource = \"s\"\n";
        let e = SurfaceCatalogue::from_toml(bad).unwrap_err().to_string();
        assert!(e.contains("k_c"), "{e}");
        assert!(SurfaceCatalogue::from_toml("nonsense = [").is_err());
    }
}
