//! The eight-heading query field as it crosses process boundaries: one
//! [`CellCost`] per map cell, one [`HeadingCost`] per heading bin (h = 0..8,
//! ψ_h = 2πh/8, h = 0 facing +x). costd stores its field in exactly this layout so
//! that a cost update is a copy of a rectangle of it.

use iceoryx2::prelude::ZeroCopySend;

/// Bits of [`HeadingCost::reasons`] (docs/design.md §4), bit 0 first. 0 = admissible.
pub mod reasons {
    /// |pitch| above the policy's limit.
    pub const PITCH: u8 = 1 << 0;
    /// |roll| above the policy's limit.
    pub const ROLL: u8 = 1 << 1;
    /// Support residual ρ above ρ_max.
    pub const RESIDUAL: u8 = 1 << 2;
    /// Height departure δ under the body above δ_max.
    pub const DEPARTURE: u8 = 1 << 3;
    /// An obstruction lies within d_safe of the body.
    pub const CLEARANCE: u8 = 1 << 4;
    /// A sample falls outside the map's bilinear domain.
    pub const OUTSIDE: u8 = 1 << 5;
    /// All bits defined by protocol v1.
    pub const ALL: u8 = PITCH | ROLL | RESIDUAL | DEPARTURE | CLEARANCE | OUTSIDE;
}

/// The query result of one (cell, heading) pair (36 bytes, little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("vctp.HeadingCost.v1")]
#[repr(C)]
pub struct HeadingCost {
    /// Cost multiplier K = 1 + w_a·F + w_s·T + w_u·U; +inf when inadmissible. Offset 0.
    pub k: f32,
    /// Attitude term F ∈ [0, 1]. Offset 4.
    pub f: f32,
    /// Surface term T. Offset 8.
    pub t: f32,
    /// Unknown-evidence term U. Offset 12.
    pub u: f32,
    /// Predicted pitch α, rad (nose up positive). Offset 16.
    pub pitch_rad: f32,
    /// Predicted roll β, rad. Offset 20.
    pub roll_rad: f32,
    /// Support residual ρ, m. Offset 24.
    pub rho_m: f32,
    /// Height departure δ under the body, m. Offset 28.
    pub delta_m: f32,
    /// [`reasons`] bitmask; 0 = admissible. Offset 32.
    pub reasons: u8,
    /// 1 when support could not be fitted (unknown support), else 0. Offset 33.
    pub unknown: u8,
    /// Reserved, 0. Offset 34.
    pub reserved: u16,
}

impl HeadingCost {
    /// Encoded size in bytes.
    pub const SIZE: usize = 36;

    /// Whether the pair may be entered (no observed violation).
    pub fn admissible(&self) -> bool {
        self.reasons == 0
    }

    /// Whether `other` is the same to the bit (every f32's bits, reasons and
    /// flags): NaN equals NaN, 0.0 differs from -0.0, unlike `==`.
    pub fn bit_eq(&self, other: &HeadingCost) -> bool {
        self.k.to_bits() == other.k.to_bits()
            && self.f.to_bits() == other.f.to_bits()
            && self.t.to_bits() == other.t.to_bits()
            && self.u.to_bits() == other.u.to_bits()
            && self.pitch_rad.to_bits() == other.pitch_rad.to_bits()
            && self.roll_rad.to_bits() == other.roll_rad.to_bits()
            && self.rho_m.to_bits() == other.rho_m.to_bits()
            && self.delta_m.to_bits() == other.delta_m.to_bits()
            && self.reasons == other.reasons
            && self.unknown == other.unknown
    }
}

/// All eight headings of one cell (288 bytes).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("vctp.CellCost.v1")]
#[repr(C)]
pub struct CellCost {
    /// Indexed by heading bin.
    pub headings: [HeadingCost; 8],
}

impl CellCost {
    /// Encoded size in bytes.
    pub const SIZE: usize = 8 * HeadingCost::SIZE;

    /// Whether every heading is the same to the bit ([`HeadingCost::bit_eq`]).
    pub fn bit_eq(&self, other: &CellCost) -> bool {
        self.headings
            .iter()
            .zip(&other.headings)
            .all(|(a, b)| a.bit_eq(b))
    }
}
