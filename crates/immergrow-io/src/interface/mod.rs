//! Triangulation of the zero level set {ψ = 0} inside given (cut) cells, for viewing the
//! interface and for checks of area and enclosed volume.
//!
//! Every cell's level-set polynomial (Bernstein form on the cell's local coordinates) is
//! sampled on an s × s × s sub-lattice of the cell, each sub-cube is split into the six
//! Kuhn tetrahedra, and marching tetrahedra extracts the triangles. The sub-lattices of all
//! cells form one global lattice of `cells[a] * s + 1` points per axis:
//!
//! - the sign of ψ at a lattice point is evaluated once (by the first listed cell that
//!   contains it) and shared by all cells, and the vertex on a lattice edge is computed
//!   once and shared, so the surface is watertight across sub-cubes and cells;
//! - a vertex is the zero of the cell polynomial along its edge, found by regula falsi
//!   (Illinois), so it lies on {ψ_h = 0} to round-off, not just on the linear
//!   interpolant;
//! - triangles are oriented so that their normals (right-hand rule) point out of the body
//!   {ψ > 0}.
//!
//! A lattice point with ψ ≤ 0 counts as outside. Where the zero set passes exactly through
//! a lattice point, several vertices (one per edge) coincide there and some triangles have
//! zero area; the mesh stays watertight by edge keys.
//!
//! The piecewise-linear surface is within O((h/s)²) of {ψ_h = 0}: its area and enclosed
//! volume converge at second order in the sub-lattice spacing h/s.
//!
//! Cost: (s + 1)³ polynomial evaluations per cell plus a few per vertex; the shared sign
//! and vertex tables hold O(s³) entries per cell, for the whole surface at once.

mod kuhn;
mod root;

use crate::cell_list::check_cells;
use crate::vtk::{Field, PolyData, BACKGROUND_CELL_FIELD};
use crate::IoError;
use immergrow_geometry::{DiscreteLevelSet, GeometryError};
use immergrow_mesh::Grid;
use immergrow_quadrature::bernstein::Bernstein;
use std::collections::HashMap;

/// Largest number of sub-lattice intervals per cell and axis.
pub const MAX_SUBDIVISIONS: usize = 64;

/// A triangle surface in physical coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleSurface {
    /// Vertex coordinates (physical units).
    pub points: Vec<[f64; 3]>,
    /// Triangles as vertex indices, normals (right-hand rule) pointing out of the body.
    pub triangles: Vec<[usize; 3]>,
    /// The background cell in which each vertex was computed (the first listed cell
    /// containing its edge).
    pub cell_of_point: Vec<usize>,
}

impl TriangleSurface {
    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Half the cross product (p1 − p0) × (p2 − p0) of triangle `t`: the outward normal
    /// times the triangle's area (length²).
    pub fn area_vector(&self, t: usize) -> [f64; 3] {
        let [p0, p1, p2] = self.triangles[t].map(|i| self.points[i]);
        let (a, b) = (sub(p1, p0), sub(p2, p0));
        cross(a, b).map(|c| 0.5 * c)
    }

    /// Total area (length²).
    pub fn area(&self) -> f64 {
        (0..self.n_triangles()).map(|t| norm(self.area_vector(t))).sum()
    }

    /// Signed volume (length³) of the cones from `apex` over all triangles,
    /// Σ (p0 − apex) · ((p1 − apex) × (p2 − apex)) / 6.
    ///
    /// For a closed surface this is the enclosed volume whatever the apex. For a surface
    /// that ends on planes through `apex` (e.g. symmetry planes of the box containing the
    /// apex) it is the volume of the body bounded by the surface and those planes, since
    /// the cones over the planar parts have zero height.
    pub fn enclosed_volume(&self, apex: [f64; 3]) -> f64 {
        self.triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|i| sub(self.points[i], apex));
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// The edges used by exactly one triangle, as (from, to) in the direction of that
    /// triangle's boundary, sorted. Empty for a closed surface; otherwise the edges where
    /// the surface leaves the union of the triangulated cells (normally the box faces).
    pub fn boundary_edges(&self) -> Vec<[usize; 2]> {
        let mut uses: HashMap<[usize; 2], (usize, [usize; 2])> = HashMap::new();
        for tri in &self.triangles {
            for k in 0..3 {
                let directed = [tri[k], tri[(k + 1) % 3]];
                let key = [directed[0].min(directed[1]), directed[0].max(directed[1])];
                uses.entry(key).or_insert((0, directed)).0 += 1;
            }
        }
        let mut edges: Vec<[usize; 2]> = uses.into_values().filter(|(n, _)| *n == 1).map(|(_, e)| e).collect();
        edges.sort_unstable();
        edges
    }

