//! The growing ball as a radially symmetric boundary-value problem, solved by shooting
//! (see the [module documentation](super) for the derivation).

use super::ode::{self, OdeError, Options};
use immergrow_material::EnergyConvention;
use std::fmt;
use std::sync::Arc;

/// Errors of the benchmark reference solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchmarkError {
    /// A scalar input is out of its admissible range.
    #[error("invalid parameter {name} = {value}: must be {requirement}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// The growth function is not positive and finite, or its derivative is not finite.
    #[error("invalid growth at r = {r}: ϑ = {theta}, ϑ′ = {derivative} (need ϑ > 0 and both finite)")]
    InvalidGrowth {
        /// Reference radius where the growth was evaluated.
        r: f64,
        /// ϑ(r).
        theta: f64,
        /// ϑ′(r).
        derivative: f64,
    },
    /// The radial equations broke down along a trajectory (a stretch reached zero, or the
    /// radial stiffness ∂²ψ/∂a² vanished so that the ODE is no longer solvable for a′).
    #[error("radial equations break down at r = {r}: {reason}")]
    Breakdown {
        /// Reference radius of the breakdown.
        r: f64,
        /// What went wrong.
        reason: &'static str,
    },
    /// The adaptive integrator gave up.
    #[error("ODE integration failed at r = {r}: {reason}")]
    Integration {
        /// Reference radius reached.
        r: f64,
        /// What went wrong.
        reason: &'static str,
    },
    /// No centre stretch could be found that makes the surface traction-free.
    #[error("shooting on the centre stretch failed: {reason}")]
    Shooting {
        /// What went wrong.
        reason: String,
    },
}

type ScalarFn = Arc<dyn Fn(f64) -> f64 + Send + Sync>;

/// A radial isotropic growth field ϑ(r) (dimensionless, F_g = ϑ I) together with its
/// derivative ϑ′(r) (per unit length); r is the reference radius.
///
/// The radial equations contain ϑ′ explicitly, so both must be supplied and consistent.
#[derive(Clone)]
pub struct Growth {
    theta: ScalarFn,
    derivative: ScalarFn,
}

impl Growth {
    /// Growth from closures for ϑ(r) and ϑ′(r). They are checked (ϑ > 0, both finite) by
    /// [`GrowingSphere::new`] on a sample of [0, R] and at every evaluation while solving.
    pub fn new(
        theta: impl Fn(f64) -> f64 + Send + Sync + 'static,
        derivative: impl Fn(f64) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self {
            theta: Arc::new(theta),
            derivative: Arc::new(derivative),
        }
    }

    /// ϑ(r) = a + b r; the paper's benchmark (docs/model.md §14) is `linear(1.0, 0.3)`.
    pub fn linear(a: f64, b: f64) -> Self {
        Self::new(move |r| a + b * r, move |_| b)
    }

    /// Uniform growth ϑ = c, whose exact solution is the stress-free x = c r.
    pub fn constant(c: f64) -> Self {
        Self::linear(c, 0.0)
    }

    /// ϑ(r).
    #[inline]
    pub fn value(&self, r: f64) -> f64 {
        (self.theta)(r)
    }

    /// ϑ′(r).
    #[inline]
    pub fn derivative(&self, r: f64) -> f64 {
        (self.derivative)(r)
    }
}

impl Default for Growth {
    /// The paper's benchmark growth ϑ = 1 + 0.3 r.
    fn default() -> Self {
        Self::linear(1.0, 0.3)
    }
}

impl fmt::Debug for Growth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Growth {{ ϑ(0) = {}, ϑ′(0) = {} }}",
            self.value(0.0),
            self.derivative(0.0)
        )
    }
}

/// The radial deformed position of the *incompressible* limit (Jₑ = 1), docs/model.md (M60):
/// x(r)³ = 3 ∫₀ʳ ϑ(s)³ s² ds. Returns the displacement
/// u_r = x(r) − r (same length unit as r), or NaN if r is negative or not finite.
///
/// The integral is evaluated by composite Gauss–Legendre quadrature (20 points per panel),
/// doubling the panels until two successive values agree to 1e-15 relative (exact at once for
/// polynomial ϑ of degree ≤ 12).
pub fn incompressible_displacement(growth: &Growth, r: f64) -> f64 {
    if !(r.is_finite() && r >= 0.0) {
        return f64::NAN;
    }
    if r == 0.0 {
        return 0.0;
    }
    let rule = immergrow_quadrature::gauss::gauss_legendre(20);
    let integrate = |panels: usize| {
        let h = r / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            for (t, w) in rule.nodes.iter().zip(&rule.weights) {
                let s = (p as f64 + t) * h;
                sum += w * growth.value(s).powi(3) * s * s;
            }
        }
        3.0 * sum * h
    };
    let mut panels = 1;
    let mut value = integrate(panels);
    while panels < 4096 {
        panels *= 2;
        let refined = integrate(panels);
        let converged = (refined - value).abs() <= 1e-15 * refined.abs();
        value = refined;
        if converged {
            break;
        }
    }
    value.cbrt() - r
}

