//! A fused `sin_cos` for the FK hot path.
//!
//! `f64::sin_cos` in std calls `sin` and `cos` separately (two libm calls);
//! this one reduces the argument once (Cody-Waite, three-part π/2 as in
//! fdlibm) and evaluates fdlibm's minimax kernels, accurate to about 1 ulp.
//! Arguments beyond ±1e5 rad fall back to std.

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_6e0; // first 33 bits of π/2
const PIO2_2: f64 = 6.077_100_506_303_966e-11; // next 33 bits
const PIO2_3: f64 = 2.022_266_248_711_166_5e-21; // the rest

const S1: f64 = -1.666_666_666_666_663_2e-1;
const S2: f64 = 8.333_333_333_322_49e-3;
const S3: f64 = -1.984_126_982_985_795e-4;
const S4: f64 = 2.755_731_370_707_007e-6;
const S5: f64 = -2.505_076_025_340_686_3e-8;
const S6: f64 = 1.589_690_995_211_55e-10;
const C1: f64 = 4.166_666_666_666_66e-2;
const C2: f64 = -1.388_888_888_887_411e-3;
const C3: f64 = 2.480_158_728_947_673e-5;
const C4: f64 = -2.755_731_435_139_066_3e-7;
const C5: f64 = 2.087_572_321_298_175e-9;
const C6: f64 = -1.135_964_755_778_819_5e-11;

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    // Round to nearest with the 1.5·2^52 trick: `f64::round` is a library
    // call on the x86-64 baseline (no SSE4.1 `roundsd`).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let k = (x * FRAC_2_PI + SHIFT) - SHIFT;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c =
        w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
    // k is integral and |k| < 2^17 here; quadrant = k mod 4 (two's
    // complement `& 3` is the Euclidean remainder), applied without branches
    let n = (k as i64) & 3;
    let (s1, c1) = if n & 1 == 1 { (c, -s) } else { (s, c) };
    if n & 2 == 2 { (-s1, -c1) } else { (s1, c1) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std_to_an_ulp_or_two() {
        let mut worst: f64 = 0.0;
        for i in -200_000..=200_000 {
            let x = f64::from(i) * 1e-4 * std::f64::consts::PI; // ±20π
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst <= 4.5e-16, "{worst}");
        for x in [1e-300, -1e-20, 0.0, -0.0, 1e4 + 0.3, -99_999.9] {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 1e-15 * x.abs().max(1.0) && (c - x.cos()).abs() <= 1e-12,
                "{x}"
            );
        }
        for x in [f64::NAN, f64::INFINITY, 1e10] {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert_eq!(s.is_nan(), es.is_nan());
            assert_eq!(c.is_nan(), ec.is_nan());
        }
    }
}
