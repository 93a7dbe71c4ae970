//! The text `format!("{}", x)` gives an f64, written faster than std writes it.
//!
//! std's `{}` prints the shortest digits that read back to the same f64, the closest such
//! ones to the exact value, laid out without an exponent (`0.0000001`, `1e21` as
//! `1000000000000000000000`, `-0`, `NaN`, `inf`). zmij computes the same shortest, closest
//! digits (about 4× faster, without `core::fmt`) but lays them out with an exponent, so its
//! text is re-laid out here. The two can differ only where two shortest candidates are
//! equally close, which zmij breaks to even and std away from zero (1125899906842624.25 is
//! `…624.2` in zmij, `…624.3` in std): such values are handed to std.

use std::io::Write;

/// Appends the text `format!("{x}")` gives `x`.
pub fn write_display(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        // std's own words (tested); empty volumes make NaN common in a table.
        out.extend_from_slice(match (x.is_nan(), x > 0.0) {
            (true, _) => b"NaN".as_slice(),
            (false, true) => b"inf",
            (false, false) => b"-inf",
        });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(x).as_bytes();
    // Most values of a table come without an exponent: zmij's text is then std's, but for
    // the `.0` zmij puts after an integer (whose last digit weighs 10^0 or more, so no tie).
    // Unrolling every value through the general layout below cost more than zmij itself.
    if !s.contains(&b'e') {
        if let Some(int) = s.strip_suffix(b".0") {
            out.extend_from_slice(int);
            return;
        }
        if let Some(dot) = s.iter().position(|&c| c == b'.') {
            let frac = (s.len() - dot - 1) as i32;
            if s.last() != Some(&b'0') && !is_halfway(x, -frac) {
                out.extend_from_slice(s);
                return;
            }
        }
    }
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let (mantissa, exp10) = match s.iter().position(|&c| c == b'e') {
        Some(i) => (&s[..i], parse_exponent(&s[i + 1..])),
        None => (s, 0),
    };
    // The digits without the point, and where the point is (digits before it).
    let mut digits = [0u8; 32];
    let mut n = 0;
    let mut point = None;
    for &c in mantissa {
        if c == b'.' {
            point = Some(n);
        } else if n < digits.len() {
            digits[n] = c;
            n += 1;
        }
    }
    let mut point = point.unwrap_or(n) as i32 + exp10;
    let lead = digits[..n].iter().take_while(|&&c| c == b'0').count();
    if lead == n {
        out.extend_from_slice(if neg { b"-0" } else { b"0" });
        return;
    }
    point -= lead as i32;
    let sig = &digits[lead..n];
    let sig = &sig[..sig.len() - sig.iter().rev().take_while(|&&c| c == b'0').count()];
    let count = sig.len() as i32;
    // x ≈ 0.sig × 10^point, so the last digit has weight 10^(point − count).
    if is_halfway(x, point - count) {
        // Writing into a Vec cannot fail.
        let _ = write!(out, "{x}");
        return;
    }
    if neg {
        out.push(b'-');
    }
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.resize(out.len() + (-point) as usize, b'0');
        out.extend_from_slice(sig);
    } else if point >= count {
        out.extend_from_slice(sig);
        out.resize(out.len() + (point - count) as usize, b'0');
    } else {
        out.extend_from_slice(&sig[..point as usize]);
        out.push(b'.');
        out.extend_from_slice(&sig[point as usize..]);
    }
}

/// The exponent after zmij's `e`: an optional sign, then decimal digits.
fn parse_exponent(s: &[u8]) -> i32 {
    let (sign, digits) = match s.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, s),
    };
    sign * digits.iter().fold(0i32, |e, &d| e * 10 + (d - b'0') as i32)
}

/// Whether `x` (finite, non-zero) lies exactly halfway between two multiples of 10^`e`, the
/// only case where two shortest candidates can be equally close. For `e ≥ 0` that cannot
/// happen with both candidates reading back to `x` (their spacing 10^e exceeds x's ulp);
/// for `e < 0`, x = m·2^q is halfway iff 2·x·10^(−e) = m·5^(−e)·2^(q+1−e) is an odd
/// integer, i.e. iff the 2-adic valuation of x, tz(m) + q, is e − 1.
fn is_halfway(x: f64, e: i32) -> bool {
    if e >= 0 {
        return false;
    }
    let bits = x.to_bits();
    let frac = bits & ((1u64 << 52) - 1);
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let (m, q) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | 1u64 << 52, biased - 1075)
    };
    m.trailing_zeros() as i32 + q == e - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[track_caller]
    fn same_as_std(x: f64) {
        let mut out = Vec::new();
        write_display(&mut out, x);
        assert_eq!(
            std::str::from_utf8(&out).unwrap(),
            format!("{x}"),
            "bits {:#x}",
            x.to_bits()
        );
    }

    /// A deterministic pseudo-random sequence of u64.
    fn lcg(seed: u64) -> impl Iterator<Item = u64> {
        let mut s = seed;
        std::iter::repeat_with(move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s ^ (s >> 29)
        })
    }

    #[test]
    fn special_values_are_stds() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-7,
            1e15,
            1e16,
            1e21,
            1e22,
            1e23,
            123.0,
            0.001,
            2.5e-5,
            5e-324,
            -5e-324,
            2.2250738585072014e-308,
            2.225073858507201e-308,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            same_as_std(x);
        }
    }

    /// The ties zmij breaks otherwise than std: x in [2^50, 2^51) ends in .25 or .75 and
    /// its 17-digit candidates .2/.3 (or .7/.8) are equally close.
    #[test]
    fn ties_are_stds() {
        let x = (1u64 << 50) as f64 + 0.25;
        assert_ne!(
            zmij::Buffer::new().format_finite(x),
            format!("{x}"),
            "zmij and std break this tie differently, so the test exercises the fallback"
        );
        for (k, r) in lcg(7).take(200_000).enumerate() {
            let n = (1u64 << 50) + (r >> 14);
            let frac = [0.25, 0.75, 0.5, 0.125][k % 4];
            same_as_std(n as f64 + frac);
            same_as_std(-(n as f64 + frac));
        }
        // Every double halfway between two multiples of 10^e at some e, near each binary
        // exponent: m odd, x = m·2^q.
        for (k, r) in lcg(11).take(400_000).enumerate() {
            let q = (k % 200) as i32 - 150;
            let m = ((r >> 11) | 1) as f64;
            same_as_std(m * 2f64.powi(q));
        }
    }

    /// Random bit patterns (every exponent, subnormals included), random integers, and
    /// short decimals such as a table holds.
    #[test]
    fn random_values_are_stds() {
        let mut halfway = 0;
        for r in lcg(3).take(2_000_000) {
            let x = f64::from_bits(r);
            same_as_std(x);
            let mut buf = zmij::Buffer::new();
            let text = buf.format_finite(x);
            let last = text.split('e').next().unwrap().len() as i32;
            halfway += (x.is_finite() && x != 0.0 && is_halfway(x, -last)) as usize;
        }
        // The fast path is the rule, std the rare exception (a rough count: `-last` is only
        // an upper bound of the last digit's exponent).
        assert!(halfway < 20_000, "{halfway} of 2e6 handed to std");
        for r in lcg(5).take(200_000) {
            same_as_std((r >> (r % 64)) as f64);
            same_as_std(f64::from_bits(r & 0x800f_ffff_ffff_ffff));
            same_as_std((r % 100_000) as f64 / 1000.0);
        }
    }
}
