//! VTK XML poly data (`.vtp`): points with point data, optionally one vertex cell per
//! point (so that a point cloud renders) and triangles.

use super::field::{check_points, Field};
use super::xml;
use crate::atomic::write_atomically;
use crate::IoError;
use std::io::Write;
use std::path::Path;

/// Points in 3D (physical units) with point fields, optional vertex cells and triangles.
///
/// Typical uses: quadrature points with their weights (vertices on), a triangulated
/// interface (triangles, see [`crate::interface::TriangleSurface::to_poly_data`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PolyData {
    points: Vec<[f64; 3]>,
    vertices: bool,
    triangles: Vec<[usize; 3]>,
    point_fields: Vec<Field>,
}

impl PolyData {
    /// The points, without vertices, triangles or fields.
    ///
    /// # Errors
    /// [`IoError::NonFinite`] for a non-finite coordinate.
    pub fn new(points: Vec<[f64; 3]>) -> Result<Self, IoError> {
        check_points(&points)?;
        Ok(Self {
            points,
            vertices: false,
            triangles: Vec::new(),
            point_fields: Vec::new(),
        })
    }

    /// Whether to write one vertex cell (`Verts`) per point; off by default. Without
    /// cells ParaView shows nothing until a glyph or "Points" representation is chosen.
    pub fn set_vertices(&mut self, vertices: bool) {
        self.vertices = vertices;
    }

    /// Sets the triangles (`Polys`), each three point indices, counter-clockwise seen from
    /// the side its normal points to.
    ///
    /// # Errors
    /// [`IoError::Connectivity`] (naming the triangle) if an index is not below
    /// [`PolyData::n_points`].
    pub fn set_triangles(&mut self, triangles: Vec<[usize; 3]>) -> Result<(), IoError> {
        let n = self.points.len();
        if let Some(t) = triangles.iter().position(|tri| tri.iter().any(|&i| i >= n)) {
            return Err(IoError::Connectivity {
                cell: t,
                reason: format!(
                    "triangle {:?} refers to a point that does not exist ({n} points)",
                    triangles[t]
                ),
            });
        }
        self.triangles = triangles;
        Ok(())
    }

    /// Adds a field with one tuple per point.
    ///
    /// # Errors
    /// As [`super::UnstructuredGrid::add_point_field`].
    pub fn add_point_field(&mut self, field: Field) -> Result<(), IoError> {
        field.check_name(&self.point_fields)?;
        field.check_values(self.n_points())?;
        self.point_fields.push(field);
        Ok(())
    }

    /// The points.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The triangles.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// The point fields, in the order added.
    pub fn point_fields(&self) -> &[Field] {
        &self.point_fields
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    /// Writes the data as an ASCII VTK XML poly data file (`.vtp`), atomically.
    ///
    /// # Errors
    /// As [`write_atomically`].
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        write_atomically(path, |w| self.write_xml(w))
    }

    /// The XML document.
    fn write_xml(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let n_verts = if self.vertices { self.n_points() } else { 0 };
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(w, r#"<VTKFile type="PolyData" {}>"#, xml::FILE_ATTRIBUTES)?;
        writeln!(w, "  <PolyData>")?;
        writeln!(
            w,
            r#"    <Piece NumberOfPoints="{}" NumberOfVerts="{n_verts}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="{}">"#,
            self.n_points(),
            self.triangles.len()
        )?;
        xml::fields(w, "      ", "PointData", &self.point_fields)?;
        xml::points(w, "      ", &self.points)?;
        if self.vertices {
            let nodes: Vec<usize> = (0..self.n_points()).collect();
            let offsets: Vec<usize> = (1..=self.n_points()).collect();
            writeln!(w, "      <Verts>")?;
            xml::connectivity(w, "        ", &nodes, &offsets)?;
            writeln!(w, "      </Verts>")?;
        }
        if !self.triangles.is_empty() {
            let offsets: Vec<usize> = (1..=self.triangles.len()).map(|t| 3 * t).collect();
            writeln!(w, "      <Polys>")?;
            xml::connectivity(w, "        ", self.triangles.as_flattened(), &offsets)?;
            writeln!(w, "      </Polys>")?;
        }
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </PolyData>")?;
        writeln!(w, "</VTKFile>")
    }
}
