//! Geographic (longitude, latitude) ↔ UTM, by the transverse Mercator series of
//! J. P. Snyder, "Map Projections — A Working Manual" (USGS PP 1395, 1987, eqs.
//! 3-21, 8-9…8-25). Pure.
//!
//! **[decision, ours]** A geographic DEM is projected to the UTM zone of its centre
//! (zone ⌊(λ + 180°)/6°⌋ + 1, north or south by the centre's latitude; the Norway
//! and Svalbard exceptions are not applied), on the WGS 84 ellipsoid, so a DEM
//! lands in the same frame as a UTM survey of the same place. Error budget: the
//! series is good to about 1 mm within ±4° of the central meridian (a map
//! is at most ≈ 20 km wide at 10 m cells, so it never strays further than ≈ 0.2°
//! past a zone edge); UTM's scale factor (0.9996 on the central meridian, up to
//! ≈ 1.0010 at a zone edge) makes map lengths differ from ground lengths by at
//! most 0.1 %; datums other than WGS 84 (NAD83, ETRS89: GRS 80, same shape to
//! 0.1 mm) are taken as WGS 84, which moves the map by their datum shift (≈ 1 m),
//! not its shape.

/// A reference ellipsoid: semi-major axis a (m) and flattening f.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-major axis, m.
    pub a: f64,
    /// Flattening.
    pub f: f64,
}

impl Ellipsoid {
    /// WGS 84.
    pub const WGS84: Ellipsoid = Ellipsoid {
        a: 6_378_137.0,
        f: 1.0 / 298.257_223_563,
    };
    /// Clarke 1866 (Snyder's worked examples).
    pub const CLARKE_1866: Ellipsoid = Ellipsoid {
        a: 6_378_206.4,
        f: 1.0 / 294.978_698_2,
    };

    fn e2(&self) -> f64 {
        self.f * (2.0 - self.f)
    }

    /// Meridian arc length from the equator to latitude `phi` (rad), m (Snyder 3-21).
    fn meridian_arc(&self, phi: f64) -> f64 {
        let e2 = self.e2();
        let (e4, e6) = (e2 * e2, e2 * e2 * e2);
        self.a
            * ((1.0 - e2 / 4.0 - 3.0 * e4 / 64.0 - 5.0 * e6 / 256.0) * phi
                - (3.0 * e2 / 8.0 + 3.0 * e4 / 32.0 + 45.0 * e6 / 1024.0) * (2.0 * phi).sin()
                + (15.0 * e4 / 256.0 + 45.0 * e6 / 1024.0) * (4.0 * phi).sin()
                - (35.0 * e6 / 3072.0) * (6.0 * phi).sin())
    }
}

/// A transverse Mercator projection: central meridian, scale on it, false origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransverseMercator {
    /// The ellipsoid.
    pub ellipsoid: Ellipsoid,
    /// Central meridian, degrees.
    pub lon0_deg: f64,
    /// Scale factor on the central meridian.
    pub k0: f64,
    /// Added to x, m.
    pub false_easting: f64,
    /// Added to y, m.
    pub false_northing: f64,
}

/// A UTM zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UtmZone {
    /// Zone number 1–60.
    pub number: u8,
    /// Northern hemisphere (false northing 0) or southern (10 000 km).
    pub north: bool,
}

impl UtmZone {
    /// The zone holding (lon, lat) in degrees (no Norway/Svalbard exceptions).
    pub fn containing(lon_deg: f64, lat_deg: f64) -> Self {
        let lon = (lon_deg + 180.0).rem_euclid(360.0);
        let number = ((lon / 6.0).floor() as i64).clamp(0, 59) as u8 + 1;
        Self {
            number,
            north: lat_deg >= 0.0,
        }
    }

    /// Central meridian, degrees.
    pub fn central_meridian_deg(&self) -> f64 {
        f64::from(self.number) * 6.0 - 183.0
    }

    /// The zone's WGS 84 EPSG code (326NN north, 327NN south).
    pub fn epsg(&self) -> u32 {
        if self.north {
            32600 + u32::from(self.number)
        } else {
            32700 + u32::from(self.number)
        }
    }

    /// The zone's projection on `ellipsoid`.
    pub fn projection(&self, ellipsoid: Ellipsoid) -> TransverseMercator {
        TransverseMercator {
            ellipsoid,
            lon0_deg: self.central_meridian_deg(),
            k0: 0.9996,
            false_easting: 500_000.0,
            false_northing: if self.north { 0.0 } else { 10_000_000.0 },
        }
    }
}

impl std::fmt::Display for UtmZone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "WGS 84 / UTM zone {}{} (EPSG {})",
            self.number,
            if self.north { 'N' } else { 'S' },
            self.epsg()
        )
    }
}

impl TransverseMercator {
    /// (lon, lat) degrees → (x, y) m (Snyder 8-9…8-15).
    pub fn forward(&self, lon_deg: f64, lat_deg: f64) -> (f64, f64) {
        let el = self.ellipsoid;
        let e2 = el.e2();
        let ep2 = e2 / (1.0 - e2);
        let phi = lat_deg.to_radians();
        let dlon = (lon_deg - self.lon0_deg + 540.0).rem_euclid(360.0) - 180.0;
        let (s, c) = phi.sin_cos();
        let n = el.a / (1.0 - e2 * s * s).sqrt();
        let t = (s / c).powi(2);
        let cc = ep2 * c * c;
        let a = dlon.to_radians() * c;
        let m = el.meridian_arc(phi);
        let x = self.k0
            * n
            * (a + (1.0 - t + cc) * a.powi(3) / 6.0
                + (5.0 - 18.0 * t + t * t + 72.0 * cc - 58.0 * ep2) * a.powi(5) / 120.0);
        let y = self.k0
            * (m + n
                * (s / c)
                * (a * a / 2.0
                    + (5.0 - t + 9.0 * cc + 4.0 * cc * cc) * a.powi(4) / 24.0
                    + (61.0 - 58.0 * t + t * t + 600.0 * cc - 330.0 * ep2) * a.powi(6) / 720.0));
        (x + self.false_easting, y + self.false_northing)
    }

