//! Number formatting shared by every text jointly writes (constraint
//! descriptions, CLI tables, reports).

/// A compact decimal: up to 6 decimals, trailing zeros and `-0` removed;
/// `inf`/`-inf`/`NaN` spelled out.
///
/// # Examples
/// ```
/// use jointly_core::format::compact;
/// assert_eq!(compact(0.0036), "0.0036");
/// assert_eq!(compact(-1.0), "-1");
/// assert_eq!(compact(-1e-9), "0");
/// assert_eq!(compact(f64::INFINITY), "inf");
/// ```
pub fn compact(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" { "0".into() } else { s }
}
