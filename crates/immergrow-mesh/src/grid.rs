//! Uniform axis-aligned background grid of box cells.

use crate::lattice::{checked_product, linear_index, multi_index};
use crate::{InteriorFace, MeshError};

/// Relative tolerance (fraction of the box extent per axis) within which [`Grid::locate`]
/// clamps points lying slightly outside the box onto it.
pub const LOCATE_TOLERANCE: f64 = 1e-12;

/// Smallest admissible ratio `cell size / max(|min|, |max|)` per axis, so that all cell
/// faces are distinct, strictly increasing floating-point numbers. (Cell sizes must also be
/// normal floating-point numbers, i.e. at least `f64::MIN_POSITIVE`.)
pub const MIN_CELL_SIZE_RATIO: f64 = 16.0 * f64::EPSILON;

/// A uniform grid of `cells[a]` equal cells per axis on the box `[min, max]` (physical units).
///
/// Cells are numbered lexicographically with axis 0 fastest. Each cell is the image of the
/// reference cell `[0,1]^D` under the affine map of [`Grid::to_physical`].
///
/// Cell faces along axis `a` sit at `min[a] + k * h[a]` for `k < cells[a]` and exactly at
/// `max[a]` for `k = cells[a]`; [`Grid::cell_box`], [`Grid::to_physical`] and
/// [`Grid::locate`] all use these same face coordinates, so they agree bit for bit at faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<const D: usize> {
    min: [f64; D],
    max: [f64; D],
    cells: [usize; D],
    h: [f64; D],
    n_cells: usize,
}

impl<const D: usize> Grid<D> {
    /// Builds the grid on `[min, max]` with `cells[a]` cells along axis `a`.
    ///
    /// Errors if `D == 0`, if some bound is not finite or `min[a] >= max[a]`, if some
    /// `cells[a] == 0`, if the cells are too small to resolve in floating point
    /// (see [`MIN_CELL_SIZE_RATIO`]), or if the total cell count overflows `usize`.
    pub fn new(min: [f64; D], max: [f64; D], cells: [usize; D]) -> Result<Self, MeshError> {
        if D == 0 {
            return Err(MeshError::ZeroDimension);
        }
        let mut h = [0.0; D];
        for (axis, h_axis) in h.iter_mut().enumerate() {
            *h_axis = checked_cell_size(axis, min[axis], max[axis], cells[axis])?;
        }
        let n_cells = checked_product(cells).ok_or_else(|| MeshError::TooManyCells { cells: cells.to_vec() })?;
        Ok(Self {
            min,
            max,
            cells,
            h,
            n_cells,
        })
    }

    /// Lower corner of the box (physical units).
    pub fn min(&self) -> [f64; D] {
        self.min
    }

    /// Upper corner of the box (physical units).
    pub fn max(&self) -> [f64; D] {
        self.max
    }

    /// Number of cells along each axis.
    pub fn cells_per_axis(&self) -> [usize; D] {
        self.cells
    }

    /// Cell edge length `h[a] = (max[a] - min[a]) / cells[a]` per axis (physical units).
    pub fn cell_size(&self) -> [f64; D] {
        self.h
    }

    /// Measure (length, area, volume) of one cell: the product of [`Grid::cell_size`].
    pub fn cell_measure(&self) -> f64 {
        self.h.iter().product()
    }

    /// Total number of cells.
    pub fn n_cells(&self) -> usize {
        self.n_cells
    }

    /// Linear index of the cell with multi-index `multi` (lexicographic, axis 0 fastest).
    ///
    /// Precondition: `multi[a] < cells_per_axis()[a]` (checked in debug builds).
    pub fn cell_index(&self, multi: [usize; D]) -> usize {
        debug_assert!(
            multi.iter().zip(self.cells.iter()).all(|(m, n)| m < n),
            "cell multi-index {multi:?} out of range {:?}",
            self.cells
        );
        linear_index(multi, self.cells)
    }