    /// (x, y) m → (lon, lat) degrees (Snyder 7-19, 3-24, 8-17…8-25).
    pub fn inverse(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let el = self.ellipsoid;
        let e2 = el.e2();
        let ep2 = e2 / (1.0 - e2);
        let (e4, e6) = (e2 * e2, e2 * e2 * e2);
        let x = x_m - self.false_easting;
        let m = (y_m - self.false_northing) / self.k0;
        let mu = m / (el.a * (1.0 - e2 / 4.0 - 3.0 * e4 / 64.0 - 5.0 * e6 / 256.0));
        let r = (1.0 - e2).sqrt();
        let e1 = (1.0 - r) / (1.0 + r);
        let phi1 = mu
            + (3.0 * e1 / 2.0 - 27.0 * e1.powi(3) / 32.0) * (2.0 * mu).sin()
            + (21.0 * e1 * e1 / 16.0 - 55.0 * e1.powi(4) / 32.0) * (4.0 * mu).sin()
            + (151.0 * e1.powi(3) / 96.0) * (6.0 * mu).sin()
            + (1097.0 * e1.powi(4) / 512.0) * (8.0 * mu).sin();
        let (s, c) = phi1.sin_cos();
        let c1 = ep2 * c * c;
        let t1 = (s / c).powi(2);
        let w = 1.0 - e2 * s * s;
        let n1 = el.a / w.sqrt();
        let r1 = el.a * (1.0 - e2) / w.powf(1.5);
        let d = x / (n1 * self.k0);
        let phi = phi1
            - (n1 * (s / c) / r1)
                * (d * d / 2.0
                    - (5.0 + 3.0 * t1 + 10.0 * c1 - 4.0 * c1 * c1 - 9.0 * ep2) * d.powi(4) / 24.0
                    + (61.0 + 90.0 * t1 + 298.0 * c1 + 45.0 * t1 * t1
                        - 252.0 * ep2
                        - 3.0 * c1 * c1)
                        * d.powi(6)
                        / 720.0);
        let lon = self.lon0_deg
            + ((d - (1.0 + 2.0 * t1 + c1) * d.powi(3) / 6.0
                + (5.0 - 2.0 * c1 + 28.0 * t1 - 3.0 * c1 * c1 + 8.0 * ep2 + 24.0 * t1 * t1)
                    * d.powi(5)
                    / 120.0)
                / c)
                .to_degrees();
        (lon, phi.to_degrees())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn snyder_worked_example() {
        // Snyder (1987) p. 269: φ = 40°30' N, λ = 73°30' W, λ0 = 75° W, k0 = 0.9996,
        // Clarke 1866 → x = 127 106.5 m, y = 4 484 124.4 m.
        let tm = TransverseMercator {
            ellipsoid: Ellipsoid::CLARKE_1866,
            lon0_deg: -75.0,
            k0: 0.9996,
            false_easting: 0.0,
            false_northing: 0.0,
        };
        let (x, y) = tm.forward(-73.5, 40.5);
        assert!((x - 127_106.5).abs() < 0.1, "{x}");
        assert!((y - 4_484_124.4).abs() < 0.1, "{y}");
        let (lon, lat) = tm.inverse(x, y);
        assert!(
            (lon + 73.5).abs() < 1e-9 && (lat - 40.5).abs() < 1e-9,
            "{lon} {lat}"
        );
    }

    #[test]
    fn utm_zones_and_round_trips() {
        let z = UtmZone::containing(-97.33, 32.67);
        assert_eq!((z.number, z.north, z.epsg()), (14, true, 32614));
        assert_eq!(z.central_meridian_deg(), -99.0);
        assert_eq!(UtmZone::containing(69.2, 33.3).epsg(), 32642);
        assert_eq!(UtmZone::containing(151.2, -33.9).epsg(), 32756);
        assert_eq!(UtmZone::containing(180.0, 0.0).number, 1);
        let tm = z.projection(Ellipsoid::WGS84);
        // The central meridian maps to the false easting; the equator to northing 0.
        let (x, y) = tm.forward(-99.0, 0.0);
        assert!((x - 500_000.0).abs() < 1e-6 && y.abs() < 1e-6);
        // One degree of latitude at 45° is 111 132 m on WGS 84, × k0 on the meridian.
        let (_, y0) = tm.forward(-99.0, 44.5);
        let (_, y1) = tm.forward(-99.0, 45.5);
        assert!(((y1 - y0) - 111_132.0 * 0.9996).abs() < 5.0, "{}", y1 - y0);
        for (lon, lat) in [
            (-97.33, 32.67),
            (-101.9, 10.0),
            (-96.1, 70.0),
            (-99.0, 0.01),
        ] {
            let (x, y) = tm.forward(lon, lat);
            let (lo, la) = tm.inverse(x, y);
            let (x2, y2) = tm.forward(lo, la);
            assert!(
                (x2 - x).abs() < 1e-3 && (y2 - y).abs() < 1e-3,
                "{lon} {lat}"
            );
        }
    }
}
