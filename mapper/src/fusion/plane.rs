//! Least-squares planes z = a + gx·u + gy·v through points, shared by the gated
//! start-patch fill ([`super::fill`]) and the edge of the support surface
//! ([`super::surface`]), docs/design.md §12. Pure.

/// The least-squares plane through `pts` (x, y, z in metres) in coordinates
/// relative to `origin`: (a, gx, gy), a the height at the origin, gx and gy the
/// gradient (m/m). `None` for fewer than three points or a degenerate (collinear)
/// set, or non-finite input. Solved with centred moments (numerically stable far
/// from the origin).
pub(crate) fn fit(pts: &[(f64, f64, f64)], origin: (f64, f64)) -> Option<(f64, f64, f64)> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mut su, mut sv, mut suu, mut suv, mut svv, mut sz, mut suz, mut svz) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, z) in pts {
        let (u, v) = (x - origin.0, y - origin.1);
        su += u;
        sv += v;
        suu += u * u;
        suv += u * v;
        svv += v * v;
        sz += z;
        suz += u * z;
        svz += v * z;
    }
    let (mu, mv, mz) = (su / n, sv / n, sz / n);
    let (cuu, cuv, cvv) = (suu / n - mu * mu, suv / n - mu * mv, svv / n - mv * mv);
    let (cuz, cvz) = (suz / n - mu * mz, svz / n - mv * mz);
    let det = cuu * cvv - cuv * cuv;
    let scale = (cuu + cvv).max(1e-12);
    if !det.is_finite() || det.abs() <= 1e-6 * scale * scale {
        return None;
    }
    let gx = (cuz * cvv - cvz * cuv) / det;
    let gy = (cvz * cuu - cuz * cuv) / det;
    let a = mz - gx * mu - gy * mv;
    a.is_finite().then_some((a, gx, gy))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::fit;

    #[test]
    fn recovers_an_exact_plane_and_refuses_collinear_points() {
        let plane = |x: f64, y: f64| 2.0 + 0.1 * (x - 5.0) - 0.3 * (y - 7.0);
        let pts: Vec<_> = [(4.0, 6.0), (6.0, 6.5), (5.5, 8.0), (4.2, 7.7)]
            .iter()
            .map(|&(x, y)| (x, y, plane(x, y)))
            .collect();
        let (a, gx, gy) = fit(&pts, (5.0, 7.0)).unwrap();
        assert!((a - 2.0).abs() < 1e-12 && (gx - 0.1).abs() < 1e-12 && (gy + 0.3).abs() < 1e-12);
        let line: Vec<_> = (0..5)
            .map(|k| (f64::from(k), 2.0 * f64::from(k), 1.0))
            .collect();
        assert_eq!(fit(&line, (0.0, 0.0)), None);
        assert_eq!(fit(&pts[..2], (0.0, 0.0)), None);
    }
}
