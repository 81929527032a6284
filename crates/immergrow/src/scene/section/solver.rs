//! `[solver]` and `[solver.petsc]`: load stepping, Newton and the linear solver. Its typed
//! section with the defaults, the keys as written, the conversion, the checks of its values
//! and the section as written back, side by side: a key of `[solver]` is added here (and in
//! docs/scenes.md).

use super::boundary::RawBoundary;
use crate::scene::convert::{not_applicable, positive};
use crate::scene::locate::{child, SceneProblem};
use crate::scene::Scene;
use immergrow_solver::{DirichletMethod, FactorPrecision, LineSearch, Predictor};
use serde::{Deserialize, Serialize, Serializer};

/// The linear solver of each Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearMethod {
    /// Sparse Cholesky, falling back to LU. Default.
    #[default]
    Auto,
    /// Sparse Cholesky only.
    Cholesky,
    /// Sparse LU.
    Lu,
    /// Preconditioned conjugate gradients.
    Cg,
    /// PETSc (Krylov + AMG, on one rank or under `mpirun`), configured by `[solver.petsc]`;
    /// needs immergrow built with the `petsc` feature.
    Petsc,
    /// CG preconditioned by a geometric multigrid V-cycle on the background grid
    /// ([`immergrow_solver::GeometricMultigrid`]): Q1 or Q2, a symmetric tangent, one process.
    Multigrid,
}

impl LinearMethod {
    /// The name written as `linear = "..."`.
    pub fn name(self) -> &'static str {
        match self {
            LinearMethod::Auto => "auto",
            LinearMethod::Cholesky => "cholesky",
            LinearMethod::Lu => "lu",
            LinearMethod::Cg => "cg",
            LinearMethod::Petsc => "petsc",
            LinearMethod::Multigrid => "multigrid",
        }
    }
}

/// `[solver.petsc]`: the PETSc backend (`linear = "petsc"`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PetscSettings {
    /// `gamg` (CG + smoothed aggregation with rigid-body modes; default), `hypre` (CG +
    /// BoomerAMG) or `mumps` (direct Cholesky).
    pub preconditioner: PetscPreconditioner,
    /// Relative tolerance on the true residual, in (0, 1). Default 1e-10.
    pub rtol: f64,
    /// Krylov iterations at most, ≥ 1. Default 1000.
    pub max_iterations: usize,
    /// Keep the preconditioner while iterations ≤ reuse_factor × (after a fresh setup) + 5;
    /// 0 sets it up for every solve. Default 2.
    pub reuse_factor: f64,
    /// PETSc options (names without `-`), e.g. `pc_gamg_threshold = 0.02`. Default none.
    pub options: std::collections::BTreeMap<String, String>,
}

impl Default for PetscSettings {
    fn default() -> Self {
        Self {
            preconditioner: PetscPreconditioner::Gamg,
            rtol: 1e-10,
            max_iterations: 1000,
            reuse_factor: 2.0,
            options: Default::default(),
        }
    }
}

/// `[solver.petsc] preconditioner`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PetscPreconditioner {
    /// CG + GAMG. Default.
    #[default]
    Gamg,
    /// CG + hypre BoomerAMG.
    Hypre,
    /// MUMPS Cholesky.
    Mumps,
}

