//! Models shipped with jointly, looked up by name in `jointly-models` (the
//! only crate that embeds their files). A shipped TOML's `urdf = "x.urdf"`
//! resolves to the embedded URDF of the same file name.

pub use jointly_models::ShippedModel;

/// Names of the shipped models.
///
/// # Examples
/// ```
/// for name in jointly_urdf::shipped_names() {
///     assert!(jointly_urdf::shipped::find(name).is_some());
/// }
/// ```
pub fn shipped_names() -> Vec<&'static str> {
    jointly_models::names()
}

/// The shipped model called `name`, if any.
pub fn find(name: &str) -> Option<&'static ShippedModel> {
    jointly_models::find(name)
}
