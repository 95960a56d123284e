//! Plausibility checks of a survey file (pure): does the header's CRS agree with
//! the coordinates, and is z an elevation or a height above ground? Both are
//! decisions of ours (docs/design.md §12, "A CRS that contradicts the coordinates",
//! "Height-normalised tiles"):
//!
//! - a geographic CRS whose header bounds leave ±180° / ±90° is contradicted (the
//!   numbers are projected lengths; often a default an exporter wrote); a projected
//!   CRS whose bounds lie within ±180 / ±90 and span less than 1 unit on both axes
//!   (yet more than 0) reads as degrees; `--units` overrides either;
//! - a tile is taken for height-normalised when it spans at least
//!   [`NORMALISED_MIN_SPAN_M`] on both axes and either its ground class (2; at least
//!   [`NORMALISED_MIN_GROUND`] points) has |mean| ≤ 0.5 m and σ ≤ 0.5 m, or the lowest
//!   returns of its 10 m blocks (≥ 3 points each, ≥ 9 blocks) have |median| ≤ 0.5 m and
//!   a 10–90 % spread ≤ 1 m; `--allow-normalised` maps it anyway (a polder, a beach).

use crate::fusion::Point;
use std::collections::HashMap;

/// Smallest extent (m, both axes) for the normalisation check.
pub const NORMALISED_MIN_SPAN_M: f64 = 20.0;
/// Fewest ground-class points for the ground criterion.
pub const NORMALISED_MIN_GROUND: u64 = 100;
/// Block edge of the lowest-return criterion, m.
pub const BLOCK_M: f64 = 10.0;
/// Most blocks tracked (beyond, the lowest-return criterion is not used).
pub const MAX_BLOCKS: usize = 1 << 20;
/// ASPRS ground.
const GROUND: u8 = 2;

/// What a pass over the kept points learns: their extent, the ground class's
/// height moments and the lowest return per 10 m block. Bounded memory (at most
/// [`MAX_BLOCKS`] blocks).
#[derive(Debug, Clone, Default)]
pub struct LowStats {
    extent: Option<[f64; 4]>,
    ground_n: u64,
    ground_sum: f64,
    ground_sum2: f64,
    blocks: HashMap<(i64, i64), (f64, u32)>,
    blocks_overflow: bool,
}

impl LowStats {
    /// Adds points (metres) with their classification codes.
    pub fn add(&mut self, points: &[Point], codes: &[u8]) {
        for (p, &code) in points.iter().zip(codes) {
            let max_z = f64::from(terrain::map::MAX_ELEVATION_M);
            if !(p.x_m.is_finite() && p.y_m.is_finite() && p.z_m.is_finite()) || p.z_m.abs() > max_z
            {
                continue;
            }
            let e = self.extent.get_or_insert([p.x_m, p.y_m, p.x_m, p.y_m]);
            *e = [
                e[0].min(p.x_m),
                e[1].min(p.y_m),
                e[2].max(p.x_m),
                e[3].max(p.y_m),
            ];
            if code == GROUND {
                self.ground_n += 1;
                self.ground_sum += p.z_m;
                self.ground_sum2 += p.z_m * p.z_m;
            }
            let key = (
                (p.x_m / BLOCK_M).floor() as i64,
                (p.y_m / BLOCK_M).floor() as i64,
            );
            if let Some(b) = self.blocks.get_mut(&key) {
                b.0 = b.0.min(p.z_m);
                b.1 = b.1.saturating_add(1);
            } else if self.blocks.len() < MAX_BLOCKS {
                self.blocks.insert(key, (p.z_m, 1));
            } else {
                self.blocks_overflow = true;
            }
        }
    }

    /// The extent (min x, min y, max x, max y) of the finite points, m.
    pub fn extent(&self) -> Option<[f64; 4]> {
        self.extent
    }

    /// Ground class: (points, mean, standard deviation), m.
    pub fn ground(&self) -> Option<(u64, f64, f64)> {
        (self.ground_n > 0).then(|| {
            let n = self.ground_n as f64;
            let mean = self.ground_sum / n;
            let var = (self.ground_sum2 / n - mean * mean).max(0.0);
            (self.ground_n, mean, var.sqrt())
        })
    }