/// `[solver]`: load stepping and Newton.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Solver {
    /// Equal load steps to t = 1, ≥ 1. Default 5.
    pub load_steps: usize,
    /// Newton's relative residual tolerance (to the step's initial residual), > 0.
    /// Default 1e-10.
    pub tolerance: f64,
    /// Newton iterations per load step, ≥ 1. Default 25.
    pub max_iterations: usize,
    /// The linear solver. Default [`LinearMethod::Auto`].
    pub linear: LinearMethod,
    /// Newton's line search. Default [`LineSearch::Auto`].
    pub line_search: LineSearch,
    /// With `linear = "auto"` on a symmetric problem: keep the Cholesky factor and solve the
    /// next Newton systems by CG preconditioned with it, factoring only when that fails
    /// ([`immergrow_solver::AutoSolver::reuse_factor`]). Default true
    /// ([`immergrow_solver::AutoSolver::RECOMMENDED_REUSE_FACTOR`]). A scene file may
    /// write it only where it applies: not with another `linear`, nor with Nitsche's method
    /// (whose unsymmetric tangent `auto` solves by LU).
    pub reuse_factor: bool,
    /// With `linear = "auto"` (on a symmetric problem) or `"cholesky"`: `double` or `single`
    /// (the default, [`immergrow_solver::AutoSolver::RECOMMENDED_PRECISION`]): an f32 factor
    /// (half the memory) that preconditions CG in f64 to the same 1e-12 residual
    /// ([`immergrow_solver::FactorPrecision`]). Written elsewhere, an error.
    pub factor_precision: FactorPrecision,
    /// The first Newton iterate: `auto` (default: `growth` without `[contact]`, `none` with
    /// it), `none` (u = 0) or `growth` (the small-strain solution about the stress-free grown
    /// state; [`immergrow_solver::Predictor`]).
    pub predictor: Predictor,
    /// `[solver.petsc]`: the PETSc backend's settings (used with `linear = "petsc"`; the
    /// table is an error with another `linear`).
    pub petsc: PetscSettings,
}

impl Solver {
    /// Newton's settings of this section; `auto` line search and predictor are passed on,
    /// for Newton to resolve from the problem (energy line search and no growth predictor
    /// with a contact term).
    pub fn newton_options(&self) -> immergrow_solver::NewtonOptions {
        immergrow_solver::NewtonOptions {
            load_steps: self.load_steps,
            relative_tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            line_search: self.line_search,
            predictor: self.predictor,
            ..Default::default()
        }
    }

    /// Whether `reuse_factor` is used: with `linear = "auto"` on a `symmetric` tangent (the
    /// runner's `auto` solves an unsymmetric one by LU).
    pub fn reuse_factor_applies(&self, symmetric: bool) -> bool {
        self.linear == LinearMethod::Auto && symmetric
    }

    /// Whether `factor_precision` is used: with `linear = "cholesky"`, or `"auto"` on a
    /// `symmetric` tangent.
    pub fn factor_precision_applies(&self, symmetric: bool) -> bool {
        self.linear == LinearMethod::Cholesky || self.reuse_factor_applies(symmetric)
    }
}

impl Default for Solver {
    fn default() -> Self {
        Self {
            load_steps: 1,
            tolerance: 1e-10,
            max_iterations: 25,
            linear: LinearMethod::Auto,
            line_search: LineSearch::Auto,
            reuse_factor: immergrow_solver::AutoSolver::RECOMMENDED_REUSE_FACTOR,
            factor_precision: immergrow_solver::AutoSolver::RECOMMENDED_PRECISION,
            predictor: Predictor::Auto,
            petsc: PetscSettings::default(),
        }
    }
}

/// `[solver]` as written: the keys that apply to its linear solver.
pub(crate) struct WrittenSolver<'a> {
    pub solver: &'a Solver,
    /// Whether the tangent is symmetric (not with Nitsche's method).
    pub symmetric: bool,
    /// Whether `[time]` gives the steps (then `load_steps` is not written).
    pub timed: bool,
}

impl Serialize for WrittenSolver<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            #[serde(skip_serializing_if = "Option::is_none")]
            load_steps: Option<usize>,
            tolerance: f64,
            max_iterations: usize,
            linear: LinearMethod,
            line_search: LineSearch,
            #[serde(skip_serializing_if = "Option::is_none")]
            reuse_factor: Option<bool>,
            #[serde(skip_serializing_if = "Option::is_none")]
            factor_precision: Option<FactorPrecision>,
            predictor: Predictor,
            #[serde(skip_serializing_if = "Option::is_none")]
            petsc: Option<&'a PetscSettings>,
        }
        let s = self.solver;
        Written {
            load_steps: (!self.timed).then_some(s.load_steps),
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            linear: s.linear,
            line_search: s.line_search,
            reuse_factor: s.reuse_factor_applies(self.symmetric).then_some(s.reuse_factor),
            factor_precision: s.factor_precision_applies(self.symmetric).then_some(s.factor_precision),
            predictor: s.predictor,
            petsc: (s.linear == LinearMethod::Petsc).then_some(&s.petsc),
        }
        .serialize(serializer)
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolver {
    pub load_steps: Option<usize>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<usize>,
    pub linear: Option<LinearMethod>,
    pub line_search: Option<LineSearch>,
    pub reuse_factor: Option<bool>,
    pub factor_precision: Option<FactorPrecision>,
    pub predictor: Option<Predictor>,
    pub petsc: Option<RawPetsc>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPetsc {
    pub preconditioner: Option<PetscPreconditioner>,
    pub rtol: Option<f64>,
    pub max_iterations: Option<usize>,
    pub reuse_factor: Option<f64>,
    pub options: Option<std::collections::BTreeMap<String, RawOptionValue>>,
}

/// A PETSc option's value as written: text, number or boolean.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawOptionValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl RawOptionValue {
    pub fn text(&self) -> String {
        match self {
            RawOptionValue::Bool(b) => b.to_string(),
            RawOptionValue::Int(i) => i.to_string(),
            RawOptionValue::Float(f) => format!("{f:e}"),
            RawOptionValue::Text(s) => s.clone(),
        }
    }
}

