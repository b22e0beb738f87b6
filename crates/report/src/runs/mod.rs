//! Layer 1 (runs): the runs under a directory with their numbers, pooled into groups, and those the gallery shows.

pub(crate) mod bodies;
pub(crate) mod gallery;
pub(crate) mod groups;
pub(crate) mod load;
pub(crate) mod metrics;
