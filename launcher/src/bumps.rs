//! Synthetic increments for `vctp stress`: a fully observed base map (a scenario's
//! final map) and random M × M m terrain bumps on it. Each bump patch rewrites the
//! base cells plus a smooth bump, so the map never drifts away from the base.

use crate::LaunchError;
use ipc_types::{increment_flags, MapCell, MapIncrementHeader};
use terrain::scenario::{self, Family};
use terrain::{MapParams, ScenarioInfo, TerrainMap};

/// A small deterministic generator (SplitMix64).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Parameters of the bumps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BumpParams {
    /// Patch edge, m.
    pub patch_m: f64,
    /// Largest bump height (up or down), m.
    pub amplitude_m: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for BumpParams {
    fn default() -> Self {
        Self {
            patch_m: 2.0,
            amplitude_m: 0.04,
            seed: 0x5354_5245_5353,
        }
    }
}

/// The built-in base map of `vctp stress`: the final map of the surface-avoidance
/// scenario (variant 0, 200 × 120 cells at 0.2 m, fully observed), with its start
/// and goal.
pub fn builtin_base() -> Result<(TerrainMap, ScenarioInfo), LaunchError> {
    let s = scenario::generate(Family::SurfaceAvoidance, 0)?;
    let g = scenario::geometry();
    let mut base = TerrainMap::new(g, Family::SurfaceAvoidance.map_id(0), MapParams::default())?;
    for inc in &s.increments {
        base.apply(&inc.header, &inc.cells)?;
    }
    Ok((base, s.info))
}

/// The base map and a generator of bump increments on it.
#[derive(Debug, Clone)]
pub struct BumpSource {
    base: TerrainMap,
    params: BumpParams,
    rng: Rng,
    patch_cells: u32,
}

impl BumpSource {
    /// Bumps on `base` (any map, e.g. a recording's final map).
    pub fn on_map(base: TerrainMap, params: BumpParams) -> Result<Self, LaunchError> {
        let g = *base.geometry();
        let res = f64::from(g.resolution_m);
        if !(params.patch_m.is_finite() && params.patch_m >= res) {
            return Err(LaunchError::Patch {
                patch_m: params.patch_m,
                resolution_m: res,
            });
        }
        let patch_cells = ((params.patch_m / res).round() as u32).min(g.width.min(g.height));
        Ok(Self {
            base,
            params,
            rng: Rng::new(params.seed),
            patch_cells,
        })
    }

    /// Patch edge in cells.
    pub fn patch_cells(&self) -> u32 {
        self.patch_cells
    }

    /// The whole base map as one NEW_MAP increment.
    pub fn base_increment(&self) -> (MapIncrementHeader, Vec<MapCell>) {
        let mut h = self.base.header_template();
        h.flags = increment_flags::NEW_MAP;
        h.patch_w = h.width;
        h.patch_h = h.height;
        let cells = (0..self.base.geometry().len())
            .map(|k| self.base.cell(k))
            .collect();
        (h, cells)
    }

    /// The next random bump patch.
    pub fn next_bump(&mut self, stamp_ns: u64) -> (MapIncrementHeader, Vec<MapCell>) {
        let g = *self.base.geometry();
        let n = self.patch_cells;
        let i0 = (self.rng.uniform(0.0, f64::from(g.width - n + 1)) as u32).min(g.width - n);
        let j0 = (self.rng.uniform(0.0, f64::from(g.height - n + 1)) as u32).min(g.height - n);
        let amp = self
            .rng
            .uniform(-self.params.amplitude_m, self.params.amplitude_m) as f32;
        let mut h = self.base.header_template();
        h.stamp_ns = stamp_ns;
        h.patch_i0 = i0;
        h.patch_j0 = j0;
        h.patch_w = n;
        h.patch_h = n;
        let half = f64::from(n) / 2.0;
        let mut cells = Vec::with_capacity((n * n) as usize);
        for dj in 0..n {
            for di in 0..n {
                let mut c = self.base.cell(g.index(i0 + di, j0 + dj));
                let (u, v) = (
                    (f64::from(di) + 0.5 - half) / half,
                    (f64::from(dj) + 0.5 - half) / half,
                );
                let r2 = (u * u + v * v).min(1.0);
                let w = (0.5 + 0.5 * (std::f64::consts::PI * r2.sqrt()).cos()) as f32;
                if c.flags & ipc_types::cell_flags::GEOMETRY_OBSERVED != 0 {
                    c.z_support_m += amp * w;
                    if c.z_upper_m.is_finite() {
                        c.z_upper_m += amp * w;
                    }
                }
                cells.push(c);
            }
        }
        (h, cells)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumps_stay_inside_and_apply() {
        let (base, _) = builtin_base().unwrap();
        let mut src = BumpSource::on_map(base, BumpParams::default()).unwrap();
        let (h, c) = src.base_increment();
        let mut map =
            TerrainMap::new(*src.base.geometry(), h.map_id, MapParams::default()).unwrap();
        map.apply(&h, &c).unwrap();
        for k in 0..200 {
            let (h, c) = src.next_bump(k);
            assert_eq!((h.patch_w, h.patch_h), (10, 10));
            assert!(ipc_types::check::check_increment(&h, c.len()).is_ok());
            map.apply(&h, &c).unwrap();
        }
    }
}