    /// The surface as VTK poly data, with the point field
    /// [`BACKGROUND_CELL_FIELD`] (the cell of every vertex).
    ///
    /// # Errors
    /// [`IoError::Connectivity`] if a triangle refers to a missing point,
    /// [`IoError::NonFinite`] for a non-finite coordinate, [`IoError::FieldLength`] if
    /// `cell_of_point` does not have one entry per point (only possible for a surface
    /// edited by hand).
    pub fn to_poly_data(&self) -> Result<PolyData, IoError> {
        let mut data = PolyData::new(self.points.clone())?;
        data.set_triangles(self.triangles.clone())?;
        let cells = self.cell_of_point.iter().map(|&c| c as f64).collect();
        data.add_point_field(Field::scalar(BACKGROUND_CELL_FIELD, cells))?;
        Ok(data)
    }
}

/// Triangulates the zero set of `level_set` in the cells `cells` (normally the cut cells)
/// with `subdivisions` sub-lattice intervals per cell and axis, from the exact cell
/// polynomials [`DiscreteLevelSet::cell_polynomial`].
///
/// # Errors
/// As [`triangulate_interface_with`].
pub fn triangulate_interface(
    level_set: &DiscreteLevelSet<3>,
    cells: &[usize],
    subdivisions: usize,
) -> Result<TriangleSurface, IoError> {
    triangulate_interface_with(level_set.space().grid(), cells, subdivisions, |cell| {
        level_set.cell_polynomial(cell)
    })
}

/// Triangulates the zero set of the polynomials `polynomial(cell)` (Bernstein form on the
/// cell's local coordinates `[0,1]³`, ψ > 0 inside) in the cells `cells` of `grid`, with
/// `subdivisions` sub-lattice intervals per cell and axis. Cells are processed in the
/// order given, which fixes the output order.
///
/// For an analytic level set pass e.g.
/// `|cell| { let (lo, hi) = grid.cell_box(cell); level_set.restrict(lo, hi, 2) }`.
///
/// # Errors
/// [`IoError::InvalidParameter`] unless `1 <= subdivisions <=` [`MAX_SUBDIVISIONS`];
/// [`IoError::BackgroundCell`] for a cell out of range or listed twice;
/// [`IoError::Polynomial`] (naming the cell) if `polynomial` fails or returns a
/// polynomial that is not three-dimensional.
pub fn triangulate_interface_with(
    grid: &Grid<3>,
    cells: &[usize],
    subdivisions: usize,
    mut polynomial: impl FnMut(usize) -> Result<Bernstein, GeometryError>,
) -> Result<TriangleSurface, IoError> {
    if !(1..=MAX_SUBDIVISIONS).contains(&subdivisions) {
        return Err(IoError::InvalidParameter {
            name: "subdivisions",
            reason: format!("{subdivisions} is not in 1..={MAX_SUBDIVISIONS}"),
        });
    }
    check_cells(cells, grid.n_cells())?;
    let mut lattice = Lattice::new(grid, subdivisions);
    for &cell in cells {
        let poly = polynomial(cell).map_err(|source| IoError::Polynomial { cell, source })?;
        if poly.dim() != 3 {
            return Err(IoError::Polynomial {
                cell,
                source: GeometryError::InvalidParameter {
                    name: "polynomial",
                    reason: format!("dimension {}, 3 expected", poly.dim()),
                },
            });
        }
        lattice.triangulate_cell(cell, &poly);
    }
    log::debug!(
        "interface: {} triangles, {} vertices in {} cells ({subdivisions} subdivisions)",
        lattice.surface.triangles.len(),
        lattice.surface.points.len(),
        cells.len()
    );
    Ok(lattice.surface)
}

