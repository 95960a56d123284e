//! A filleted polyline: straight runs between vertices, each interior corner rounded
//! by a circular arc of one radius tangent to both runs. Used for the centreline of
//! the contact-placement two-track; the only query is the distance of a point to the
//! curve.

/// One piece of the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// A segment from `a` to `b`, m.
    Line { a: (f64, f64), b: (f64, f64) },
    /// An arc of `radius_m` about `centre` from the radius towards `from` to the
    /// radius towards `to` (less than a half turn).
    Arc {
        centre: (f64, f64),
        radius_m: f64,
        from: (f64, f64),
        to: (f64, f64),
    },
}

/// A polyline with circular fillets at its interior vertices.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FilletedPath {
    pieces: Vec<Piece>,
}

fn sub(p: (f64, f64), q: (f64, f64)) -> (f64, f64) {
    (p.0 - q.0, p.1 - q.1)
}

fn cross(p: (f64, f64), q: (f64, f64)) -> f64 {
    p.0 * q.1 - p.1 * q.0
}

fn dot(p: (f64, f64), q: (f64, f64)) -> f64 {
    p.0 * q.0 + p.1 * q.1
}

fn unit(p: (f64, f64)) -> (f64, f64) {
    let n = p.0.hypot(p.1);
    (p.0 / n, p.1 / n)
}

impl FilletedPath {
    /// The path through `vertices` (≥ 2, consecutive ones distinct) with every
    /// interior corner rounded by an arc of `radius_m`. The caller keeps the runs long
    /// enough for the tangent lengths R·tan(φ/2) of the corners at both of their ends.
    pub(crate) fn new(vertices: &[(f64, f64)], radius_m: f64) -> Self {
        let mut pieces = Vec::new();
        let Some(&first) = vertices.first() else {
            return Self { pieces };
        };
        let mut from = first;
        for w in vertices.windows(3) {
            let (p, v, n) = (w[0], w[1], w[2]);
            let (u_in, u_out) = (unit(sub(v, p)), unit(sub(n, v)));
            let turn = cross(u_in, u_out);
            let phi = turn.atan2(dot(u_in, u_out));
            if phi.abs() < 1e-9 {
                continue;
            }
            let t = radius_m * (0.5 * phi.abs()).tan();
            let t_in = (v.0 - u_in.0 * t, v.1 - u_in.1 * t);
            let t_out = (v.0 + u_out.0 * t, v.1 + u_out.1 * t);
            // Centre on the inside of the turn: the left normal for a left turn.
            let s = turn.signum();
            let centre = (
                t_in.0 - s * u_in.1 * radius_m,
                t_in.1 + s * u_in.0 * radius_m,
            );
            pieces.push(Piece::Line { a: from, b: t_in });
            pieces.push(Piece::Arc {
                centre,
                radius_m,
                from: t_in,
                to: t_out,
            });
            from = t_out;
        }
        if let Some(&last) = vertices.last() {
            pieces.push(Piece::Line { a: from, b: last });
        }
        Self { pieces }
    }

    /// Distance from `p` to the curve, m (∞ for an empty path).
    pub(crate) fn distance_m(&self, p: (f64, f64)) -> f64 {
        self.pieces
            .iter()
            .map(|piece| match *piece {
                Piece::Line { a, b } => {
                    let ab = sub(b, a);
                    let len2 = dot(ab, ab);
                    let t = if len2 > 0.0 {
                        (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let q = (a.0 + t * ab.0, a.1 + t * ab.1);
                    (p.0 - q.0).hypot(p.1 - q.1)
                }
                Piece::Arc {
                    centre,
                    radius_m,
                    from,
                    to,
                } => {
                    let (a, b, q) = (sub(from, centre), sub(to, centre), sub(p, centre));
                    let s = cross(a, b).signum();
                    // Inside the sector between the two radii (ends: covered by the lines).
                    if s * cross(a, q) >= 0.0 && s * cross(q, b) >= 0.0 {
                        (q.0.hypot(q.1) - radius_m).abs()
                    } else {
                        f64::INFINITY
                    }
                }
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    #[test]
    fn straight_path_is_a_segment() {
        let p = FilletedPath::new(&[(0.0, 0.0), (10.0, 0.0)], 3.0);
        assert!((p.distance_m((5.0, 0.6)) - 0.6).abs() < 1e-12);
        assert!((p.distance_m((-1.0, 0.0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn corner_is_a_tangent_arc_of_the_radius() {
        // 0° run, then 45° up: the fillet of radius 3 starts R·tan(22.5°) before the vertex.
        let r = 3.0;
        let p = FilletedPath::new(&[(0.0, 0.0), (10.0, 0.0), (20.0, 10.0)], r);
        let t = r * (0.5 * FRAC_PI_4).tan();
        let arc_start = (10.0 - t, 0.0);
        assert!(p.distance_m(arc_start) < 1e-12);
        // Mid-arc point: at 22.5° round the centre (10 − t, 3).
        let mid = (
            10.0 - t + r * (0.5 * FRAC_PI_4).sin(),
            r - r * (0.5 * FRAC_PI_4).cos(),
        );
        assert!(p.distance_m(mid) < 1e-9);
        // The vertex itself lies off the rounded curve, outside the turn.
        let off = p.distance_m((10.0, 0.0));
        let expected = r / (0.5 * FRAC_PI_4).cos() - r;
        assert!((off - expected).abs() < 1e-9, "{off} vs {expected}");
        // A right turn mirrors it.
        let q = FilletedPath::new(&[(0.0, 0.0), (10.0, 0.0), (20.0, -10.0)], r);
        assert!((q.distance_m((10.0, 0.0)) - expected).abs() < 1e-9);
    }
}
