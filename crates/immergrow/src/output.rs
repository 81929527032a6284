//! VTK output of a simulation, the writer `immergrow run` uses, for a program of one's own:
//! per converged step the active cells with their fields (`cells_NNNN.vtu`: u and ψ per
//! node; ϑ, σ, von Mises, J, J_g, J_e per cell), the interface moved by u
//! (`interface_NNNN.vtp`) and the contact points with their gap and pressures
//! (`contact_NNNN.vtp`); the quadrature points; and the `.pvd` series over all of them
//! ([`VtkSeries::collection`], written with `Collection::write`). Fields and units:
//! docs/output.md.
//!
//! ```text
//! let mut series = VtkSeries::new(dir, true);
//! for (index, (t, u)) in steps.iter().enumerate() {
//!     series.write_step(&problem, &body, u, StepLoad { stage: *t, global: *t }, index + 1)?;
//! }
//! series.collection.write(dir.join("steps.pvd"))?;
//! ```

use immergrow_geometry::{CellRules, LevelSet};
use immergrow_io::interface::{triangulate_interface_with, TriangleSurface};
use immergrow_io::vtk::{BackgroundMesh, Collection, Field, PolyData};
use immergrow_io::IoError;
use immergrow_material::{GrowthLaw, Hyperelastic};
use immergrow_solver::{ContactReport, Problem, SolverError};
use std::path::Path;

/// Sub-divisions per cell axis of the interface triangulation written to VTK.
pub const INTERFACE_SUBDIVISIONS: usize = 3;

/// The growth state of an evolving law at the volume points, for the points file: its
/// history (in the order of the cells written) and whether growth is isotropic
/// (J_g = ϑ³; ϑ along a fibre).
#[derive(Debug, Clone, Copy)]
pub struct PointGrowth<'h> {
    /// The committed states.
    pub history: &'h immergrow_solver::GrowthHistory,
    /// J_g = ϑ³ when true, ϑ otherwise.
    pub isotropic: bool,
}

/// Why a file of the output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Writing or building a VTK file failed.
    #[error("{0}")]
    Io(#[from] IoError),
    /// The fields to write could not be evaluated.
    #[error("{0}")]
    Solver(#[from] SolverError),
}

/// The load parameter of a step twice: as the stage's problem sees it (its material maps it to
/// Scalar fields beyond the mechanics' for a step's cells file: per global node of the space
/// (`node`) and per active cell (`cell`), by name.
#[derive(Debug, Clone, Default)]
pub struct ExtraFields {
    /// (name, one value per node of the space).
    pub node: Vec<(String, Vec<f64>)>,
    /// (name, one value per active cell).
    pub cell: Vec<(String, Vec<f64>)>,
}

/// the whole growth) and of the whole growth (what the output series is indexed by).
#[derive(Debug, Clone, Copy)]
pub struct StepLoad {
    /// t ∈ (0, 1] of the stage.
    pub stage: f64,
    /// t0 + span · stage, of the whole growth.
    pub global: f64,
}

/// The files of an output directory, as they are written, and their `.pvd` series.
pub struct VtkSeries<'a> {
    dir: &'a Path,
    /// The `.pvd` series: (load parameter, part, file).
    pub collection: Collection,
    /// Every file written, relative to the directory.
    pub files: Vec<String>,
    /// The interface in the reference configuration, triangulated at a stage's first step.
    interface: Option<TriangleSurface>,
    /// Whether this process writes the files (rank 0 of a distributed run).
    is_root: bool,
}

impl<'a> VtkSeries<'a> {
    /// Nothing written yet into `dir`; only a root (`is_root`, rank 0 of a distributed run)
    /// writes files, every process takes part in the collective field evaluation.
    pub fn new(dir: &'a Path, is_root: bool) -> Self {
        Self {
            dir,
            collection: Collection::new(),
            files: Vec::new(),
            interface: None,
            is_root,
        }
    }

    /// A new stage's body: its interface is triangulated again at its first step.
    pub fn new_stage(&mut self) {
        self.interface = None;
    }
}

