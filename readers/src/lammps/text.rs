//! Tokens and numbers of LAMMPS-style text, and the split of a data block into chunks of
//! whole lines for parallel parsing.

/// Why one row could not be parsed (turned into a `path:line:` error by the caller).
#[derive(Debug, Clone, PartialEq)]
pub enum RowError {
    /// The row has `found` values where `expected` were announced.
    Short { found: usize, expected: usize },
    /// More values than columns.
    Long { expected: usize },
    /// Column `col` (0-based) holds `token`, which is not a number of the needed kind.
    Bad {
        col: usize,
        token: String,
        integer: bool,
    },
    /// Column `col` holds NaN or an infinity.
    NonFinite { col: usize, token: String },
    /// A header line where a data row was expected.
    Item,
}

#[inline]
pub fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == b'\r'
}

/// Skips blanks from `p`.
#[inline]
pub fn skip_space(line: &[u8], mut p: usize) -> usize {
    while p < line.len() && is_space(line[p]) {
        p += 1;
    }
    p
}

/// End of the token starting at `p`.
#[inline]
pub fn token_end(line: &[u8], mut p: usize) -> usize {
    while p < line.len() && !is_space(line[p]) {
        p += 1;
    }
    p
}

fn token_string(line: &[u8], p: usize) -> String {
    let e = token_end(line, p);
    let t = String::from_utf8_lossy(&line[p..e]);
    if t.len() > 40 {
        format!(
            "{}...",
            &t[..t.char_indices().nth(37).map_or(t.len(), |c| c.0)]
        )
    } else {
        t.into_owned()
    }
}

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Whether the eight bytes of `v` are all ASCII digits.
#[inline]
fn eight_digits(v: u64) -> bool {
    (v & 0xF0F0_F0F0_F0F0_F0F0) == 0x3030_3030_3030_3030
        && ((v.wrapping_add(0x0606_0606_0606_0606)) & 0xF0F0_F0F0_F0F0_F0F0)
            == 0x3030_3030_3030_3030
}

/// The value of eight ASCII digits (first digit in the lowest byte), by pairwise
/// multiply-adds in one register.
#[inline]
fn parse_eight(v: u64) -> u64 {
    let v = v - 0x3030_3030_3030_3030;
    let v = (v * 10) + (v >> 8);
    let lo = (v & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32));
    let hi = ((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32));
    (lo.wrapping_add(hi)) >> 32
}

/// Clinger's fast path for the short decimals engines write (`%g`: `-4.72211`,
/// `1.0472e-05`): a mantissa below 2^53 times or over an exact power of ten up to 1e22 is a
/// single correctly rounded IEEE operation, so the result is the exact nearest double.
/// `None` for anything else (long mantissas, big exponents, NaN, junk), which the general
/// parser then handles.
#[inline]
fn fast_decimal(line: &[u8], p: usize) -> Option<(f64, usize)> {
    let mut q = p;
    let neg = match line.get(q) {
        Some(b'-') => {
            q += 1;
            true
        }
        Some(b'+') => {
            q += 1;
            false
        }
        _ => false,
    };
    let mut m: u64 = 0;
    let mut digits = 0;
    let mut e: i32 = 0;
    while let Some(&c) = line.get(q) {
        if !c.is_ascii_digit() {
            break;
        }
        m = m * 10 + (c - b'0') as u64;
        digits += 1;
        q += 1;
        if digits > 18 {
            return None;
        }
    }
    if line.get(q) == Some(&b'.') {
        q += 1;
        // Eight fraction digits at a time where they are there (the usual `%g` tail).
        if digits <= 10 {
            if let Some(chunk) = line.get(q..q + 8) {
                let v = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
                if eight_digits(v) {
                    m = m * 100_000_000 + parse_eight(v);
                    digits += 8;
                    e -= 8;
                    q += 8;
                }
            }
        }
        while let Some(&c) = line.get(q) {
            if !c.is_ascii_digit() {
                break;
            }
            m = m * 10 + (c - b'0') as u64;
            digits += 1;
            e -= 1;
            q += 1;
            if digits > 18 {
                return None;
            }
        }
    }
    if digits == 0 {
        return None;
    }
    if let Some(b'e' | b'E') = line.get(q) {
        q += 1;
        let eneg = match line.get(q) {
            Some(b'-') => {
                q += 1;
                true
            }
            Some(b'+') => {
                q += 1;
                false
            }
            _ => false,
        };
        let mut x: i32 = 0;
        let start = q;
        while let Some(&c) = line.get(q) {
            if !c.is_ascii_digit() || q - start > 4 {
                break;
            }
            x = x * 10 + (c - b'0') as i32;
            q += 1;
        }
        if q == start || line.get(q).is_some_and(|c| c.is_ascii_digit()) {
            return None;
        }
        e += if eneg { -x } else { x };
    }
    if q < line.len() && !is_space(line[q]) {
        return None;
    }
    if m > 1 << 53 {
        return None;
    }
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&e) {
        m as f64 * POW10[e as usize]
    } else if (-22..0).contains(&e) {
        m as f64 / POW10[(-e) as usize]
    } else {
        return None;
    };
    Some((if neg { -v } else { v }, q))
}

