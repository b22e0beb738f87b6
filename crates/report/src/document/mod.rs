//! Layer 5 (document): the report's files, `report.md` and its gallery section.

pub(crate) mod files;
pub(crate) mod gallery;
pub(crate) mod render;
