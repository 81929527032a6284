//! Classification of cells as inside, outside or cut, from Bernstein bounds.
//!
//! The Bernstein coefficients of a polynomial enclose its range on the cell (convex-hull
//! property), so a cell is called [`CellKind::Inside`] only when every coefficient is
//! positive beyond the zero tolerance (`c > ` [`Bernstein::zero_tolerance`], i.e.
//! [`ZERO_TOLERANCE`](immergrow_quadrature::bernstein::ZERO_TOLERANCE) times the largest
//! magnitude) and [`CellKind::Outside`] only when
//! every coefficient is below its negative. Everything else is [`CellKind::Cut`]: a cut
//! cell is never called uncut.
//!
//! **Touching zero sets.** Where the zero set only touches the cell (a corner, an edge or a
//! whole face lies on {f = 0}, the rest has one sign), a coefficient is zero, or round-off
//! of zero, and the cell is classified `Cut`. This is the conservative choice, and the one
//! the cut-cell quadrature relies on: the same tolerance decides there which faces carry
//! f ≡ 0, and a face with f ≡ 0 belongs to the cell on the body's side, which returns its
//! full volume and the surface on that face (the cell on the other side returns nothing).
//! A plane lying on a grid plane therefore makes both neighbouring cells `Cut`, and the
//! one inside the body holds the surface. Loose bounds can also call a one-signed cell
//! `Cut`; that costs a cut quadrature, never accuracy.

use crate::{GeometryError, LevelSet};
use immergrow_mesh::Grid;
use immergrow_quadrature::bernstein::Bernstein;
use rayon::prelude::*;

/// Where a cell lies relative to the body {f > 0}.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellKind {
    /// f > 0 on the whole cell (proven by the bounds).
    Inside,
    /// f < 0 on the whole cell (proven by the bounds).
    Outside,
    /// Not proven one-signed: the interface may pass through or touch the cell.
    Cut,
}

/// Classifies one cell polynomial by its Bernstein bounds, with coefficients within
/// [`Bernstein::zero_tolerance`] of zero counted as zero (see the module documentation).
pub fn classify_polynomial(poly: &Bernstein) -> CellKind {
    let (lo, hi) = poly.bounds();
    let tol = poly.zero_tolerance();
    if lo > tol {
        CellKind::Inside
    } else if hi < -tol {
        CellKind::Outside
    } else {
        CellKind::Cut
    }
}

/// Classifies every cell of `grid` from the restriction of `level_set` to the cell
/// (exact for discrete level sets, interpolation of `degree` for analytic ones), in
/// parallel. The result is indexed by cell.
pub fn classify_cells<const D: usize>(
    grid: &Grid<D>,
    level_set: &impl LevelSet<D>,
    degree: usize,
) -> Result<Vec<CellKind>, GeometryError> {
    (0..grid.n_cells())
        .into_par_iter()
        .map(|cell| {
            let (lo, hi) = grid.cell_box(cell);
            Ok(classify_polynomial(&level_set.restrict(lo, hi, degree)?))
        })
        .collect()
}

/// [`classify_cells`] for the cells `cells` only (one process's share of a distributed
/// run), in order.
pub fn classify_cells_in<const D: usize>(
    grid: &Grid<D>,
    level_set: &impl LevelSet<D>,
    degree: usize,
    cells: std::ops::Range<usize>,
) -> Result<Vec<CellKind>, GeometryError> {
    if cells.end > grid.n_cells() {
        return Err(GeometryError::InvalidParameter {
            name: "cells",
            reason: format!("{cells:?} beyond the grid's {} cells", grid.n_cells()),
        });
    }
    cells
        .into_par_iter()
        .map(|cell| {
            let (lo, hi) = grid.cell_box(cell);
            Ok(classify_polynomial(&level_set.restrict(lo, hi, degree)?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DiscreteLevelSet, HalfSpace, Sphere};
    use immergrow_mesh::LagrangeSpace;
    use proptest::prelude::*;

    /// Sign of f at a dense lattice of points of the unit cell, corners and faces included.
    fn sampled_signs(poly: &Bernstein) -> (bool, bool) {
        let m = 24;
        let (mut pos, mut neg) = (false, false);
        for i in 0..=m {
            for j in 0..=m {
                for k in 0..=m {
                    let v = poly.eval(&[i as f64 / m as f64, j as f64 / m as f64, k as f64 / m as f64]);
                    pos |= v > 0.0;
                    neg |= v < 0.0;
                }
            }
        }
        (pos, neg)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        #[test]
        fn classification_never_misses_a_cut_cell(
            p in 1usize..=2,
            coeffs in prop::collection::vec(-1.0..1.0f64, 27),
            shift in -0.8..0.8f64,
        ) {
            let n = (p + 1).pow(3);
            let c: Vec<f64> = coeffs[..n].iter().map(|v| v + shift).collect();
            let poly = Bernstein::new(3, &[p; 3], c).unwrap();
            let (pos, neg) = sampled_signs(&poly);
            match classify_polynomial(&poly) {
                CellKind::Inside => prop_assert!(!neg),
                CellKind::Outside => prop_assert!(!pos),
                CellKind::Cut => {}
            }
            if pos && neg {
                prop_assert_eq!(classify_polynomial(&poly), CellKind::Cut);
            }
        }
    }

    #[test]
    fn plane_on_a_grid_plane_makes_both_neighbours_cut() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [4; 3]).unwrap();
        let plane = HalfSpace::new([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
        let kinds = classify_cells(&grid, &plane, 1).unwrap();
        for (cell, kind) in kinds.iter().enumerate() {
            let (lo, hi) = grid.cell_box(cell);
            let expected = if hi[0] <= 0.25 + 1e-12 {
                CellKind::Inside
            } else if lo[0] >= 0.75 - 1e-12 {
                CellKind::Outside
            } else if hi[0] == 0.5 || lo[0] == 0.5 {
                CellKind::Cut
            } else {
                unreachable!()
            };
            assert_eq!(*kind, expected, "cell {cell} box {lo:?}..{hi:?}");
        }
    }

    #[test]
    fn sphere_touching_a_corner_is_cut_and_the_sphere_counts_are_consistent() {
        // The ball of radius 0.5 about the origin touches the cell [0.5,1]x[0,0.5]x[0,0.5]
        // only at its corner (0.5, 0, 0): a zero coefficient, hence Cut.
        let grid = Grid::new([0.0; 3], [1.0; 3], [2; 3]).unwrap();
        let ball = Sphere::new([0.0; 3], 0.5).unwrap();
        let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid.clone(), 1).unwrap(), &ball);
        let kinds = classify_cells(&grid, &f_h, 1).unwrap();
        assert_eq!(kinds[grid.cell_index([1, 0, 0])], CellKind::Cut);
        assert_eq!(kinds[grid.cell_index([1, 1, 1])], CellKind::Outside);
        assert_eq!(kinds[grid.cell_index([0, 0, 0])], CellKind::Cut);
    }
}