    /// Kept returns per m² over the blocks holding at least 3 of them (the density
    /// of the covered area, not of the header's or the extent's rectangle).
    pub fn density_per_m2(&self) -> Option<f64> {
        if self.blocks_overflow {
            return None;
        }
        let (n, blocks) = self
            .blocks
            .values()
            .filter(|b| b.1 >= 3)
            .fold((0u64, 0u64), |(n, k), b| (n + u64::from(b.1), k + 1));
        (blocks > 0).then(|| n as f64 / (blocks as f64 * BLOCK_M * BLOCK_M))
    }

    /// Lowest returns of the blocks with at least 3 points: (blocks, median, 10 %
    /// and 90 % quantiles), m.
    pub fn block_minima(&self) -> Option<(usize, f64, f64, f64)> {
        if self.blocks_overflow {
            return None;
        }
        let mut v: Vec<f64> = self
            .blocks
            .values()
            .filter(|b| b.1 >= 3)
            .map(|b| b.0)
            .collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
        Some((v.len(), q(0.5), q(0.1), q(0.9)))
    }
}

/// Why the tile looks height-normalised, if it does (module docs).
pub fn normalised(s: &LowStats) -> Option<String> {
    let e = s.extent()?;
    let (w, h) = (e[2] - e[0], e[3] - e[1]);
    if w < NORMALISED_MIN_SPAN_M || h < NORMALISED_MIN_SPAN_M {
        return None;
    }
    let mut evidence = Vec::new();
    let ground = s
        .ground()
        .filter(|&(n, mean, sd)| n >= NORMALISED_MIN_GROUND && mean.abs() <= 0.5 && sd <= 0.5);
    if let Some((n, mean, sd)) = ground {
        evidence.push(format!(
            "its {n} ground (class 2) returns lie at {mean:.2} ± {sd:.2} m"
        ));
    }
    let blocks = s
        .block_minima()
        .filter(|&(n, med, p10, p90)| n >= 9 && med.abs() <= 0.5 && p90 - p10 <= 1.0);
    if let Some((n, med, p10, p90)) = blocks {
        evidence.push(format!(
            "the lowest returns of its {n} {BLOCK_M} m blocks have median {med:.2} m \
             (10–90 %: {p10:.2}..{p90:.2} m)"
        ));
    }
    if evidence.is_empty() {
        return None;
    }
    Some(format!(
        "z looks like height above ground, not elevation (a height-normalised tile): over \
         {w:.0} × {h:.0} m, {}; real terrain is not that flat at 0 m. Mapped as it is, the \
         ground would be flat at 0 m and canopy heights read as obstacles on it. Use the tile \
         before normalisation, or pass --allow-normalised to map it anyway",
        evidence.join(", and ")
    ))
}

fn degrees_range(b: &[f64; 4]) -> bool {
    b[0] >= -180.0 && b[2] <= 180.0 && b[1] >= -90.0 && b[3] <= 90.0
}

/// Why header bounds (min x, min y, max x, max y, file units) contradict a
/// geographic CRS, if they do.
pub fn geographic_contradiction(b: &[f64; 4]) -> Option<String> {
    (!degrees_range(b)).then(|| {
        format!(
            "the CRS says geographic (longitude/latitude in degrees) but the header bounds x \
             {:.3}..{:.3}, y {:.3}..{:.3} are far outside ±180° / ±90°: the coordinates are \
             projected lengths and the CRS record is likely wrong (a default written by the \
             exporting tool, or the base CRS of a projected one); pass --units m|ft|us-ft to \
             say what they are",
            b[0], b[2], b[1], b[3]
        )
    })
}

