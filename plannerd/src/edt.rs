//! Exact Euclidean distance transform on the grid (Felzenszwalb & Huttenlocher 2012),
//! distances between cell centres, in metres.

use terrain::GridGeometry;

/// 1D squared distance transform of `f` (∞ = no site) into `d`.
fn dt1(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let mut k = 0usize;
    let mut have = false;
    for q in 0..n {
        if !f[q].is_finite() {
            continue;
        }
        if !have {
            v[0] = q;
            z[0] = f64::NEG_INFINITY;
            z[1] = f64::INFINITY;
            k = 0;
            have = true;
            continue;
        }
        loop {
            let p = v[k];
            let qf = q as f64;
            let pf = p as f64;
            let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * qf - 2.0 * pf);
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola dominates everywhere.
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    if !have {
        d.iter_mut().for_each(|x| *x = f64::INFINITY);
        return;
    }
    let mut k = 0usize;
    for (q, dq) in d.iter_mut().enumerate() {
        let qf = q as f64;
        while z[k + 1] < qf {
            k += 1;
        }
        let p = v[k] as f64;
        *dq = (qf - p) * (qf - p) + f[v[k]];
    }
}

/// Distance (m) from every cell centre to the nearest cell with `site[c] == true`
/// (∞ when there is none).
pub(crate) fn distance_m(geometry: &GridGeometry, site: &[bool]) -> Vec<f32> {
    let w = geometry.width as usize;
    let h = geometry.height as usize;
    let n = w.max(h);
    let mut f = vec![0.0f64; n];
    let mut d = vec![0.0f64; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut sq = vec![f64::INFINITY; w * h];
    // Columns.
    for i in 0..w {
        for j in 0..h {
            f[j] = if site[j * w + i] { 0.0 } else { f64::INFINITY };
        }
        dt1(&f[..h], &mut d[..h], &mut v, &mut z);
        for j in 0..h {
            sq[j * w + i] = d[j];
        }
    }
    // Rows.
    let r = f64::from(geometry.resolution_m);
    let mut out = vec![f32::INFINITY; w * h];
    for j in 0..h {
        f[..w].copy_from_slice(&sq[j * w..(j + 1) * w]);
        dt1(&f[..w], &mut d[..w], &mut v, &mut z);
        for i in 0..w {
            out[j * w + i] = (d[i].sqrt() * r) as f32;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let g = GridGeometry::new(0.0, 0.0, 0.5, 13, 9).unwrap();
        let mut site = vec![false; g.len()];
        for k in [5usize, 17, 60, 61, 100] {
            site[k] = true;
        }
        let d = distance_m(&g, &site);
        for (c, dc) in d.iter().enumerate() {
            let (ci, cj) = g.cell_of(c);
            let mut best = f64::INFINITY;
            for (s, _) in site.iter().enumerate().filter(|(_, &b)| b) {
                let (si, sj) = g.cell_of(s);
                let dx = f64::from(ci) - f64::from(si);
                let dy = f64::from(cj) - f64::from(sj);
                best = best.min((dx * dx + dy * dy).sqrt() * 0.5);
            }
            assert!(
                (f64::from(*dc) - best).abs() < 1e-4,
                "cell {c}: {} vs {best}",
                dc
            );
        }
        assert!(distance_m(&g, &vec![false; g.len()])
            .iter()
            .all(|x| x.is_infinite()));
    }
}
