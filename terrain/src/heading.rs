//! Heading bins: eight headings ψ_h = 2πh/8, h = 0 facing +x (east), counter-clockwise.

use std::fmt;

/// One of the eight heading bins. Always in 0..8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Heading(u8);

impl Heading {
    /// Number of heading bins.
    pub const COUNT: usize = 8;

    /// All eight headings, in bin order.
    pub const ALL: [Heading; 8] = [
        Heading(0),
        Heading(1),
        Heading(2),
        Heading(3),
        Heading(4),
        Heading(5),
        Heading(6),
        Heading(7),
    ];

    /// The heading of bin `h mod 8`.
    pub const fn new(h: u8) -> Self {
        Heading(h % 8)
    }

    /// The bin index, 0..8.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// The bin as u8, 0..8.
    pub const fn bin(self) -> u8 {
        self.0
    }

    /// ψ_h = 2πh/8 in radians.
    pub fn psi_rad(self) -> f64 {
        std::f64::consts::TAU * f64::from(self.0) / 8.0
    }

    /// The heading rotated by `k` bins (k·45°, counter-clockwise).
    pub const fn rotated(self, k: i32) -> Self {
        Heading(((self.0 as i32 + k).rem_euclid(8)) as u8)
    }

    /// The opposite heading (h + 4), the body heading when reversing along h.
    pub const fn opposite(self) -> Self {
        self.rotated(4)
    }

    /// The grid step (di, dj) of this heading on the 8-connected grid.
    pub const fn grid_step(self) -> (i32, i32) {
        match self.0 {
            0 => (1, 0),
            1 => (1, 1),
            2 => (0, 1),
            3 => (-1, 1),
            4 => (-1, 0),
            5 => (-1, -1),
            6 => (0, -1),
            _ => (1, -1),
        }
    }

    /// The heading whose grid step is (di, dj), for unit steps; `None` otherwise.
    pub fn from_grid_step(di: i32, dj: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|h| h.grid_step() == (di, dj))
    }

    /// The nearest heading bin to an angle in radians (any range).
    pub fn nearest(psi_rad: f64) -> Self {
        let bins = (psi_rad / (std::f64::consts::TAU / 8.0)).round() as i64;
        Heading(bins.rem_euclid(8) as u8)
    }
}

impl fmt::Display for Heading {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "h{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_angles_agree() {
        for h in Heading::ALL {
            let (di, dj) = h.grid_step();
            let a = f64::from(dj).atan2(f64::from(di));
            assert_eq!(Heading::nearest(a), h);
            assert_eq!(Heading::from_grid_step(di, dj), Some(h));
            assert_eq!(h.opposite().opposite(), h);
        }
        assert_eq!(Heading::nearest(-0.1), Heading::new(0));
        assert_eq!(Heading::new(9), Heading::new(1));
        assert_eq!(Heading::new(0).rotated(-1), Heading::new(7));
    }
}