    /// Multi-index of cell `cell`; inverse of [`Grid::cell_index`].
    ///
    /// Precondition: `cell < n_cells()` (checked in debug builds).
    pub fn cell_multi_index(&self, cell: usize) -> [usize; D] {
        debug_assert!(cell < self.n_cells, "cell {cell} out of range");
        multi_index(cell, self.cells)
    }

    /// Physical bounds `(lo, hi)` of cell `cell`.
    ///
    /// Precondition: `cell < n_cells()` (checked in debug builds).
    pub fn cell_box(&self, cell: usize) -> ([f64; D], [f64; D]) {
        let multi = self.cell_multi_index(cell);
        let mut lo = [0.0; D];
        let mut hi = [0.0; D];
        for (axis, (l, h)) in lo.iter_mut().zip(hi.iter_mut()).enumerate() {
            *l = self.face_coord(axis, multi[axis]);
            *h = self.face_coord(axis, multi[axis] + 1);
        }
        (lo, hi)
    }

    /// Physical point of reference coordinates `xi` in cell `cell`:
    /// `x[a] = (1 - xi[a]) lo[a] + xi[a] hi[a]`, exact at `xi[a] = 0` and `xi[a] = 1`.
    ///
    /// `xi` is normally in `[0,1]^D`; other values extrapolate the affine map.
    /// Precondition: `cell < n_cells()` (checked in debug builds).
    pub fn to_physical(&self, cell: usize, xi: [f64; D]) -> [f64; D] {
        let (lo, hi) = self.cell_box(cell);
        let mut x = [0.0; D];
        for (axis, x_axis) in x.iter_mut().enumerate() {
            *x_axis = lerp(lo[axis], hi[axis], xi[axis]);
        }
        x
    }

    /// Cell containing `x` and the local coordinates `xi` in `[0,1]^D` of `x` in that cell.
    ///
    /// Per axis, the cell is the one with `lo <= x < hi` (face coordinates as in
    /// [`Grid::cell_box`]): a point exactly on an interior face belongs to the cell on the
    /// **upper** side (`xi = 0` there), except on the box's max face, which belongs to the
    /// last cell (`xi = 1`). Points within [`LOCATE_TOLERANCE`] times the axis extent outside
    /// the box are clamped onto it; points farther away, or non-finite, give `None`.
    /// Does not allocate.
    pub fn locate(&self, x: [f64; D]) -> Option<(usize, [f64; D])> {
        let mut multi = [0; D];
        let mut xi = [0.0; D];
        for (axis, (m, t)) in multi.iter_mut().zip(xi.iter_mut()).enumerate() {
            (*m, *t) = self.locate_on_axis(axis, x[axis])?;
        }
        Some((linear_index(multi, self.cells), xi))
    }

    /// Every cell whose closed box contains `x`, with the local coordinates of `x` in it:
    /// the cell of [`Grid::locate`] first, then, for each axis on which `x` lies on an
    /// interior face (`xi = 0`), also the lower neighbour (`xi = 1`) — up to 2^D cells.
    /// Empty when `locate` gives `None`.
    pub fn cells_containing(&self, x: [f64; D]) -> Vec<(usize, [f64; D])> {
        let Some((cell, xi)) = self.locate(x) else {
            return Vec::new();
        };
        let mut out = vec![(self.cell_multi_index(cell), xi)];
        for axis in 0..D {
            let mut more = Vec::new();
            for (multi, xi) in &out {
                if xi[axis] == 0.0 && multi[axis] > 0 {
                    let (mut m, mut x) = (*multi, *xi);
                    m[axis] -= 1;
                    x[axis] = 1.0;
                    more.push((m, x));
                }
            }
            out.extend(more);
        }
        out.into_iter()
            .map(|(m, xi)| (linear_index(m, self.cells), xi))
            .collect()
    }

