//! Layer 2 (tables): the tidy tables written beside the report, and the body sets as data.

pub(crate) mod bodies;
pub(crate) mod tidy;
