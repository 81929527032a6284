//! The growth history carried across a mapping of staged growth (docs/model.md (M58)): the
//! new stage's quadrature points take their growth variables from the old stage's field at
//! their pre-images.
//!
//! The old field is made continuous inside each cell first ([`GrowthField`]): per active cell,
//! the weighted least-squares fit of the committed variables over the cell's volume points by
//! a polynomial of total degree ≤ 1 in the cell's local coordinates (the mean alone where the
//! points do not determine it). This is the L² projection onto discontinuous P1 with the
//! cell's own quadrature: it keeps every cell's integral of ϑ, reproduces a linear field
//! exactly, and costs a 4 × 4 solve per cell. A new point X (the grown configuration is the
//! new reference) is then located in the deformed old mesh ([`DeformedMesh::preimage_extended`]),
//! and the old cell's polynomial is evaluated at its local coordinates there, clamped to the
//! range of the cell's point values (a steep fit on a small cut cell, or its continuation
//! beyond the cell, cannot create a state the law never had).

use crate::history::GrowthHistory;
use crate::mapping::{DeformedMesh, ReferenceMap};
use crate::SolverError;
use immergrow_geometry::CellRules;
use nalgebra::{Matrix4, Vector4};

/// Modes of the fit: 1, ξ − ½, η − ½, ζ − ½.
const MODES: usize = 4;

/// Below this reciprocal condition estimate (smallest over largest diagonal of the Cholesky
/// factor, squared) the linear part is dropped and the cell keeps its mean.
const MIN_CONDITION: f64 = 1e-10;

/// The old stage's growth variables as a polynomial of degree ≤ 1 per active cell.
#[derive(Debug, Clone)]
pub struct GrowthField {
    cells: Vec<usize>,
    variables: usize,
    /// `MODES × variables` coefficients per cell.
    coefficients: Vec<f64>,
    /// The least and largest value of each variable over the cell's points: the fit is
    /// clamped to them, so a steep fit on a small cut cell, or its continuation beyond the
    /// cell, cannot leave the range the law's states had (ϑ ≤ 0, ϑ ≥ ϑ_max).
    bounds: Vec<[f64; 2]>,
}

/// The volume points' physical weights and the J_acc of their maps to the original
/// configuration ([`GrowthHistory::original_volume`]).
#[derive(Debug, Clone)]
pub struct OriginalVolume {
    weights: Vec<f64>,
    jacobians: Vec<f64>,
}

/// What a transfer did: how many new points found a pre-image, and how many did not (they
/// start from the law's initial state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferReport {
    /// New points that took their state from a pre-image.
    pub transferred: usize,
    /// New points without a pre-image within the reach.
    pub without_preimage: usize,
}

fn modes(xi: [f64; 3]) -> [f64; MODES] {
    [1.0, xi[0] - 0.5, xi[1] - 0.5, xi[2] - 0.5]
}

impl GrowthField {
    /// The field of `history`'s committed variables over the volume rules of `rules` (the
    /// rules it was built for). Points still at their initial state make the field undefined
    /// there: a history must have committed a step.
    pub fn from_history(history: &GrowthHistory, rules: &CellRules<3>) -> Result<Self, SolverError> {
        let values = history.committed();
        let v = history.variables();
        let mut coefficients = Vec::with_capacity(history.cells().len() * MODES * v);
        let mut bounds = Vec::with_capacity(history.cells().len() * v);
        for (position, &cell) in history.cells().iter().enumerate() {
            let rule = rules.volume(cell);
            let first = history.first_point(position);
            let mut normal = Matrix4::zeros();
            let mut rhs = vec![Vector4::zeros(); v];
            let mut weight = 0.0;
            let mut mean = vec![0.0; v];
            let mut range = vec![[f64::INFINITY, f64::NEG_INFINITY]; v];
            for q in 0..rule.len() {
                let xi = [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]];
                let w = rule.weights[q];
                let n = Vector4::from(modes(xi));
                normal += n * n.transpose() * w;
                weight += w;
                for (k, r) in rhs.iter_mut().enumerate() {
                    let value = values[(first + q) * v + k];
                    if !value.is_finite() {
                        return Err(SolverError::Inconsistent(format!(
                            "the growth history of cell {cell} has a point without a converged state"
                        )));
                    }
                    *r += n * (w * value);
                    mean[k] += w * value;
                    range[k] = [range[k][0].min(value), range[k][1].max(value)];
                }
            }
            let linear = normal.cholesky().filter(|c| {
                let d = c.l().diagonal();
                let (lo, hi) = d
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
                (lo / hi).powi(2) > MIN_CONDITION
            });
            for k in 0..v {
                let c = match &linear {
                    Some(chol) => chol.solve(&rhs[k]),
                    None => Vector4::new(mean[k] / weight, 0.0, 0.0, 0.0),
                };
                coefficients.extend(c.iter());
            }
            bounds.extend(range);
        }
        Ok(Self {
            cells: history.cells().to_vec(),
            variables: v,
            coefficients,
            bounds,
        })
    }

    /// The variables at local coordinates `xi` of `cell` (continued linearly outside the
    /// unit cell), each clamped to the range of the cell's point values; `None` if the cell
    /// is not one of the field's.
    pub fn at(&self, cell: usize, xi: [f64; 3]) -> Option<Vec<f64>> {
        let position = self.cells.binary_search(&cell).ok()?;
        let n = modes(xi);
        let v = self.variables;
        let block = &self.coefficients[position * MODES * v..(position + 1) * MODES * v];
        let bounds = &self.bounds[position * v..(position + 1) * v];
        Some(
            block
                .chunks_exact(MODES)
                .zip(bounds)
                .map(|(c, [lo, hi])| c.iter().zip(&n).map(|(a, b)| a * b).sum::<f64>().clamp(*lo, *hi))
                .collect(),
        )
    }
}

