//! Layer 5 (document): the report's files and `report.md`.

pub(crate) mod files;
pub(crate) mod render;
