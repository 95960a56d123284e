//! Runtime-dispatched instruction sets of the query kernel (**ours**, issue 12;
//! docs/decisions.md "Kernel SIMD"; docs/design.md §4).
//!
//! The kernel is written once, as plain Rust over fixed-size lane arrays (`[f32; 8]`),
//! and compiled twice: for the baseline target (x86-64: SSE2) and, through [`pulp`]'s
//! safe `V3::vectorize`, for x86-64-v3 (AVX2, FMA, BMI2), where a row block's eight
//! lanes fill one 256-bit register. The CPU is probed once at run time; no `unsafe`.
//!
//! **Bit-identical across levels, by construction**: target features change which
//! instructions LLVM may pick, never the IEEE operations asked for (Rust neither
//! contracts `a * b + c` into a fused multiply-add nor reassociates float sums;
//! `atan`/`sqrt` are the same calls at every level). So the kernel uses no `mul_add`:
//! only on AVX2 it would change bits, everywhere it would make SSE2 call the slow
//! software `fmaf`. `costd/tests/selective.rs` (`every_simd_level_gives_the_scalar_bits`)
//! compares every method's field at each available level bit for bit.

use crate::CostError;

/// The instruction set the kernel runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum SimdLevel {
    /// The best level this CPU supports ([`SimdLevel::best`]).
    #[default]
    Auto,
    /// The compilation target's baseline (SSE2 on x86-64; the only level elsewhere).
    Scalar,
    /// x86-64-v3: AVX2 + FMA (FMA is enabled but never used, see the module docs).
    Avx2,
}

impl SimdLevel {
    /// Every concrete level this CPU can run, baseline first.
    pub fn available() -> Vec<SimdLevel> {
        let mut v = vec![SimdLevel::Scalar];
        if avx2_available() {
            v.push(SimdLevel::Avx2);
        }
        v
    }

    /// The fastest level this CPU can run.
    pub fn best() -> SimdLevel {
        if avx2_available() {
            SimdLevel::Avx2
        } else {
            SimdLevel::Scalar
        }
    }

    /// `Auto` resolved to a concrete level; an explicit level the CPU lacks is an error.
    pub fn resolve(self) -> Result<SimdLevel, CostError> {
        match self {
            SimdLevel::Auto => Ok(SimdLevel::best()),
            SimdLevel::Scalar => Ok(SimdLevel::Scalar),
            SimdLevel::Avx2 if avx2_available() => Ok(SimdLevel::Avx2),
            SimdLevel::Avx2 => Err(CostError::SimdUnavailable(self.name())),
        }
    }

    /// Lower-case name (`auto`, `scalar`, `avx2`).
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Auto => "auto",
            SimdLevel::Scalar => "scalar",
            SimdLevel::Avx2 => "avx2",
        }
    }
}

