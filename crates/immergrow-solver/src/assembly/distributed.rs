//! A process's part of a distributed problem (a slab of cells, [`Problem::new_partitioned`])
//! and the sums over the processes: residuals, cell fields, probes and any vector.

use super::driver::LocalAssembly;
use super::postprocess::{CellFields, ProbeValues};
use super::{Assembled, Problem};
use crate::partition::{Communicator, SlabPartition};
use crate::{DofMap, SolverError};
use immergrow_geometry::CellRules;
use immergrow_material::{GrowthLaw, GrowthMaterial, Hyperelastic};
use immergrow_mesh::LagrangeSpace;

/// Values of a [`ProbeValues`] packed for a sum over processes: found flag, cell,
/// displacement, ϑ, σ, J.
const PROBE_VALUES: usize = 16;

impl ProbeValues {
    fn to_array(self) -> Vec<f64> {
        let mut v = vec![1.0, self.cell as f64];
        v.extend(self.displacement);
        v.push(self.theta);
        v.extend(self.cauchy_stress.iter().flatten());
        v.push(self.jacobian);
        v
    }

    /// `None` when no process found the point (flag 0).
    fn from_array(v: &[f64]) -> Option<Self> {
        if v[0] == 0.0 {
            return None;
        }
        let mut cauchy_stress = [[0.0; 3]; 3];
        for (r, row) in cauchy_stress.iter_mut().enumerate() {
            row.copy_from_slice(&v[6 + 3 * r..9 + 3 * r]);
        }
        Some(Self {
            cell: v[1] as usize,
            displacement: [v[2], v[3], v[4]],
            theta: v[5],
            cauchy_stress,
            jacobian: v[15],
        })
    }
}

/// Values of a [`CellFields`] packed for a sum over processes (all but the cell index).
const CELL_FIELD_VALUES: usize = 16;

impl CellFields {
    fn to_array(self) -> [f64; CELL_FIELD_VALUES] {
        let mut v = [0.0; CELL_FIELD_VALUES];
        v[0] = self.volume;
        v[1] = self.deformed_volume;
        v[2] = self.theta;
        v[3..12].copy_from_slice(&self.cauchy_stress);
        v[12] = self.von_mises;
        v[13] = self.jacobian;
        v[14] = self.growth_jacobian;
        v[15] = self.elastic_jacobian;
        v
    }

    fn from_array(cell: usize, v: &[f64]) -> Self {
        let mut cauchy_stress = [0.0; 9];
        cauchy_stress.copy_from_slice(&v[3..12]);
        Self {
            cell,
            volume: v[0],
            deformed_volume: v[1],
            theta: v[2],
            cauchy_stress,
            von_mises: v[12],
            jacobian: v[13],
            growth_jacobian: v[14],
            elastic_jacobian: v[15],
        }
    }
}

impl<'a, H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'a, H, L> {
    /// The part of a distributed problem assembled by one process: the active cells of the
    /// process's slab in `partition` (its pattern holds only their couplings). Residuals, the growth predictor's
    /// right-hand side, cell fields, probes and L² errors are then summed over the processes
    /// of `comm` (every process gets the whole vector), while the tangent holds only this
    /// process's contributions, in the global numbering, to be summed by a distributed linear
    /// solver. A failure on one process is a failure on all.
    ///
    /// A constant form added later ([`Problem::with_constant_form`]) must hold this process's
    /// part only; surface loads and staged growth (a reference map) are not supported in a
    /// distributed run.
    pub fn new_partitioned(
        space: &'a LagrangeSpace<3>,
        rules: &'a CellRules<3>,
        dofs: &'a DofMap,
        material: &'a GrowthMaterial<H, L>,
        partition: &SlabPartition,
        comm: &'a dyn Communicator,
    ) -> Result<Self, SolverError> {
        let empty = crate::pattern::for_cells(space, dofs, &[], std::iter::empty())?;
        Self::with_pattern(space, rules, dofs, material, empty)?.partitioned(partition, comm)
    }

    fn partitioned(mut self, partition: &SlabPartition, comm: &'a dyn Communicator) -> Result<Self, SolverError> {
        if partition.size() != comm.size() || partition.rank() != comm.rank() {
            return Err(SolverError::Inconsistent(format!(
                "partition of rank {} of {} used on rank {} of {}",
                partition.rank(),
                partition.size(),
                comm.rank(),
                comm.size()
            )));
        }
        let cells: Vec<usize> = self
            .dofs
            .active_cells()
            .iter()
            .copied()
            .filter(|&c| partition.owns_cell(c))
            .collect();
        let constrained = self.own_constrained_dofs(partition);
        self.pattern = crate::pattern::for_cells(self.space, self.dofs, &cells, std::iter::empty())?;
        if !self.surface_offsets.is_empty() {
            self.surface_offsets = std::iter::once(0)
                .chain(cells.iter().scan(0, |sum, &cell| {
                    *sum += self.rules.surface(cell).len();
                    Some(*sum)
                }))
                .collect();
        }
        self.own_cells = Some(cells);
        self.own_constrained = Some(constrained);
        self.comm = Some(comm);
        Ok(self)
    }

