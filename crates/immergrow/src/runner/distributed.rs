//! A run on several processes (`mpirun` with `linear = "petsc"`): the processes, the
//! agreement of their results, the classification shared between them and the sums over them.

use super::RunError;
#[cfg(feature = "petsc")]
use crate::scene::LinearMethod;
use crate::scene::{BodyLevelSet, Scene};
use immergrow_geometry::{CellKind, CellRules};
use immergrow_solver::{Communicator, SlabPartition, SolverError};

/// A distributed run supports neither staged growth nor contact yet.
pub(super) fn check_supported(scene: &Scene, comm: Option<&dyn Communicator>) -> Result<(), RunError> {
    if let Some(c) = comm {
        if scene.stages.count > 1 || scene.contact.is_some() || scene.growth.law.is_evolving() {
            return Err(RunError::Unsupported {
                key: "solver.linear",
                reason: format!(
                    "a distributed run ({} processes) supports neither staged growth, contact nor an evolving \
                     growth law yet; run them in one process",
                    c.size()
                ),
            });
        }
    }
    Ok(())
}

/// The processes of a distributed run: PETSc's world when the scene asks for PETSc and
/// `mpirun` started more than one rank; `None` for a run in one process.
#[cfg(feature = "petsc")]
pub(super) fn distribution(scene: &Scene) -> Result<Option<Box<dyn Communicator>>, RunError> {
    if scene.solver.linear != LinearMethod::Petsc {
        return Ok(None);
    }
    let comm = immergrow_petsc::PetscCommunicator::world().map_err(|e| RunError::setting("solver.linear", e))?;
    Ok((comm.size() > 1).then(|| Box::new(comm) as Box<dyn Communicator>))
}

#[cfg(not(feature = "petsc"))]
pub(super) fn distribution(_: &Scene) -> Result<Option<Box<dyn Communicator>>, RunError> {
    Ok(None)
}

/// A rank-local result made collective: when any rank failed, every rank fails, with its
/// own error or with [`SolverError::OtherProcess`], so that no rank goes on alone into a
/// collective call.
pub(super) fn agree<T>(comm: &dyn Communicator, result: Result<T, RunError>) -> Result<T, RunError> {
    let mut failed = [f64::from(u8::from(result.is_err()))];
    comm.sum(&mut failed)?;
    match result {
        Ok(_) if failed[0] > 0.0 => Err(SolverError::OtherProcess { smaller_step: false }.into()),
        other => other,
    }
}

/// The classification of every cell in a distributed run: each process classifies an equal
/// share of the cell layers, and the shares are summed (as codes 0 outside, 1 inside, 2 cut).
pub(super) fn classification(
    scene: &Scene,
    body: &BodyLevelSet,
    grid: &immergrow_mesh::Grid<3>,
    comm: &dyn Communicator,
) -> Result<Vec<CellKind>, RunError> {
    let [nx, ny, nz] = grid.cells_per_axis();
    let (rank, size) = (comm.rank(), comm.size());
    let layers = rank * nz / size..(rank + 1) * nz / size;
    let cells = layers.start * nx * ny..layers.end * nx * ny;
    let mut codes = vec![0.0; grid.n_cells()];
    let own = agree(comm, scene.cell_kinds_in(body, cells.clone()).map_err(RunError::from))?;
    for (code, kind) in codes[cells].iter_mut().zip(own) {
        *code = match kind {
            CellKind::Outside => 0.0,
            CellKind::Inside => 1.0,
            CellKind::Cut => 2.0,
        };
    }
    comm.sum(&mut codes)?;
    Ok(codes
        .iter()
        .map(|&c| match c as u8 {
            1 => CellKind::Inside,
            2 => CellKind::Cut,
            _ => CellKind::Outside,
        })
        .collect())
}

/// The active cells of a distributed run: inside cells, and the cut cells whose rule is not
/// empty on the process that built it (a sum over processes).
pub(super) fn active_cells(
    rules: &CellRules<3>,
    partition: &SlabPartition,
    comm: &dyn Communicator,
) -> Result<Vec<usize>, RunError> {
    let cut = rules.cut_cells();
    let mut non_empty: Vec<f64> = cut
        .iter()
        .map(|&c| f64::from(u8::from(partition.owns_cell(c) && !rules.volume(c).is_empty())))
        .collect();
    comm.sum(&mut non_empty)?;
    let mut next_cut = 0;
    Ok(rules
        .active_cells()
        .filter(|&cell| {
            if rules.kinds()[cell] == CellKind::Inside {
                return true;
            }
            // Cut: the active cells and the cut cells both ascend.
            while cut[next_cut] < cell {
                next_cut += 1;
            }
            non_empty[next_cut] > 0.0
        })
        .collect())
}

/// The reference volume of the body: the measure of the volume rules of the cells `cells`
/// (all active cells, or a process's), summed over the processes of a distributed run.
pub(super) fn reference_volume(
    rules: &CellRules<3>,
    cells: &[usize],
    comm: Option<&dyn Communicator>,
) -> Result<f64, RunError> {
    let Some(comm) = comm else {
        return Ok(rules.total_volume());
    };
    let mut volume = [cells.iter().map(|&c| rules.volume(c).measure()).sum::<f64>()];
    comm.sum(&mut volume)?;
    Ok(volume[0])
}
