//! Writers of VTK XML files that ParaView opens: unstructured grids (`.vtu`), poly data
//! (`.vtp`) and collections (`.pvd`), all ASCII with full `f64` precision and written
//! atomically.
//!
//! - [`Field`]: a named scalar, vector or 3×3 tensor array per point or cell.
//! - [`UnstructuredGrid`] with [`Cells`] of a [`CellType`]: any points and cells.
//! - [`BackgroundMesh`] and [`write_grid_cells`]: selected cells of the background grid
//!   with fields per node and per cell.
//! - [`PolyData`]: point clouds and triangle surfaces.
//! - [`Collection`]: time series.

mod background;
mod collection;
mod field;
mod polydata;
mod unstructured;
mod xml;

#[cfg(test)]
mod tests;

pub use background::{write_grid_cells, BackgroundMesh, BACKGROUND_CELL_FIELD, HEXAHEDRON_CORNERS};
pub use collection::{Collection, CollectionEntry};
pub use field::Field;
pub use polydata::PolyData;
pub use unstructured::{CellType, Cells, UnstructuredGrid};
