//! A tiny deterministic pseudo-random number generator (SplitMix64).
//!
//! The experiments must give the same numbers on every machine and with every
//! version of the dependencies, so we do not use the `rand` crate: its
//! algorithms and seeding may change between releases. SplitMix64
//! (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014; the reference constants are Vigna's `splitmix64.c`) is a
//! 64-bit state generator with a full period of 2^64 that passes BigCrush; it
//! is more than good enough for picking samples inside trajectory intervals.

/// The generator, shared with the global solver (`jointly_core::rng`).
pub use jointly_core::rng::SplitMix64;
