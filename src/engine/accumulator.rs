//! Time accumulation of per-snapshot sums in blocks, for means and their standard errors.
//!
//! Snapshots of a DEM run are correlated, so the standard error of a time mean must come
//! from averages over blocks of consecutive snapshots (Flyvbjerg & Petersen 1989). The
//! number of snapshots is not known in advance, so the accumulator keeps at most
//! `max_blocks` complete blocks: when they are all full, neighbours are merged pairwise
//! and the block length doubles. That is deterministic and keeps memory fixed.
//!
//! Within the block being filled, sums are compensated (Neumaier); complete blocks are
//! combined pairwise. The error of a mean over 10⁵ snapshots is then a few ulps, not 10⁵.

/// Block sums of `width` numbers per snapshot.
#[derive(Debug, Clone)]
pub struct Accumulator {
    width: usize,
    max_blocks: usize,
    block_len: u64,
    blocks: Vec<Vec<f64>>,
    current: Vec<f64>,
    compensation: Vec<f64>,
    current_len: u64,
    /// Block vectors freed by merges, reused for the next complete block.
    spare: Vec<Vec<f64>>,
}

impl Accumulator {
    /// An empty accumulator of `width` numbers and at most `max_blocks` (even, ≥ 2) blocks.
    pub fn new(width: usize, max_blocks: usize) -> Self {
        let max_blocks = max_blocks.max(2) & !1;
        Accumulator {
            width,
            max_blocks,
            block_len: 1,
            blocks: Vec::with_capacity(max_blocks),
            current: vec![0.0; width],
            compensation: vec![0.0; width],
            current_len: 0,
            spare: Vec::new(),
        }
    }

    /// Numbers per snapshot.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Snapshots added so far.
    pub fn count(&self) -> u64 {
        self.blocks.len() as u64 * self.block_len + self.current_len
    }

    /// Adds one snapshot's numbers.
    pub fn add(&mut self, values: &[f64]) {
        assert_eq!(values.len(), self.width, "accumulator width");
        for ((s, c), &x) in self
            .current
            .iter_mut()
            .zip(self.compensation.iter_mut())
            .zip(values)
        {
            *s = neumaier(*s, c, x);
        }
        self.current_len += 1;
        if self.current_len == self.block_len {
            // Every entry of `done` is written below, so a spare needs no clearing.
            let mut done = self.spare.pop().unwrap_or_else(|| vec![0.0; self.width]);
            for ((d, s), c) in done
                .iter_mut()
                .zip(&mut self.current)
                .zip(&mut self.compensation)
            {
                *d = *s + *c;
                *s = 0.0;
                *c = 0.0;
            }
            self.current_len = 0;
            self.push_block(done);
        }
    }

    /// [`Accumulator::add`] of the numbers in `values`, taking their storage where the
    /// snapshot completes a block on its own (the first `max_blocks` snapshots, and every
    /// one of a run that short): the block is then formed in place, with the operations
    /// `add` performs on a zero sum and compensation, so that it holds the same bits
    /// without touching (on a fresh accumulator: faulting in) the running sums nor
    /// copying into a new block. `values` comes back empty or as a spare block vector,
    /// to be refilled by the caller.
    pub fn add_vec(&mut self, values: &mut Vec<f64>) {
        assert_eq!(values.len(), self.width, "accumulator width");
        if !(self.block_len == 1 && self.current_len == 0) {
            self.add(values);
            return;
        }
        // `current` and `compensation` are zero here (as `add` leaves them after a block).
        // The zero is opaque to the compiler: knowing it, it could fold the sums into
        // forms that keep other NaN signs than `add`'s (fields.vtr writes NaN bits).
        let zero = std::hint::black_box(0.0f64);
        for x in values.iter_mut() {
            let mut c = zero;
            let t = neumaier(zero, &mut c, *x);
            *x = t + c;
        }
        let spare = self.spare.pop().unwrap_or_default();
        let block = std::mem::replace(values, spare);
        self.push_block(block);
    }

    /// Keeps a complete block, merging pairs of blocks when there are `max_blocks`.
    fn push_block(&mut self, block: Vec<f64>) {
        self.blocks.push(block);
        if self.blocks.len() == self.max_blocks {
            self.merge_pairs();
        }
    }

    fn merge_pairs(&mut self) {
        let old = std::mem::take(&mut self.blocks);
        let mut it = old.into_iter();
        while let (Some(mut a), Some(b)) = (it.next(), it.next()) {
            for (x, y) in a.iter_mut().zip(&b) {
                *x += y;
            }
            self.blocks.push(a);
            self.spare.push(b);
        }
        self.block_len *= 2;
    }

    /// The mean over every snapshot added (NaN everywhere when none was).
    pub fn mean(&self) -> Vec<f64> {
        let n = self.count();
        let mut total = pairwise_sum(&self.blocks, self.width);
        if self.current_len == 0 {
            // No partial block: the running sums are all +0, and were perhaps never
            // touched (see `add_vec`); reading them would fault in their pages. Adding
            // +0 + +0 is what reading them adds.
            let zero = std::hint::black_box(0.0f64);
            total.iter_mut().for_each(|t| *t += zero + zero);
        } else {
            for ((t, s), c) in total.iter_mut().zip(&self.current).zip(&self.compensation) {
                *t += s + c;
            }
        }
        let inv = 1.0 / n as f64;
        total.iter_mut().for_each(|t| {
            *t = if n == 0 { f64::NAN } else { *t * inv };
        });
        total
    }