/// The growing-ball benchmark (docs/model.md (M59)): a ball of reference radius R, isotropic growth
/// ϑ(r), compressible Neo-Hookean ψ(Cₑ) = λ/8 ln²I₃ + μ/2 (I₁ − 3 − ln I₃) ((M6)) on
/// Fₑ = F/ϑ, traction-free surface, radially symmetric x(r) with x(0) = 0.
///
/// λ and μ are Lamé constants in units of stress (Pa, or any consistent unit; only λ/μ
/// matters for the deformation), R a length. The energy convention selects W = ψ (per
/// reference volume, the paper's default) or W = J_g ψ = ϑ³ ψ (per intermediate volume).
#[derive(Clone, Debug)]
pub struct GrowingSphere {
    lambda: f64,
    mu: f64,
    radius: f64,
    convention: EnergyConvention,
    growth: Growth,
}

/// Reference radius where the outward integration starts, relative to R. The start
/// a = b = b₀ there leaves an error O((r₀/R)⁴) in the solution at r ~ R and ≤ O(r₀²) in u
/// anywhere (module documentation), far below round-off.
const START_RADIUS: f64 = 1e-8;

/// Smallest effective integrator tolerance (round-off floor of the method).
const TOLERANCE_FLOOR: f64 = 1e-14;

/// Ratio of the integrator's local tolerance to the requested accuracy.
const LOCAL_TOLERANCE_FACTOR: f64 = 0.1;

impl GrowingSphere {
    /// Validates and stores the problem: μ > 0, λ > −2μ/3 (positive bulk modulus), R > 0, all
    /// finite, and ϑ > 0 with ϑ, ϑ′ finite at 257 sample points of [0, R].
    pub fn new(
        lambda: f64,
        mu: f64,
        radius: f64,
        convention: EnergyConvention,
        growth: Growth,
    ) -> Result<Self, BenchmarkError> {
        let invalid = |name, value, requirement| BenchmarkError::InvalidParameter {
            name,
            value,
            requirement,
        };
        if !(mu.is_finite() && mu > 0.0) {
            return Err(invalid("mu", mu, "finite and > 0"));
        }
        if !(lambda.is_finite() && 3.0 * lambda + 2.0 * mu > 0.0) {
            return Err(invalid("lambda", lambda, "finite and > -2 mu / 3"));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(invalid("radius", radius, "finite and > 0"));
        }
        for i in 0..=256 {
            let r = radius * i as f64 / 256.0;
            check_growth(&growth, r)?;
        }
        Ok(Self {
            lambda,
            mu,
            radius,
            convention,
            growth,
        })
    }

    /// The paper's benchmark: R = 1, ϑ = 1 + 0.3 r.
    pub fn paper(lambda: f64, mu: f64, convention: EnergyConvention) -> Result<Self, BenchmarkError> {
        Self::new(lambda, mu, 1.0, convention, Growth::default())
    }

    /// First Lamé constant λ.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Shear modulus μ.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Reference radius R.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Energy convention.
    pub fn convention(&self) -> EnergyConvention {
        self.convention
    }

    /// The growth field.
    pub fn growth(&self) -> &Growth {
        &self.growth
    }

