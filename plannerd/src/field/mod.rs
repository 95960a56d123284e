//! What the planner reads of the query field (docs/design.md §6, "The planner's
//! field"): the trait [`CostView`] and its two stores — costd's whole
//! [`terrain::QueryField`] (36 B per cell-heading pair, exact in every term; offline
//! planning, experiments, diagnosis) and [`CompactField`] (7 B per pair: K, the
//! reasons and flag bits, and the attitude use F; plannerd's mirror).

mod compact;
mod store;
mod view;

pub use compact::CompactField;
pub use store::{FieldStore, RectWrite};
pub use view::{AttitudeLimits, CostView};
