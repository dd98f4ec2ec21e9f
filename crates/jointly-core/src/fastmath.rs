//! A fused `sin_cos` for the FK hot path and an inlined `atan2` for the
//! elevation input of constraints.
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

// fdlibm's atan kernel for |z| < 7/16 (s_atan.c), split into odd and even
// parts.
const AT: [f64; 11] = [
    3.333_333_333_333_293e-1,
    -1.999_999_999_987_648_3e-1,
    1.428_571_427_250_346_6e-1,
    -1.111_111_040_546_235_6e-1,
    9.090_887_133_436_507e-2,
    -7.691_876_205_044_83e-2,
    6.661_073_137_387_531e-2,
    -5.833_570_133_790_573_5e-2,
    4.976_877_994_615_932_4e-2,
    -3.653_157_274_421_691_6e-2,
    1.628_582_011_536_578_2e-2,
];
const PI_4_HI: f64 = std::f64::consts::FRAC_PI_4;
const PI_4_LO: f64 = 3.061_616_997_868_383e-17;
const PI_2_HI: f64 = std::f64::consts::FRAC_PI_2;
const PI_2_LO: f64 = 6.123_233_995_736_766e-17;
const PI_HI: f64 = std::f64::consts::PI;
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// `atan2(y, x)` within 2 ulp of std (tested) for finite arguments, inlined:
/// no libm call and no errno wrapper, one division. Zeros, infinities and
/// NaN go to std.
///
/// The ratio t = min(|x|,|y|)/max(|x|,|y|) ∈ [0, 1] is reduced once more
/// about t = 1 (z = (min − max)/(min + max), atan t = π/4 + atan z) so that
/// |z| ≤ tan(π/8) < 7/16, where fdlibm's kernel holds.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ay > ax { (ax, ay) } else { (ay, ax) };
    if !(lo > 0.0 && hi < f64::INFINITY) {
        return y.atan2(x);
    }
    // tan(π/8) = √2 − 1
    let far = lo > 0.414_213_562_373_095_1 * hi;
    let z = if far { (lo - hi) / (lo + hi) } else { lo / hi };
    // Estrin's scheme (pairs, then powers of w): half the dependent steps
    // of Horner's.
    let s = z * z;
    let w = s * s;
    let w2 = w * w;
    let w4 = w2 * w2;
    let s1 = s * ((AT[0] + w * AT[2]) + w2 * (AT[4] + w * AT[6]) + w4 * (AT[8] + w * AT[10]));
    let s2 = w * ((AT[1] + w * AT[3]) + w2 * (AT[5] + w * AT[7]) + w4 * AT[9]);
    // atan of the ratio, in [0, π/4]
    let mut r = if far {
        PI_4_HI - ((z * (s1 + s2) - PI_4_LO) - z)
    } else {
        z - z * (s1 + s2)
    };
    if ay > ax {
        r = PI_2_HI - (r - PI_2_LO);
    }
    if x < 0.0 {
        r = PI_HI - (r - PI_LO);
    }
    r.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let (ia, ib) = (a.to_bits() as i64, b.to_bits() as i64);
        (ia - ib).unsigned_abs()
    }

    #[test]
    fn atan2_matches_std_within_two_ulp() {
        let mut rng = crate::rng::SplitMix64::new(7);
        let mut worst = 0;
        for _ in 0..2_000_000 {
            // magnitudes over many decades, every quadrant, ratios near 1
            // and near tan(π/8)
            let m = 10f64.powf(rng.range(-8.0, 8.0));
            let y = rng.range(-1.0, 1.0) * m;
            let sign = if rng.next_u64().is_multiple_of(2) {
                1.0
            } else {
                -1.0
            };
            let x = match rng.next_u64() % 3 {
                0 => rng.range(-1.0, 1.0) * m,
                1 => y * rng.range(0.999, 1.001) * sign,
                _ => y * rng.range(2.40, 2.43) * sign,
            };
            let (got, want) = (atan2(y, x), y.atan2(x));
            let u = ulps(got, want);
            assert!(
                u <= 2,
                "atan2({y:e}, {x:e}) = {got:e}, std {want:e} ({u} ulp)"
            );
            worst = worst.max(u);
        }
        // not bit-identical to libm (which would make the test vacuous)
        assert!(worst >= 1);
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (1.0, f64::INFINITY),
            (f64::INFINITY, -1.0),
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
            (1e-310, 1.0),
            (1.0, 1e-310),
        ] {
            let (got, want) = (atan2(y, x), y.atan2(x));
            assert!(
                got.to_bits() == want.to_bits() || ulps(got, want) <= 2,
                "atan2({y}, {x}) = {got}, std {want}"
            );
        }
    }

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