    /// Solves the boundary-value problem. `tolerance` (> 0, dimensionless) is the target
    /// accuracy of the stretches and of u_r / R; the integrator runs with local tolerances
    /// (relative and absolute) of `0.1 · tolerance`, floored at 1e-14. On the paper
    /// benchmark the errors in u_r and ‖u‖ stay below tolerance/5 (about 1e-13 at 1e-12).
    ///
    /// Shooting: the centre stretch b₀ = x′(0)/ϑ(0) is bracketed by stepping ln b₀ away from 0
    /// (the incompressible and the uniform-growth value b₀ = 1) and then found by Brent's
    /// method to round-off on the condition P_rr(R) = 0.
    pub fn solve(&self, tolerance: f64) -> Result<RadialSolution, BenchmarkError> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(BenchmarkError::InvalidParameter {
                name: "tolerance",
                value: tolerance,
                requirement: "finite and > 0",
            });
        }
        let local = (LOCAL_TOLERANCE_FACTOR * tolerance).max(TOLERANCE_FLOOR);
        let opts = Options {
            rtol: local,
            atol: local,
            max_steps: 2_000_000,
            initial_step: None,
        };
        let residual = |t: f64| self.shoot(t.exp(), &opts, None);
        let t = find_root(residual)?;
        let b0 = t.exp();
        let mut steps = Vec::new();
        let surface_residual = self.shoot(b0, &opts, Some(&mut steps))?;
        log::debug!(
            "growing sphere λ = {}, μ = {}: b₀ = {b0}, {} steps, P_rr(R)/(λ+2μ) = {:e}",
            self.lambda,
            self.mu,
            steps.len(),
            surface_residual / (self.lambda.abs() + 2.0 * self.mu)
        );
        Ok(RadialSolution {
            problem: self.clone(),
            b0,
            steps,
            opts,
            r_start: START_RADIUS * self.radius,
        })
    }

    /// Exponent k of g = W/(ϑ ψ) = ϑᵏ: −1 per reference volume, 2 per intermediate volume.
    fn g_exponent(&self) -> i32 {
        match self.convention {
            EnergyConvention::PerReferenceVolume => -1,
            EnergyConvention::PerIntermediateVolume => 2,
        }
    }

    /// ψ_a and ψ_b, the partial derivatives of ψ(a, b) = λ/2 L² + μ/2 (a² + 2b² − 3 − 2L),
    /// L = ln(a b²).
    fn psi_derivatives(&self, a: f64, b: f64) -> (f64, f64) {
        let l = a.ln() + 2.0 * b.ln();
        let psi_a = self.lambda * l / a + self.mu * (a - 1.0 / a);
        let psi_b = 2.0 * (self.lambda * l / b + self.mu * (b - 1.0 / b));
        (psi_a, psi_b)
    }

    /// Right-hand side in s = ln r of y = (a, b, q), q = ∫ u² r² dr.
    fn rhs(&self, s: f64, y: &[f64; 3]) -> Result<[f64; 3], BenchmarkError> {
        let r = s.exp();
        let (a, b) = (y[0], y[1]);
        if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
            return Err(BenchmarkError::Breakdown {
                r,
                reason: "a stretch is no longer positive and finite",
            });
        }
        let (theta, dtheta) = check_growth(&self.growth, r)?;
        let eta = r * dtheta / theta;
        let l = a.ln() + 2.0 * b.ln();
        let (psi_a, psi_b) = self.psi_derivatives(a, b);
        let psi_aa = (self.lambda * (1.0 - l) + self.mu * (1.0 + a * a)) / (a * a);
        let psi_ab = 2.0 * self.lambda / (a * b);
        if !(psi_aa > 0.0 && psi_aa.is_finite()) {
            return Err(BenchmarkError::Breakdown {
                r,
                reason: "radial stiffness ∂²ψ/∂a² is not positive",
            });
        }
        let b_dot = a - b * (1.0 + eta);
        let k = f64::from(self.g_exponent());
        let a_dot = (psi_b - (2.0 + k * eta) * psi_a - psi_ab * b_dot) / psi_aa;
        let u = r * (theta * b - 1.0);
        let q_dot = u * u * r * r * r;
        Ok([a_dot, b_dot, q_dot])
    }

    /// Integrates outward from r₀ with a = b = b₀ and returns ψ_a at R (same sign and zero
    /// as P_rr(R) = ϑ(R)ᵏ ψ_a). Records the accepted steps if asked.
    fn shoot(
        &self,
        b0: f64,
        opts: &Options,
        mut record: Option<&mut Vec<(f64, [f64; 3])>>,
    ) -> Result<f64, BenchmarkError> {
        let r0 = START_RADIUS * self.radius;
        let theta0 = self.growth.value(0.0);
        // ∫₀^r₀ u² r² dr with u ≈ r (ϑ(0) b₀ − 1).
        let q0 = (theta0 * b0 - 1.0).powi(2) * r0.powi(5) / 5.0;
        let y_end = ode::integrate(
            |s, y: &[f64; 3]| self.rhs(s, y),
            r0.ln(),
            [b0, b0, q0],
            self.radius.ln(),
            opts,
            |s, y, _| {
                if let Some(rec) = record.as_deref_mut() {
                    rec.push((s, *y));
                }
            },
        )
        .map_err(|e| ode_error(e, self.radius))?;
        Ok(self.psi_derivatives(y_end[0], y_end[1]).0)
    }
}

fn check_growth(growth: &Growth, r: f64) -> Result<(f64, f64), BenchmarkError> {
    let theta = growth.value(r);
    let derivative = growth.derivative(r);
    if theta.is_finite() && theta > 0.0 && derivative.is_finite() {
        Ok((theta, derivative))
    } else {
        Err(BenchmarkError::InvalidGrowth { r, theta, derivative })
    }
}

fn ode_error(e: OdeError<BenchmarkError>, radius: f64) -> BenchmarkError {
    match e {
        OdeError::Rhs(e) => e,
        OdeError::StepSizeUnderflow { t } => BenchmarkError::Integration {
            r: t.exp().min(radius),
            reason: "step size underflow",
        },
        OdeError::TooManySteps { t } => BenchmarkError::Integration {
            r: t.exp().min(radius),
            reason: "too many steps",
        },
    }
}