impl VtkSeries<'_> {
    /// Writes step `index` (from 1) of `problem` at the dof vector `u`: the active cells
    /// with their fields and the interface of `body` (its level set in the problem's
    /// reference configuration) moved by u, both added to the series at `load.global`.
    pub fn write_step<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
        &mut self,
        problem: &Problem<'_, H, L>,
        body: &dyn LevelSet<3>,
        u: &[f64],
        load: StepLoad,
        index: usize,
    ) -> Result<(), OutputError> {
        self.write_step_with(problem, body, u, load, index, &ExtraFields::default())
    }

    /// As [`VtkSeries::write_step`], with `extra` scalar fields in the cells file (a
    /// nutrient's c per node, the necrotic cells).
    pub fn write_step_with<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
        &mut self,
        problem: &Problem<'_, H, L>,
        body: &dyn LevelSet<3>,
        u: &[f64],
        load: StepLoad,
        index: usize,
        extra: &ExtraFields,
    ) -> Result<(), OutputError> {
        let space = problem.space;
        let cells = problem.dofs.active_cells();
        let t = load.global;
        // Collective in a distributed run: every process takes part, rank 0 writes. The
        // problem's material maps its own (stage) load parameter to the whole growth.
        let fields = problem.cell_fields(u, load.stage)?;
        if !self.is_root {
            return Ok(());
        }
        let mut mesh = BackgroundMesh::new(space, cells)?;
        mesh.add_node_field(&Field::vector("u", problem.dofs.nodal_displacements(u)))?;
        let psi: Vec<f64> = (0..space.n_nodes()).map(|n| body.value(space.node_coords(n))).collect();
        mesh.add_node_field(&Field::scalar("psi", psi))?;
        let column = |f: &dyn Fn(&immergrow_solver::CellFields) -> f64| fields.iter().map(f).collect::<Vec<f64>>();
        mesh.add_cell_field(&Field::scalar("theta", column(&|c| c.theta)))?;
        mesh.add_cell_field(&Field::tensor(
            "sigma",
            fields
                .iter()
                .map(|c| {
                    let s = c.cauchy_stress;
                    [[s[0], s[1], s[2]], [s[3], s[4], s[5]], [s[6], s[7], s[8]]]
                })
                .collect(),
        ))?;
        mesh.add_cell_field(&Field::scalar("von_mises", column(&|c| c.von_mises)))?;
        mesh.add_cell_field(&Field::scalar("J", column(&|c| c.jacobian)))?;
        mesh.add_cell_field(&Field::scalar("J_g", column(&|c| c.growth_jacobian)))?;
        mesh.add_cell_field(&Field::scalar("J_e", column(&|c| c.elastic_jacobian)))?;
        for (name, values) in &extra.node {
            mesh.add_node_field(&Field::scalar(name, values.clone()))?;
        }
        for (name, values) in &extra.cell {
            mesh.add_cell_field(&Field::scalar(name, values.clone()))?;
        }
        let name = format!("cells_{index:04}.vtu");
        mesh.write(self.dir.join(&name))?;
        self.collection.push_part(t, 0, name.clone())?;
        self.files.push(name);

        // The deformed interface: triangles in the reference configuration moved by u_h.
        // The reference interface is the same for every step: triangulated once.
        if self.interface.is_none() {
            let grid = space.grid();
            let degree = space.degree().max(1);
            self.interface = Some(triangulate_interface_with(
                grid,
                problem.rules.cut_cells(),
                INTERFACE_SUBDIVISIONS,
                |cell| {
                    let (lo, hi) = grid.cell_box(cell);
                    body.restrict(lo, hi, degree)
                },
            )?);
        }
        let surface = self.interface.as_ref().expect("triangulated above");
        let displacement: Vec<[f64; 3]> = surface
            .points
            .iter()
            .map(|&x| problem.dofs.displacement_at(space, u, x).unwrap_or([0.0; 3]))
            .collect();
        let deformed: Vec<[f64; 3]> = surface
            .points
            .iter()
            .zip(&displacement)
            .map(|(x, d)| [x[0] + d[0], x[1] + d[1], x[2] + d[2]])
            .collect();
        let mut poly = PolyData::new(deformed)?;
        poly.set_triangles(surface.triangles.clone())?;
        poly.add_point_field(Field::vector("u", displacement))?;
        let name = format!("interface_{index:04}.vtp");
        poly.write(self.dir.join(&name))?;
        self.collection.push_part(t, 1, name.clone())?;
        self.files.push(name);
        Ok(())
    }
}

