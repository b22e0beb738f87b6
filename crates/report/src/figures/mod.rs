//! Layer 4 (figures): drawing, every figure with its data as CSV, and the gallery's animations.

pub(crate) mod draw;
pub(crate) mod gallery;
pub(crate) mod plot;
