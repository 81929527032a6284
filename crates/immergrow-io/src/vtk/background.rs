//! Background-grid cells as a VTK unstructured grid, with fields given per node of a
//! Lagrange space and per cell: what a solver writes after a step.
//!
//! A cell of a degree-p space is written as p³ trilinear hexahedra on its (p+1)³ nodes
//! (p = 1: the cell itself; p = 2: eight sub-hexahedra through the 27 nodes), so every
//! nodal value appears in the file exactly and ParaView interpolates linearly between
//! nodes. Nodes shared by neighbouring cells are written once.

use super::{CellType, Cells, Field, UnstructuredGrid};
use crate::cell_list::check_cells;
use crate::IoError;
use immergrow_mesh::{Grid, LagrangeSpace};
use std::path::Path;

/// Corner offsets (along axes 0, 1, 2) of a hexahedron's nodes in VTK order.
pub const HEXAHEDRON_CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// Name of the cell field, added automatically, holding the background cell index of
/// every written hexahedron (as a Float64, exact below 2⁵³).
pub const BACKGROUND_CELL_FIELD: &str = "background_cell";

/// Selected cells of a Lagrange space's grid, ready to receive node and cell fields.
#[derive(Debug, Clone, PartialEq)]
pub struct BackgroundMesh {
    grid: UnstructuredGrid,
    node_of_point: Vec<usize>,
    n_nodes: usize,
    n_background_cells: usize,
    sub_cells: usize,
}

impl BackgroundMesh {
    /// The cells `cells` of `space`'s grid (e.g. the active cells), each as `p³`
    /// hexahedra; points are the space's nodes of those cells, in order of first use.
    ///
    /// # Errors
    /// [`IoError::BackgroundCell`] for a cell out of range or listed twice.
    pub fn new(space: &LagrangeSpace<3>, cells: &[usize]) -> Result<Self, IoError> {
        let grid = space.grid();
        check_cells(cells, grid.n_cells())?;
        let p = space.degree();
        let mut point_of_node = vec![usize::MAX; space.n_nodes()];
        let mut node_of_point = Vec::new();
        let mut points = Vec::new();
        let mut hexahedra = Cells::new();
        let mut corners = [0; 8];
        for &cell in cells {
            let first = grid.cell_multi_index(cell).map(|k| k * p);
            for sub in sub_cells(p) {
                for (corner, offset) in corners.iter_mut().zip(HEXAHEDRON_CORNERS) {
                    let node = space.node_index(std::array::from_fn(|a| first[a] + sub[a] + offset[a]));
                    if point_of_node[node] == usize::MAX {
                        point_of_node[node] = points.len();
                        points.push(space.node_coords(node));
                        node_of_point.push(node);
                    }
                    *corner = point_of_node[node];
                }
                hexahedra.push(CellType::Hexahedron, &corners)?;
            }
        }
        let sub_cells = p * p * p;
        let mut grid = UnstructuredGrid::new(points, hexahedra)?;
        let cell_index = cells.iter().flat_map(|&c| std::iter::repeat_n(c as f64, sub_cells));
        grid.add_cell_field(Field::scalar(BACKGROUND_CELL_FIELD, cell_index.collect()))?;
        Ok(Self {
            grid,
            node_of_point,
            n_nodes: space.n_nodes(),
            n_background_cells: cells.len(),
            sub_cells,
        })
    }

    /// The space's global node of every written point.
    pub fn node_of_point(&self) -> &[usize] {
        &self.node_of_point
    }

    /// The unstructured grid to be written.
    pub fn unstructured_grid(&self) -> &UnstructuredGrid {
        &self.grid
    }

    /// Adds a field with one tuple per global node of the space (e.g. the displacement of
    /// every node, or the level-set coefficients); only the nodes of the selected cells are
    /// written.
    ///
    /// # Errors
    /// [`IoError::FieldLength`] unless the field has one tuple per node of the space,
    /// [`IoError::NonFinite`] if any value (written or not) is not finite, and as
    /// [`UnstructuredGrid::add_point_field`].
    pub fn add_node_field(&mut self, field: &Field) -> Result<(), IoError> {
        field.check_values(self.n_nodes)?;
        self.grid
            .add_point_field(field.gather(self.node_of_point.iter().copied()))
    }

    /// Adds a field with one tuple per selected cell, in the order the cells were given
    /// (e.g. cell averages of the stress); every sub-hexahedron of a cell gets its value.
    ///
    /// # Errors
    /// [`IoError::FieldLength`] unless the field has one tuple per selected cell, and as
    /// [`UnstructuredGrid::add_cell_field`].
    pub fn add_cell_field(&mut self, field: &Field) -> Result<(), IoError> {
        field.check_values(self.n_background_cells)?;
        let s = self.sub_cells;
        self.grid
            .add_cell_field(field.gather((0..self.n_background_cells * s).map(|h| h / s)))
    }

    /// Writes the `.vtu` file atomically (see [`UnstructuredGrid::write`]).
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        self.grid.write(path)
    }
}

/// The lowest-corner offsets of the `p³` sub-cells of a cell of degree `p`, axis 0 fastest.
fn sub_cells(p: usize) -> impl Iterator<Item = [usize; 3]> {
    (0..p * p * p).map(move |i| [i % p, (i / p) % p, i / (p * p)])
}

/// Writes the cells `cells` of `grid` as trilinear hexahedra (`.vtu`, atomically), with
/// `vertex_fields` given per grid vertex (the nodes of the Q1 space on `grid`, numbered
/// lexicographically with axis 0 fastest: `(cells[0] + 1) (cells[1] + 1) (cells[2] + 1)`
/// tuples) and `cell_fields` per entry of `cells`.
///
/// For a Q2 (or higher) solution use [`BackgroundMesh`] with the solution's space, which
/// writes every node.
///
/// # Errors
/// As [`BackgroundMesh::new`], [`BackgroundMesh::add_node_field`],
/// [`BackgroundMesh::add_cell_field`] and [`UnstructuredGrid::write`].
pub fn write_grid_cells(
    path: impl AsRef<Path>,
    grid: &Grid<3>,
    cells: &[usize],
    vertex_fields: &[Field],
    cell_fields: &[Field],
) -> Result<(), IoError> {
    let space = LagrangeSpace::new(grid.clone(), 1)?;
    let mut mesh = BackgroundMesh::new(&space, cells)?;
    for field in vertex_fields {
        mesh.add_node_field(field)?;
    }
    for field in cell_fields {
        mesh.add_cell_field(field)?;
    }
    mesh.write(path)
}