fn petsc(raw: Option<&RawPetsc>) -> PetscSettings {
    let d = PetscSettings::default();
    let Some(raw) = raw else { return d };
    PetscSettings {
        preconditioner: raw.preconditioner.unwrap_or(d.preconditioner),
        rtol: raw.rtol.unwrap_or(d.rtol),
        max_iterations: raw.max_iterations.unwrap_or(d.max_iterations),
        reuse_factor: raw.reuse_factor.unwrap_or(d.reuse_factor),
        options: raw
            .options
            .as_ref()
            .map(|o| o.iter().map(|(k, v)| (k.clone(), v.text())).collect())
            .unwrap_or_default(),
    }
}

/// Whether `[boundary.surface]` imposes its displacement by Nitsche's method (its default),
/// which makes the tangent unsymmetric.
fn nitsche(boundary: Option<&RawBoundary>) -> bool {
    boundary.and_then(|b| b.surface.as_ref()).is_some_and(|s| {
        s.method.unwrap_or(super::boundary::SurfaceCondition::default().method) == DirichletMethod::Nitsche
    })
}

/// The solver settings; `reuse_factor`, `factor_precision` and `[solver.petsc]` are errors
/// when written for a linear solver that does not use them.
pub(crate) fn convert(raw: Option<&RawSolver>, boundary: Option<&RawBoundary>) -> Result<Solver, SceneProblem> {
    let d = Solver::default();
    let Some(raw) = raw else { return Ok(d) };
    let linear = raw.linear.unwrap_or(d.linear);
    let unsymmetric = nitsche(boundary);
    let lu_instead = |key: &str, what: &str| {
        not_applicable(
            "solver",
            key,
            format!(
                "does not apply here: with [boundary.surface] method = \"nitsche\" the tangent is not symmetric, \
                 so linear = \"auto\" solves by LU, which has {what}; leave `{key}` out (or use the \"penalty\" \
                 method)"
            ),
        )
    };
    if raw.reuse_factor.is_some() {
        if linear != LinearMethod::Auto {
            return Err(not_applicable(
                "solver",
                "reuse_factor",
                format!(
                    "applies to linear = \"auto\" only (it keeps that solver's Cholesky factor), not to \"{}\"",
                    linear.name()
                ),
            ));
        }
        if unsymmetric {
            return Err(lu_instead("reuse_factor", "no Cholesky factor to keep"));
        }
    }
    if raw.factor_precision.is_some() {
        if !matches!(linear, LinearMethod::Auto | LinearMethod::Cholesky) {
            return Err(not_applicable(
                "solver",
                "factor_precision",
                format!(
                    "applies to linear = \"auto\" or \"cholesky\" only (the precision of their Cholesky factor), \
                     not to \"{}\"",
                    linear.name()
                ),
            ));
        }
        if linear == LinearMethod::Auto && unsymmetric {
            return Err(lu_instead("factor_precision", "no single-precision factor"));
        }
    }
    if raw.petsc.is_some() && linear != LinearMethod::Petsc {
        return Err(not_applicable(
            "solver",
            "petsc",
            format!(
                "applies to linear = \"petsc\" only: the [solver.petsc] table configures that backend, and \
                 linear = \"{}\"",
                linear.name()
            ),
        ));
    }
    Ok(Solver {
        load_steps: raw.load_steps.unwrap_or(d.load_steps),
        tolerance: raw.tolerance.unwrap_or(d.tolerance),
        max_iterations: raw.max_iterations.unwrap_or(d.max_iterations),
        linear,
        line_search: raw.line_search.unwrap_or(d.line_search),
        reuse_factor: raw.reuse_factor.unwrap_or(d.reuse_factor),
        factor_precision: raw.factor_precision.unwrap_or(d.factor_precision),
        predictor: raw.predictor.unwrap_or(d.predictor),
        petsc: petsc(raw.petsc.as_ref()),
    })
}

