//! Tokens and numbers of LAMMPS-style text (the rows' split into chunks for parallel
//! parsing is `crate::chunk_pipeline`'s).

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
    /// Column `col` holds an integer in exponent form with fewer digits than the integer
    /// has (`%g` writes 1000003 as `1e+06`): which integer it was is lost.
    Rounded { col: usize, token: String },
    /// A header line where a data row was expected.
    Item,
}

#[inline]
pub fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == b'\r'
}

/// Whether a token ends before `b`: a blank, or the `\n` of its row. The row parsers read a
/// chunk's rows in one pass (no line split first), so every token ends at a row's end too;
/// within a line, which holds no `\n`, this is [`is_space`].
#[inline(always)]
pub fn ends_token(b: u8) -> bool {
    // One test of a bit mask (blanks and '\n' are all below 64).
    b < 64 && (1u64 << b) & END_MASK != 0
}

const END_MASK: u64 = 1 << b' ' | 1 << b'\t' | 1 << b'\r' | 1 << b'\n';

/// Whether `p` is the end of its row in `text`: the end of the text, or a `\n`.
#[inline(always)]
pub fn at_row_end(text: &[u8], p: usize) -> bool {
    matches!(text.get(p), None | Some(b'\n'))
}

/// Skips blanks from `p`.
#[inline]
pub fn skip_space(line: &[u8], mut p: usize) -> usize {
    while p < line.len() && is_space(line[p]) {
        p += 1;
    }
    p
}

/// The start of column `j`'s token (of `ncol`) in a data row, from `p`: a row that ends
/// first is short, and an `ITEM:` line where the row should start means the header's count
/// was too large.
#[inline]
pub fn token_start(line: &[u8], p: usize, j: usize, ncol: usize) -> Result<usize, RowError> {
    let p = skip_space(line, p);
    if at_row_end(line, p) {
        return Err(RowError::Short {
            found: j,
            expected: ncol,
        });
    }
    if j == 0 && line[p..].starts_with(b"ITEM:") {
        return Err(RowError::Item);
    }
    Ok(p)
}

/// The start of the next row, where the last token of a row ends at `p`: only blanks may
/// follow it before the row's `\n` (or the end of the text), else the row is long.
#[inline(always)]
pub fn next_row(text: &[u8], p: usize, ncol: usize) -> Result<usize, RowError> {
    let q = skip_space(text, p);
    if at_row_end(text, q) {
        Ok(q + 1)
    } else {
        Err(RowError::Long { expected: ncol })
    }
}

/// The start of column `j`'s token in a row from `p`: the row's first token (which may be
/// an `ITEM:` line) or one after a token.
#[inline(always)]
pub fn column_start(line: &[u8], p: usize, j: usize, ncol: usize) -> Result<usize, RowError> {
    if j == 0 {
        token_start(line, p, j, ncol)
    } else {
        next_token(line, p, j, ncol)
    }
}

/// [`token_start`] for a column `j` ≥ 1, where `p` is the end of the token before. Engines
/// write one blank between tokens: that case needs no loop (a byte above b' ' is no
/// blank), and the others go out of line, so that the row loop keeps its registers.
#[inline(always)]
pub fn next_token(line: &[u8], p: usize, j: usize, ncol: usize) -> Result<usize, RowError> {
    match line.get(p..p + 2) {
        Some(&[b' ', c]) if c > b' ' => Ok(p + 1),
        _ => token_start_slowly(line, p, j, ncol),
    }
}

#[cold]
#[inline(never)]
fn token_start_slowly(line: &[u8], p: usize, j: usize, ncol: usize) -> Result<usize, RowError> {
    token_start(line, p, j, ncol)
}

/// End of the token starting at `p`, eight bytes at a time (skipped columns are a third of
/// LIGGGHTS' contact rows).
#[inline]
pub fn token_end(line: &[u8], mut p: usize) -> usize {
    while let Some(eight) = line.get(p..p + 8) {
        let v = u64::from_le_bytes(eight.try_into().unwrap_or_default());
        let m = low_bytes(v);
        if m != 0 {
            // The first byte ≤ b' ' is mostly the blank; where it is another control byte,
            // the exact test takes over from there.
            let at = p + (m.trailing_zeros() / 8) as usize;
            if ends_token(line[at]) {
                return at;
            }
            let m = end_bytes(v);
            if m != 0 {
                return p + (m.trailing_zeros() / 8) as usize;
            }
        }
        p += 8;
    }
    while p < line.len() && !ends_token(line[p]) {
        p += 1;
    }
    p
}

