//! costd: the eight-heading vehicle query field (SPEC §4–5).

pub mod field;

pub use field::{CellRect, QueryField};
