//! Layer 3 (analysis): every number the report states, as data; no Markdown, no file.

pub(crate) mod bodysets;
pub(crate) mod samples;
pub(crate) mod sections;
pub mod verdict;