/// The top bit of each byte of `v` that is at most b' ' (blanks among them: tokens have
/// none, so this one test finds a token's end); bytes above the lowest such byte may be
/// flagged wrongly (a borrow), so only the lowest flag counts.
#[inline(always)]
fn low_bytes(v: u64) -> u64 {
    const ONES: u64 = 0x0101_0101_0101_0101;
    v.wrapping_sub(ONES * 0x21) & !v & (ONES << 7)
}

/// The top bit of each byte of `v` that [`ends_token`]; bytes above the lowest such byte may
/// be flagged wrongly (a borrow), so only the lowest flag counts.
#[inline(always)]
fn end_bytes(v: u64) -> u64 {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let zero = |x: u64| x.wrapping_sub(ONES) & !x & (ONES << 7);
    zero(v ^ (ONES * b' ' as u64))
        | zero(v ^ (ONES * b'\t' as u64))
        | zero(v ^ (ONES * b'\r' as u64))
        | zero(v ^ (ONES * b'\n' as u64))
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

/// Decimal exponents the integer paths below handle: 5^27 < 2^63.
const MAX_EXACT: i32 = 27;

const POW5: [u64; 28] = {
    let mut t = [1u64; 28];
    let mut i = 1;
    while i < 28 {
        t[i] = t[i - 1] * 5;
        i += 1;
    }
    t
};

/// For k ≥ 1, from one pass over the powers of 5, with b the bit length of 5^k:
/// - [`RECIP5`]: ⌊2^(63 + b) / 5^k⌋ + 1, a 64-bit reciprocal of 5^k that errs high by less
///   than one unit;
/// - [`RECIP5_EXP`]: 1086 − b − k, the biased exponent field, less one, of w/10^k for a w
///   with its top bit set and a product of 128 bits in [`by_reciprocal`].
const RECIP5_TABLES: ([u64; 28], [u64; 28]) = {
    let (mut recip, mut exp) = ([0u64; 28], [0u64; 28]);
    let mut k = 1;
    while k < 28 {
        let bits = 64 - POW5[k].leading_zeros();
        recip[k] = ((1u128 << (63 + bits)) / POW5[k] as u128) as u64 + 1;
        exp[k] = 1086 - bits as u64 - k as u64;
        k += 1;
    }
    (recip, exp)
};

/// See [`RECIP5_TABLES`].
const RECIP5: [u64; 28] = RECIP5_TABLES.0;

/// See [`RECIP5_TABLES`].
const RECIP5_EXP: [u64; 28] = RECIP5_TABLES.1;

/// The value of eight ASCII digits (first digit in the lowest byte), by pairwise
/// multiply-adds in one register.
#[cfg(test)]
fn parse_eight(v: u64) -> u64 {
    eight_values(v - 0x3030_3030_3030_3030)
}

/// The value of eight digit values 0..=9 in the bytes of `v` (first digit in the lowest
/// byte).
#[inline(always)]
fn eight_values(v: u64) -> u64 {
    let v = (v * 10) + (v >> 8);
    let lo = (v & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32));
    let hi = ((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32));
    (lo.wrapping_add(hi)) >> 32
}

/// 10^k as integers, k = 0..=19.
const POW10_U64: [u64; 20] = {
    let mut t = [1u64; 20];
    let mut i = 1;
    while i < 20 {
        t[i] = t[i - 1] * 10;
        i += 1;
    }
    t
};

/// How many of the eight bytes of `v` are ASCII digits before the first that is not (the
/// lowest byte first), and the bytes' digit values (`v` minus `'0'` in each byte; exact in the
/// digit bytes, which no borrow leaves). With x the values, a byte is no digit where x or
/// x + 0x76 has its top bit set; a borrow or carry into a byte comes only out of a lower byte
/// that is flagged itself, so the count is exact.
#[inline(always)]
fn digit_run(v: u64) -> (usize, u64) {
    let x = v.wrapping_sub(0x3030_3030_3030_3030);
    let flags = (x | x.wrapping_add(0x7676_7676_7676_7676)) & 0x8080_8080_8080_8080;
    ((flags.trailing_zeros() / 8) as usize, x)
}

/// What one eight-byte step of [`digits`] found.
enum Step {
    /// Eight digits taken: go on from here.
    More(usize),
    /// Fewer than eight: the digits end here.
    Done(usize),
    /// Fewer than eight bytes left in the line: go on one digit at a time from here.
    Short(usize),
    /// More than 19 significant digits.
    Overflow,
}

