//! Post-processing of a solution: cell averages of the output fields, the solution at a
//! point (probes) and the L² error against a reference displacement.

use super::cell_values::{PointRule, QuadraturePoint};
use super::{Evaluation, Problem};
use crate::dilatation::{projected_gradient, Dilatation, PointTerms};
use crate::history::StatePoint;
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic, MaterialPointResponse};
use nalgebra::Matrix3;
use rayon::prelude::*;

#[cfg(doc)]
use crate::DofMap;

/// The solution at one point (see [`Problem::probe`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeValues {
    /// Background cell holding the point.
    pub cell: usize,
    /// Displacement u (length).
    pub displacement: [f64; 3],
    /// Growth variable ϑ.
    pub theta: f64,
    /// Cauchy stress σ (stress).
    pub cauchy_stress: [[f64; 3]; 3],
    /// J = det F.
    pub jacobian: f64,
}

/// Cell averages of the output fields (see docs/output.md), over the body's quadrature points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellFields {
    /// Background cell index.
    pub cell: usize,
    /// Volume of cell ∩ body (length³).
    pub volume: f64,
    /// Deformed volume ∫ J dV (length³).
    pub deformed_volume: f64,
    /// Growth variable ϑ (first growth variable).
    pub theta: f64,
    /// Cauchy stress σ = P Fᵀ / J (stress), row-major.
    pub cauchy_stress: [f64; 9],
    /// von Mises stress √(3/2 s:s), s = dev σ (stress).
    pub von_mises: f64,
    /// J = det F.
    pub jacobian: f64,
    /// J_g = det F_g.
    pub growth_jacobian: f64,
    /// Jₑ = J / J_g.
    pub elastic_jacobian: f64,
}

impl CellFields {
    /// Zero sums for `cell`.
    fn zero(cell: usize) -> Self {
        Self {
            cell,
            volume: 0.0,
            deformed_volume: 0.0,
            theta: 0.0,
            cauchy_stress: [0.0; 9],
            von_mises: 0.0,
            jacobian: 0.0,
            growth_jacobian: 0.0,
            elastic_jacobian: 0.0,
        }
    }

    /// Adds a point of weight `w` with deformation gradient `f` (det F = `j`, the total J
    /// `j_total` of staged growth), the material response `resp` and the first
    /// Piola–Kirchhoff stress `p` of the element.
    fn add_point(
        &mut self,
        w: f64,
        f: &Matrix3<f64>,
        j: f64,
        j_total: f64,
        resp: &MaterialPointResponse,
        p: &Matrix3<f64>,
    ) {
        let sigma = p * f.transpose() / j;
        let s = sigma - Matrix3::identity() * (sigma.trace() / 3.0);
        self.volume += w;
        self.deformed_volume += w * j;
        self.theta += w * resp.state.growth_tensor.variables().first().copied().unwrap_or(1.0);
        for r in 0..3 {
            for c in 0..3 {
                self.cauchy_stress[3 * r + c] += w * sigma[(r, c)];
            }
        }
        self.von_mises += w * (1.5 * s.component_mul(&s).sum()).sqrt();
        self.jacobian += w * j_total;
        self.growth_jacobian += w * resp.state.growth_tensor.jacobian();
        self.elastic_jacobian += w * resp.elastic_jacobian;
    }

    /// The sums divided by the volume (when positive): the averages.
    fn averaged(mut self) -> Self {
        if self.volume > 0.0 {
            let v = self.volume;
            self.theta /= v;
            self.cauchy_stress.iter_mut().for_each(|s| *s /= v);
            self.von_mises /= v;
            self.jacobian /= v;
            self.growth_jacobian /= v;
            self.elastic_jacobian /= v;
        }
        self
    }
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// The finite element displacement gradient-based fields averaged over each active cell
    /// (see [`CellFields`]), at the dof vector `u` and load parameter `t`.
    pub fn cell_fields(&self, u: &[f64], t: f64) -> Result<Vec<CellFields>, SolverError> {
        let local = self
            .cells()
            .par_iter()
            .map(|&cell| self.cell_field(cell, u, t))
            .collect();
        if self.comm.is_none() {
            return local;
        }
        self.gather_cell_fields(local)
    }