/// Parses a finite float token at `p`; returns it and the position after it.
#[inline]
pub fn float_at(line: &[u8], p: usize, col: usize) -> Result<(f64, usize), RowError> {
    if let Some(r) = fast_decimal(line, p) {
        return Ok(r);
    }
    match fast_float2::parse_partial::<f64, _>(&line[p..]) {
        Ok((v, n)) if n > 0 && (p + n == line.len() || is_space(line[p + n])) => {
            if v.is_finite() {
                Ok((v, p + n))
            } else {
                Err(RowError::NonFinite {
                    col,
                    token: token_string(line, p),
                })
            }
        }
        _ => Err(RowError::Bad {
            col,
            token: token_string(line, p),
            integer: false,
        }),
    }
}

/// Parses a non-negative integer token at `p` (an integral float like `12` or `1.2e+06`
/// written by `%g` is accepted where it is exact).
#[inline]
pub fn uint_at(line: &[u8], p: usize, col: usize) -> Result<(u64, usize), RowError> {
    let mut v: u64 = 0;
    let mut q = p;
    while q < line.len() && line[q].is_ascii_digit() {
        v = match v
            .checked_mul(10)
            .and_then(|v| v.checked_add((line[q] - b'0') as u64))
        {
            Some(v) => v,
            None => break,
        };
        q += 1;
    }
    if q > p && (q == line.len() || is_space(line[q])) {
        return Ok((v, q));
    }
    // Not a plain integer: an integral float?
    let bad = || RowError::Bad {
        col,
        token: token_string(line, p),
        integer: true,
    };
    let (f, e) = float_at(line, p, col).map_err(|_| bad())?;
    if f >= 0.0 && f.fract() == 0.0 && f < 9.007_199_254_740_992e15 {
        Ok((f as u64, e))
    } else {
        Err(bad())
    }
}

/// Parses a signed integer token (image flags).
#[inline]
pub fn int_at(line: &[u8], p: usize, col: usize) -> Result<(i32, usize), RowError> {
    let neg = line.get(p) == Some(&b'-');
    let s = p + (neg || line.get(p) == Some(&b'+')) as usize;
    let (v, e) = uint_at(line, s, col).map_err(|_| RowError::Bad {
        col,
        token: token_string(line, p),
        integer: true,
    })?;
    if v > i32::MAX as u64 {
        return Err(RowError::Bad {
            col,
            token: token_string(line, p),
            integer: true,
        });
    }
    Ok((if neg { -(v as i32) } else { v as i32 }, e))
}

/// The lines of `text` (without their `\n`), found with memchr.
pub fn lines(text: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut start = 0;
    let mut ends = memchr::memchr_iter(b'\n', text);
    std::iter::from_fn(move || {
        let s = start;
        match ends.next() {
            Some(e) => {
                start = e + 1;
                Some(&text[s..e])
            }
            None if s < text.len() => {
                start = text.len();
                Some(&text[s..])
            }
            None => None,
        }
    })
}

/// Byte ranges of about `parts` chunks of `block`, each made of whole lines.
pub fn chunk_ranges(block: &[u8], parts: usize) -> Vec<(usize, usize)> {
    let parts = parts.max(1);
    let mut out = Vec::with_capacity(parts);
    let step = block.len() / parts + 1;
    let mut start = 0;
    while start < block.len() {
        let target = (start + step).min(block.len());
        let end = if target >= block.len() {
            block.len()
        } else {
            match memchr::memchr(b'\n', &block[target - 1..]) {
                Some(k) => target + k,
                None => block.len(),
            }
        };
        out.push((start, end));
        start = end;
    }
    out
}