    /// The means of the complete blocks, each over `block_len` snapshots (the partial
    /// block being filled is left out, so every block weighs the same).
    pub fn block_means(&self) -> Vec<Vec<f64>> {
        let inv = 1.0 / self.block_len as f64;
        self.blocks
            .iter()
            .map(|b| b.iter().map(|x| x * inv).collect())
            .collect()
    }

    /// Complete blocks.
    pub fn blocks(&self) -> usize {
        self.blocks.len()
    }

    /// Snapshots per complete block.
    pub fn block_len(&self) -> u64 {
        self.block_len
    }
}

/// `s + x`, the low-order part it loses added to `c` (Neumaier: the part lost by whichever
/// addend is smaller).
#[inline(always)]
fn neumaier(s: f64, c: &mut f64, x: f64) -> f64 {
    let t = s + x;
    if s.abs() >= x.abs() {
        *c += (s - t) + x;
    } else {
        *c += (x - t) + s;
    }
    t
}

/// Sum of equal-length vectors by pairwise (tree) summation in a fixed order.
fn pairwise_sum(blocks: &[Vec<f64>], width: usize) -> Vec<f64> {
    match blocks.len() {
        0 => vec![0.0; width],
        1 => blocks[0].clone(),
        n => {
            let (a, b) = blocks.split_at(n / 2);
            let mut s = pairwise_sum(a, width);
            for (x, y) in s.iter_mut().zip(pairwise_sum(b, width)) {
                *x += y;
            }
            s
        }
    }
}

/// Standard error of the mean of `values` (NaN where fewer than two are finite-counted):
/// sqrt(Σ (x − x̄)² / (n (n − 1))). A NaN value makes the result NaN.
pub fn standard_error(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return f64::NAN;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let ss: f64 = values.iter().map(|x| (x - mean) * (x - mean)).sum();
    (ss / (n as f64 * (n as f64 - 1.0))).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_merge_pairwise_and_keep_the_mean() {
        let mut acc = Accumulator::new(1, 4);
        for i in 0..11 {
            acc.add(&[i as f64]);
        }
        // 11 snapshots: blocks of 1 fill 4 slots after 4, merge to 2 blocks of 2; then
        // 4 blocks of 2 after 8, merge to 2 blocks of 4; 3 more are in the current block.
        assert_eq!(acc.block_len(), 4);
        assert_eq!(acc.count(), 11);
        assert_eq!(acc.block_means(), vec![vec![1.5], vec![5.5]]);
        assert_eq!(acc.mean(), vec![5.0]);
    }

    #[test]
    fn long_sums_stay_accurate() {
        // 0.1 is not representable; a naive running sum of 1e5 of them drifts by ~1e-12
        // relative, the compensated one stays at rounding level.
        let mut acc = Accumulator::new(2, 32);
        for i in 0..100_000u32 {
            acc.add(&[0.1, 1e8 + (i % 7) as f64 * 0.1]);
        }
        let m = acc.mean();
        assert!((m[0] - 0.1).abs() <= 2.0 * f64::EPSILON * 0.1, "{}", m[0]);
        // mean of (i % 7) * 0.1 over 100000 = 0.1 * (sum over i) / 1e5
        let exact: f64 = (0..100_000u32).map(|i| (i % 7) as f64).sum::<f64>() * 0.1 / 1e5;
        assert!(
            (m[1] - (1e8 + exact)).abs() <= 4.0 * f64::EPSILON * 1e8,
            "{}",
            m[1]
        );
    }

    /// `add_vec` must leave the bits `add` leaves, signed zeros, infinities and NaNs
    /// included, whether it forms a block in place or falls back to `add`.
    #[test]
    fn add_vec_gives_the_bits_of_add() {
        let specials = [
            0.0,
            -0.0,
            1e308,
            -1e-310,
            0.1,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        let width = specials.len() + 3;
        let mut by_add = Accumulator::new(width, 4);
        let mut by_vec = Accumulator::new(width, 4);
        let mut values = Vec::new();
        for k in 0..13u32 {
            let row: Vec<f64> = (0..width)
                .map(|i| {
                    specials
                        .get((i + k as usize) % width)
                        .copied()
                        .unwrap_or(k as f64 * 0.3)
                })
                .collect();
            by_add.add(&row);
            values.clear();
            values.extend_from_slice(&row);
            by_vec.add_vec(&mut values);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(by_add.count(), by_vec.count());
            assert_eq!(bits(&by_add.mean()), bits(&by_vec.mean()), "mean after {k}");
            let (a, b) = (by_add.block_means(), by_vec.block_means());
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(bits(x), bits(y), "blocks after {k}");
            }
        }
        assert_eq!(by_vec.block_len(), 4);
    }

    /// With no partial block, `mean` adds +0 instead of reading the running sums: a
    /// mean of −0 still comes out +0 (−0 + +0), as when they were read.
    #[test]
    fn mean_of_complete_blocks_by_hand() {
        let mut acc = Accumulator::new(3, 4);
        acc.add(&[-0.0, 0.1, 3.0]);
        acc.add(&[-0.0, 0.2, 5.0]);
        let m = acc.mean();
        assert_eq!(m[0].to_bits(), 0.0f64.to_bits());
        assert_eq!(m[1], (0.1 + 0.2) * 0.5);
        assert_eq!(m[2], 4.0);
    }

    #[test]
    fn standard_error_of_known_values() {
        // values 1..=4: mean 2.5, Σ(x-x̄)² = 5, sem = sqrt(5 / 12)
        assert!((standard_error(&[1.0, 2.0, 3.0, 4.0]) - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
        assert!(standard_error(&[1.0]).is_nan());
    }
}
