//! Lookup from particle id to row, reused across snapshots.

use std::collections::HashMap;

/// Maps particle ids to their row in [`crate::Particles`].
///
/// Dense ids (the common case: 1..=N with few gaps) use a direct table; sparse ids fall
/// back to a hash map. Both keep their memory between snapshots.
#[derive(Debug, Clone, Default)]
pub struct IdIndex {
    dense: Vec<u32>,
    sparse: HashMap<u64, u32>,
    use_dense: bool,
}

const NONE: u32 = u32::MAX;

impl IdIndex {
    /// Rebuilds the index for `ids`. Returns the first duplicated id, if any.
    pub fn rebuild(&mut self, ids: &[u64]) -> Result<(), u64> {
        let max = ids.iter().copied().max().unwrap_or(0);
        // A direct table is worth it while it stays within a few times the particle count.
        self.use_dense = max < 4 * ids.len() as u64 + 1024;
        self.dense.clear();
        self.sparse.clear();
        if self.use_dense {
            self.dense.resize(max as usize + 1, NONE);
            for (row, &id) in ids.iter().enumerate() {
                let slot = &mut self.dense[id as usize];
                if *slot != NONE {
                    return Err(id);
                }
                *slot = row as u32;
            }
        } else {
            for (row, &id) in ids.iter().enumerate() {
                if self.sparse.insert(id, row as u32).is_some() {
                    return Err(id);
                }
            }
        }
        Ok(())
    }

    /// The row of `id`, if present.
    #[inline]
    pub fn get(&self, id: u64) -> Option<usize> {
        if self.use_dense {
            match self.dense.get(id as usize) {
                Some(&r) if r != NONE => Some(r as usize),
                _ => None,
            }
        } else {
            self.sparse.get(&id).map(|&r| r as usize)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_and_sparse_and_duplicates() {
        let mut ix = IdIndex::default();
        ix.rebuild(&[5, 3, 9]).unwrap();
        assert_eq!(ix.get(3), Some(1));
        assert_eq!(ix.get(4), None);
        assert_eq!(ix.get(100), None);
        ix.rebuild(&[1, 1_000_000_000_000]).unwrap();
        assert_eq!(ix.get(1_000_000_000_000), Some(1));
        assert_eq!(ix.get(5), None);
        assert_eq!(ix.rebuild(&[2, 7, 2]), Err(2));
        assert_eq!(ix.rebuild(&[10, 1 << 40, 10]), Err(10));
    }
}
