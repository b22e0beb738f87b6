//! xNES (placeholder)