/// How many chunks to parse a block of `len` bytes in: one per 256 KiB, at most four per
/// thread of the current rayon pool. The result never depends on it.
pub fn chunk_count(len: usize) -> usize {
    let by_size = len / (256 * 1024) + 1;
    by_size.min(rayon::current_num_threads() * 4).max(1)
}

/// Takes the first `n` elements off an optional slice.
#[inline]
pub fn take_front<'a, T>(s: &mut Option<&'a mut [T]>, n: usize) -> Option<&'a mut [T]> {
    let whole = s.take()?;
    let (a, b) = whole.split_at_mut(n);
    *s = Some(b);
    Some(a)
}

/// Takes the first `n` elements off a slice.
#[inline]
pub fn take_front_mut<'a, T>(s: &mut &'a mut [T], n: usize) -> &'a mut [T] {
    let whole = std::mem::take(s);
    let (a, b) = whole.split_at_mut(n);
    *s = b;
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(float_at(b"1.5e3 x", 0, 0), Ok((1500.0, 5)));
        assert!(matches!(
            float_at(b"nan", 0, 2),
            Err(RowError::NonFinite { col: 2, .. })
        ));
        assert!(matches!(float_at(b"1.5x", 0, 0), Err(RowError::Bad { .. })));
        assert_eq!(uint_at(b"123 4", 0, 0), Ok((123, 3)));
        assert_eq!(uint_at(b"1.23457e+06", 0, 0), Ok((1_234_570, 11)));
        assert!(uint_at(b"1.5", 0, 0).is_err());
        assert!(uint_at(b"-1", 0, 0).is_err());
        assert_eq!(int_at(b"-3", 0, 0), Ok((-3, 2)));
    }

    proptest::proptest! {
        /// The fast path gives the same bits as the general parser, for every form engines
        /// write (`%g`, `%.17g`, `{:e}`) and for mangled tokens.
        #[test]
        fn fast_path_is_exact(bits in proptest::num::u64::ANY, digits in 1usize..18, junk in 0u8..4) {
            let x = f64::from_bits(bits);
            proptest::prop_assume!(x.is_finite());
            let small = x.abs().max(1e-300).log10().clamp(-40.0, 40.0);
            let y = 10f64.powf(small.fract()) * if x < 0.0 { -1.0 } else { 1.0 } * 10f64.powi(small.trunc() as i32);
            for v in [x, y, (y * 1e6).round() / 1e6] {
                for text in [format!("{v:e}"), format!("{v:.*e}", digits), format!("{v}"), format!("{:.*}", digits, v)] {
                    let text = match junk { 1 => format!("{text}x"), 2 => format!("{text}e"), 3 => format!("-{text}"), _ => text };
                    let want = fast_float2::parse_partial::<f64, _>(text.as_bytes()).ok().filter(|r| r.1 == text.len()).map(|r| r.0.to_bits());
                    let got = float_at(text.as_bytes(), 0, 0).ok().map(|r| r.0.to_bits());
                    proptest::prop_assert_eq!(got, want.filter(|&b| f64::from_bits(b).is_finite()), "{}", text);
                }
            }
        }
    }

    #[test]
    fn eight_digits_at_once() {
        let v = u64::from_le_bytes(*b"12345678");
        assert!(eight_digits(v));
        assert_eq!(parse_eight(v), 12_345_678);
        assert_eq!(parse_eight(u64::from_le_bytes(*b"00299849")), 299_849);
        assert!(!eight_digits(u64::from_le_bytes(*b"1234e678")));
        assert!(!eight_digits(u64::from_le_bytes(*b"1234 678")));
        assert_eq!(float_at(b"0.00299849 ", 0, 0), Ok((0.00299849, 10)));
        assert_eq!(
            float_at(b"-12.345678901e-3", 0, 0),
            Ok((-12.345678901e-3, 16))
        );
    }

    #[test]
    fn chunks_cover_whole_lines() {
        let block = b"a\nbb\nccc\ndddd\ne\n";
        for parts in 1..8 {
            let r = chunk_ranges(block, parts);
            assert_eq!(r.first().unwrap().0, 0);
            assert_eq!(r.last().unwrap().1, block.len());
            for w in r.windows(2) {
                assert_eq!(w[0].1, w[1].0);
            }
            for &(_, e) in &r {
                assert_eq!(block[e - 1], b'\n');
            }
        }
        assert!(chunk_ranges(b"", 4).is_empty());
    }
}
