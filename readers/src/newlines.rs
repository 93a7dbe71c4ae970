//! Finding the first n line ends of a text, at the speed of a pass over its bytes.
//!
//! The readers hand the parsers chunks of whole lines, so something has to find the n-th
//! `\n` of every chunk before it is parsed. One `memchr` per line did that at about half the
//! speed of one pass over the bytes: on the bench's 62 MB contact file, 11.5 ms against
//! 5.3 ms for a count over a freshly mapped file, on the thread that cuts the chunks
//! (docs/performance.md). Here the line ends are counted block by block (memchr's count, a
//! pass of SIMD compares), and only the block that holds the n-th end is searched line by
//! line.

/// Bytes counted at once: about 27 lines of LIGGGHTS' contact rows, so the search by line
/// in the last block is short, and long enough for the count to run at full speed.
const BLOCK: usize = 16 * 1024;

/// How many of the first line ends of `s` there are, at most `n`, and the position just
/// after the last of them (0 where there is none).
pub fn first_line_ends(s: &[u8], n: u64) -> (u64, usize) {
    let mut got = 0u64;
    let mut after = 0;
    let mut pos = 0;
    if n == 0 {
        return (0, 0);
    }
    for block in s.chunks(BLOCK) {
        let c = count(block) as u64;
        if got + c < n {
            got += c;
            if c > 0 {
                // The block has a line end, so memrchr finds one.
                after = pos + memchr::memrchr(b'\n', block).map_or(0, |k| k + 1);
            }
        } else {
            for k in memchr::memchr_iter(b'\n', block) {
                got += 1;
                after = pos + k + 1;
                if got == n {
                    break;
                }
            }
            return (got, after);
        }
        pos += block.len();
    }
    (got, after)
}

/// The number of `\n` in `s`: memchr's count, one pass of SIMD compares (AVX2 where the
/// CPU has it).
fn count(s: &[u8]) -> usize {
    memchr::memchr_iter(b'\n', s).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The first `n` line ends one at a time, as the readers found them before.
    fn by_memchr(s: &[u8], n: u64) -> (u64, usize) {
        let mut got = 0;
        let mut after = 0;
        if n == 0 {
            return (0, 0);
        }
        for k in memchr::memchr_iter(b'\n', s) {
            got += 1;
            after = k + 1;
            if got == n {
                break;
            }
        }
        (got, after)
    }

    proptest! {
        #[test]
        fn the_same_line_ends_as_one_memchr_per_line(
            lines in proptest::collection::vec((0usize..700, any::<bool>()), 0..200),
            n in 0u64..260,
            junk in any::<u8>(),
        ) {
            // Lines of any length (some longer than a block), with any other byte in them.
            let mut s = Vec::new();
            for (len, long) in lines {
                let len = if long { len * 40 } else { len };
                s.extend(std::iter::repeat(if junk == b'\n' { b'x' } else { junk }).take(len));
                s.push(b'\n');
            }
            s.extend_from_slice(b"no end");
            prop_assert_eq!(first_line_ends(&s, n), by_memchr(&s, n));
            for cut in [0, 1, 31, 32, 33, BLOCK - 1, BLOCK, BLOCK + 1] {
                let t = &s[..cut.min(s.len())];
                prop_assert_eq!(first_line_ends(t, n), by_memchr(t, n));
            }
        }
    }

    #[test]
    fn counts_every_line_end_of_blocks_of_nothing_else() {
        let s = vec![b'\n'; BLOCK];
        assert_eq!(count(&s), BLOCK);
        assert_eq!(first_line_ends(&s, u64::MAX), (BLOCK as u64, BLOCK));
        assert_eq!(first_line_ends(&s, 300), (300, 300));
        let two = vec![b'\n'; 3 * BLOCK + 5];
        assert_eq!(
            first_line_ends(&two, u64::MAX),
            (two.len() as u64, two.len())
        );
    }
}