/// Up to eight digits at `q` appended to `m`, with no branch per digit. `FITS`: `m` is
/// known to be below 10^11, where eight more digits fit and the bound needs no test.
#[inline(always)]
fn step<const FITS: bool>(line: &[u8], q: usize, m: &mut u64) -> Step {
    let Some(eight) = line.get(q..q + 8) else {
        return Step::Short(q);
    };
    let v = u64::from_le_bytes(eight.try_into().unwrap_or_default());
    let (n, values) = digit_run(v);
    // Below 10^11 eight more digits fit; only the last steps of long mantissas need the
    // exact bound.
    debug_assert!(!FITS || *m < 100_000_000_000);
    if !FITS && *m >= 100_000_000_000 && *m >= POW10_U64[19 - n] {
        return Step::Overflow;
    }
    if n == 8 {
        *m = *m * 100_000_000 + eight_values(values);
        Step::More(q + 8)
    } else {
        // The values of the n digits moved to the last places of eight, zeros before them;
        // n = 0 shifts all out.
        let top = values.checked_shl(8 * (8 - n) as u32).unwrap_or(0);
        *m = *m * POW10_U64[n] + eight_values(top);
        Step::Done(q + n)
    }
}

/// Appends the digits at `q` to `m`, eight bytes at a time (the profile's cost was the
/// mispredicted end of per-digit loops), one at a time near the end of the line. The first
/// three steps are written out: each then has a branch of its own, which learns where
/// `%.17g` fractions end (after two full steps, mostly) far better than one shared branch.
/// `None` where `m` would pass 19 significant digits (leading zeros add none).
///
/// `SMALL`: `m` is at most 9 here (a mantissa's first digits, or the fraction after one
/// integer digit): after one step it is below 10^9, so neither of the first two steps can
/// pass the bound, and they test none (two of the three steps of a `%.17g` fraction).
#[inline(always)]
fn digits<const SMALL: bool>(line: &[u8], q: usize, m: &mut u64) -> Option<usize> {
    debug_assert!(!SMALL || *m <= 9);
    let mut q = q;
    macro_rules! one_step {
        ($fits:tt) => {
            match step::<$fits>(line, q, m) {
                Step::More(next) => q = next,
                Step::Done(end) => return Some(end),
                Step::Overflow => return None,
                Step::Short(at) => return digits_one_by_one(line, at, m),
            }
        };
    }
    one_step!(SMALL);
    one_step!(SMALL);
    one_step!(false);
    loop {
        one_step!(false);
    }
}

/// The digits at `q`, one at a time (the last bytes of a line).
#[inline(always)]
fn digits_one_by_one(line: &[u8], mut q: usize, m: &mut u64) -> Option<usize> {
    while q < line.len() {
        let d = line[q].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        if *m >= POW10_U64[18] {
            return None;
        }
        *m = *m * 10 + d as u64;
        q += 1;
    }
    Some(q)
}

/// 2^e as a double, where that is a normal number.
#[inline]
fn pow2(e: i32) -> Option<f64> {
    (-1022..=1023)
        .contains(&e)
        .then(|| f64::from_bits(((e + 1023) as u64) << 52))
}

/// The double nearest to w·2^e2 (w ≠ 0), where `sticky` says nonzero bits were cut below w's
/// last bit: 53 bits, ties to even. `None` where the result would not be normal.
#[inline]
fn round_bits(w: u128, e2: i32, sticky: bool) -> Option<f64> {
    let shift = 128 - w.leading_zeros() as i32 - 53;
    if shift <= 0 {
        // w has at most 53 bits: exact (the quotient path always keeps 64 bits, so bits
        // lost below a short w do not occur).
        return if sticky {
            None
        } else {
            Some(w as u64 as f64 * pow2(e2)?)
        };
    }
    let mut m = (w >> shift) as u64;
    let rest = w & ((1u128 << shift) - 1);
    let half = 1u128 << (shift - 1);
    if rest > half || (rest == half && (sticky || m & 1 == 1)) {
        m += 1;
    }
    let mut e = e2 + shift;
    if m == 1 << 53 {
        m >>= 1;
        e += 1;
    }
    Some(m as f64 * pow2(e)?)
}