impl std::fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SimdLevel {
    type Err = CostError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(SimdLevel::Auto),
            "scalar" => Ok(SimdLevel::Scalar),
            "avx2" => Ok(SimdLevel::Avx2),
            other => Err(CostError::UnknownSimdLevel(other.to_string())),
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn avx2_available() -> bool {
    pulp::x86::V3::is_available()
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_available() -> bool {
    false
}

/// Runs `f` compiled for `level` (a concrete level from [`SimdLevel::resolve`];
/// `Auto` or an unavailable level runs the baseline). `f.call` and everything it
/// calls must be `#[inline(always)]` for the wider instructions to reach the kernel
/// — a closure is not enough: LLVM keeps a large closure out of line, compiled for
/// the baseline (seen in the disassembly), so callers pass a struct whose `call`
/// is `#[inline(always)]`.
#[inline(always)]
pub(crate) fn run<F: pulp::NullaryFnOnce>(level: SimdLevel, f: F) -> F::Output {
    #[cfg(target_arch = "x86_64")]
    if level == SimdLevel::Avx2 {
        if let Some(v3) = pulp::x86::V3::try_new() {
            return v3.vectorize(f);
        }
    }
    let _ = level;
    f.call()
}

/// Bound on |[`atan_lanes`] − atan| for finite `f32` arguments and ±∞, rad, as
/// the test `atan_lanes_is_within_its_bound` asserts: the largest error it measures
/// against `f64::atan` (every 97th positive `f32`, all exponents) is 1.40e-7 rad
/// (≈ 1.2 `f32` ulp near ±π/2, where an ulp is 1.19e-7).
pub const ATAN_MAX_ERROR_RAD: f32 = 2.4e-7;

/// The arctangent of each lane (**ours**, issue 12; docs/decisions.md "Kernel atan").
///
/// Cephes' `atanf` made branch-free: the argument is reduced to |t| ≤ tan(π/8)
/// by atan(x) = π/2 + atan(−1/x) above tan(3π/8) and π/4 + atan((x−1)/(x+1))
/// above tan(π/8) (lane selects and one division), then an odd degree-9
/// polynomial. Plain IEEE operations only (no `mul_add`, no libm), so the same
/// lanes give the same bits at every [`SimdLevel`] and for every `N` — the
/// kernel calls it with `N = 8` on row blocks and `N = 1` on single pairs. NaN
/// stays NaN; ±∞ gives ±π/2; the sign of zero is kept.
#[inline(always)]
pub fn atan_lanes<const N: usize>(x: &[f32; N]) -> [f32; N] {
    const TAN_3PI_8: f32 = 2.414_213_6;
    const TAN_PI_8: f32 = 0.414_213_57;
    let mut out = [0.0f32; N];
    for (o, &v) in out.iter_mut().zip(x) {
        let ax = v.abs();
        let big = ax > TAN_3PI_8;
        let mid = ax > TAN_PI_8;
        let num = if big {
            -1.0
        } else if mid {
            ax - 1.0
        } else {
            ax
        };
        let den = if big {
            ax
        } else if mid {
            ax + 1.0
        } else {
            1.0
        };
        let y0 = if big {
            std::f32::consts::FRAC_PI_2
        } else if mid {
            std::f32::consts::FRAC_PI_4
        } else {
            0.0
        };
        let t = num / den;
        let z = t * t;
        let p = (((8.053_744_5e-2 * z - 1.387_768_6e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1)
            * z
            * t
            + t;
        *o = (y0 + p).copysign(v);
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse_resolve_and_run() {
        for l in [SimdLevel::Auto, SimdLevel::Scalar, SimdLevel::Avx2] {
            assert_eq!(l.name().parse::<SimdLevel>().unwrap(), l);
        }
        assert!("sse9".parse::<SimdLevel>().is_err());
        let avail = SimdLevel::available();
        assert_eq!(avail[0], SimdLevel::Scalar);
        assert!(avail.contains(&SimdLevel::Auto.resolve().unwrap()));
        assert_eq!(
            SimdLevel::Avx2.resolve().is_ok(),
            avail.contains(&SimdLevel::Avx2)
        );
        for l in avail {
            assert_eq!(run(l, || 2 + 2), 4);
        }
    }

    /// Every 97th positive `f32` bit pattern (≈ 22M values, all exponents) plus the
    /// edges; odd symmetry is exact by construction (`copysign`), checked on a few.
    #[test]
    fn atan_lanes_is_within_its_bound() {
        let mut worst = 0.0f64;
        let mut bits = 0u32;
        let check = |x: f32, worst: &mut f64| {
            let got = atan_lanes(&[x])[0];
            let err = (f64::from(got) - f64::from(x).atan()).abs();
            assert!(
                err <= f64::from(ATAN_MAX_ERROR_RAD),
                "atan({x:e}) = {got:e}, error {err:e}"
            );
            assert_eq!(
                atan_lanes(&[-x])[0].to_bits(),
                (-got).to_bits(),
                "odd at {x:e}"
            );
            *worst = worst.max(err);
        };
        while bits < f32::INFINITY.to_bits() {
            check(f32::from_bits(bits), &mut worst);
            bits += 97;
        }
        for x in [
            0.0,
            f32::MIN_POSITIVE,
            0.414_213_57,
            1.0,
            2.414_213_6,
            1e30,
            f32::MAX,
        ] {
            check(x, &mut worst);
        }
        assert_eq!(atan_lanes(&[f32::INFINITY])[0], std::f32::consts::FRAC_PI_2);
        assert!(atan_lanes(&[f32::NAN])[0].is_nan());
        assert_eq!(atan_lanes(&[-0.0f32])[0].to_bits(), (-0.0f32).to_bits());
        // Eight lanes give the bits of eight single calls.
        let xs = [
            0.1f32,
            -0.5,
            0.9,
            1.7,
            -3.0,
            40.0,
            0.414_213_6,
            -2.414_213_5,
        ];
        let wide = atan_lanes(&xs);
        for (x, w) in xs.iter().zip(wide) {
            assert_eq!(atan_lanes(&[*x])[0].to_bits(), w.to_bits());
        }
        assert!(worst > 0.0);
        eprintln!("atan_lanes: largest error {worst:e} rad");
    }
}
