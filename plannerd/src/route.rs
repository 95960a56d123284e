//! Routes: the primitive sequence found by the lattice search and its samples.

use crate::lattice::{Connector, Direction, PrimitiveSet};
use crate::planner::Pose;
use terrain::{GridGeometry, Heading};

/// One primitive of a route, applied at a start cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RouteStep {
    /// Start cell index of the primitive.
    pub cell: u32,
    /// Body heading at the primitive's start.
    pub start: Heading,
    /// Index of the primitive in `PrimitiveSet::from_heading(start)`.
    pub prim: u8,
}

/// A route sample (≤ 10 cm spacing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteSample {
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
    /// Body heading, rad.
    pub psi_rad: f64,
    /// Travel direction.
    pub dir: Direction,
    /// Reference speed, m/s.
    pub v_mps: f64,
    /// Signed curvature of the interval ending at this sample (0 for the first), 1/m.
    pub kappa: f64,
    /// Arc length from the route start, m.
    pub s_m: f64,
}

/// A checked route: an optional start connection from the exact requested pose into
/// the lattice, the primitive sequence, and an optional final connection to the exact
/// goal position (see `plannerd/src/lattice/connect.rs`).
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Start connection (exact start pose → first lattice state); `None` when the
    /// start is a lattice pose or no admissible connection existed (the route then
    /// begins at the lattice snap of the start).
    pub head: Option<Connector>,
    /// Primitive sequence.
    pub steps: Vec<RouteStep>,
    /// Final connection (last lattice state → goal position); `None` when the route
    /// ends on a lattice state (the goal-tolerance fallback, or a goal at a cell
    /// centre).
    pub tail: Option<Connector>,
    /// Samples; at a gear change the joint appears twice (once per direction).
    pub samples: Vec<RouteSample>,
    /// Route objective J (Eq. 4), cost metres.
    pub cost_j: f64,
    /// Number of gear changes.
    pub gear_changes: u32,
    /// Length, m.
    pub length_m: f64,
    /// The requested start pose of the query that produced the route. The fine
    /// checker verifies the route starts there: exactly when the route has a start
    /// connection (or no steps), else within the lattice snap (the start cell's
    /// centre at the nearest heading bin); `None`: not checked.
    pub requested_start: Option<Pose>,
}

impl Route {
    /// Builds samples from primitive steps (speeds left at 0; see [`crate::speed_profile`]).
    pub fn from_steps(
        steps: Vec<RouteStep>,
        prims: &PrimitiveSet,
        geometry: &GridGeometry,
        cost_j: f64,
    ) -> Self {
        Self::assemble(None, steps, None, prims, geometry, cost_j)
    }

    /// Builds samples from a start connection, primitive steps and a final
    /// connection (speeds left at 0). Connections are sampled at the primitives'
    /// spacings; a step naming no primitive contributes nothing.
    pub fn assemble(
        head: Option<Connector>,
        steps: Vec<RouteStep>,
        tail: Option<Connector>,
        prims: &PrimitiveSet,
        geometry: &GridGeometry,
        cost_j: f64,
    ) -> Self {
        let mut b = Builder::default();
        let pp = prims.params();
        let (sp, ap) = (pp.straight_spacing_m, pp.arc_spacing_m);
        if let Some(c) = &head {
            b.push(c.dir, c.length_m(), connector_points(c, sp, ap));
        }
        for st in &steps {
            let Some(p) = prims.from_heading(st.start).get(usize::from(st.prim)) else {
                continue;
            };
            let (i, j) = geometry.cell_of(st.cell as usize);
            let (cx, cy) = geometry.cell_center(i, j);
            let pts = p
                .samples
                .iter()
                .map(|q| (cx + q.x_m, cy + q.y_m, q.psi_rad, q.kappa, q.s_m))
                .collect();
            b.push(p.dir, p.length_m, pts);
        }
        if let Some(c) = &tail {
            b.push(c.dir, c.length_m(), connector_points(c, sp, ap));
        }
        Self {
            head,
            steps,
            tail,
            samples: b.samples,
            cost_j,
            gear_changes: b.gear_changes,
            length_m: b.s_base,
            requested_start: None,
        }
    }

    /// A route that stays at one pose (the start already lies within the goal
    /// tolerance): one sample, no steps.
    pub fn stationary(x_m: f64, y_m: f64, psi_rad: f64) -> Self {
        Self {
            head: None,
            steps: Vec::new(),
            tail: None,
            samples: vec![RouteSample {
                x_m,
                y_m,
                psi_rad,
                dir: Direction::Forward,
                v_mps: 0.0,
                kappa: 0.0,
                s_m: 0.0,
            }],
            cost_j: 0.0,
            gear_changes: 0,
            length_m: 0.0,
            requested_start: None,
        }
    }

    /// The same route, recording the requested start pose of its query.
    pub fn with_requested_start(mut self, start: Pose) -> Self {
        self.requested_start = Some(start);
        self
    }

    /// The final pose (x, y, ψ), if any.
    pub fn end_pose(&self) -> Option<(f64, f64, f64)> {
        self.samples.last().map(|s| (s.x_m, s.y_m, s.psi_rad))
    }

    /// The first pose (x, y, ψ), if any.
    pub fn start_pose(&self) -> Option<(f64, f64, f64)> {
        self.samples.first().map(|s| (s.x_m, s.y_m, s.psi_rad))
    }
}

/// Points (x, y, ψ, κ of the interval ending there, s) of a connection.
fn connector_points(c: &Connector, sp: f64, ap: f64) -> Vec<(f64, f64, f64, f64, f64)> {
    c.samples(sp, ap)
        .iter()
        .map(|q| (q.pose.x_m, q.pose.y_m, q.pose.psi_rad, q.pose.kappa, q.s_m))
        .collect()
}

/// Concatenates segment samples; at a gear change the joint appears twice.
#[derive(Default)]
struct Builder {
    samples: Vec<RouteSample>,
    s_base: f64,
    gear_changes: u32,
    last_dir: Option<Direction>,
}

impl Builder {
    fn push(&mut self, dir: Direction, length_m: f64, pts: Vec<(f64, f64, f64, f64, f64)>) {
        let gear = self.last_dir.is_some_and(|d| d != dir);
        if gear {
            self.gear_changes += 1;
        }
        for (k, (x_m, y_m, psi_rad, kappa, s)) in pts.into_iter().enumerate() {
            if k == 0 && self.last_dir.is_some() && !gear {
                continue;
            }
            self.samples.push(RouteSample {
                x_m,
                y_m,
                psi_rad,
                dir,
                v_mps: 0.0,
                kappa: if k == 0 { 0.0 } else { kappa },
                s_m: self.s_base + s,
            });
        }
        self.s_base += length_m;
        self.last_dir = Some(dir);
    }
}
