//! The paper's simulation scenario families (docs/design.md §2, paper Sec. III-E): seeded,
//! reproducible maps on a 0.20 m grid of 40 × 24 m (200 × 120 cells, origin (0, 0)),
//! eight variants each, with a start pose, a goal and the increments that build the map.
//!
//! Each family's layout is documented at the top of its module. The same
//! (family, variant) always gives the same bytes: geometry changes come from a
//! SplitMix64 generator seeded by the family and variant.

mod canvas;
mod contact_placement;
mod cross_slope;
mod hidden_object;
mod joint_bank;
pub mod rng;
pub mod rough;
mod surface_avoidance;
mod track;

pub use canvas::surface_ids;
pub use rng::SplitMix64;

use crate::grid::GridGeometry;
use crate::increment::{Increment, ScenarioInfo};
use std::fmt;
use std::str::FromStr;

/// Start pose (x_m, y_m, ψ_deg) of the straight-crossing families (surface avoidance,
/// cross-slope, contact placement, hidden object): the direct route to [`GOAL`] is a
/// straight 30.00 m along +x.
pub const START: (f64, f64, f64) = (5.0, 12.0, 0.0);
/// Goal (x_m, y_m) of the straight-crossing families.
pub const GOAL: (f64, f64) = (35.0, 12.0);

/// Number of variants per family (`0..VARIANTS`).
pub const VARIANTS: u32 = 8;
/// Grid resolution of every scenario, m.
pub const RESOLUTION_M: f32 = 0.20;
/// Grid width of every scenario, cells (40 m).
pub const WIDTH_CELLS: u32 = 200;
/// Grid height of every scenario, cells (24 m).
pub const HEIGHT_CELLS: u32 = 120;

/// The scenario grid: origin (0, 0), 0.20 m, 200 × 120 cells.
pub fn geometry() -> GridGeometry {
    GridGeometry {
        origin_x_m: 0.0,
        origin_y_m: 0.0,
        resolution_m: RESOLUTION_M,
        width: WIDTH_CELLS,
        height: HEIGHT_CELLS,
    }
}

/// A scenario family: each isolates one route-choice mechanism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// A short unfavourable surface strip and a broad bypass around its end; in half
    /// the variants the strip does not reach the direct line.
    SurfaceAvoidance,
    /// A uniform side slope crossed off-camber, with no flat way around.
    CrossSlope,
    /// Curved compacted wheel strips on gravel and a paved bypass.
    ContactPlacement,
    /// Grass between banked paved shoulders.
    JointBank,
    /// A map revealed in prefixes; the last increment reveals a vehicle-sized block.
    HiddenObject,
}

impl Family {
    /// Every family, in declaration order.
    pub const ALL: [Family; 5] = [
        Family::SurfaceAvoidance,
        Family::CrossSlope,
        Family::ContactPlacement,
        Family::JointBank,
        Family::HiddenObject,
    ];

    /// The command-line and metadata name, e.g. `hidden-object`.
    pub fn name(self) -> &'static str {
        match self {
            Family::SurfaceAvoidance => "surface-avoidance",
            Family::CrossSlope => "cross-slope",
            Family::ContactPlacement => "contact-placement",
            Family::JointBank => "joint-bank",
            Family::HiddenObject => "hidden-object",
        }
    }

    /// A small code unique per family, used in seeds and map IDs.
    fn code(self) -> u64 {
        match self {
            Family::SurfaceAvoidance => 1,
            Family::CrossSlope => 2,
            Family::ContactPlacement => 3,
            Family::JointBank => 4,
            Family::HiddenObject => 5,
        }
    }

    /// The fixed map ID of a variant of this family.
    pub fn map_id(self, variant: u32) -> u64 {
        0x5643_5450_0000_0000 | (self.code() << 16) | u64::from(variant)
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Family {
    type Err = ScenarioError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Family::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| ScenarioError::UnknownFamily(s.to_owned()))
    }
}

/// Why a scenario could not be generated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScenarioError {
    /// The family name is not one of [`Family::ALL`].
    #[error(
        "unknown scenario family `{0}` (known: surface-avoidance, cross-slope, \
         contact-placement, joint-bank, hidden-object)"
    )]
    UnknownFamily(String),
    /// The variant number is not in `0..VARIANTS`.
    #[error("variant {variant} does not exist (variants are 0..{VARIANTS})")]
    VariantOutOfRange {
        /// The requested variant.
        variant: u32,
    },
}

/// A generated scenario: start, goal and the increments that build its map.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Family, variant, start pose and goal.
    pub info: ScenarioInfo,
    /// The map, as increments in publication order.
    pub increments: Vec<Increment>,
}

/// What a family builder returns.
pub(crate) struct Layout {
    /// Start (x_m, y_m, psi_deg).
    pub(crate) start: (f64, f64, f64),
    /// Goal (x_m, y_m).
    pub(crate) goal: (f64, f64),
    /// The increments.
    pub(crate) increments: Vec<Increment>,
}

impl Layout {
    /// A fully observed map: the whole canvas, sent as four row bands.
    pub(crate) fn fully_observed(
        start: (f64, f64, f64),
        goal: (f64, f64),
        map_id: u64,
        canvas: &canvas::Canvas,
    ) -> Self {
        let mut seq = canvas::Sequencer::new(canvas.geometry(), map_id);
        seq.push_row_bands(canvas, 4);
        Layout {
            start,
            goal,
            increments: seq.finish(),
        }
    }
}

/// Generates `variant` (0..8) of `family`.
pub fn generate(family: Family, variant: u32) -> Result<Scenario, ScenarioError> {
    if variant >= VARIANTS {
        return Err(ScenarioError::VariantOutOfRange { variant });
    }
    let mut seed_rng =
        SplitMix64::new(0x5643_5450_5343_4e00 ^ (family.code() << 32) ^ u64::from(variant));
    let mut rng = SplitMix64::new(seed_rng.next_u64());
    let g = geometry();
    let map_id = family.map_id(variant);
    let layout = match family {
        Family::SurfaceAvoidance => surface_avoidance::build(&g, map_id, variant, &mut rng),
        Family::CrossSlope => cross_slope::build(&g, map_id, variant, &mut rng),
        Family::ContactPlacement => contact_placement::build(&g, map_id, variant, &mut rng),
        Family::JointBank => joint_bank::build(&g, map_id, variant, &mut rng),
        Family::HiddenObject => hidden_object::build(&g, map_id, variant, &mut rng),
    };
    Ok(Scenario {
        info: ScenarioInfo {
            family: family.name().to_owned(),
            variant,
            start_x_m: layout.start.0,
            start_y_m: layout.start.1,
            start_psi_deg: layout.start.2,
            goal_x_m: layout.goal.0,
            goal_y_m: layout.goal.1,
        },
        increments: layout.increments,
    })
}
