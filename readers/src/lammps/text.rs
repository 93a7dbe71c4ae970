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

/// Parses a finite float token at `p`; returns it and the position after it.
#[inline]
pub fn float_at(line: &[u8], p: usize, col: usize) -> Result<(f64, usize), RowError> {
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