/// Finds a zero of the shooting residual f(t), t = ln b₀, assumed increasing in t (more
/// expansion at the centre gives more radial tension at the surface): brackets it by steps
/// of growing size from t = 0 (shrinking a step that leaves the domain where the radial
/// equations are solvable), trying the other direction if that fails, then Brent's method.
fn find_root(mut f: impl FnMut(f64) -> Result<f64, BenchmarkError>) -> Result<f64, BenchmarkError> {
    let f0 = f(0.0)?;
    if f0 == 0.0 {
        return Ok(0.0);
    }
    let preferred = if f0 > 0.0 { -1.0 } else { 1.0 };
    let mut reasons = Vec::new();
    for direction in [preferred, -preferred] {
        match bracket(&mut f, f0, direction) {
            Ok((a, fa, b, fb)) => return brent(&mut f, a, fa, b, fb),
            Err(reason) => reasons.push(reason),
        }
    }
    Err(BenchmarkError::Shooting {
        reason: format!("no sign change of P_rr(R) found: {}", reasons.join("; ")),
    })
}

type Bracket = (f64, f64, f64, f64);

/// Steps t from 0 in `direction` until f changes sign; on failure, says how far it got.
fn bracket(f: &mut impl FnMut(f64) -> Result<f64, BenchmarkError>, f0: f64, direction: f64) -> Result<Bracket, String> {
    const MAX_T: f64 = 10.0;
    let (mut t, mut ft) = (0.0, f0);
    let mut step = 1e-2;
    let mut last_error = None;
    for _ in 0..400 {
        let trial = t + direction * step;
        if trial.abs() > MAX_T {
            break;
        }
        match f(trial) {
            Ok(fv) if fv == 0.0 || fv.signum() != ft.signum() => return Ok((t, ft, trial, fv)),
            Ok(fv) => {
                (t, ft) = (trial, fv);
                step *= 2.0;
            }
            Err(e) => {
                last_error = Some(e);
                step *= 0.25;
                if step < 1e-14 {
                    break;
                }
            }
        }
    }
    Err(format!(
        "towards {} b₀ the residual keeps its sign (ψ_a(R) = {ft:e} at b₀ = {}){}",
        if direction > 0.0 { "larger" } else { "smaller" },
        t.exp(),
        last_error.map(|e| format!(", beyond which {e}")).unwrap_or_default()
    ))
}

