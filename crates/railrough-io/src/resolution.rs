//! The decimal resolution of sample times that were never printed (Parquet columns, arrays
//! in memory): the resolution the times have when printed shortest round-trip, as a CSV
//! writer prints them, so that such times read as the CSV of the same data reads.

use crate::text::parse_number;

/// Lowers `t_res_exp` (the finest resolution so far, as the decimal exponent of the last
/// digit) when `t` prints with a finer last digit. Cheap when it does not (one multiply,
/// round and divide), which is nearly every row: the finest resolution settles within the
/// first rows. `single`: the time is stored as float32.
pub(crate) fn note_resolution(t_res_exp: &mut i32, t: f64, single: bool) {
    let e = *t_res_exp;
    if e < -(POW10.len() as i32 - 1) {
        // Below 1e-22 s a resolution changes no tolerance.
        return;
    }
    if prints_at(t, e, single) != Some(true) {
        *t_res_exp = e.min(printed_exponent(t, single));
    }
}

/// Exact powers of ten (1e22 is the largest exactly representable in an f64).
pub(crate) const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Whether `t` prints with its last digit at 10^e or coarser: whether the multiple of 10^e
/// nearest `t` reads back as `t`. The multiple `m 10^e` is read back exactly as a parser
/// would (Clinger: `m` and 10^|e| are exact doubles and one operation rounds correctly);
/// `None` when 10^e is not an exact double. For float32 times the comparison is in float32.
pub(crate) fn prints_at(t: f64, e: i32, single: bool) -> Option<bool> {
    let p = *POW10.get(usize::try_from(e.unsigned_abs()).ok()?)?;
    let scaled = if e < 0 { t * p } else { t / p };
    if !scaled.is_finite() {
        return None;
    }
    if scaled.abs() > 9_007_199_254_740_992.0 {
        // 10^e is below the spacing of doubles at t, so some multiple of it lies within
        // half a spacing of t and reads back as t.
        return Some(true);
    }
    let m = round_half_away(scaled);
    let back = if e < 0 { m / p } else { m * p };
    Some(if single {
        (back as f32).to_bits() == (t as f32).to_bits()
    } else {
        back.to_bits() == t.to_bits() || (back == 0.0 && t == 0.0)
    })
}

/// `x.round()` (half away from zero) for finite |x| <= 2^53, without the library call that
/// `f64::round` compiles to on the baseline x86-64 target: the truncation through an
/// integer is exact there, and so is the difference `x - trunc(x)`.
#[inline]
fn round_half_away(x: f64) -> f64 {
    let truncated = (x as i64) as f64;
    let fraction = x - truncated;
    let rounded = if fraction.abs() >= 0.5 {
        truncated + fraction.signum()
    } else {
        truncated
    };
    // A zero keeps the sign of `x`, as `round` gives it.
    rounded.copysign(x)
}

/// The decimal exponent of the last digit of `t` printed shortest round-trip (as Rust's and
/// Python's float formatting print it), in the precision it is stored in.
pub(crate) fn printed_exponent(t: f64, single: bool) -> i32 {
    let text = if single {
        format!("{:e}", t as f32)
    } else {
        format!("{t:e}")
    };
    parse_number(text.as_bytes()).map_or(0, |(_, e)| e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_without_the_library_call_is_round() {
        let mut cases = vec![0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, 0.49999999999999994];
        cases.extend([4503599627370495.5, -4503599627370495.5, 9007199254740992.0]);
        // A spread of magnitudes and fractions, both signs.
        let mut x = 0.37f64;
        for _ in 0..2000 {
            x = x * 1.618 + 0.123;
            if x > 1e15 {
                x *= 1e-14;
            }
            cases.extend([x, -x, x.floor() + 0.5, -(x.floor() + 0.5)]);
        }
        for c in cases {
            assert_eq!(round_half_away(c).to_bits(), c.round().to_bits(), "{c}");
        }
    }

    #[test]
    fn printed_exponent_is_the_last_digit_of_the_shortest_text() {
        assert_eq!(printed_exponent(3.90625e-5, false), -10);
        assert_eq!(printed_exponent(0.000039, false), -6);
        assert_eq!(printed_exponent(12.0, false), 0);
        assert_eq!(printed_exponent(120.0, false), 1);
        assert_eq!(printed_exponent(0.0, false), 0);
        assert_eq!(printed_exponent(f64::from(0.1f32), true), -1);
        assert_eq!(printed_exponent(f64::from(0.1f32), false), -17);
    }

    #[test]
    fn prints_at_agrees_with_the_shortest_text() {
        // 1 us steps as `%.6f` prints them: coarse enough at 1e-6, not at 1e-5.
        let t = 123.456789;
        assert_eq!(prints_at(t, -6, false), Some(true));
        assert_eq!(prints_at(t, -5, false), Some(false));
        assert_eq!(prints_at(t, -7, false), Some(true));
        // An exact binary fraction needs all its digits.
        assert_eq!(prints_at(3.90625e-5, -10, false), Some(true));
        assert_eq!(prints_at(3.90625e-5, -9, false), Some(false));
        assert_eq!(prints_at(1.0, 30, false), None);
        for (i, t) in [0.0, 1e-3, 0.1 + 0.2, 7.0 / 25_600.0, 3600.123456]
            .into_iter()
            .enumerate()
        {
            let e = printed_exponent(t, false);
            assert_eq!(prints_at(t, e, false), Some(true), "case {i}: {t} at {e}");
            if t != 0.0 {
                assert_eq!(prints_at(t, e + 1, false), Some(false), "case {i}: {t}");
            }
        }
    }
}