    /// The fields of one cell (see [`Problem::cell_fields`]).
    fn cell_field(&self, cell: usize, u: &[f64], t: f64) -> Result<CellFields, SolverError> {
        let dofs = self.cell_dofs(cell)?;
        let mut values = self.cell_values(cell, &dofs, Some(u));
        let rule = PointRule::volume(self.rules.volume(cell));
        let mut out = CellFields::zero(cell);
        let eval = Evaluation {
            t,
            dt: 0.0,
            with_tangent: false,
        };
        let projected = match self.dilatation {
            Dilatation::Projected => Some(self.projected_cell(&mut values, eval)?),
            Dilatation::Pointwise => None,
        };
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let acc = p.accumulated()?;
            let j = p.f.determinant();
            let j_total = j * acc.map_or(1.0, |a| a.jacobian);
            let (resp, stress) = match &projected {
                Some(pc) => (pc.points[q].response, pc.effective_stress(q)),
                None => {
                    let resp = self.material_at(cell, &p.f, p.x, acc.as_ref(), StatePoint::Volume(q), t, 0.0)?;
                    let stress = resp.first_piola_kirchhoff;
                    (resp, stress)
                }
            };
            out.add_point(p.w, &p.f, j, j_total, &resp, &stress);
        }
        Ok(out.averaged())
    }

    /// Displacement, ϑ and Cauchy stress of the finite element solution at the reference
    /// point `x` (load parameter `t`); `None` when `x` is outside the grid or its cell is
    /// not active. Whether `x` lies in the body is the caller's question (level set). On a
    /// face shared with an inactive cell, the active cell is used ([`DofMap::locate_active`]);
    /// the stress is that of the first active cell found.
    pub fn probe(&self, u: &[f64], t: f64, x: [f64; 3]) -> Result<Option<ProbeValues>, SolverError> {
        self.probe_within(u, t, x, 0.0)
    }

    /// As [`Problem::probe`], with the cell located by [`DofMap::locate_active_within`]: for a
    /// material point carried by a mapping to within `reach` cells of the active cells.
    pub fn probe_within(&self, u: &[f64], t: f64, x: [f64; 3], reach: f64) -> Result<Option<ProbeValues>, SolverError> {
        let local = self.probe_local(u, t, x, reach);
        if self.comm.is_none() {
            return local;
        }
        self.gather_probe(local)
    }

    fn probe_local(&self, u: &[f64], t: f64, x: [f64; 3], reach: f64) -> Result<Option<ProbeValues>, SolverError> {
        let Some((cell, xi)) = self.dofs.locate_active_within(self.space, x, reach) else {
            return Ok(None);
        };
        if self.own_cells.is_some() && self.cells().binary_search(&cell).is_err() {
            return Ok(None);
        }
        let dofs = self.cell_dofs(cell)?;
        let mut values = self.cell_values(cell, &dofs, Some(u));
        let p = values.reinit(QuadraturePoint {
            xi,
            x,
            w: 0.0,
            normal: [0.0; 3],
        });
        let displacement = p.displacement();
        let f = p.f;
        let acc = p.accumulated()?;
        let (resp, stress) = match self.dilatation {
            Dilatation::Pointwise => {
                let resp = self.material_at(cell, &f, x, acc.as_ref(), StatePoint::Cell, t, 0.0)?;
                let stress = resp.first_piola_kirchhoff;
                (resp, stress)
            }
            Dilatation::Projected => {
                let eval = Evaluation {
                    t,
                    dt: 0.0,
                    with_tangent: false,
                };
                let pc = self.projected_cell(&mut values, eval)?;
                let n = pc.basis.values(x);
                let (j, j_bar) = (f.determinant(), n.dot(&pc.dilatation));
                let resp = self.material_at(
                    cell,
                    &projected_gradient(&f, j, j_bar),
                    x,
                    acc.as_ref(),
                    StatePoint::Cell,
                    t,
                    0.0,
                )?;
                let terms = PointTerms::new(&f, j_bar, &resp.first_piola_kirchhoff, None);
                let stress = terms.effective_stress(pc.pressure_at(&n));
                (resp, stress)
            }
        };
        let sigma = stress * f.transpose() / f.determinant();
        let mut cauchy_stress = [[0.0; 3]; 3];
        for (r, row) in cauchy_stress.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = sigma[(r, c)];
            }
        }
        Ok(Some(ProbeValues {
            cell,
            displacement,
            theta: resp.state.growth_tensor.variables().first().copied().unwrap_or(1.0),
            cauchy_stress,
            jacobian: f.determinant() * acc.map_or(1.0, |a| a.jacobian),
        }))
    }

    /// ∫_body |u_h − u_ref|² dV and ∫_body |u_ref|² dV with the problem's volume rules
    /// (length⁵): the squared L² error against a reference displacement.
    pub fn l2_error_squared(
        &self,
        u: &[f64],
        reference: &(dyn Fn([f64; 3]) -> [f64; 3] + Sync),
    ) -> Result<(f64, f64), SolverError> {
        let parts: Result<Vec<(f64, f64)>, SolverError> = self
            .cells()
            .par_iter()
            .map(|&cell| {
                let dofs = self.cell_dofs(cell)?;
                let mut values = self.cell_values(cell, &dofs, Some(u));
                let rule = PointRule::volume(self.rules.volume(cell));
                let (mut err, mut norm) = (0.0, 0.0);
                for q in 0..rule.len() {
                    let p = values.reinit_at(&rule, q);
                    let r = reference(p.x);
                    let uh = p.displacement();
                    for k in 0..3 {
                        err += p.w * (uh[k] - r[k]).powi(2);
                        norm += p.w * r[k].powi(2);
                    }
                }
                Ok((err, norm))
            })
            .collect();
        let sums = parts.map(|parts| {
            let (e, n) = parts.iter().fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
            vec![e, n]
        });
        let sums = self.sum_over_processes(sums, 2)?;
        Ok((sums[0], sums[1]))
    }
}
