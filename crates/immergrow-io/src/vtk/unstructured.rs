//! VTK XML unstructured grids (`.vtu`): points, cells of any supported type, point and
//! cell data.

use super::field::{check_points, Field};
use super::xml;
use crate::atomic::write_atomically;
use crate::IoError;
use std::io::Write;
use std::path::Path;

/// The VTK cell types this writer supports, with VTK's node orders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellType {
    /// A single point (`VTK_VERTEX` = 1).
    Vertex,
    /// A triangle (`VTK_TRIANGLE` = 5); counter-clockwise seen from its normal.
    Triangle,
    /// A quadrilateral (`VTK_QUAD` = 9), nodes in cyclic order.
    Quad,
    /// A tetrahedron (`VTK_TETRA` = 10); nodes 1, 2, 3 counter-clockwise seen from node 0.
    Tetra,
    /// A trilinear hexahedron (`VTK_HEXAHEDRON` = 12): with corner offsets along the axes,
    /// nodes (0,0,0), (1,0,0), (1,1,0), (0,1,0), (0,0,1), (1,0,1), (1,1,1), (0,1,1)
    /// (see [`super::HEXAHEDRON_CORNERS`]).
    Hexahedron,
}

impl CellType {
    /// VTK's numeric cell type.
    pub fn vtk_id(self) -> u8 {
        match self {
            CellType::Vertex => 1,
            CellType::Triangle => 5,
            CellType::Quad => 9,
            CellType::Tetra => 10,
            CellType::Hexahedron => 12,
        }
    }

    /// Number of nodes of a cell of this type.
    pub fn n_nodes(self) -> usize {
        match self {
            CellType::Vertex => 1,
            CellType::Triangle => 3,
            CellType::Quad | CellType::Tetra => 4,
            CellType::Hexahedron => 8,
        }
    }
}

/// The cells of an unstructured grid: type and node list (indices into the points) of each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cells {
    types: Vec<CellType>,
    connectivity: Vec<usize>,
    offsets: Vec<usize>,
}

impl Cells {
    /// No cells.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a cell of type `kind` with the given nodes (point indices, in VTK order).
    ///
    /// # Errors
    /// [`IoError::Connectivity`] if `nodes.len()` differs from [`CellType::n_nodes`].
    pub fn push(&mut self, kind: CellType, nodes: &[usize]) -> Result<(), IoError> {
        if nodes.len() != kind.n_nodes() {
            return Err(IoError::Connectivity {
                cell: self.types.len(),
                reason: format!("a {kind:?} has {} nodes, {} given", kind.n_nodes(), nodes.len()),
            });
        }
        self.types.push(kind);
        self.connectivity.extend_from_slice(nodes);
        self.offsets.push(self.connectivity.len());
        Ok(())
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.types.len()
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.types.is_empty()
    }

    /// Type and nodes of cell `cell` (`None` if out of range).
    pub fn get(&self, cell: usize) -> Option<(CellType, &[usize])> {
        let end = *self.offsets.get(cell)?;
        Some((
            self.types[cell],
            &self.connectivity[end - self.types[cell].n_nodes()..end],
        ))
    }

    /// Checks every node index is below `n_points`.
    fn check_nodes(&self, n_points: usize) -> Result<(), IoError> {
        for cell in 0..self.len() {
            if let Some((_, nodes)) = self.get(cell) {
                if let Some(node) = nodes.iter().find(|&&n| n >= n_points) {
                    return Err(IoError::Connectivity {
                        cell,
                        reason: format!("node {node} does not exist ({n_points} points)"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// An unstructured grid: points in 3D (physical units), cells, and fields on either.
#[derive(Debug, Clone, PartialEq)]
pub struct UnstructuredGrid {
    points: Vec<[f64; 3]>,
    cells: Cells,
    point_fields: Vec<Field>,
    cell_fields: Vec<Field>,
}

impl UnstructuredGrid {
    /// The grid of `points` and `cells`, without fields.
    ///
    /// # Errors
    /// [`IoError::NonFinite`] for a non-finite coordinate; [`IoError::Connectivity`] if a
    /// cell refers to a point that does not exist.
    pub fn new(points: Vec<[f64; 3]>, cells: Cells) -> Result<Self, IoError> {
        check_points(&points)?;
        cells.check_nodes(points.len())?;
        Ok(Self {
            points,
            cells,
            point_fields: Vec::new(),
            cell_fields: Vec::new(),
        })
    }

    /// The points.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The cells.
    pub fn cells(&self) -> &Cells {
        &self.cells
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The point fields, in the order added.
    pub fn point_fields(&self) -> &[Field] {
        &self.point_fields
    }

    /// The cell fields, in the order added.
    pub fn cell_fields(&self) -> &[Field] {
        &self.cell_fields
    }

    /// Adds a field with one tuple per point.
    ///
    /// # Errors
    /// [`IoError::FieldLength`] unless it has [`UnstructuredGrid::n_points`] tuples,
    /// [`IoError::NonFinite`] for a NaN or infinite value, [`IoError::FieldName`] for an
    /// empty name or one already used by a point field.
    pub fn add_point_field(&mut self, field: Field) -> Result<(), IoError> {
        field.check_name(&self.point_fields)?;
        field.check_values(self.n_points())?;
        self.point_fields.push(field);
        Ok(())
    }

    /// Adds a field with one tuple per cell; errors as [`UnstructuredGrid::add_point_field`]
    /// with [`UnstructuredGrid::n_cells`] tuples.
    pub fn add_cell_field(&mut self, field: Field) -> Result<(), IoError> {
        field.check_name(&self.cell_fields)?;
        field.check_values(self.n_cells())?;
        self.cell_fields.push(field);
        Ok(())
    }

    /// Writes the grid as an ASCII VTK XML unstructured grid (`.vtu`), atomically.
    ///
    /// # Errors
    /// As [`write_atomically`].
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        write_atomically(path, |w| self.write_xml(w))
    }

    /// The XML document.
    fn write_xml(&self, w: &mut dyn Write) -> std::io::Result<()> {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(w, r#"<VTKFile type="UnstructuredGrid" {}>"#, xml::FILE_ATTRIBUTES)?;
        writeln!(w, "  <UnstructuredGrid>")?;
        writeln!(
            w,
            r#"    <Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
            self.n_points(),
            self.n_cells()
        )?;
        xml::fields(w, "      ", "PointData", &self.point_fields)?;
        xml::fields(w, "      ", "CellData", &self.cell_fields)?;
        xml::points(w, "      ", &self.points)?;
        writeln!(w, "      <Cells>")?;
        xml::connectivity(w, "        ", &self.cells.connectivity, &self.cells.offsets)?;
        let types = self.cells.types.iter().map(|t| t.vtk_id());
        xml::data_array(w, "        ", "UInt8", "types", 1, 16, types)?;
        writeln!(w, "      </Cells>")?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </UnstructuredGrid>")?;
        writeln!(w, "</VTKFile>")
    }
}