/// Brent's method (inverse quadratic interpolation, secant and bisection) on a bracket with
/// f(a) f(b) ≤ 0, to round-off in t.
fn brent(
    f: &mut impl FnMut(f64) -> Result<f64, BenchmarkError>,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
) -> Result<f64, BenchmarkError> {
    if fa == 0.0 {
        return Ok(a);
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..300 {
        if fb == 0.0 {
            return Ok(b);
        }
        if fb.signum() == fc.signum() {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 1e-16;
        let m = 0.5 * (c - b);
        if m.abs() <= tol {
            return Ok(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let rr = fb / fc;
                p = s * (2.0 * m * qq * (qq - rr) - (b - a) * (rr - 1.0));
                q = (qq - 1.0) * (rr - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = d;
            }
        } else {
            d = m;
            e = d;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b)?;
    }
    Err(BenchmarkError::Shooting {
        reason: "Brent's method did not converge in 300 iterations".into(),
    })
}

/// Radial principal stretches: radial λ_r = x′ (= ϑ a) and hoop λ_θ = x/r (= ϑ b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretches {
    /// λ_r = dx/dr.
    pub radial: f64,
    /// λ_θ = λ_φ = x/r.
    pub hoop: f64,
}

/// The solution of [`GrowingSphere::solve`]: the accepted integration steps in s = ln r of
/// (a, b, q); values between steps are obtained by re-integrating from the step before, so
/// every query is accurate to the solve's tolerance. All queries take a reference radius
/// r ∈ [0, R] and return NaN outside it.
#[derive(Clone, Debug)]
pub struct RadialSolution {
    problem: GrowingSphere,
    b0: f64,
    steps: Vec<(f64, [f64; 3])>,
    opts: Options,
    r_start: f64,
}

impl RadialSolution {
    /// The problem solved.
    pub fn problem(&self) -> &GrowingSphere {
        &self.problem
    }

    /// Elastic stretch at the centre, b₀ = a(0) = b(0) = x′(0)/ϑ(0) (= Jₑ(0)^(1/3)).
    pub fn centre_elastic_stretch(&self) -> f64 {
        self.b0
    }

    /// Number of accepted integration steps.
    pub fn step_count(&self) -> usize {
        self.steps.len().saturating_sub(1)
    }

    /// (a, b, q) at r, with a = b = b₀ below the start radius r₀ = 1e-8 R.
    fn state(&self, r: f64) -> Option<[f64; 3]> {
        if !(r >= 0.0 && r <= self.problem.radius) {
            return None;
        }
        if r <= self.r_start {
            return Some([self.b0, self.b0, 0.0]);
        }
        let s = r.ln();
        let last = self.steps.last()?;
        if s >= last.0 {
            return Some(last.1);
        }
        let i = self.steps.partition_point(|st| st.0 <= s).saturating_sub(1);
        let (s_i, y_i) = self.steps[i];
        if s == s_i {
            return Some(y_i);
        }
        let opts = Options {
            initial_step: Some(s - s_i),
            ..self.opts
        };
        ode::integrate(
            |s, y: &[f64; 3]| self.problem.rhs(s, y),
            s_i,
            y_i,
            s,
            &opts,
            |_, _, _| {},
        )
        .ok()
    }

    /// Radial displacement u_r(r) = x(r) − r (length unit of R); NaN outside [0, R].
    pub fn displacement(&self, r: f64) -> f64 {
        match self.state(r) {
            Some(y) => r * (self.problem.growth.value(r) * y[1] - 1.0),
            None => f64::NAN,
        }
    }

    /// Principal stretches x′ and x/r at r (NaN outside [0, R]).
    pub fn stretch(&self, r: f64) -> Stretches {
        match self.state(r) {
            Some(y) => {
                let theta = self.problem.growth.value(r);
                Stretches {
                    radial: theta * y[0],
                    hoop: theta * y[1],
                }
            }
            None => Stretches {
                radial: f64::NAN,
                hoop: f64::NAN,
            },
        }
    }

    /// Radial component of the first Piola–Kirchhoff stress, P_rr = ∂W/∂x′ = ϑᵏ ψ_a (units of
    /// λ, μ); zero at r = R for the traction-free surface.
    pub fn radial_piola_stress(&self, r: f64) -> f64 {
        match self.state(r) {
            Some(y) => {
                let theta = self.problem.growth.value(r);
                theta.powi(self.problem.g_exponent()) * self.problem.psi_derivatives(y[0], y[1]).0
            }
            None => f64::NAN,
        }
    }

    /// Radial Cauchy stress σ_rr = P_rr x′/J = ϑᵏ ψ_a / (ϑ² b²) (units of λ, μ).
    pub fn radial_stress(&self, r: f64) -> f64 {
        match self.state(r) {
            Some(y) => {
                let theta = self.problem.growth.value(r);
                let g = theta.powi(self.problem.g_exponent());
                g * self.problem.psi_derivatives(y[0], y[1]).0 / (theta * theta * y[1] * y[1])
            }
            None => f64::NAN,
        }
    }

    /// Hoop Cauchy stress σ_θθ = σ_φφ = P_θθ (x/r)/J = ϑᵏ ψ_b / (2 ϑ² a b) (units of λ, μ).
    pub fn hoop_stress(&self, r: f64) -> f64 {
        match self.state(r) {
            Some(y) => {
                let theta = self.problem.growth.value(r);
                let g = theta.powi(self.problem.g_exponent());
                g * self.problem.psi_derivatives(y[0], y[1]).1 / (2.0 * theta * theta * y[0] * y[1])
            }
            None => f64::NAN,
        }
    }

    /// ‖u‖_L² over the eighth of the ball (the finite element domain of the benchmark):
    /// sqrt(π/2 ∫₀^R u_r² r² dr), with the integral carried along the ODE (q′ = u² r³ in s) and
    /// so accurate to the solve's tolerance. Unit: length^(5/2).
    pub fn l2_norm_eighth(&self) -> f64 {
        let q = self.steps.last().map_or(f64::NAN, |st| st.1[2]);
        (std::f64::consts::FRAC_PI_2 * q).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use EnergyConvention::{PerIntermediateVolume, PerReferenceVolume};

    const RADII: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

    /// docs/benchmarks.md, "Reference values": λ, then u_r at RADII and ‖u‖ over the eighth ball (μ = 1).
    const REFERENCE_TABLE: [(f64, [f64; 5]); 4] = [
        (
            1.0,
            [
                3.061554293470e-02,
                7.880931787841e-02,
                1.435938827751e-01,
                2.240287745056e-01,
                1.138468692663e-01,
            ],
        ),
        (
            10.0,
            [
                1.776916685582e-02,
                6.178729244961e-02,
                1.315906978697e-01,
                2.266332627386e-01,
                1.091069168177e-01,
            ],
        ),
        (
            100.0,
            [
                1.452352162075e-02,
                5.721756726759e-02,
                1.282120112006e-01,
                2.275781973998e-01,
                1.078905705078e-01,
            ],
        ),
        (
            1e4,
            [
                1.411638861108e-02,
                5.663212863809e-02,
                1.277706088212e-01,
                2.277102413318e-01,
                1.077357418042e-01,
            ],
        ),
    ];
    const INTERMEDIATE_TABLE: [(f64, [f64; 5]); 4] = [
        (
            1.0,
            [
                3.478224449003e-02,
                8.398897466132e-02,
                1.481770738866e-01,
                2.277212286754e-01,
                1.167701640581e-01,
            ],
        ),
        (
            10.0,
            [
                1.912203045288e-02,
                6.345748939945e-02,
                1.329395824599e-01,
                2.274919039069e-01,
                1.098875261925e-01,
            ],
        ),
        (
            100.0,
            [
                1.468580375825e-02,
                5.742162439499e-02,
                1.283758077661e-01,
                2.276756467898e-01,
                1.079824048575e-01,
            ],
        ),
        (
            1e4,
            [
                1.411804543987e-02,
                5.663421794146e-02,
                1.277722855983e-01,
                2.277112299821e-01,
                1.077366778942e-01,
            ],
        ),
    ];
    const INCOMPRESSIBLE: [f64; 4] = [
        1.411221972642e-02,
        5.662611855599e-02,
        1.277660659506e-01,
        2.277116109172e-01,
    ];

    fn values(solution: &RadialSolution) -> [f64; 5] {
        let mut v = [0.0; 5];
        for (vi, r) in v.iter_mut().zip(RADII) {
            *vi = solution.displacement(r);
        }
        v[4] = solution.l2_norm_eighth();
        v
    }

    /// Reproduces one table of docs/benchmarks.md ("Reference values"); returns the largest |ours − reference|.
    fn check_table(convention: EnergyConvention, table: &[(f64, [f64; 5]); 4], tolerance: f64) -> f64 {
        let mut worst: f64 = 0.0;
        for (lambda, reference) in table {
            let solution = GrowingSphere::paper(*lambda, 1.0, convention)
                .unwrap()
                .solve(tolerance)
                .unwrap();
            for (ours, theirs) in values(&solution).iter().zip(reference) {
                worst = worst.max((ours - theirs).abs());
            }
        }
        worst
    }

    #[test]
    fn reproduces_reference_volume_table() {
        // The references carry 13 significant digits (rounding ≤ 5e-14) and are accurate to
        // about 1e-13; our error at tolerance 1e-12 is of that size too.
        let worst = check_table(PerReferenceVolume, &REFERENCE_TABLE, 1e-12);
        assert!(worst < 1e-12, "largest deviation {worst:e}");
    }

    #[test]
    fn reproduces_intermediate_volume_table() {
        let worst = check_table(PerIntermediateVolume, &INTERMEDIATE_TABLE, 1e-12);
        assert!(worst < 1e-12, "largest deviation {worst:e}");
    }

    #[test]
    fn coarse_tolerance_is_met() {
        // The requested tolerance bounds the actual error (here with a margin of 5).
        for (tolerance, convention, table) in [
            (1e-8, PerReferenceVolume, &REFERENCE_TABLE),
            (1e-10, PerIntermediateVolume, &INTERMEDIATE_TABLE),
        ] {
            let worst = check_table(convention, table, tolerance);
            assert!(worst < 0.2 * tolerance, "tolerance {tolerance:e}: deviation {worst:e}");
        }
    }

    #[test]
    fn uniform_growth_is_stress_free_scaling() {
        for convention in [PerReferenceVolume, PerIntermediateVolume] {
            for lambda in [-0.5, 0.0, 1.0, 100.0, 1e6] {
                let ball = GrowingSphere::new(lambda, 1.0, 2.0, convention, Growth::constant(1.5)).unwrap();
                let solution = ball.solve(1e-12).unwrap();
                assert_eq!(solution.centre_elastic_stretch(), 1.0);
                for r in [0.0, 1e-9, 0.3, 1.0, 1.7, 2.0] {
                    assert!(
                        (solution.displacement(r) - 0.5 * r).abs() <= 4.0 * f64::EPSILON * r,
                        "r = {r}"
                    );
                    let st = solution.stretch(r);
                    assert!((st.radial - 1.5).abs() < 1e-15 && (st.hoop - 1.5).abs() < 1e-15);
                    assert!(solution.radial_stress(r).abs() < 1e-14 && solution.hoop_stress(r).abs() < 1e-14);
                }
                // ‖0.5 r‖² over the eighth ball: π/2 · 0.25 · R⁵/5.
                let exact = (std::f64::consts::FRAC_PI_2 * 0.25 * 32.0 / 5.0).sqrt();
                assert!((solution.l2_norm_eighth() - exact).abs() < 1e-13 * exact);
            }
        }
    }

    #[test]
    fn incompressible_closed_form() {
        let growth = Growth::default();
        for (r, reference) in RADII.iter().zip(INCOMPRESSIBLE) {
            // The references carry 13 significant digits: rounding up to 5e-14.
            assert!((incompressible_displacement(&growth, *r) - reference).abs() < 6e-14);
        }
        // A non-polynomial growth: ϑ = e^r, x³ = 3∫ e^{3s} s² ds in closed form.
        let growth = Growth::new(f64::exp, f64::exp);
        let r: f64 = 0.8;
        let x3 = ((9.0 * r * r - 6.0 * r + 2.0) * (3.0 * r).exp() - 2.0) / 9.0;
        assert!((incompressible_displacement(&growth, r) - (x3.cbrt() - r)).abs() < 1e-14);
        assert!(incompressible_displacement(&growth, -1.0).is_nan());
        assert_eq!(incompressible_displacement(&growth, 0.0), 0.0);
    }

    #[test]
    fn approaches_incompressible_limit() {
        let growth = Growth::default();
        for convention in [PerReferenceVolume, PerIntermediateVolume] {
            let mut previous = [f64::INFINITY; 4];
            for lambda in [1.0, 10.0, 100.0, 1e3, 1e4, 1e5] {
                let solution = GrowingSphere::paper(lambda, 1.0, convention)
                    .unwrap()
                    .solve(1e-12)
                    .unwrap();
                for (i, r) in RADII.iter().enumerate() {
                    let gap = (solution.displacement(*r) - incompressible_displacement(&growth, *r)).abs();
                    // Per intermediate volume u(R) at λ = 1 happens to lie closer to the limit
                    // than at λ = 10 (the gap changes sign in between); monotone from λ = 10 on.
                    if i == 0 || lambda > 10.0 {
                        assert!(gap < previous[i], "{convention:?} λ = {lambda}, r = {r}: {gap:e}");
                    }
                    previous[i] = gap;
                }
                if lambda == 1e4 {
                    // docs/benchmarks.md, "Reference values": about 4e-4 relative at r = 0.25.
                    let relative = previous[0] / INCOMPRESSIBLE[0];
                    assert!(
                        (2e-4..6e-4).contains(&relative),
                        "{convention:?}: relative gap {relative:e}"
                    );
                }
            }
            // The gap closes like μ/λ: at λ = 1e5 it is about a tenth of that at 1e4.
            assert!(previous[0] / INCOMPRESSIBLE[0] < 6e-5);
        }
    }

    #[test]
    fn surface_is_traction_free_and_stresses_consistent() {
        for convention in [PerReferenceVolume, PerIntermediateVolume] {
            for lambda in [1.0, 1e4] {
                let solution = GrowingSphere::paper(lambda, 1.0, convention)
                    .unwrap()
                    .solve(1e-12)
                    .unwrap();
                let scale = lambda + 2.0 * 1.0;
                assert!(solution.radial_piola_stress(1.0).abs() < 1e-14 * scale);
                assert!(solution.radial_stress(1.0).abs() < 1e-14 * scale);
                // Near the centre the stress state is hydrostatic; growth that increases outward
                // puts the core in compression... or tension, depending on the convention's
                // weighting; check only σ_rr = σ_θθ at the centre.
                let (srr, stt) = (solution.radial_stress(1e-9), solution.hoop_stress(1e-9));
                assert!((srr - stt).abs() < 1e-12 * scale, "{srr} vs {stt}");
                // J = x′ (x/r)² = ϑ³ Jₑ and σ = P Fᵀ / J for the radial component.
                let r = 0.6;
                let st = solution.stretch(r);
                let sigma = solution.radial_piola_stress(r) * st.radial / (st.radial * st.hoop * st.hoop);
                assert!((sigma - solution.radial_stress(r)).abs() < 1e-13 * scale);
            }
        }
    }

    #[test]
    fn equilibrium_holds_between_steps() {
        // (r² P_rr)′ = 2 r P_θθ, checked by central differences at points between steps.
        let solution = GrowingSphere::paper(10.0, 1.0, PerReferenceVolume)
            .unwrap()
            .solve(1e-13)
            .unwrap();
        let ball = solution.problem();
        for r in [0.123, 0.4567, 0.891] {
            let h = 1e-4;
            let m = |r: f64| r * r * solution.radial_piola_stress(r);
            let lhs = (m(r + h) - m(r - h)) / (2.0 * h);
            let st = solution.stretch(r);
            let theta = ball.growth().value(r);
            let (_, psi_b) = ball.psi_derivatives(st.radial / theta, st.hoop / theta);
            let rhs = r * psi_b / theta;
            assert!((lhs - rhs).abs() < 1e-8, "r = {r}: {lhs} vs {rhs}");
        }
        // Interpolated displacement is consistent with the radial stretch: u′ = x′ − 1.
        let r = 0.37;
        let h = 1e-4;
        let du = (solution.displacement(r + h) - solution.displacement(r - h)) / (2.0 * h);
        assert!((du - (solution.stretch(r).radial - 1.0)).abs() < 1e-8);
    }

    #[test]
    fn halving_the_tolerance_changes_less_than_the_tolerance() {
        for convention in [PerReferenceVolume, PerIntermediateVolume] {
            for lambda in [1.0, 100.0, 1e4] {
                let ball = GrowingSphere::paper(lambda, 1.0, convention).unwrap();
                for tolerance in [1e-8, 1e-10, 1e-12] {
                    let coarse = values(&ball.solve(tolerance).unwrap());
                    let fine = values(&ball.solve(0.5 * tolerance).unwrap());
                    for (c, f) in coarse.iter().zip(fine) {
                        assert!(
                            (c - f).abs() < tolerance,
                            "λ = {lambda}, tol = {tolerance:e}: {:e}",
                            c - f
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn other_radius_scales() {
        // ϑ(r) = 1 + 0.3 r/R on a ball of radius R is the unit problem scaled by R.
        let radius = 3.0;
        let growth = Growth::linear(1.0, 0.3 / radius);
        let ball = GrowingSphere::new(10.0, 1.0, radius, PerReferenceVolume, growth).unwrap();
        let solution = ball.solve(1e-12).unwrap();
        let (_, reference) = REFERENCE_TABLE[1];
        for (r, u) in RADII.iter().zip(reference) {
            assert!((solution.displacement(r * radius) - radius * u).abs() < 1e-11);
        }
        assert!((solution.l2_norm_eighth() - radius.powf(2.5) * reference[4]).abs() < 1e-11);
    }

    #[test]
    fn queries_outside_the_ball_are_nan() {
        let solution = GrowingSphere::paper(1.0, 1.0, PerReferenceVolume)
            .unwrap()
            .solve(1e-10)
            .unwrap();
        for r in [-0.1, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
            assert!(solution.displacement(r).is_nan());
            assert!(solution.radial_stress(r).is_nan());
            assert!(solution.stretch(r).radial.is_nan());
        }
        assert_eq!(solution.displacement(0.0), 0.0);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let new = |lambda, mu, radius| GrowingSphere::new(lambda, mu, radius, PerReferenceVolume, Growth::default());
        for (lambda, mu, radius) in [
            (1.0, 0.0, 1.0),
            (1.0, -1.0, 1.0),
            (-2.0 / 3.0, 1.0, 1.0),
            (-1.0, 1.0, 1.0),
            (1.0, 1.0, 0.0),
            (1.0, 1.0, -1.0),
            (f64::NAN, 1.0, 1.0),
            (1.0, f64::INFINITY, 1.0),
            (1.0, 1.0, f64::NAN),
        ] {
            assert!(
                matches!(new(lambda, mu, radius), Err(BenchmarkError::InvalidParameter { .. })),
                "λ = {lambda}, μ = {mu}, R = {radius}"
            );
        }
        let ball = new(1.0, 1.0, 1.0).unwrap();
        for tolerance in [0.0, -1e-10, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                ball.solve(tolerance),
                Err(BenchmarkError::InvalidParameter { name: "tolerance", .. })
            ));
        }
        for growth in [
            Growth::linear(1.0, -2.0),
            Growth::linear(0.0, 1.0),
            Growth::new(|r| 1.0 + r, |_| f64::NAN),
        ] {
            let result = GrowingSphere::new(1.0, 1.0, 1.0, PerReferenceVolume, growth);
            assert!(
                matches!(result, Err(BenchmarkError::InvalidGrowth { .. })),
                "{result:?}"
            );
        }
    }

    #[test]
    fn strong_growth_beyond_convexity() {
        // docs/benchmarks.md: ϑ = 1 + 3r drives Jₑ(0) beyond e, where ln² J stops being convex.
        // While the radial stiffness ψ_aa stays positive the shooting still works.
        let e = std::f64::consts::E;
        for (convention, lambda, beyond_e) in [
            (PerReferenceVolume, 0.1, true),
            (PerReferenceVolume, 0.5, true),
            (PerReferenceVolume, 1.0, false),
            (PerReferenceVolume, 10.0, false),
            (PerIntermediateVolume, 1.0, true),
            (PerIntermediateVolume, 2.0, true),
            (PerIntermediateVolume, 10.0, true),
            (PerIntermediateVolume, 12.0, false),
        ] {
            let ball = GrowingSphere::new(lambda, 1.0, 1.0, convention, Growth::linear(1.0, 3.0)).unwrap();
            let solution = ball.solve(1e-12).unwrap();
            let je0 = solution.centre_elastic_stretch().powi(3);
            assert_eq!(je0 > e, beyond_e, "{convention:?} λ = {lambda}: Jₑ(0) = {je0}");
            assert!(solution.radial_piola_stress(1.0).abs() < 1e-12 * (lambda + 2.0));
            let finer = ball.solve(0.5e-12).unwrap();
            for r in RADII {
                assert!((solution.displacement(r) - finer.displacement(r)).abs() < 1e-12);
            }
        }
        // Known limitation, reported rather than hidden: per intermediate volume with
        // 2.5 ≲ λ ≲ 9.5 (μ = 1) every trajectory loses radial ellipticity (ψ_aa = 0, first at
        // the centre) before P_rr(R) reaches 0, so no smooth radial equilibrium with ψ_aa > 0
        // exists and the shooting fails with an explanation.
        for lambda in [3.0, 5.0, 9.0] {
            let ball = GrowingSphere::new(lambda, 1.0, 1.0, PerIntermediateVolume, Growth::linear(1.0, 3.0)).unwrap();
            let result = ball.solve(1e-10);
            assert!(
                matches!(result, Err(BenchmarkError::Shooting { .. })),
                "λ = {lambda}: {result:?}"
            );
        }
    }
}