/// A lattice edge: its lower end (global lattice multi-index) and the offset to the upper
/// end as bits (bit a set: +1 along axis a).
type EdgeKey = ([usize; 3], u8);

/// The global sub-lattice with the signs and vertices computed so far.
struct Lattice<'g> {
    grid: &'g Grid<3>,
    subdivisions: usize,
    inside: HashMap<[usize; 3], bool>,
    vertex: HashMap<EdgeKey, usize>,
    surface: TriangleSurface,
}

impl<'g> Lattice<'g> {
    fn new(grid: &'g Grid<3>, subdivisions: usize) -> Self {
        Self {
            grid,
            subdivisions,
            inside: HashMap::new(),
            vertex: HashMap::new(),
            surface: TriangleSurface::default(),
        }
    }

    /// Adds the triangles of one cell.
    fn triangulate_cell(&mut self, cell: usize, poly: &Bernstein) {
        let s = self.subdivisions;
        let origin = self.grid.cell_multi_index(cell).map(|k| k * s);
        let local_inside = self.cell_signs(origin, poly);
        let sign_at = |l: [usize; 3]| local_inside[l[0] + (s + 1) * (l[1] + (s + 1) * l[2])];
        for k in 0..s {
            for j in 0..s {
                for i in 0..s {
                    let base = [i, j, k];
                    for (chain, positive) in kuhn::TETRAHEDRA {
                        let corners = chain.map(|offset| add(base, offset));
                        let inside = corners.map(sign_at);
                        for tri in kuhn::triangles(inside, positive) {
                            let vertices =
                                tri.map(|(lo, hi)| self.edge_vertex(cell, poly, origin, corners[lo], corners[hi]));
                            self.surface.triangles.push(vertices);
                        }
                    }
                }
            }
        }
    }

    /// The sign (ψ > 0) at every local lattice point of a cell (axis 0 fastest), taken from
    /// the shared table, and evaluated from `poly` for points not seen before.
    fn cell_signs(&mut self, origin: [usize; 3], poly: &Bernstein) -> Vec<bool> {
        let s = self.subdivisions;
        let mut signs = Vec::with_capacity((s + 1).pow(3));
        for k in 0..=s {
            for j in 0..=s {
                for i in 0..=s {
                    let local = [i, j, k];
                    let sign = *self
                        .inside
                        .entry(add(origin, local))
                        .or_insert_with(|| poly.eval(&local_coordinates(local, s)) > 0.0);
                    signs.push(sign);
                }
            }
        }
        signs
    }

    /// The vertex on the lattice edge from local point `lo` to the componentwise larger
    /// `hi` of `cell`, computed now if no cell has computed it yet.
    fn edge_vertex(
        &mut self,
        cell: usize,
        poly: &Bernstein,
        origin: [usize; 3],
        lo: [usize; 3],
        hi: [usize; 3],
    ) -> usize {
        let bits = (0..3).filter(|&a| hi[a] > lo[a]).fold(0u8, |b, a| b | (1 << a));
        let key = (add(origin, lo), bits);
        if let Some(&v) = self.vertex.get(&key) {
            return v;
        }
        let s = self.subdivisions;
        let (xi_lo, xi_hi) = (local_coordinates(lo, s), local_coordinates(hi, s));
        let along = |t: f64| -> [f64; 3] { std::array::from_fn(|a| xi_lo[a] + t * (xi_hi[a] - xi_lo[a])) };
        let psi = |t: f64| poly.eval(&along(t));
        let t = root::edge_zero(psi, poly.eval(&xi_lo), poly.eval(&xi_hi));
        let index = self.surface.points.len();
        self.surface.points.push(self.grid.to_physical(cell, along(t)));
        self.surface.cell_of_point.push(cell);
        self.vertex.insert(key, index);
        index
    }
}

/// Local coordinates in [0,1]³ of local lattice point `l` (exact at 0 and 1).
fn local_coordinates(l: [usize; 3], s: usize) -> [f64; 3] {
    l.map(|i| i as f64 / s as f64)
}

fn add(a: [usize; 3], b: [usize; 3]) -> [usize; 3] {
    std::array::from_fn(|k| a[k] + b[k])
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| a[k] - b[k])
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests;