/// Checks `[solver]` and `[solver.petsc]`; the linear solver against the symmetry of the
/// tangent (which `[boundary.surface]` decides) in its place among them.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let s = &scene.solver;
    if s.load_steps == 0 {
        return Err(SceneProblem::invalid("solver.load_steps", "at least 1 load step is needed").with_value(0usize));
    }
    positive("solver.tolerance", s.tolerance, "the tolerance")?;
    if s.max_iterations == 0 {
        return Err(
            SceneProblem::invalid("solver.max_iterations", "at least 1 Newton iteration is needed").with_value(0usize),
        );
    }
    if s.linear == LinearMethod::Multigrid && scene.mesh.degree > 2 {
        return Err(SceneProblem::invalid(
            "solver.linear",
            "\"multigrid\" works on Q1 and Q2 meshes (mesh.degree = 1 or 2); p-multigrid from Q3 is not there yet: \
             use \"auto\" or \"petsc\"",
        )
        .with_value(scene.mesh.degree));
    }
    if !scene.has_symmetric_tangent()
        && matches!(
            s.linear,
            LinearMethod::Cholesky | LinearMethod::Cg | LinearMethod::Multigrid
        )
    {
        return Err(SceneProblem::invalid(
            "solver.linear",
            format!(
                "\"{}\" needs a symmetric tangent, and [boundary.surface] method = \"nitsche\" makes it \
                 unsymmetric: use \"auto\" or \"lu\" (LU), \"petsc\", or the \"penalty\" method",
                s.linear.name()
            ),
        ));
    }
    let p = &scene.solver.petsc;
    if !(p.rtol > 0.0 && p.rtol < 1.0) {
        return Err(
            SceneProblem::invalid("solver.petsc.rtol", "the relative tolerance must lie in (0, 1)").with_value(p.rtol),
        );
    }
    if p.max_iterations == 0 {
        return Err(
            SceneProblem::invalid("solver.petsc.max_iterations", "at least 1 iteration is needed").with_value(0usize),
        );
    }
    if !(p.reuse_factor >= 0.0 && p.reuse_factor.is_finite()) {
        return Err(
            SceneProblem::invalid("solver.petsc.reuse_factor", "must be a non-negative number")
                .with_value(p.reuse_factor),
        );
    }
    for name in p.options.keys() {
        if name.is_empty() || name.starts_with('-') || name.contains(char::is_whitespace) {
            return Err(SceneProblem::invalid(
                child("solver.petsc.options", name),
                "write PETSc option names without the leading '-' and without spaces",
            ));
        }
    }
    // After the PETSc settings, so that a build without PETSc still checks them.
    if s.linear == LinearMethod::Petsc && !cfg!(feature = "petsc") {
        return Err(SceneProblem::invalid(
            "solver.linear",
            "\"petsc\" needs immergrow built with the `petsc` feature (PETSc and MPI installed)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn petsc_option_values_become_text() {
        let raw: RawPetsc = toml::from_str(
            "[options]\npc_gamg_threshold = 0.02\nksp_monitor = true\nksp_type = \"gmres\"\npc_mg_levels = 3\n",
        )
        .unwrap();
        let p = petsc(Some(&raw));
        assert_eq!(p.options["pc_gamg_threshold"], "2e-2");
        assert_eq!(p.options["ksp_monitor"], "true");
        assert_eq!(p.options["ksp_type"], "gmres");
        assert_eq!(p.options["pc_mg_levels"], "3");
    }
}
