//! Runtime-dispatched instruction sets of the query kernel (**ours**, issue 12;
//! docs/decisions.md "Kernel SIMD").
//!
//! The kernel is written once, as plain Rust over fixed-size lane arrays
//! (`[f32; 8]`), and compiled twice: for the baseline target (x86-64: SSE2) and,
//! through [`pulp`]'s safe `V3::vectorize`, for x86-64-v3 (AVX2, FMA, BMI2), where
//! the eight lanes of a row block fill one 256-bit register. The CPU is probed once
//! at run time; no `unsafe` in this crate.
//!
//! **Bit-identical across levels, by construction.** Enabling target features only
//! changes which instructions LLVM may pick, never the IEEE operations the source
//! asks for: Rust does not contract `a * b + c` into a fused multiply-add (no
//! `fp-contract`), does not reassociate float sums, and `atan`/`sqrt` are the same
//! correctly specified calls at every level. So the kernel uses no `mul_add` at all
//! — a fused multiply-add rounds once instead of twice, and using it only on the
//! AVX2 path would change bits; using it everywhere would make the SSE2 path call
//! the (slow) software `fmaf`. The test `tests/simd_levels.rs` compiles every
//! method's field at each available level and compares them bit for bit.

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
}
