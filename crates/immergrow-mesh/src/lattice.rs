//! Index arithmetic on `D`-dimensional lattices (lexicographic, axis 0 fastest).

/// Linear index of `multi` in a lattice with `extents` points per axis, axis 0 fastest.
pub(crate) fn linear_index<const D: usize>(multi: [usize; D], extents: [usize; D]) -> usize {
    multi
        .iter()
        .zip(extents.iter())
        .rev()
        .fold(0, |acc, (&m, &e)| acc * e + m)
}

/// Inverse of [`linear_index`]: multi-index of `index`, axis 0 fastest.
pub(crate) fn multi_index<const D: usize>(mut index: usize, extents: [usize; D]) -> [usize; D] {
    let mut multi = [0; D];
    for (m, &e) in multi.iter_mut().zip(extents.iter()) {
        *m = index % e;
        index /= e;
    }
    multi
}

/// Product of the extents, or `None` on overflow.
pub(crate) fn checked_product<const D: usize>(extents: [usize; D]) -> Option<usize> {
    extents.iter().try_fold(1usize, |acc, &e| acc.checked_mul(e))
}

/// Iterator over all multi-indices of a lattice, in increasing linear order.
#[derive(Debug, Clone)]
pub(crate) struct LatticeIter<const D: usize> {
    extents: [usize; D],
    next: Option<[usize; D]>,
}

impl<const D: usize> LatticeIter<D> {
    /// All multi-indices `m` with `m[a] < extents[a]`; empty if any extent is zero.
    pub(crate) fn new(extents: [usize; D]) -> Self {
        let empty = extents.contains(&0);
        Self {
            extents,
            next: if empty { None } else { Some([0; D]) },
        }
    }
}

impl<const D: usize> Iterator for LatticeIter<D> {
    type Item = [usize; D];

    fn next(&mut self) -> Option<[usize; D]> {
        let current = self.next?;
        let mut following = current;
        let mut carried_out = true;
        for (m, &e) in following.iter_mut().zip(self.extents.iter()) {
            *m += 1;
            if *m < e {
                carried_out = false;
                break;
            }
            *m = 0;
        }
        self.next = if carried_out { None } else { Some(following) };
        Some(current)
    }
}
