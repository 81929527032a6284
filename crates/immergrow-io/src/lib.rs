//! Output of immersed finite element results.
//!
//! - [`vtk`]: VTK XML files that ParaView opens — unstructured grids (`.vtu`) of
//!   background cells with node and cell fields, poly data (`.vtp`) for point clouds and
//!   surfaces, and collections (`.pvd`) for time series. ASCII, full `f64` precision,
//!   written atomically ([`atomic`]).
//! - [`interface`]: a watertight, outward-oriented triangulation of the zero level set
//!   {ψ_h = 0} in the cut cells, with area and enclosed-volume helpers.
//!
//! Conventions: coordinates are physical, in the grid's length unit; the body is
//! {ψ > 0}; surface normals point out of the body; tensors are written row-major.
//! docs/output.md describes the files and the fields a run writes.
//!
//! ```
//! use immergrow_geometry::{classify_cells, CellKind, DiscreteLevelSet, Sphere};
//! use immergrow_io::interface::triangulate_interface;
//! use immergrow_io::vtk::{write_grid_cells, Collection, Field};
//! use immergrow_mesh::{Grid, LagrangeSpace};
//!
//! // The eighth ball R = 1 on [0, 1.25]³, 8³ cells, Q1 nodal level set.
//! let grid = Grid::new([0.0; 3], [1.25; 3], [8; 3])?;
//! let space = LagrangeSpace::new(grid.clone(), 1)?;
//! let psi = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0)?);
//! let kinds = classify_cells(&grid, &psi, 1)?;
//! let active: Vec<usize> = (0..grid.n_cells()).filter(|&c| kinds[c] != CellKind::Outside).collect();
//! let cut: Vec<usize> = (0..grid.n_cells()).filter(|&c| kinds[c] == CellKind::Cut).collect();
//!
//! let dir = std::env::temp_dir().join(format!("immergrow-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! // Background cells with the level set per vertex and the cell index parity per cell.
//! let parity: Vec<f64> = active.iter().map(|&c| (c % 2) as f64).collect();
//! write_grid_cells(
//!     dir.join("cells.vtu"),
//!     &grid,
//!     &active,
//!     &[Field::scalar("psi", psi.coeffs().to_vec())],
//!     &[Field::scalar("parity", parity)],
//! )?;
//! // The interface, 4 sub-intervals per cell and axis.
//! let surface = triangulate_interface(&psi, &cut, 4)?;
//! assert!((surface.area() - std::f64::consts::FRAC_PI_2).abs() < 0.02);
//! surface.to_poly_data()?.write(dir.join("interface.vtp"))?;
//! // Both as one time step.
//! let mut series = Collection::new();
//! series.push_part(0.0, 0, "cells.vtu")?;
//! series.push_part(0.0, 1, "interface.vtp")?;
//! series.write(dir.join("run.pvd"))?;
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod atomic;
mod cell_list;
pub mod error;
pub mod interface;
pub mod vtk;

#[cfg(test)]
mod test_support;

pub use error::IoError;
