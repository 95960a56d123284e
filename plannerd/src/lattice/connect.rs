//! Continuous connections for exact endpoints (paper Sec. III-C; docs/design.md §6).
//!
//! A [`Connector`] is a short path of constant-curvature pieces (straights and arcs
//! of the turning radius) driven in one direction. Two are built:
//! - the *start connection*: from the exact requested pose (x, y, ψ) to a lattice
//!   state (a cell centre at a heading bin), a shortest curve–straight–curve
//!   (Dubins CSC) path, forward or reverse ([`connect_pose`]);
//! - the *final connection* (Hybrid-A*-style analytic expansion): from a lattice
//!   state to the goal *position* at any heading (the goal heading is free), an arc
//!   of the turning radius of at most `max_turn_rad` followed by a straight
//!   ([`connect_point`]).
//!
//! Both are sampled like primitives (≤ 10 cm on straights, ≤ 5 cm on arcs) and
//! checked like primitives by the search, retention and the fine checker.

use crate::lattice::Direction;
use std::f64::consts::{PI, TAU};

/// One constant-curvature piece of a connector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Signed path curvature in the direction of travel, 1/m (+ left, 0 straight).
    pub kappa: f64,
    /// Length, m (> 0).
    pub length_m: f64,
}

/// A pose on a connector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConnPose {
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
    /// Body heading, rad (travel heading + π when reversing).
    pub psi_rad: f64,
    /// Signed path curvature at this arc length (of the piece containing it), 1/m.
    pub kappa: f64,
}

/// A continuous connection driven in one direction, from an absolute start pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    /// Start east, m.
    pub x_m: f64,
    /// Start north, m.
    pub y_m: f64,
    /// Body heading at the start, rad.
    pub psi_rad: f64,
    /// Travel direction.
    pub dir: Direction,
    /// Pieces in order.
    pub pieces: Vec<Piece>,
}

/// One sample of a connector (for K integration and the swept check).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConnSample {
    /// Pose (with the curvature of the interval ending here; the first sample's is
    /// that of the first piece).
    pub pose: ConnPose,
    /// Arc length from the connector start, m.
    pub s_m: f64,
    /// Trapezoid integration weight, m.
    pub weight_m: f64,
}

fn flip(dir: Direction) -> f64 {
    match dir {
        Direction::Forward => 0.0,
        Direction::Reverse => PI,
    }
}

/// Advances a travel pose (x, y, θ) by `s` along curvature `kappa`.
fn advance(x: f64, y: f64, th: f64, kappa: f64, s: f64) -> (f64, f64, f64) {
    if kappa.abs() < 1e-12 {
        (x + s * th.cos(), y + s * th.sin(), th)
    } else {
        let th1 = th + kappa * s;
        (
            x + (th1.sin() - th.sin()) / kappa,
            y - (th1.cos() - th.cos()) / kappa,
            th1,
        )
    }
}