    /// Neighbour of `cell` across its face normal to `axis`; `side` 0 = lower, 1 = upper.
    ///
    /// `None` at the box boundary, and for `axis >= D`, `side > 1` or `cell >= n_cells()`.
    pub fn neighbour(&self, cell: usize, axis: usize, side: usize) -> Option<usize> {
        if axis >= D || side > 1 || cell >= self.n_cells {
            return None;
        }
        let mut multi = self.cell_multi_index(cell);
        match side {
            0 => multi[axis] = multi[axis].checked_sub(1)?,
            _ if multi[axis] + 1 < self.cells[axis] => multi[axis] += 1,
            _ => return None,
        }
        Some(linear_index(multi, self.cells))
    }

    /// All faces shared by two cells, each exactly once, ordered by axis and then by lower cell.
    ///
    /// Their number is `sum_a (cells[a] - 1) * prod_{b != a} cells[b]`.
    pub fn interior_faces(&self) -> Vec<InteriorFace> {
        let mut faces = Vec::with_capacity(self.n_interior_faces());
        for axis in 0..D {
            let stride = self.stride(axis);
            let last = self.cells[axis] - 1;
            faces.extend(
                (0..self.n_cells)
                    .filter(|&cell| (cell / stride) % self.cells[axis] < last)
                    .map(|lower| InteriorFace {
                        axis,
                        lower,
                        upper: lower + stride,
                    }),
            );
        }
        faces
    }

    /// Number of interior faces, as returned by [`Grid::interior_faces`].
    pub fn n_interior_faces(&self) -> usize {
        (0..D)
            .map(|axis| self.n_cells / self.cells[axis] * (self.cells[axis] - 1))
            .sum()
    }

    /// Coordinate along `axis` of the `k`-th cell face (`k = 0..=cells[axis]`).
    fn face_coord(&self, axis: usize, k: usize) -> f64 {
        if k >= self.cells[axis] {
            self.max[axis]
        } else {
            self.min[axis] + k as f64 * self.h[axis]
        }
    }

    /// Difference of linear cell indices between neighbours along `axis`.
    fn stride(&self, axis: usize) -> usize {
        self.cells[..axis].iter().product()
    }

    /// Cell index and local coordinate of `x` along one axis (see [`Grid::locate`]).
    fn locate_on_axis(&self, axis: usize, x: f64) -> Option<(usize, f64)> {
        let (min, max) = (self.min[axis], self.max[axis]);
        let tol = LOCATE_TOLERANCE * (max - min);
        if !(x >= min - tol && x <= max + tol) {
            return None; // far outside, or NaN
        }
        let x = x.clamp(min, max);
        let n = self.cells[axis];
        // Float-to-int `as` saturates, so the guess is in 0..n; correct it by exact comparisons.
        let mut k = (((x - min) / self.h[axis]).floor() as usize).min(n - 1);
        while k + 1 < n && x >= self.face_coord(axis, k + 1) {
            k += 1;
        }
        while k > 0 && x < self.face_coord(axis, k) {
            k -= 1;
        }
        let (lo, hi) = (self.face_coord(axis, k), self.face_coord(axis, k + 1));
        Some((k, ((x - lo) / (hi - lo)).clamp(0.0, 1.0)))
    }
}

/// `(1 - t) a + t b`, exact at `t = 0` and `t = 1`.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    (1.0 - t) * a + t * b
}

/// Validates one axis and returns its cell size.
fn checked_cell_size(axis: usize, min: f64, max: f64, cells: usize) -> Result<f64, MeshError> {
    let extent = max - min;
    // Negated comparison also rejects NaN.
    if !(min.is_finite() && max.is_finite() && min < max && extent.is_finite()) {
        return Err(MeshError::InvalidBounds { axis, min, max });
    }
    if cells == 0 {
        return Err(MeshError::ZeroCells { axis });
    }
    let cell_size = extent / cells as f64;
    let magnitude = min.abs().max(max.abs());
    if !(cell_size >= MIN_CELL_SIZE_RATIO * magnitude && cell_size >= f64::MIN_POSITIVE) {
        return Err(MeshError::CellsTooSmall {
            axis,
            cell_size,
            magnitude,
            min_ratio: MIN_CELL_SIZE_RATIO,
        });
    }
    Ok(cell_size)
}