/// w/10^k (1 ≤ k ≤ 27) by one multiplication with the reciprocal of 5^k. The 128-bit product
/// exceeds the exact one by less than 2^64, so wherever the bits below the 53 kept ones are
/// not within 2^64 of the rounding point, the rounding is that of the exact quotient;
/// elsewhere (a fraction of a percent of values) `None`.
///
/// Both factors have their top bit set, so the product has 127 or 128 bits and the 53 kept
/// bits and the rounding bits below them all lie in its upper 64 bits: the decision needs no
/// 128-bit shifts (which the profile showed as a fifth of the parse).
#[inline(always)]
fn by_reciprocal(w: u64, k: usize) -> Option<f64> {
    let s = w.leading_zeros();
    let hi = (((w << s) as u128 * RECIP5[k] as u128) >> 64) as u64;
    // The product has 128 bits (top = 0) or 127 (top = 1): shifted to 128, the 53 kept bits
    // are the top ones of `hi` and the 11 below them the rest (for 127 bits, 10 and a 0,
    // which halves and doubles alike).
    let top = (hi >> 63) ^ 1;
    let hi = hi << top;
    // The low bits are below/above half by more than 2^64 where the rest says so:
    // low ≥ half + 2^64 ⟺ rest > half; 2^64 ≤ low < half ⟺ 0 < rest < half. The rest
    // 0 or half are those with no bit below half's.
    let rest = hi & 0x7FF;
    if rest & 0x3FF == 0 {
        return None;
    }
    // Up or down at random from value to value: no branch to mispredict.
    let m = (hi >> 11) + (rest > 0x400) as u64;
    // m is in [2^52, 2^53]: the double's bits are the exponent field plus m without its
    // leading bit (so the field less one, plus m); m = 2^53 (rounded up past 53 bits)
    // carries into the exponent by itself. w/10^k lies in [1e-27, 2^64): always normal.
    let field = RECIP5_EXP[k] - top - s as u64;
    Some(f64::from_bits((field << 52) + m))
}

/// w·10^q correctly rounded, for |q| ≤ 27 and w ≠ 0, in integer arithmetic: w·5^q is exact in
/// 128 bits; w/5^k by reciprocal, or where that cannot decide, by an exact 128-bit division
/// keeping a quotient of at least 64 bits and the remainder as a sticky bit.
///
/// The reciprocal path, taken by nearly every `%.17g` number, is inlined into the parser;
/// the rest is out of line so that it costs the hot loop nothing.
#[inline(always)]
fn scaled(w: u64, q: i32) -> Option<f64> {
    if q < 0 {
        if let Some(v) = by_reciprocal(w, (-q) as usize) {
            return Some(v);
        }
    }
    scaled_exactly(w, q)
}

/// [`scaled`] where the reciprocal cannot decide, or for q ≥ 0.
#[cold]
#[inline(never)]
fn scaled_exactly(w: u64, q: i32) -> Option<f64> {
    if q >= 0 {
        return round_bits(w as u128 * POW5[q as usize] as u128, q, false);
    }
    let k = (-q) as usize;
    let s = w.leading_zeros() + 63;
    let n = (w as u128) << s;
    let d = POW5[k] as u128;
    round_bits(n / d, -(s as i32) - k as i32, n % d != 0)
}

/// One pass over a decimal token as engines write it (`%g`: `-4.72211`, `1.0472e-05`;
/// `%.17g`: `0.00051610115635816788`): sign, up to 19 significant digits (eight at a time in
/// the fraction), exponent. Short mantissas with small exponents go through Clinger's fast
/// path (both operands exact, one IEEE operation); the rest within 10^±27 through
/// [`scaled`]. All of these are correctly rounded, so the result is the nearest double,
/// as from any correct parser. `None` for anything else (more digits, big exponents, NaN,
/// junk), which the general parser then handles.
#[inline(always)]
fn fast_decimal(line: &[u8], p: usize) -> Option<(f64, usize)> {
    let len = line.len();
    let mut q = p;
    let c0 = *line.get(q)?;
    let neg = c0 == b'-';
    q += (neg || c0 == b'+') as usize;
    let mut m: u64 = 0;
    let mut e: i32 = 0;
    let int_start = q;
    // `%g` and `%.17g` write one digit before the point (`0.…` below 1, `7.69…e-06`): such an
    // integer part needs no digit loop.
    let one_digit = match line.get(q..q + 2) {
        Some(&[d, b'.']) if d.is_ascii_digit() => {
            m = (d - b'0') as u64;
            q += 1;
            true
        }
        _ => {
            q = digits::<true>(line, q, &mut m)?;
            false
        }
    };
    let mut any = q > int_start;
    if q < len && line[q] == b'.' {
        q += 1;
        let frac_start = q;
        q = if one_digit {
            digits::<true>(line, q, &mut m)?
        } else {
            digits::<false>(line, q, &mut m)?
        };
        e = -((q - frac_start) as i32);
        any |= q > frac_start;
    }
    if !any {
        return None;
    }
    if q < len && (line[q] | 0x20) == b'e' {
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
        let start = q;
        let mut x: i32 = 0;
        // `%g` writes two exponent digits (three from 1e100): no loop for two.
        if let Some(&[a, b, c]) = line.get(q..q + 3) {
            if a.is_ascii_digit() && b.is_ascii_digit() && !c.is_ascii_digit() {
                x = (a - b'0') as i32 * 10 + (b - b'0') as i32;
                q += 2;
            }
        }
        while q < len {
            let d = line[q].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            if q - start == 4 {
                return None;
            }
            x = x * 10 + d as i32;
            q += 1;
        }
        if q == start {
            return None;
        }
        e += if eneg { -x } else { x };
    }
    if q < len && !ends_token(line[q]) {
        return None;
    }
    let v = if m == 0 {
        0.0
    } else if m <= 1 << 53 && (-22..=22).contains(&e) {
        if e >= 0 {
            m as f64 * POW10[e as usize]
        } else {
            m as f64 / POW10[(-e) as usize]
        }
    } else if (-MAX_EXACT..=MAX_EXACT).contains(&e) {
        scaled(m, e)?
    } else {
        return None;
    };
    // v ≥ 0 (or +0): the sign bit alone negates it, without a branch.
    Some((f64::from_bits(v.to_bits() | (neg as u64) << 63), q))
}