/// Why header bounds (file units) contradict a projected CRS in `unit`, if they
/// look like degrees.
pub fn projected_contradiction(b: &[f64; 4], unit: &super::units::LengthUnit) -> Option<String> {
    let (w, h) = (b[2] - b[0], b[3] - b[1]);
    let tiny = w < 1.0 && h < 1.0 && (w > 0.0 || h > 0.0);
    (degrees_range(b) && tiny).then(|| {
        let lat = (0.5 * (b[1] + b[3])).to_radians();
        format!(
            "the CRS is projected in {} but the header bounds x {:.6}..{:.6}, y {:.6}..{:.6} \
             span {w:.6} × {h:.6} units within ±180 / ±90: they look like longitude/latitude \
             degrees (≈ {:.0} × {:.0} m), and the CRS record is likely wrong; reproject the \
             file to a projected CRS, or pass --units m|ft|us-ft if the numbers really are \
             lengths",
            unit.name,
            b[0],
            b[2],
            b[1],
            b[3],
            w * 111_320.0 * lat.cos(),
            h * 110_574.0
        )
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::survey::units::LengthUnit;

    fn tile(z: impl Fn(f64, f64) -> f64, ground: bool) -> LowStats {
        let mut s = LowStats::default();
        let mut pts = Vec::new();
        let mut codes = Vec::new();
        for a in 0..90 {
            for b in 0..90 {
                let (x, y) = (481_260.0 + f64::from(a), 3_812_921.0 + f64::from(b));
                pts.push(Point::new(x, y, z(x, y)));
                codes.push(if ground { 2 } else { 1 });
                // A tree return above every tenth point.
                if a % 10 == 0 {
                    pts.push(Point::new(x, y, z(x, y) + 15.0));
                    codes.push(5);
                }
            }
        }
        s.add(&pts, &codes);
        s
    }

    #[test]
    fn normalised_tiles_are_told_from_terrain() {
        let flat0 = |x: f64, _: f64| 0.05 * ((x * 7.0).sin() + 1.0);
        let why = normalised(&tile(flat0, true)).unwrap();
        assert!(
            why.contains("ground (class 2)") && why.contains("--allow-normalised"),
            "{why}"
        );
        // No ground class: the lowest returns alone.
        let why = normalised(&tile(flat0, false)).unwrap();
        assert!(
            why.contains("lowest returns") && !why.contains("class 2"),
            "{why}"
        );
        // Terrain: a 2 % slope at 1500 m, or flat at 40 m.
        assert!(normalised(&tile(|x, _| 1500.0 + 0.02 * x, true)).is_none());
        assert!(normalised(&tile(|_, _| 40.0, true)).is_none());
        // Sloping terrain through 0 m (a coast): the spread is too wide.
        assert!(normalised(&tile(|x, _| 0.05 * (x - 481_305.0), true)).is_none());
        // Too small to tell.
        let mut s = LowStats::default();
        s.add(
            &[Point::new(0.0, 0.0, 0.0), Point::new(5.0, 5.0, 0.0)],
            &[2, 2],
        );
        assert!(normalised(&s).is_none());
        assert_eq!(s.extent(), Some([0.0, 0.0, 5.0, 5.0]));
        // Non-finite points are left out of the extent.
        s.add(
            &[Point::new(f64::NAN, 1e9, 0.0), Point::new(1.0, 1.0, 1e9)],
            &[2, 2],
        );
        assert_eq!(s.extent(), Some([0.0, 0.0, 5.0, 5.0]));
    }

    #[test]
    fn crs_contradictions() {
        // Geographic CRS, UTM-sized numbers.
        let why =
            geographic_contradiction(&[393_775.8, 3_689_071.9, 394_069.2, 3_689_273.1]).unwrap();
        assert!(why.contains("±180") && why.contains("--units"), "{why}");
        assert!(geographic_contradiction(&[-97.5, 32.5, -97.4, 32.6]).is_none());
        // Projected metres, degree-sized numbers.
        let m = LengthUnit::metre();
        let why = projected_contradiction(&[-97.485, 32.52, -97.48, 32.523], &m).unwrap();
        assert!(
            why.contains("degrees") && why.contains("≈ 469 × 332 m"),
            "{why}"
        );
        assert!(
            projected_contradiction(&[481_260.0, 3_812_921.0, 481_350.0, 3_813_011.0], &m)
                .is_none()
        );
        // A local frame tens of metres across, and a single point, are fine.
        assert!(projected_contradiction(&[0.0, 0.0, 50.0, 30.0], &m).is_none());
        assert!(projected_contradiction(&[0.0, 0.0, 0.0, 0.0], &m).is_none());
    }
}
