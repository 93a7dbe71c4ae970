//! An optional column that keeps its buffer while absent.

/// One field of a column store that a file may or may not carry.
///
/// Absent is not zero: [`Column::get`] returns `None` for a column the file lacked. The
/// buffer survives [`Column::clear`] and [`Column::set_absent`], so refilling a snapshot
/// does not reallocate, whichever columns the next file carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Column<T> {
    data: Vec<T>,
    present: bool,
}

impl<T> Default for Column<T> {
    fn default() -> Self {
        Column {
            data: Vec::new(),
            present: false,
        }
    }
}

impl<T> Column<T> {
    /// An absent column.
    pub fn absent() -> Self {
        Self::default()
    }

    /// A present column holding `data`.
    pub fn from_vec(data: Vec<T>) -> Self {
        Column {
            data,
            present: true,
        }
    }

    /// The values, or `None` where the data lacked this field.
    pub fn get(&self) -> Option<&[T]> {
        self.present.then_some(self.data.as_slice())
    }

    /// Mutable values, or `None` where absent.
    pub fn get_mut(&mut self) -> Option<&mut [T]> {
        if self.present {
            Some(self.data.as_mut_slice())
        } else {
            None
        }
    }

    /// Whether the field is present.
    pub fn is_present(&self) -> bool {
        self.present
    }

    /// Marks the column present and empties it, keeping its capacity, and returns the
    /// buffer to be filled.
    pub fn start(&mut self) -> &mut Vec<T> {
        self.data.clear();
        self.present = true;
        &mut self.data
    }

    /// Marks the column absent, keeping its capacity.
    pub fn set_absent(&mut self) {
        self.data.clear();
        self.present = false;
    }

    /// Empties the column without changing whether it is present.
    pub fn clear(&mut self) {
        self.data.clear();
    }

    /// Appends a value; only meaningful while present.
    pub fn push(&mut self, value: T) {
        debug_assert!(self.present, "push onto an absent column");
        self.data.push(value);
    }

    /// Number of stored values (0 when absent).
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether no values are stored.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Capacity of the retained buffer.
    pub fn capacity(&self) -> usize {
        self.data.capacity()
    }

    /// The raw buffer, present or not (for writers that reuse it).
    pub fn buffer_mut(&mut self) -> &mut Vec<T> {
        &mut self.data
    }

    /// Sets presence without touching the data (the caller fills the buffer itself).
    pub fn set_present(&mut self, present: bool) {
        self.present = present;
    }
}

impl<T: Clone> Column<T> {
    /// Appends `other`'s values (the next piece of one snapshot); false, appending nothing,
    /// where one of the two carries the field and the other does not.
    pub fn append(&mut self, other: &Column<T>) -> bool {
        if self.present != other.present {
            return false;
        }
        self.data.extend_from_slice(&other.data);
        true
    }

    /// Keeps the values whose `keep` is true, in order (nothing to do where absent).
    pub fn retain_rows(&mut self, keep: &[bool]) {
        if self.present {
            retain_rows(&mut self.data, keep);
        }
    }

    /// Reorders by `perm` (new position `i` takes old element `perm[i]`).
    pub fn permute(&mut self, perm: &[usize], scratch: &mut Vec<T>) {
        if !self.present {
            return;
        }
        scratch.clear();
        scratch.extend(perm.iter().map(|&i| self.data[i].clone()));
        std::mem::swap(&mut self.data, scratch);
    }
}

/// Keeps the elements of `v` whose `keep` is true, in order.
pub(crate) fn retain_rows<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = keep.iter();
    v.retain(|_| *k.next().unwrap_or(&true));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absent_is_not_zero_and_keeps_capacity() {
        let mut c: Column<f64> = Column::absent();
        assert!(c.get().is_none());
        c.start().extend([1.0, 2.0, 3.0]);
        assert_eq!(c.get(), Some(&[1.0, 2.0, 3.0][..]));
        let cap = c.capacity();
        c.set_absent();
        assert!(c.get().is_none());
        assert_eq!(c.capacity(), cap);
        c.start().push(4.0);
        assert_eq!(c.get(), Some(&[4.0][..]));
        assert_eq!(c.capacity(), cap);
    }
}