/// Parses a finite float token at `p`; returns it and the position after it.
#[inline(always)]
pub fn float_at(line: &[u8], p: usize, col: usize) -> Result<(f64, usize), RowError> {
    if let Some(r) = fast_decimal(line, p) {
        return Ok(r);
    }
    match fast_float2::parse_partial::<f64, _>(&line[p..]) {
        Ok((v, n)) if n > 0 && (p + n == line.len() || ends_token(line[p + n])) => {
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
    // Ids, types and flags of up to seven digits followed by a blank: eight bytes at once,
    // in line; the rest out of line.
    if let Some(eight) = line.get(p..).and_then(<[u8]>::first_chunk::<8>) {
        let (n, values) = digit_run(u64::from_le_bytes(*eight));
        if (1..8).contains(&n) && ends_token(eight[n]) {
            return Ok((eight_values(values << (8 * (8 - n))), p + n));
        }
    }
    uint_at_slowly(line, p, col)
}

/// [`uint_at`] of a token that must fit 32 bits (particle types, wall ids): a larger one
/// is a bad token of column `col`.
#[inline(always)]
pub fn u32_at(line: &[u8], p: usize, col: usize) -> Result<(u32, usize), RowError> {
    let (v, e) = uint_at(line, p, col)?;
    let v = u32::try_from(v).map_err(|_| RowError::Bad {
        col,
        token: v.to_string(),
        integer: true,
    })?;
    Ok((v, e))
}

/// Parses the `n` rows at the start of a chunk's `text` with `row`, which parses the row at
/// a start into row `i` and returns the next row's start; on error the 0-based row. Each
/// row's parse finds where it ends ('\n' ends a token like a blank): no pass over the bytes
/// to split the lines first.
#[inline(always)]
pub fn parse_rows(
    text: &[u8],
    n: usize,
    mut row: impl FnMut(&[u8], usize, usize) -> Result<usize, RowError>,
) -> Result<(), (usize, RowError)> {
    let mut p = 0;
    for i in 0..n {
        p = row(text, p, i).map_err(|e| (i, e))?;
    }
    Ok(())
}

/// [`uint_at`] for the other integer tokens.
#[inline(never)]
fn uint_at_slowly(line: &[u8], p: usize, col: usize) -> Result<(u64, usize), RowError> {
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
    if q > p && (q == line.len() || ends_token(line[q])) {
        return Ok((v, q));
    }
    // Not a plain integer: an integral float?
    let bad = || RowError::Bad {
        col,
        token: token_string(line, p),
        integer: true,
    };
    let (f, e) = float_at(line, p, col).map_err(|_| bad())?;
    if rounded_integer(&line[p..e], f) {
        return Err(RowError::Rounded {
            col,
            token: token_string(line, p),
        });
    }
    if f >= 0.0 && f.fract() == 0.0 && f < 9.007_199_254_740_992e15 {
        Ok((f as u64, e))
    } else {
        Err(bad())
    }
}

/// Whether `token`, an integral value `f` in exponent form, has fewer significant digits
/// than `f` has integer digits: `%g`'s six digits turn every id from 999 995 to 1 000 004
/// into `1e+06`, so the token does not say which id it was.
pub fn rounded_integer(token: &[u8], f: f64) -> bool {
    let Some(mark) = token.iter().position(|&b| b == b'e' || b == b'E') else {
        return false;
    };
    let written = token[..mark]
        .iter()
        .filter(|b| b.is_ascii_digit())
        .skip_while(|&&b| b == b'0')
        .count();
    f >= 1.0 && (written as f64) < f.log10().floor() + 1.0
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

/// The lines of `text` (without their `\n`), found with memchr: the reference the chunk
/// pipeline's tests split their text with (the row parsers find each row's end themselves).
#[cfg(test)]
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
        // %g's six digits of 1234567: any of 1234565..1234574, refused; all seven digits are exact.
        assert!(matches!(
            uint_at(b"1.23457e+06", 0, 0),
            Err(RowError::Rounded { .. })
        ));
        assert_eq!(uint_at(b"1.234567e+06", 0, 0), Ok((1_234_567, 12)));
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

    proptest::proptest! {
        /// Random decimal texts of every shape the digit steps meet (integer parts of 0 to
        /// 21 digits, with or without a point, fractions of 0 to 25 digits, leading zeros,
        /// exponents) against `str::parse`, bit for bit, also when the token ends the line.
        #[test]
        fn digit_steps_match_std_parse(t in "[-+]?[0-9]{0,21}(\\.[0-9]{0,25})?([eE][-+]?[0-9]{1,3})?", tail in 0u8..4) {
            let text = match tail { 0 => t.clone(), 1 => format!("{t} 1.5"), 2 => format!("{t}\t"), _ => format!("{t}\r") };
            let want: Option<f64> = t.parse().ok().filter(|v: &f64| v.is_finite());
            let got = float_at(text.as_bytes(), 0, 0).ok();
            proptest::prop_assert_eq!(got.map(|r| r.0.to_bits()), want.map(f64::to_bits), "{}", text);
            if let Some((_, end)) = got {
                proptest::prop_assert_eq!(end, t.len());
            }
        }
    }

    /// The one-pass parser against the standard library's (correctly rounded) `str::parse`,
    /// bit for bit: edge strings, then random doubles in every form engines print and random
    /// digit strings, with halfway cases written out in full.
    #[test]
    fn fast_decimal_matches_std_parse() {
        let check = |t: &str| {
            let want: Option<f64> = t.parse().ok();
            if let Some((v, e)) = fast_decimal(t.as_bytes(), 0) {
                assert_eq!(e, t.len(), "{t}");
                let w = want.unwrap_or_else(|| panic!("accepted `{t}`, which str::parse refuses"));
                assert_eq!(v.to_bits(), w.to_bits(), "{t}: {v:e} against {w:e}");
            }
            // The public entry point, whichever path it takes, agrees too.
            match (float_at(t.as_bytes(), 0, 0), want) {
                (Ok((v, _)), Some(w)) => assert_eq!(v.to_bits(), w.to_bits(), "{t}"),
                (Ok((v, _)), None) => panic!("float_at accepted `{t}` as {v}"),
                (Err(_), Some(w)) => assert!(
                    !w.is_finite() || t.contains(['i', 'n', 'I', 'N']),
                    "float_at refused `{t}`"
                ),
                (Err(_), None) => {}
            }
        };
        for t in [
            "0",
            "-0",
            "-0.0",
            "0.0",
            "+0",
            "1",
            "1.",
            ".5",
            "-.5",
            "1e5",
            "1E-5",
            "1e+22",
            "1e23",
            "9007199254740993",
            "9007199254740992",
            "9007199254740993e-3",
            "0.1",
            "0.30000000000000004",
            "2.2250738585072014e-308",
            "2.2250738585072011e-308",
            "4.9e-324",
            "5e-324",
            "1.7976931348623157e308",
            "1.7976931348623159e308",
            "123456789012345678901",
            "1234567890123456789",
            "12345678901234567890",
            "0.000000000000000000000000001",
            "1e-27",
            "1e-28",
            "9.999999999999999e-28",
            "99999999999999999999e-27",
            "1.0000000000000002",
            "0.00051610115635816788",
            // Round up to a power of two: the mantissa carries into the exponent.
            "0.99999999999999999",
            "0.99999999999999998",
            "1.9999999999999999e-5",
            "0.49999999999999999",
            "3.9999999999999999e-20",
            "7.9999999999999999e+20",
            "-0.0049970602376007735",
            "24465",
            "1.2e+06",
            "-4.72211",
            "1.0472e-05",
            "0.1000000000000000055511151231257827",
            // `%.17g` as LIGGGHTS writes it, and its neighbours in digit count and exponent.
            "0.00070378952959103229",
            "-0.00070378952959103229",
            "7.6977990660540788e-06",
            "-2.6254695756437733e-05",
            "-8.8854693918889106e-100",
            "1.0000000000000000e-05",
            "0e-05",
            "-0e+00",
            "1e-0005",
            "1e-005",
            "9999999999999999999",
            "99999999999999999999",
            "0.9999999999999999999",
            "0.99999999999999999999",
            "4.9406564584124654e-324",
            "2.2250738585072009e-308",
            "1.7976931348623157e+308",
            "1e22",
            "-1e23",
            "1e",
            "1e+",
            "-",
            "+",
            ".",
            "e5",
            "1.5x",
            "--1",
            "1e00001",
            "nan",
            "inf",
            "-inf",
            "1ee5",
            "0x10",
        ] {
            check(t);
        }
        let mut st = 0x1234_5678_9abc_def0u64;
        let mut rnd = move || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            st
        };
        for _ in 0..20_000 {
            let r = rnd();
            let x = f64::from_bits(r);
            let digits = (rnd() % 19 + 1) as usize;
            let mag = (rnd() % 60) as i32 - 35;
            let y = x.abs().max(1e-300).log10().fract().abs() * 10f64.powi(mag);
            for v in [
                x,
                y,
                -y,
                f64::from_bits(r >> 12),
                f64::MIN_POSITIVE * (r % 1000) as f64,
            ] {
                if !v.is_finite() {
                    continue;
                }
                check(&format!("{v:e}"));
                check(&format!("{v:.digits$e}"));
                check(&format!("{v}"));
                check(&format!("{v:.digits$}"));
                check(&format!("{v:.17e}"));
                check(&format!("{v:.16e}"));
            }
            let n = (rnd() % 22 + 1) as usize;
            let mant: String = (0..n)
                .map(|_| (b'0' + (rnd() % 10) as u8) as char)
                .collect();
            let dot = (rnd() as usize) % (n + 1);
            let sign = if r & 1 == 1 { "-" } else { "" };
            let ex = (rnd() % 70) as i32 - 40;
            check(&format!("{sign}{}.{}e{ex}", &mant[..dot], &mant[dot..]));
            check(&format!("{sign}{}.{}", &mant[..dot], &mant[dot..]));
            // Exact halfway points between neighbouring doubles: a 54-bit odd integer
            // times 2^j, written out as the integer N = odd·2^j, or as odd·5^k·10^-k.
            let odd = (rnd() >> 10) | 1 | (1 << 53);
            let j = (rnd() % 10) as u32;
            check(&format!("{}", (odd as u128) << j));
            let k = (rnd() % 4) as u32;
            check(&format!("{}e-{k}", odd as u128 * 5u128.pow(k)));
            check(&format!("{}e-{}", odd as u128 * 5u128.pow(k + 8), k + 8));
        }
    }

    /// The reciprocal path against the exact division wherever it decides, for random and
    /// edge mantissas at every k; and it decides nearly always.
    #[test]
    fn reciprocal_matches_exact_division() {
        let mut st = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            st
        };
        let mut undecided = 0;
        let mut total = 0;
        for k in 1..=MAX_EXACT as usize {
            let mut ws = vec![
                1,
                2,
                3,
                5,
                9,
                u64::MAX,
                u64::MAX - 1,
                1 << 63,
                (1 << 63) - 1,
            ];
            ws.extend(POW10_U64);
            ws.extend(POW5);
            ws.extend(POW5.iter().map(|p| p.wrapping_mul(1 << 10)));
            for _ in 0..200_000 {
                let r = rnd();
                // every bit length
                ws.push(r >> (rnd() % 64));
            }
            for w in ws.into_iter().filter(|&w| w != 0) {
                total += 1;
                let exact = scaled_exactly(w, -(k as i32)).expect("normal");
                if total % 64 == 0 {
                    let std: f64 = format!("{w}e-{k}").parse().unwrap();
                    assert_eq!(exact.to_bits(), std.to_bits(), "{w}e-{k}");
                }
                match by_reciprocal(w, k) {
                    Some(v) => assert_eq!(v.to_bits(), exact.to_bits(), "{w} / 10^{k}"),
                    None => undecided += 1,
                }
            }
        }
        assert!(undecided * 100 < total, "{undecided} of {total} undecided");
    }

    /// The digit count and values of every eight-byte word over bytes that are digits,
    /// near digits or blanks, against a byte loop.
    #[test]
    fn digit_run_matches_byte_loop() {
        let alphabet = [
            b'0', b'5', b'9', b'/', b':', b' ', b'.', b'e', 0x00, 0x7F, 0x80, 0xB9, 0xC9, 0xFA,
            0xFF, b'-',
        ];
        let mut st = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..1_000_000 {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            let bytes: [u8; 8] = std::array::from_fn(|i| alphabet[(st >> (4 * i)) as usize & 15]);
            let (n, values) = digit_run(u64::from_le_bytes(bytes));
            let want = bytes.iter().take_while(|b| b.is_ascii_digit()).count();
            assert_eq!(n, want, "{bytes:?}");
            for (i, b) in bytes.iter().enumerate().take(n) {
                assert_eq!((values >> (8 * i)) as u8, b - b'0', "{bytes:?}");
            }
        }
    }

    /// The eight-byte integer path against the digit loop: every length of digits around
    /// seven, followed by every kind of byte, with and without bytes after them.
    #[test]
    fn uint_fast_path_matches_digit_loop() {
        for len in 0..=12 {
            for after in [
                &b""[..],
                b" ",
                b"\t",
                b"\r",
                b" 12345678",
                b"x",
                b".5 ",
                b"e+06 ",
                b"\x0c ",
                b"\n",
                b"12345678901234567890",
            ] {
                for lead in ["", "0", "00000000"] {
                    let digits: String = lead
                        .chars()
                        .chain("98765432109876".chars())
                        .take(len)
                        .collect();
                    let t = [digits.as_bytes(), after].concat();
                    assert_eq!(uint_at(&t, 0, 3), uint_at_slowly(&t, 0, 3), "{t:?}");
                    let shifted = [b"7 ".as_slice(), &t].concat();
                    assert_eq!(
                        uint_at(&shifted, 2, 3),
                        uint_at_slowly(&shifted, 2, 3),
                        "{t:?}"
                    );
                }
            }
        }
        assert_eq!(uint_at(b"1234567 x", 0, 0), Ok((1_234_567, 7)));
        assert_eq!(uint_at(b"0000001\t", 0, 0), Ok((1, 7)));
    }

    #[test]
    fn token_end_finds_the_first_blank() {
        // Every position of every blank (and of the row's '\n'), in tokens shorter and
        // longer than eight bytes, against the byte loop; bytes that only look near a blank
        // (0x1F, 0x21, 0x08, 0x0B, 0x0C, 0x0E, 0xA0, 0x89, 0x8A) are not blanks.
        for len in 0..20 {
            for filler in [b'7', 0x1F, 0x21, 0x08, 0x0B, 0x0C, 0x0E, 0xA0, 0x89, 0x8A] {
                for blank in [b' ', b'\t', b'\r', b'\n'] {
                    for at in 0..=len {
                        let mut line = vec![filler; len];
                        if at < len {
                            line[at] = blank;
                            // a second blank later must not matter
                            if at + 2 < len {
                                line[at + 2] = b' ';
                            }
                        }
                        for p in 0..=len {
                            let mut q = p;
                            while q < line.len() && !is_space(line[q]) && line[q] != b'\n' {
                                q += 1;
                            }
                            assert_eq!(token_end(&line, p), q, "{line:?} from {p}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn eight_digits_at_once() {
        let v = u64::from_le_bytes(*b"12345678");
        assert_eq!(digit_run(v).0, 8);
        assert_eq!(parse_eight(v), 12_345_678);
        assert_eq!(parse_eight(u64::from_le_bytes(*b"00299849")), 299_849);
        assert_eq!(digit_run(u64::from_le_bytes(*b"1234e678")).0, 4);
        assert_eq!(digit_run(u64::from_le_bytes(*b"1234 678")).0, 4);
        assert_eq!(digit_run(u64::from_le_bytes(*b" 1234567")).0, 0);
        assert_eq!(digit_run(u64::from_le_bytes(*b"9/:01234")).0, 1);
        // A byte >= 0xFA carries into the next byte: only bytes after a non-digit.
        assert_eq!(
            digit_run(u64::from_le_bytes([
                b'7', 0xFF, b'0', 0xFA, b'1', b'2', b'3', b'4'
            ]))
            .0,
            1
        );
        for b in 0..=255u8 {
            let v = u64::from_le_bytes([b, b'5', b'5', b'5', b'5', b'5', b'5', b'5']);
            assert_eq!(
                digit_run(v).0,
                if b.is_ascii_digit() { 8 } else { 0 },
                "byte {b}"
            );
        }
        // Digits at every length through `digits`, each against the plain value.
        for len in 1..=19 {
            let t = "9876543210123456789"[..len].to_string() + " ";
            let mut m = 0;
            assert_eq!(digits::<true>(t.as_bytes(), 0, &mut m), Some(len));
            assert_eq!(m, t.trim().parse::<u64>().unwrap());
        }
        let mut m = 0;
        assert_eq!(
            digits::<true>(b"12345678901234567890 ", 0, &mut m),
            None,
            "20 digits"
        );
        let mut m = 0;
        assert_eq!(
            digits::<true>(b"00000000000000000000001 ", 0, &mut m),
            Some(23),
            "leading zeros"
        );
        assert_eq!(m, 1);
        assert_eq!(float_at(b"0.00299849 ", 0, 0), Ok((0.00299849, 10)));
        assert_eq!(
            float_at(b"-12.345678901e-3", 0, 0),
            Ok((-12.345678901e-3, 16))
        );
    }
}
