//! A crop rectangle in map metres (`--crop X0,Y0,W,H` of `vctp map from-las` and
//! `vctp map from-dem`): the lower-left corner and the size. Pure.

/// A rectangle in map metres: [x0, x0 + w) × [y0, y0 + h).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crop {
    /// x of the lower-left corner, m.
    pub x0: f64,
    /// y of the lower-left corner, m.
    pub y0: f64,
    /// Width, m (> 0).
    pub w: f64,
    /// Height, m (> 0).
    pub h: f64,
}

impl Crop {
    /// Parses `X0,Y0,W,H` (metres; W and H positive, all within the map's
    /// coordinate range).
    pub fn parse(s: &str) -> Result<Self, String> {
        let v: Vec<f64> = s
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("`{s}`: expected X0,Y0,W,H in metres"))?;
        let [x0, y0, w, h] = v[..] else {
            return Err(format!(
                "`{s}`: expected 4 numbers X0,Y0,W,H in metres, got {}",
                v.len()
            ));
        };
        let max = ipc_types::bounds::MAX_COORD_M;
        if !(x0.is_finite() && y0.is_finite() && x0.abs() <= max && y0.abs() <= max) {
            return Err(format!(
                "`{s}`: the corner must be finite and within ±{max} m"
            ));
        }
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && w <= max && h <= max) {
            return Err(format!("`{s}`: W and H must be positive metres"));
        }
        Ok(Self { x0, y0, w, h })
    }

    /// Whether (x, y) lies inside (half-open at the +x/+y edges).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && x < self.x0 + self.w && y >= self.y0 && y < self.y0 + self.h
    }

    /// Whether it overlaps the box (x min, y min, x max, y max).
    pub fn overlaps(&self, b: &[f64; 4]) -> bool {
        self.x0 < b[2] && self.x0 + self.w > b[0] && self.y0 < b[3] && self.y0 + self.h > b[1]
    }
}

impl std::fmt::Display for Crop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} × {} m at ({}, {})", self.w, self.h, self.x0, self.y0)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn parses_and_refuses() {
        let c = Crop::parse("698000, 6259850,150,100.5").unwrap();
        assert_eq!((c.x0, c.y0, c.w, c.h), (698000.0, 6259850.0, 150.0, 100.5));
        assert!(c.contains(698000.0, 6259850.0) && !c.contains(698150.0, 6259900.0));
        assert!(c.overlaps(&[698100.0, 6259900.0, 699000.0, 6260000.0]));
        assert!(!c.overlaps(&[698150.0, 6259850.0, 699000.0, 6260000.0]));
        for bad in [
            "1,2,3",
            "1,2,0,4",
            "1,2,3,-4",
            "a,b,c,d",
            "1e300,0,1,1",
            "1,2,3,4,5",
        ] {
            assert!(Crop::parse(bad).is_err(), "{bad}");
        }
    }
}
