//! Shared helpers for the k comparison benches.
