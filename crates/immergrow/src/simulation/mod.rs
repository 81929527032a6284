//! An owning simulation: the grid, the body, its cut-cell rules, the dofs, the material and
//! the terms in one value that can be stored and returned, with a scene's defaults for what
//! is not set ([`SimulationBuilder`]), solved by [`Simulation::solve`] (or with VTK output by
//! [`Simulation::solve_with_output`]).
//!
//! Underneath it are the borrowing pieces: [`Simulation::problem`] is the
//! [`Problem`] a program composing its own solve uses (with [`Newton`], its own linear
//! solver, its own observer). The walk-through is docs/guide.md, section 4.

mod builder;

pub use builder::SimulationBuilder;

use crate::output::{OutputError, StepLoad, VtkSeries};
use crate::scene::BodyLevelSet;
use immergrow_geometry::{CellRules, LevelSet};
use immergrow_material::{GrowthLaw, GrowthMaterial, GrowthState, Hyperelastic};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{
    ContactReport, ContactTerm, Dilatation, DirichletMethod, DofMap, EmbeddedDirichlet, GrowthHistory, LoadPosition,
    Newton, NewtonOptions, NewtonResult, ProbeValues, Problem, SolverError, StepObserver, StepRecord, SurfaceLoad,
};
use std::path::Path;