    /// The constrained dofs whose unit diagonal the process of `partition` sets: each is set
    /// once, by the process of the first active cell holding its node.
    fn own_constrained_dofs(&self, partition: &SlabPartition) -> Vec<usize> {
        let mut first_cell = vec![usize::MAX; self.dofs.active_nodes().len()];
        let mut nodes = vec![0; self.space.basis().n_local()];
        for &cell in self.dofs.active_cells() {
            self.space.cell_nodes(cell, &mut nodes);
            for &node in &nodes {
                let rank = self.dofs.node_rank(node);
                if let Some(first) = first_cell.get_mut(rank).filter(|f| **f == usize::MAX) {
                    *first = cell;
                }
            }
        }
        (0..self.dofs.n_dofs())
            .filter(|&d| self.dofs.is_constrained(d) && partition.owns_cell(first_cell[d / 3]))
            .collect()
    }

    /// The constrained dofs whose unit diagonal this process sets.
    pub(super) fn constrained_diagonal(&self) -> Box<dyn Iterator<Item = usize> + '_> {
        match &self.own_constrained {
            Some(list) => Box::new(list.iter().copied()),
            None => Box::new((0..self.dofs.n_dofs()).filter(|&d| self.dofs.is_constrained(d))),
        }
    }

    /// Sums a process's part `local` (of `len` entries) over the processes of a distributed
    /// run, and passes it through otherwise. A failure on any process fails every process
    /// (with its own error, or [`SolverError::OtherProcess`]), so that all take the same path.
    pub(crate) fn sum_over_processes(
        &self,
        local: Result<Vec<f64>, SolverError>,
        len: usize,
    ) -> Result<Vec<f64>, SolverError> {
        let Some(comm) = self.comm else { return local };
        let (mut values, error) = match local {
            Ok(v) if v.len() == len => (v, None),
            Ok(v) => (
                vec![0.0; len],
                Some(SolverError::Inconsistent(format!(
                    "{} entries to sum, {len} expected",
                    v.len()
                ))),
            ),
            Err(e) => (vec![0.0; len], Some(e)),
        };
        let smaller_step = error.as_ref().is_some_and(|e| e.calls_for_smaller_step());
        values.push(f64::from(u8::from(smaller_step)));
        values.push(f64::from(u8::from(error.is_some() && !smaller_step)));
        comm.sum(&mut values)?;
        let hard = values.pop().unwrap_or(0.0) > 0.0;
        let smaller = values.pop().unwrap_or(0.0) > 0.0;
        match error {
            // Its own error, unless it asks for a smaller step where another process failed hard.
            Some(e) if !hard || !e.calls_for_smaller_step() => Err(e),
            _ if hard => Err(SolverError::OtherProcess { smaller_step: false }),
            _ if smaller => Err(SolverError::OtherProcess { smaller_step: true }),
            _ => Ok(values),
        }
    }

    /// The assembly of a distributed run from this process's part: the residual and the
    /// per-dof sums of |contributions| summed over the processes in one call, the tangent
    /// this process's part.
    pub(super) fn sum_assembly(&self, local: Result<LocalAssembly, SolverError>) -> Result<Assembled, SolverError> {
        let n = self.dofs.n_dofs();
        let (packed, tangent) = match local {
            Ok(a) => {
                let mut packed = a.residual;
                packed.extend(a.magnitudes);
                (Ok(packed), a.tangent)
            }
            Err(e) => (Err(e), None),
        };
        let mut packed = self.sum_over_processes(packed, 2 * n)?;
        let magnitudes = packed.split_off(n);
        Ok(Assembled {
            residual: packed,
            force_scale: super::driver::norm(&magnitudes),
            tangent,
        })
    }

    /// Every active cell's fields, from the process that owns it.
    pub(super) fn gather_cell_fields(
        &self,
        local: Result<Vec<CellFields>, SolverError>,
    ) -> Result<Vec<CellFields>, SolverError> {
        let active = self.dofs.active_cells();
        let packed = local.map(|fields| {
            let mut packed = vec![0.0; CELL_FIELD_VALUES * active.len()];
            for f in fields {
                let i = active.partition_point(|&c| c < f.cell);
                packed[CELL_FIELD_VALUES * i..CELL_FIELD_VALUES * (i + 1)].copy_from_slice(&f.to_array());
            }
            packed
        });
        let packed = self.sum_over_processes(packed, CELL_FIELD_VALUES * active.len())?;
        Ok(active
            .iter()
            .zip(packed.chunks_exact(CELL_FIELD_VALUES))
            .map(|(&cell, v)| CellFields::from_array(cell, v))
            .collect())
    }

    /// A probe from the process that owns its cell (one cell is found, the same everywhere).
    pub(super) fn gather_probe(
        &self,
        local: Result<Option<ProbeValues>, SolverError>,
    ) -> Result<Option<ProbeValues>, SolverError> {
        let packed = local.map(|found| found.map_or_else(|| vec![0.0; PROBE_VALUES], |p| p.to_array()));
        let packed = self.sum_over_processes(packed, PROBE_VALUES)?;
        Ok(ProbeValues::from_array(&packed))
    }
}