fn wrap(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

/// Angle in [0, 2π), with values within 1e-9 of 2π taken as 0.
fn mod2pi(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r > TAU - 1e-9 {
        0.0
    } else {
        r
    }
}

impl Connector {
    /// Total length, m.
    pub fn length_m(&self) -> f64 {
        self.pieces.iter().map(|p| p.length_m).sum()
    }

    /// Smallest radius of curvature of any piece, m (`inf` when all are straight).
    pub fn min_radius_m(&self) -> f64 {
        self.pieces
            .iter()
            .filter(|p| p.kappa.abs() > 1e-12)
            .map(|p| 1.0 / p.kappa.abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// Pose at arc length `s_m` (clamped to [0, length]).
    pub fn pose_at(&self, s_m: f64) -> ConnPose {
        self.pose_via(s_m, |n| {
            let mut at = self.travel_start();
            for p in &self.pieces[..n] {
                at = advance(at.0, at.1, at.2, p.kappa, p.length_m);
            }
            at
        })
    }

    /// [`Connector::pose_at`] as a function of the arc length, the pieces' start
    /// poses advanced to once (the same calls on the same arguments: the same poses
    /// to the bit).
    pub(crate) fn poser(&self) -> impl Fn(f64) -> ConnPose + '_ {
        let starts = self.piece_starts();
        move |s_m: f64| self.pose_via(s_m, |n| starts[n])
    }

    /// The travel pose (x, y, θ) at the start.
    fn travel_start(&self) -> (f64, f64, f64) {
        (self.x_m, self.y_m, self.psi_rad + flip(self.dir))
    }

    /// The travel pose at the start of every piece and at the end (what
    /// [`Connector::pose_at`] advances to: the same calls on the same arguments).
    fn piece_starts(&self) -> Vec<(f64, f64, f64)> {
        let mut at = self.travel_start();
        let mut out = Vec::with_capacity(self.pieces.len() + 1);
        out.push(at);
        for p in &self.pieces {
            at = advance(at.0, at.1, at.2, p.kappa, p.length_m);
            out.push(at);
        }
        out
    }

    /// [`Connector::pose_at`] given `start_of(n)`, the travel pose at the start of
    /// piece n (n = the number of pieces: at the end).
    fn pose_via(&self, s_m: f64, start_of: impl Fn(usize) -> (f64, f64, f64)) -> ConnPose {
        let mut left = s_m.max(0.0);
        let mut kappa = self.pieces.first().map_or(0.0, |p| p.kappa);
        for (n, p) in self.pieces.iter().enumerate() {
            let last = n + 1 == self.pieces.len();
            let t = if last { left.min(p.length_m) } else { left };
            if t <= p.length_m || last {
                let (x, y, th) = start_of(n);
                let (a, b, c) = advance(x, y, th, p.kappa, t);
                return ConnPose {
                    x_m: a,
                    y_m: b,
                    psi_rad: wrap(c - flip(self.dir)),
                    kappa: p.kappa,
                };
            }
            left -= p.length_m;
            kappa = p.kappa;
        }
        let (x, y, th) = start_of(self.pieces.len());
        ConnPose {
            x_m: x,
            y_m: y,
            psi_rad: wrap(th - flip(self.dir)),
            kappa,
        }
    }

    /// The part of the connection from arc length `s_m` on (clamped to [0, length]),
    /// as a connection of its own starting at the pose there.
    pub fn after(&self, s_m: f64) -> Connector {
        let q = self.pose_at(s_m);
        let mut left = s_m.clamp(0.0, self.length_m());
        let mut pieces = Vec::with_capacity(self.pieces.len());
        for p in &self.pieces {
            if left >= p.length_m {
                left -= p.length_m;
                continue;
            }
            pieces.push(Piece {
                kappa: p.kappa,
                length_m: p.length_m - left,
            });
            left = 0.0;
        }
        Connector {
            x_m: q.x_m,
            y_m: q.y_m,
            psi_rad: q.psi_rad,
            dir: self.dir,
            pieces,
        }
    }

    /// End pose (x, y, body ψ).
    pub fn end_pose(&self) -> (f64, f64, f64) {
        let q = self.pose_at(self.length_m());
        (q.x_m, q.y_m, q.psi_rad)
    }

    /// Samples: piece boundaries plus interior points at ≤ `straight_spacing_m` on
    /// straights and ≤ `arc_spacing_m` on arcs, both ends included.
    pub fn samples(&self, straight_spacing_m: f64, arc_spacing_m: f64) -> Vec<ConnSample> {
        self.sample_iter(straight_spacing_m, arc_spacing_m)
            .collect()
    }

    /// The samples of [`Connector::samples`], one at a time (a check can stop at
    /// the first it refuses), the piece starts advanced to once.
    pub(crate) fn sample_iter(
        &self,
        straight_spacing_m: f64,
        arc_spacing_m: f64,
    ) -> impl Iterator<Item = ConnSample> + '_ {
        let mut s = vec![(0.0, self.pieces.first().map_or(0.0, |p| p.kappa))];
        let mut at = 0.0;
        for p in &self.pieces {
            let sp = if p.kappa.abs() < 1e-12 {
                straight_spacing_m
            } else {
                arc_spacing_m
            };
            let n = (p.length_m / sp.max(1e-4) - 1e-9).ceil().max(1.0) as usize;
            for k in 1..=n {
                s.push((at + p.length_m * k as f64 / n as f64, p.kappa));
            }
            at += p.length_m;
        }
        let pose_at = self.poser();
        (0..s.len()).map(move |k| {
            let (sk, kappa) = s[k];
            let lo = if k == 0 { sk } else { s[k - 1].0 };
            let hi = s.get(k + 1).map_or(sk, |x| x.0);
            let mut pose = pose_at(sk);
            pose.kappa = kappa;
            ConnSample {
                pose,
                s_m: sk,
                weight_m: 0.5 * (hi - lo),
            }
        })
    }
}

fn pieces_of(words: &[(f64, f64)]) -> Vec<Piece> {
    words
        .iter()
        .filter(|(_, l)| *l > 1e-9)
        .map(|&(kappa, length_m)| Piece { kappa, length_m })
        .collect()
}

/// The shortest CSC (Dubins) path between travel poses `a` and `b` (x, y, θ) with
/// arcs of radius `r`, verified by integration (end within 1e-6 m and 1e-6 rad).
fn dubins_csc(a: (f64, f64, f64), b: (f64, f64, f64), r: f64) -> Option<Vec<Piece>> {
    let left = |p: (f64, f64, f64)| (p.0 - r * p.2.sin(), p.1 + r * p.2.cos());
    let right = |p: (f64, f64, f64)| (p.0 + r * p.2.sin(), p.1 - r * p.2.cos());
    let mut best: Option<(f64, Vec<Piece>)> = None;
    for (s0, s1) in [(1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0)] {
        let c0 = if s0 > 0.0 { left(a) } else { right(a) };
        let c1 = if s1 > 0.0 { left(b) } else { right(b) };
        let (dx, dy) = (c1.0 - c0.0, c1.1 - c0.1);
        let d = dx.hypot(dy);
        let phi = dy.atan2(dx);
        let (th, l) = if s0 == s1 {
            (phi, d)
        } else {
            if d < 2.0 * r {
                continue;
            }
            let l = (d * d - 4.0 * r * r).max(0.0).sqrt();
            let off = (2.0 * r).atan2(l);
            (if s0 > 0.0 { phi + off } else { phi - off }, l)
        };
        let t0 = mod2pi(s0 * (th - a.2));
        let t1 = mod2pi(s1 * (b.2 - th));
        let pieces = pieces_of(&[(s0 / r, r * t0), (0.0, l), (s1 / r, r * t1)]);
        let total: f64 = pieces.iter().map(|p| p.length_m).sum();
        let (mut x, mut y, mut t) = a;
        for p in &pieces {
            (x, y, t) = advance(x, y, t, p.kappa, p.length_m);
        }
        let ok = (x - b.0).hypot(y - b.1) <= 1e-6 && wrap(t - b.2).abs() <= 1e-6;
        if ok && best.as_ref().is_none_or(|(bl, _)| total < *bl) {
            best = Some((total, pieces));
        }
    }
    best.map(|(_, p)| p)
}

/// The shortest CSC connection driven in `dir` from body pose `from` (x, y, ψ) to
/// body pose `to`, arcs of radius `radius_m`; `None` when none verifies.
pub(crate) fn connect_pose(
    from: (f64, f64, f64),
    to: (f64, f64, f64),
    dir: Direction,
    radius_m: f64,
) -> Option<Connector> {
    let f = flip(dir);
    let pieces = dubins_csc(
        (from.0, from.1, from.2 + f),
        (to.0, to.1, to.2 + f),
        radius_m,
    )?;
    Some(Connector {
        x_m: from.0,
        y_m: from.1,
        psi_rad: from.2,
        dir,
        pieces,
    })
}

/// The shortest arc–straight connection driven in `dir` from body pose `from` to the
/// point `to` (any final heading), the arc of radius `radius_m` turning at most
/// `max_turn_rad`; `None` when the point is inside both turning circles or needs a
/// larger turn. A point straight ahead (within 1e-6 m) gives a single straight.
pub(crate) fn connect_point(
    from: (f64, f64, f64),
    to: (f64, f64),
    dir: Direction,
    radius_m: f64,
    max_turn_rad: f64,
) -> Option<Connector> {
    let th = from.2 + flip(dir);
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let (c, s) = (th.cos(), th.sin());
    let ahead = c * dx + s * dy;
    let lateral = -s * dx + c * dy;
    let r = radius_m;
    let mut best: Option<(f64, Vec<Piece>)> = None;
    // Straight ahead (within 1e-6 m, e.g. the f32 rounding of cell centres): one straight.
    if lateral.abs() <= 1e-6 && ahead > 0.0 {
        best = Some((
            ahead,
            vec![Piece {
                kappa: 0.0,
                length_m: ahead,
            }],
        ));
    } else {
        for sg in [1.0, -1.0] {
            // Turning centre in the travel frame: (0, σ r).
            let (px, py) = (ahead, lateral - sg * r);
            let d = px.hypot(py);
            if d < r + 1e-9 {
                continue;
            }
            let l = (d * d - r * r).sqrt();
            let phi = py.atan2(px);
            let tt = if sg > 0.0 {
                phi + r.atan2(l)
            } else {
                phi - r.atan2(l)
            };
            let turn = mod2pi(sg * tt);
            if turn > max_turn_rad {
                continue;
            }
            let pieces = pieces_of(&[(sg / r, r * turn), (0.0, l)]);
            let total = r * turn + l;
            let (mut x, mut y, mut t) = (from.0, from.1, th);
            for p in &pieces {
                (x, y, t) = advance(x, y, t, p.kappa, p.length_m);
            }
            let _ = t;
            let ok = (x - to.0).hypot(y - to.1) <= 1e-6;
            if ok && best.as_ref().is_none_or(|(bl, _)| total < *bl) {
                best = Some((total, pieces));
            }
        }
    }
    best.map(|(_, pieces)| Connector {
        x_m: from.0,
        y_m: from.1,
        psi_rad: from.2,
        dir,
        pieces,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn dubins_reaches_the_target_pose_both_directions() {
        for dir in [Direction::Forward, Direction::Reverse] {
            let sign = if dir == Direction::Forward { 1.0 } else { -1.0 };
            for (tx, ty, tpsi) in [(2.0, 0.1, 0.0), (3.0, -0.14, 0.3), (4.0, 1.0, -0.7)] {
                let to = (5.0 + sign * tx, 12.0 + ty, tpsi);
                let c = connect_pose((5.0, 12.0, 0.1), to, dir, 3.0).unwrap();
                let e = c.end_pose();
                assert!((e.0 - to.0).hypot(e.1 - to.1) < 1e-6, "{c:?}");
                assert!(wrap(e.2 - to.2).abs() < 1e-6);
                assert!(c.min_radius_m() >= 3.0 - 1e-9);
            }
        }
    }

    #[test]
    fn point_connection_ends_at_the_point() {
        for dir in [Direction::Forward, Direction::Reverse] {
            let sign = if dir == Direction::Forward { 1.0 } else { -1.0 };
            for (tx, ty) in [(2.0, 0.0), (3.0, 0.5), (2.5, -1.0)] {
                let to = (1.0 + sign * tx, 2.0 + ty);
                let c = connect_point((1.0, 2.0, 0.0), to, dir, 3.0, PI / 2.0).unwrap();
                let e = c.end_pose();
                assert!((e.0 - to.0).hypot(e.1 - to.1) < 1e-6, "{c:?}");
                let s = c.samples(0.1, 0.05);
                assert!((s[0].pose.x_m - 1.0).abs() < 1e-12);
                let last = s.last().unwrap();
                assert!((last.pose.x_m - to.0).hypot(last.pose.y_m - to.1) < 1e-6);
            }
        }
        // Beside the vehicle within the turning circle: no connection.
        assert!(connect_point((0.0, 0.0, 0.0), (0.0, 1.0), Direction::Forward, 3.0, PI).is_none());
    }

    #[test]
    fn samples_are_the_poses_at_their_arc_lengths_to_the_bit() {
        let (mut pieces, mut tried) = (0, 0);
        for dir in [Direction::Forward, Direction::Reverse] {
            for to in [(9.0, 3.0, 1.2), (-4.0, 7.5, -2.0), (30.0, -2.0, 0.4)] {
                let c = connect_pose((1.0, 2.0, 0.3), to, dir, 3.0);
                let d = connect_point((1.0, 2.0, 0.3), (to.0, to.1), dir, 3.0, PI);
                for c in [c, d].into_iter().flatten() {
                    pieces = pieces.max(c.pieces.len());
                    tried += 1;
                    for q in c.samples(0.1, 0.05) {
                        let p = c.pose_at(q.s_m);
                        let bits = |p: &ConnPose| [p.x_m, p.y_m, p.psi_rad].map(f64::to_bits);
                        assert_eq!(bits(&q.pose), bits(&p), "s = {}", q.s_m);
                    }
                }
            }
        }
        assert!(
            pieces == 3 && tried >= 9,
            "{pieces} pieces, {tried} connections"
        );
    }
}
