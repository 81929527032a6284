//! `[mesh]`: the structured background grid. Its typed section with the defaults, the keys
//! as written, the conversion and the checks of its values, side by side: a key of `[mesh]`
//! is added here (and in docs/scenes.md).

use crate::scene::convert::{count_words, finite3};
use crate::scene::limits::MAX_GRID_NODES;
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// `[mesh]`: the structured background grid on the box `[min, max]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mesh {
    /// Lower corner of the box (length). Default `[0, 0, 0]`.
    pub min: [f64; 3],
    /// Upper corner of the box (length). Default `[1.25, 1.25, 1.25]`.
    pub max: [f64; 3],
    /// Cells per axis, each ≥ 1. Default `[8, 8, 8]`.
    pub cells: [usize; 3],
    /// Lagrange degree of the displacement (and of the discrete level set): 1 (Q1), 2 (Q2)
    /// or 3 (Q3). Default 1.
    pub degree: usize,
    /// How J = det F enters the energy: `pointwise` (the standard displacement element),
    /// `projected` (J projected onto P_{k−1} per cell: the mean dilatation for Q1, Q2/P1 for
    /// Q2, Q3/P2 for Q3) or `auto` (default: projected where λ/μ calls for it, see
    /// [`DilatationMethod::solver`]).
    pub dilatation: DilatationMethod,
}

/// `[mesh] dilatation`: the treatment of the volume ratio J (see
/// [`immergrow_solver::dilatation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DilatationMethod {
    /// The projected element from λ/μ ≥ [`DilatationMethod::PROJECTED_FROM`] of the degree
    /// on, the pointwise one below. Default.
    #[default]
    Auto,
    /// J at every quadrature point.
    Pointwise,
    /// J replaced by its L² projection onto P_{k−1} over each cell's part of the body.
    Projected,
}

impl DilatationMethod {
    /// The λ/μ from which `auto` takes the projected element, for Q1, Q2 and Q3: where it
    /// is the more accurate of the two on the growing sphere (relative L² error and the
    /// largest probe error, `examples/dilatation_tradeoff.rs --lambdas 0.5,1,3,10,30,100
    /// --degrees 1,2,3 --n 16,8,6`). Q1 and Q2: both errors smaller from λ/μ = 10 on (the
    /// probe errors 2.7× and 6.8× there; at λ/μ = 3 the pointwise L² error is smaller). Q3:
    /// the pointwise element is the more accurate up to λ/μ = 30, the projected one's L²
    /// error is smaller at 100.
    pub const PROJECTED_FROM: [f64; 3] = [10.0, 10.0, 100.0];

    /// The solver's setting for a material with ratio `lambda_over_mu` (λ/μ, for the nearly
    /// incompressible law (κ − 2μ/3)/μ) and elements of degree `degree`.
    pub fn solver(self, lambda_over_mu: f64, degree: usize) -> immergrow_solver::Dilatation {
        match self {
            DilatationMethod::Pointwise => immergrow_solver::Dilatation::Pointwise,
            DilatationMethod::Projected => immergrow_solver::Dilatation::Projected,
            DilatationMethod::Auto => {
                let from = Self::PROJECTED_FROM[degree.clamp(1, 3) - 1];
                if lambda_over_mu >= from {
                    immergrow_solver::Dilatation::Projected
                } else {
                    immergrow_solver::Dilatation::Pointwise
                }
            }
        }
    }
}

impl Default for Mesh {
    fn default() -> Self {
        Self {
            min: [0.0; 3],
            max: [1.25; 3],
            cells: [8; 3],
            degree: 1,
            dilatation: DilatationMethod::Auto,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMesh {
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub cells: Option<[usize; 3]>,
    pub degree: Option<usize>,
    pub dilatation: Option<DilatationMethod>,
}

/// The typed `[mesh]`, defaults where a key is not written.
pub(crate) fn convert(raw: Option<&RawMesh>) -> Mesh {
    let d = Mesh::default();
    let Some(raw) = raw else { return d };
    Mesh {
        min: raw.min.unwrap_or(d.min),
        max: raw.max.unwrap_or(d.max),
        cells: raw.cells.unwrap_or(d.cells),
        degree: raw.degree.unwrap_or(d.degree),
        dilatation: raw.dilatation.unwrap_or(d.dilatation),
    }
}

/// Checks `[mesh]`: finite corners, a box, cells, the degree, the size of the grid.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let m = &scene.mesh;
    finite3("mesh.min", m.min)?;
    finite3("mesh.max", m.max)?;
    if let Some(a) = (0..3).find(|&a| m.min[a] >= m.max[a]) {
        return Err(SceneProblem::invalid(
            "mesh.max",
            format!(
                "max must exceed min on every axis: on axis {} max = {} ≤ min = {}",
                ["x", "y", "z"][a],
                m.max[a],
                m.min[a]
            ),
        )
        .with_value(m.max));
    }
    if m.cells.contains(&0) {
        return Err(SceneProblem::invalid("mesh.cells", "every axis needs at least 1 cell").with_value(m.cells));
    }
    if !(1..=3).contains(&m.degree) {
        return Err(
            SceneProblem::invalid("mesh.degree", "the degree must be 1 (Q1), 2 (Q2) or 3 (Q3)").with_value(m.degree),
        );
    }
    // Nodes per axis and in all, in u128 (saturating: beyond the limit either way).
    let per_axis = m.cells.map(|c| c as u128 * m.degree as u128 + 1);
    let nodes = per_axis[0].saturating_mul(per_axis[1]).saturating_mul(per_axis[2]);
    if nodes > MAX_GRID_NODES as u128 {
        return Err(SceneProblem::invalid(
            "mesh.cells",
            format!(
                "the grid has {} x {} x {} = {} nodes of degree {}, more than the {MAX_GRID_NODES} (2^24) a scene \
                 may have: a run keeps arrays over every node of the grid and indexes its tangent with 32-bit \
                 integers; use fewer cells",
                per_axis[0],
                per_axis[1],
                per_axis[2],
                count_words(nodes),
                m.degree
            ),
        )
        .with_value(m.cells));
    }
    scene.space_problem().map(|_| ())
}
