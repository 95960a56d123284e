//! Routes: the primitive sequence found by the lattice search and its samples.

use crate::lattice::{Direction, PrimitiveSet};
use crate::planner::Pose;
use mapper::{GridGeometry, Heading};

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

/// A checked route.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Primitive sequence.
    pub steps: Vec<RouteStep>,
    /// Samples; at a gear change the joint appears twice (once per direction).
    pub samples: Vec<RouteSample>,
    /// Route objective J (Eq. 4), cost metres.
    pub cost_j: f64,
    /// Number of gear changes.
    pub gear_changes: u32,
    /// Length, m.
    pub length_m: f64,
    /// The requested start pose of the query that produced the route (the route
    /// begins at its lattice snap: the start cell's centre at the nearest heading
    /// bin). The fine checker verifies the route starts there; `None`: not checked.
    pub requested_start: Option<Pose>,
}

impl Route {
    /// Builds samples from primitive steps (speeds left at 0; see [`crate::speed`]).
    pub fn from_steps(
        steps: Vec<RouteStep>,
        prims: &PrimitiveSet,
        geometry: &GridGeometry,
        cost_j: f64,
    ) -> Self {
        let mut samples: Vec<RouteSample> = Vec::new();
        let mut s_base = 0.0;
        let mut gear_changes = 0;
        let mut last_dir: Option<Direction> = None;
        for st in &steps {
            let p = &prims.from_heading(st.start)[st.prim as usize];
            let (i, j) = geometry.cell_of(st.cell as usize);
            let (cx, cy) = geometry.cell_center(i, j);
            let gear = last_dir.is_some_and(|d| d != p.dir);
            if gear {
                gear_changes += 1;
            }
            for (k, q) in p.samples.iter().enumerate() {
                if k == 0 && last_dir.is_some() && !gear {
                    continue;
                }
                samples.push(RouteSample {
                    x_m: cx + q.x_m,
                    y_m: cy + q.y_m,
                    psi_rad: q.psi_rad,
                    dir: p.dir,
                    v_mps: 0.0,
                    kappa: if k == 0 { 0.0 } else { q.kappa },
                    s_m: s_base + q.s_m,
                });
            }
            s_base += p.length_m;
            last_dir = Some(p.dir);
        }
        Self {
            steps,
            samples,
            cost_j,
            gear_changes,
            length_m: s_base,
            requested_start: None,
        }
    }

    /// A route that stays at one pose (the start already lies within the goal
    /// tolerance): one sample, no steps.
    pub fn stationary(x_m: f64, y_m: f64, psi_rad: f64) -> Self {
        Self {
            steps: Vec::new(),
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
}