impl GrowthHistory {
    /// Sets the committed variables of every volume point of `rules` (the new stage's, which
    /// this history was built for) from `field` at the point's pre-image in `deformed` (the
    /// old stage's mesh moved by its solution), continued at most `reach` cells beyond it.
    /// Points without a pre-image stay at the initial state and are counted.
    pub fn transfer_from(
        &self,
        field: &GrowthField,
        deformed: &DeformedMesh<'_>,
        rules: &CellRules<3>,
        reach: f64,
    ) -> Result<TransferReport, SolverError> {
        let grid = rules.grid();
        let v = self.variables();
        let mut values = vec![f64::NAN; self.n_points() * v];
        let mut report = TransferReport {
            transferred: 0,
            without_preimage: 0,
        };
        for (position, &cell) in self.cells().iter().enumerate() {
            let rule = rules.volume(cell);
            let first = self.first_point(position);
            for q in 0..rule.len() {
                let xi = [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]];
                let x = grid.to_physical(cell, xi);
                match deformed
                    .preimage_extended(x, reach)
                    .and_then(|p| field.at(p.cell, p.xi))
                {
                    Some(state) => {
                        values[(first + q) * v..(first + q + 1) * v].copy_from_slice(&state);
                        report.transferred += 1;
                    }
                    None => report.without_preimage += 1,
                }
            }
        }
        self.restore(&values)?;
        Ok(report)
    }

    /// The volume points' weights w and their maps' J_acc to the original configuration
    /// (`map`: the stage's map; `None` in the first stage, J_acc = 1), in the history's
    /// point order: what [`GrowthHistory::growth_integral_over`] integrates with. They change
    /// only with the stage, so a stage computes them once.
    pub fn original_volume(
        &self,
        rules: &CellRules<3>,
        map: Option<&ReferenceMap>,
    ) -> Result<OriginalVolume, SolverError> {
        let mut volume = OriginalVolume {
            weights: Vec::with_capacity(self.n_points()),
            jacobians: Vec::with_capacity(self.n_points()),
        };
        for &cell in self.cells() {
            let rule = rules.volume(cell);
            for q in 0..rule.len() {
                let xi = [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]];
                volume.weights.push(rule.scale * rule.weights[q]);
                volume.jacobians.push(match map {
                    Some(m) => m.at(cell, xi)?.jacobian,
                    None => 1.0,
                });
            }
        }
        Ok(volume)
    }

    /// ∫ J_g dV₀ over the original configuration: Σ w J_g(ϑ) / J_acc over the volume points,
    /// with J_g = ϑ³ of isotropic growth (ϑ for a fibre) per `isotropic`, and the weights and
    /// J_acc of `volume` ([`GrowthHistory::original_volume`]). Points at their initial state
    /// count as ϑ = `initial`.
    pub fn growth_integral_over(&self, volume: &OriginalVolume, isotropic: bool, initial: f64) -> f64 {
        let values = self.committed();
        let v = self.variables();
        let mut total = 0.0;
        for (p, (w, j_acc)) in volume.weights.iter().zip(&volume.jacobians).enumerate() {
            let theta = Some(values[p * v]).filter(|t| t.is_finite()).unwrap_or(initial);
            let jg = if isotropic { theta.powi(3) } else { theta };
            total += w * jg / j_acc;
        }
        total
    }

    /// [`GrowthHistory::growth_integral_over`] with the points' volume computed here.
    pub fn growth_integral(
        &self,
        rules: &CellRules<3>,
        map: Option<&ReferenceMap>,
        isotropic: bool,
        initial: f64,
    ) -> Result<f64, SolverError> {
        Ok(self.growth_integral_over(&self.original_volume(rules, map)?, isotropic, initial))
    }
}
