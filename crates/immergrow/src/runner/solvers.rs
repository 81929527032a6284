//! The linear solver a scene asks for (`[solver] linear`, `[solver.petsc]`).

use super::setup::StageSetup;
use super::RunError;
use crate::scene::{LinearMethod, Scene};
use immergrow_material::{GrowthLaw, Hyperelastic};
use immergrow_mesh::LagrangeSpace;
use immergrow_solver::{
    AutoSolver, CgSolver, CholeskySolver, DofMap, GeometricMultigrid, LinearSolver, LuSolver, MultigridOptions,
    Ordering, Problem,
};

/// The linear solver of `[solver] linear` for the stage's `problem`.
pub(super) fn linear_solver<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
    scene: &Scene,
    space: &LagrangeSpace<3>,
    setup: &StageSetup<H>,
    problem: &Problem<'_, H, L>,
) -> Result<Box<dyn LinearSolver>, RunError> {
    let dofs = &setup.dofs;
    let row_starts = setup.partition.as_ref().map(|p| p.row_starts(space, dofs));
    let symmetric = problem.is_symmetric();
    let couplings = problem.extra_couplings();
    let nd = || {
        Ordering::Custom(immergrow_solver::ordering::nested_dissection_with(
            space, dofs, couplings,
        ))
    };
    Ok(match scene.solver.linear {
        LinearMethod::Auto if symmetric => {
            let mut auto = AutoSolver::new(nd()).with_factor_precision(scene.solver.factor_precision);
            auto.reuse_factor = scene.solver.reuse_factor;
            Box::new(auto)
        }
        LinearMethod::Auto | LinearMethod::Lu => Box::new(LuSolver::default()),
        LinearMethod::Cholesky => {
            let mut cholesky = CholeskySolver::new(nd());
            cholesky.precision = scene.solver.factor_precision;
            Box::new(cholesky)
        }
        LinearMethod::Cg => Box::new(CgSolver::default()),
        LinearMethod::Petsc => petsc_solver(scene, space, dofs, row_starts, symmetric)?,
        LinearMethod::Multigrid => {
            if row_starts.is_some() {
                return Err(RunError::Unsupported {
                    key: "solver.linear",
                    reason: "\"multigrid\" runs on one process; use \"petsc\" under mpirun".into(),
                });
            }
            Box::new(
                GeometricMultigrid::new(space, dofs, MultigridOptions::for_degree(space.degree()))
                    .map_err(|e| RunError::setting("solver.linear", e))?,
            )
        }
    })
}

/// The PETSc backend of `[solver.petsc]`, with the node coordinates for GAMG's rigid-body
/// modes; for distributed assembly when the ranks' `row_starts` are given.
#[cfg(feature = "petsc")]
fn petsc_solver(
    scene: &Scene,
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    row_starts: Option<Vec<usize>>,
    symmetric: bool,
) -> Result<Box<dyn LinearSolver>, RunError> {
    use crate::scene::PetscPreconditioner;
    use immergrow_petsc::{PetscConfig, PetscSolver, Preconditioner};
    let p = &scene.solver.petsc;
    let config = PetscConfig {
        preconditioner: match p.preconditioner {
            PetscPreconditioner::Gamg => Preconditioner::Gamg,
            PetscPreconditioner::Hypre => Preconditioner::Hypre,
            PetscPreconditioner::Mumps => Preconditioner::Mumps,
        },
        rtol: p.rtol,
        max_iterations: p.max_iterations,
        reuse_factor: p.reuse_factor,
        options: p.options.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
    };
    let coordinates = dofs.active_nodes().iter().map(|&n| space.node_coords(n)).collect();
    let solver = match row_starts {
        Some(starts) => PetscSolver::distributed(config, Some(coordinates), starts, symmetric),
        None => PetscSolver::new(config, Some(coordinates)),
    }
    .map_err(|e| RunError::setting("solver.petsc", e))?;
    Ok(Box::new(solver))
}

#[cfg(not(feature = "petsc"))]
fn petsc_solver(
    _: &Scene,
    _: &LagrangeSpace<3>,
    _: &DofMap,
    _: Option<Vec<usize>>,
    _: bool,
) -> Result<Box<dyn LinearSolver>, RunError> {
    Err(RunError::Unsupported {
        key: "solver.linear",
        reason: "\"petsc\" needs immergrow built with the `petsc` feature (cargo build --features petsc; \
                 PETSc and MPI installed)"
            .into(),
    })
}