/// Why a simulation could not be built, solved or written.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// The grid or its space (a degree the mesh does not have).
    #[error("mesh: {0}")]
    Mesh(#[from] immergrow_mesh::MeshError),
    /// The body or its cut-cell rules.
    #[error("geometry: {0}")]
    Geometry(#[from] immergrow_geometry::GeometryError),
    /// The cut-cell rule.
    #[error("quadrature: {0}")]
    Quadrature(#[from] immergrow_quadrature::QuadratureError),
    /// The elastic law (no stiffness at rest).
    #[error("material: {0}")]
    Material(#[from] immergrow_material::MaterialError),
    /// The contact law's parameters.
    #[error("contact: {0}")]
    Contact(#[from] immergrow_contact::ContactError),
    /// Assembly or Newton (the dofs, a term's parameter, no convergence).
    #[error("solver: {0}")]
    Solver(#[from] SolverError),
    /// Writing the output.
    #[error("output: {0}")]
    Output(#[from] OutputError),
    /// A setting outside what the simulation supports.
    #[error("{name} = {value}: {reason}")]
    Setting {
        /// The builder's setting.
        name: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The body (f > 0) covers no cell of the grid.
    #[error("the body covers no cell of the grid [{min:?}, {max:?}]: nothing to solve")]
    EmptyBody {
        /// The grid's lower corner (length).
        min: [f64; 3],
        /// The grid's upper corner (length).
        max: [f64; 3],
    },
}

/// g(X, t) of an embedded displacement condition, with its method.
pub(crate) struct SurfaceCondition {
    method: DirichletMethod,
    penalty: f64,
    displacement: Box<dyn Fn([f64; 3], f64) -> [f64; 3] + Sync + Send>,
}

/// A built simulation: it owns everything its [`Problem`] borrows.
pub struct Simulation<H, L> {
    space: LagrangeSpace<3>,
    body: BodyLevelSet,
    rules: CellRules<3>,
    dofs: DofMap,
    symmetry: Vec<String>,
    material: GrowthMaterial<H, L>,
    dilatation: Dilatation,
    ghost: Option<GhostPenalty>,
    alpha: Option<f64>,
    loads: Vec<Box<dyn SurfaceLoad + Send>>,
    contact: Option<ContactTerm>,
    /// The augmented Lagrangian's penetration tolerance and updates per step.
    uzawa: Option<(f64, usize)>,
    surface: Option<SurfaceCondition>,
    initial_state: Option<GrowthState>,
    /// The growth history of an evolving law.
    history: Option<GrowthHistory>,
    /// T of an evolving law's time (0, T].
    time_scale: Option<f64>,
    options: NewtonOptions,
}

impl<H, L> Simulation<H, L>
where
    H: Hyperelastic + Sync,
    L: GrowthLaw + Sync,
{
    /// A simulation of `body` (a level set, f > 0 inside) on `grid`, of the elastic law
    /// `elastic` growing by `growth`; everything else takes a scene's default until set on
    /// the builder.
    pub fn builder(grid: Grid<3>, body: impl LevelSet<3> + 'static, elastic: H, growth: L) -> SimulationBuilder<H, L> {
        SimulationBuilder::new(grid, body, elastic, growth)
    }

    /// The problem: assembly of every term on the owned pieces. It builds the sparsity
    /// pattern, so keep it while it is used rather than calling this per evaluation.
    pub fn problem(&self) -> Result<Problem<'_, H, L>, SolverError> {
        self.problem_on(&self.dofs, self.ghost.as_ref())
    }

    /// The problem with every term on the dofs `dofs` (the owned ones, or the same active
    /// nodes without constraints) and its ghost penalty.
    fn problem_on<'p>(
        &'p self,
        dofs: &'p DofMap,
        ghost: Option<&'p GhostPenalty>,
    ) -> Result<Problem<'p, H, L>, SolverError> {
        let mut problem =
            Problem::new(&self.space, &self.rules, dofs, &self.material)?.with_dilatation(self.dilatation);
        if let Some(state) = &self.initial_state {
            problem = problem.with_initial_growth_state(*state);
        }
        if let Some(history) = &self.history {
            problem = problem.with_growth_history(history)?;
        }
        if let Some(end_time) = self.time_scale {
            problem = problem.with_time_scale(end_time)?;
        }
        if let Some(ghost) = ghost {
            problem = problem.with_constant_form(ghost)?;
        }
        if let Some(alpha) = self.alpha {
            problem = problem.with_fictitious_material(alpha)?;
        }
        if let Some(c) = &self.surface {
            problem = problem.with_embedded_dirichlet(EmbeddedDirichlet {
                method: c.method,
                penalty: c.penalty,
                displacement: c.displacement.as_ref(),
            })?;
        }
        for load in &self.loads {
            problem = problem.with_surface_load(load.as_ref())?;
        }
        if let Some(contact) = &self.contact {
            problem = problem.with_surface_load(contact)?;
        }
        Ok(problem)
    }

    /// Solves the load steps from u = 0 to t = 1 with the default linear solver, the
    /// multiplier updates of the augmented Lagrangian when asked for.
    pub fn solve(&self) -> Result<NewtonResult, SimulationError> {
        self.solve_observed(&mut |_, _, _| {})
    }

    /// As [`Simulation::solve`], calling `observer` after every converged (sub-)step with its
    /// record, the dof vector and the load position reached.
    pub fn solve_observed(&self, observer: StepObserver<'_>) -> Result<NewtonResult, SimulationError> {
        self.reset_history();
        let problem = self.problem()?;
        let newton = Newton::new(&problem, self.options).observer(observer);
        let result = match (&self.contact, self.uzawa) {
            (Some(term), Some((tolerance, max_updates))) => {
                let mut uzawa = term.augment(tolerance, max_updates);
                let mut update = |u: &[f64]| uzawa.update(&problem, u);
                newton.augmented(&mut update).run()
            }
            _ => newton.run(),
        };
        Ok(result?)
    }

    /// Solves as [`Simulation::solve`] and writes every converged step into `dir` as
    /// `immergrow run` does (docs/output.md): the cells with their fields, the moved
    /// interface, the contact points, and `steps.pvd`. Files written before a failure stay.
    pub fn solve_with_output(&self, dir: &Path) -> Result<NewtonResult, SimulationError> {
        self.solve_with_output_observed(dir, &mut |_, _, _| {})
    }

    /// As [`Simulation::solve_with_output`], calling `observer` after each step's files are
    /// written (as [`Simulation::solve_observed`]).
    pub fn solve_with_output_observed(
        &self,
        dir: &Path,
        observer: StepObserver<'_>,
    ) -> Result<NewtonResult, SimulationError> {
        std::fs::create_dir_all(dir).map_err(|source| {
            OutputError::Io(immergrow_io::IoError::Write {
                path: dir.to_path_buf(),
                source,
            })
        })?;
        self.reset_history();
        let problem = self.problem()?;
        let mut series = VtkSeries::new(dir, true);
        let mut failure: Option<SimulationError> = None;
        let mut index = 0;
        let mut write = |record: &StepRecord, u: &[f64], position: &LoadPosition| {
            if failure.is_some() {
                return;
            }
            index += 1;
            if let Err(e) = self.write_step(&problem, &mut series, record.t, u, index, dir) {
                failure = Some(e);
            }
            observer(record, u, position);
        };
        let newton = Newton::new(&problem, self.options).observer(&mut write);
        let result = match (&self.contact, self.uzawa) {
            (Some(term), Some((tolerance, max_updates))) => {
                let mut uzawa = term.augment(tolerance, max_updates);
                let mut update = |u: &[f64]| uzawa.update(&problem, u);
                newton.augmented(&mut update).run()
            }
            _ => newton.run(),
        };
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(result?)
    }

    /// An evolving law's states back at the initial state: every solve runs from t = 0.
    fn reset_history(&self) {
        if let Some(history) = &self.history {
            history.reset();
        }
    }

    fn write_step(
        &self,
        problem: &Problem<'_, H, L>,
        series: &mut VtkSeries<'_>,
        t: f64,
        u: &[f64],
        index: usize,
        dir: &Path,
    ) -> Result<(), SimulationError> {
        let load = StepLoad { stage: t, global: t };
        series.write_step(problem, &self.body, u, load, index)?;
        if let Some(contact) = &self.contact {
            series.write_contact(&contact.report(problem, u)?, t, index)?;
        }
        series
            .collection
            .write(dir.join("steps.pvd"))
            .map_err(OutputError::from)?;
        Ok(())
    }

    /// The force the constraints (fixed faces and symmetry planes) exert on the body at the
    /// dof vector `u` and load parameter `t`, summed per component (force): the residual of
    /// the same problem without constraints, f_int − f_ext, at the constrained dofs. With
    /// every term in equilibrium it balances the applied surface loads and contact forces.
    pub fn reaction(&self, u: &[f64], t: f64) -> Result<[f64; 3], SimulationError> {
        // The same active nodes, numbered alike (constraints only mark dofs).
        let free_dofs = DofMap::new(&self.space, &self.rules, &[])?;
        let free_ghost = match &self.ghost {
            Some(g) => Some(GhostPenalty::new(
                &self.space,
                &free_dofs,
                &self.rules,
                g.gamma(),
                g.mu(),
            )?),
            None => None,
        };
        let free = self.problem_on(&free_dofs, free_ghost.as_ref())?;
        let residual = free.residual(u, t, 0.0)?;
        let mut reaction = [0.0; 3];
        for (d, r) in residual.iter().enumerate() {
            if self.dofs.is_constrained(d) {
                reaction[d % 3] += r;
            }
        }
        Ok(reaction)
    }

    /// The displacement at the reference point `x` of the body, from the dof vector `u`
    /// (`None` outside the active cells).
    pub fn displacement_at(&self, u: &[f64], x: [f64; 3]) -> Option<[f64; 3]> {
        self.dofs.displacement_at(&self.space, u, x)
    }

    /// Displacement, ϑ, Cauchy stress and J at the reference point `x` of the body at the
    /// end of the growth (t = 1), from the dof vector `u` (`None` outside the active cells).
    pub fn probe(&self, u: &[f64], x: [f64; 3]) -> Result<Option<ProbeValues>, SimulationError> {
        Ok(self.problem()?.probe(u, 1.0, x)?)
    }

    /// The contact forces, gaps and pressures at `u` (`None` without obstacles).
    pub fn contact_report(&self, u: &[f64]) -> Result<Option<ContactReport>, SimulationError> {
        let Some(contact) = &self.contact else { return Ok(None) };
        Ok(Some(contact.report(&self.problem()?, u)?))
    }

    /// The displacement space on the grid.
    pub fn space(&self) -> &LagrangeSpace<3> {
        &self.space
    }

    /// The body as the rules were built from (its interpolation, or the level set itself).
    pub fn body(&self) -> &dyn LevelSet<3> {
        &self.body
    }

    /// The cut-cell rules.
    pub fn rules(&self) -> &CellRules<3> {
        &self.rules
    }

    /// The unknowns: active nodes and constraints.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// The material (elastic law, growth law, energy convention).
    pub fn material(&self) -> &GrowthMaterial<H, L> {
        &self.material
    }

    /// The dilatation element in use (after `auto` was resolved).
    pub fn dilatation(&self) -> Dilatation {
        self.dilatation
    }

    /// The growth history of an evolving law (`None` for prescribed growth).
    pub fn growth_history(&self) -> Option<&GrowthHistory> {
        self.history.as_ref()
    }

    /// The contact term (`None` without obstacles).
    pub fn contact(&self) -> Option<&ContactTerm> {
        self.contact.as_ref()
    }

    /// Newton's settings.
    pub fn options(&self) -> &NewtonOptions {
        &self.options
    }

    /// Changes Newton's settings of later solves.
    pub fn set_options(&mut self, options: NewtonOptions) {
        self.options = options;
    }

    /// The symmetry faces.
    pub fn symmetry_faces(&self) -> &[String] {
        &self.symmetry
    }
}
