//! Shared by the tests of this crate (and included by path by its benches).
pub mod chains;
