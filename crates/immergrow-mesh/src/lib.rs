//! Structured background grids and tensor-product Lagrange bases for immersed
//! (unfitted) finite elements.
//!
//! * [`Grid`]: a uniform box grid in `D` dimensions with cell numbering, point location and
//!   face/neighbour topology.
//! * [`LagrangeBasis`]: the tensor-product Lagrange basis `Q_p` on the reference cell `[0,1]^D`.
//! * [`LagrangeSpace`]: the continuous `Q_p` space on a grid (global node numbering,
//!   cell-to-node and node-to-cell maps, nodes on box faces).
//!
//! Conventions: all multi-indices are lexicographic with axis 0 fastest; reference
//! coordinates `xi` live in `[0,1]^D`; physical coordinates are in the grid's units.
//!
//! ```
//! use immergrow_mesh::{BoxFace, Grid, LagrangeSpace};
//!
//! let grid = Grid::new([0.0, 0.0], [2.0, 1.0], [4, 2])?;
//! let space = LagrangeSpace::new(grid, 2)?;
//! assert_eq!(space.n_nodes(), 9 * 5);
//!
//! // Interpolate f(x, y) = x y, which Q2 reproduces exactly, and evaluate at a point.
//! let f = |x: [f64; 2]| x[0] * x[1];
//! let nodal: Vec<f64> = (0..space.n_nodes()).map(|i| f(space.node_coords(i))).collect();
//! let (cell, xi) = space.grid().locate([1.3, 0.4]).expect("point is inside the box");
//! let mut values = vec![0.0; space.basis().n_local()];
//! space.basis().values(xi, &mut values);
//! let u: f64 = space
//!     .cell_nodes_vec(cell)
//!     .iter()
//!     .zip(&values)
//!     .map(|(&node, &n)| nodal[node] * n)
//!     .sum();
//! assert!((u - 1.3 * 0.4).abs() < 1e-14);
//!
//! // Nodes on the left edge, e.g. for a Dirichlet condition.
//! assert_eq!(space.face_nodes(BoxFace::from_name("x_min")?).len(), 5);
//! # Ok::<(), immergrow_mesh::MeshError>(())
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

mod basis;
mod error;
mod face;
mod grid;
mod lagrange1d;
mod lattice;
mod space;

#[cfg(test)]
mod tests;

pub use basis::LagrangeBasis;
pub use error::MeshError;
pub use face::{BoxFace, InteriorFace};
pub use grid::{Grid, LOCATE_TOLERANCE, MIN_CELL_SIZE_RATIO};
pub use lagrange1d::MAX_DEGREE;
pub use space::LagrangeSpace;