impl VtkSeries<'_> {
    /// The surface points at their deformed positions with the contact gap and pressure.
    pub fn write_contact(&mut self, report: &ContactReport, t: f64, index: usize) -> Result<(), OutputError> {
        let mut poly = PolyData::new(report.points.iter().map(|p| p.spatial_position).collect())?;
        poly.set_vertices(true);
        poly.add_point_field(Field::scalar(
            "nominal_pressure",
            report.points.iter().map(|p| p.nominal_pressure).collect(),
        ))?;
        poly.add_point_field(Field::scalar(
            "cauchy_pressure",
            report.points.iter().map(|p| p.cauchy_pressure).collect(),
        ))?;
        poly.add_point_field(Field::scalar("gap", report.points.iter().map(|p| p.gap).collect()))?;
        let name = format!("contact_{index:04}.vtp");
        poly.write(self.dir.join(&name))?;
        self.collection.push_part(t, 2, name.clone())?;
        self.files.push(name);
        Ok(())
    }
}

/// The quadrature points of the volume rules of `cells` (physical, reference configuration)
/// with their weights, and the surface points with normals when surface rules exist. In a
/// distributed run (`piece` = (rank, size)) every process writes its own cells' points as
/// `quadrature_points_<rank>.vtp` (and `surface_points_<rank>.vtp`); rank 0 lists them all.
/// With `growth`, the volume points also carry an evolving law's `theta` and `J_g`.
pub fn write_quadrature_points(
    rules: &CellRules<3>,
    cells: &[usize],
    dir: &Path,
    piece: Option<(usize, usize)>,
    files: &mut Vec<String>,
    growth: Option<&PointGrowth<'_>>,
) -> Result<(), OutputError> {
    let name = |base: &str, rank: usize| match piece {
        Some(_) => format!("{base}_{rank}.vtp"),
        None => format!("{base}.vtp"),
    };
    let (rank, size) = piece.unwrap_or((0, 1));
    let mut list = |base: &str| {
        if rank == 0 {
            files.extend((0..size).map(|r| name(base, r)));
        }
    };
    let grid = rules.grid();
    let (mut points, mut weights) = (Vec::new(), Vec::new());
    for &cell in cells {
        let rule = rules.volume(cell);
        for (q, w) in rule.weights.iter().enumerate() {
            points.push(grid.to_physical(
                cell,
                [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]],
            ));
            weights.push(rule.scale * w);
        }
    }
    let n_points = points.len();
    let mut poly = PolyData::new(points)?;
    poly.set_vertices(true);
    poly.add_point_field(Field::scalar("weight", weights))?;
    if let Some(g) = growth.filter(|g| g.history.cells() == cells && g.history.n_points() == n_points) {
        let committed = g.history.committed();
        let v = g.history.variables();
        let theta: Vec<f64> = (0..n_points).map(|p| committed[p * v]).collect();
        let jg: Vec<f64> = theta.iter().map(|t| if g.isotropic { t.powi(3) } else { *t }).collect();
        poly.add_point_field(Field::scalar("theta", theta))?;
        poly.add_point_field(Field::scalar("J_g", jg))?;
    }
    poly.write(dir.join(name("quadrature_points", rank)))?;
    list("quadrature_points");
    if rules.has_surface() {
        let (mut points, mut weights, mut normals) = (Vec::new(), Vec::new(), Vec::new());
        for &cell in rules
            .cut_cells()
            .iter()
            .filter(|c| piece.is_none() || cells.binary_search(c).is_ok())
        {
            let rule = rules.surface(cell);
            for (q, w) in rule.weights.iter().enumerate() {
                points.push(grid.to_physical(
                    cell,
                    [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]],
                ));
                weights.push(*w);
                normals.push([rule.normals[3 * q], rule.normals[3 * q + 1], rule.normals[3 * q + 2]]);
            }
        }
        let mut poly = PolyData::new(points)?;
        poly.set_vertices(true);
        poly.add_point_field(Field::scalar("weight", weights))?;
        poly.add_point_field(Field::vector("normal", normals))?;
        poly.write(dir.join(name("surface_points", rank)))?;
        list("surface_points");
    }
    Ok(())
}
