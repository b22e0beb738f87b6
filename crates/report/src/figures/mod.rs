//! Layer 4 (figures): drawing, and every figure with its data as CSV.

pub(crate) mod draw;
pub(crate) mod plot;
