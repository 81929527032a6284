//! Quasi-static nutrient (oxygen) diffusion with uptake in a ball: closed forms for linear
//! uptake and a spectral radial reference solver for general uptake such as Michaelis–Menten.
//!
//! # The problem
//!
//! A concentration c (any unit, e.g. mol/m³) in a ball of radius R (length), diffusivity
//! D > 0 (length²/time) and uptake rate r(c) (concentration/time) satisfies, quasi-statically,
//! D Δc = r(c). By radial symmetry
//!
//! > D (c″ + (2/r) c′) = r(c)  on (0, R),  c′(0) = 0,
//!
//! with, at r = R, either
//!
//! > Dirichlet: c(R) = c∞,  or  Robin (exchange): −D c′(R) = κ (c(R) − c_far),  κ > 0,
//!
//! κ a mass-transfer coefficient (length/time). In the Robin condition D c′(R), the diffusive
//! flux *into* the ball (its outward normal component is −D c′(R)), equals κ (c_far − c(R)):
//! nutrient flows in when c_far > c(R). The Biot (Sherwood) number Bi = κR/D compares exchange
//! with diffusion; Bi → ∞ recovers the Dirichlet condition with c∞ = c_far.
//!
//! # Linear uptake r = βc: closed forms
//!
//! With α = √(β/D) (1/length) and the Thiele modulus X = αR, the regular solutions of
//! c″ + 2c′/r = α²c are c = A sinh(αr)/r (cosh(αr)/r is singular at r = 0).
//!
//! **Dirichlet** ([`linear_uptake_dirichlet`]): c(R) = c∞ gives A = c∞ R / sinh X,
//!
//! > c(r) = c∞ R sinh(αr) / (r sinh(αR)),  c(0) = c∞ X / sinh X.
//!
//! **Robin** ([`linear_uptake_robin`]): c′(R) = A (αR cosh X − sinh X)/R² = c(R) g(X)/R with
//! g(X) := X coth X − 1 ≥ 0. Inserting into −D c′(R) = κ (c(R) − c_far):
//!
//! > −D g c(R)/R = κ c(R) − κ c_far  ⇒  c(R) = c_far Bi / (Bi + g(X)),
//! > A = c(R) R / sinh X = κ c_far R² / (D (X cosh X − sinh X) + κ R sinh X),
//!
//! i.e. the Robin solution is the Dirichlet one with c∞ replaced by c(R) ≤ c_far; its inflow
//! is D c′(R) = D c(R) g(X)/R.
//!
//! **Stable evaluation.** Write sinh t / t = eᵗ E(t) with E(t) = (1 − e^{−2t})/(2t) =
//! −expm1(−2t)/(2t) ∈ (0, 1]. Then
//!
//! > c(r)/c∞ = (X/x)(sinh x / sinh X) = e^{α(r−R)} E(αr)/E(αR),  x = αr,
//!
//! whose exponent is ≤ 0 and whose ratio is ≤ 1/E(X) < 2X + 1: nothing overflows for any X
//! (the centre value underflows gracefully to 0 beyond X ≈ 740), and there is no cancellation:
//! E comes from `expm1`, or for t < 10⁻³ (including r = 0) from its Taylor series
//! 1 − t + 2t²/3 − t³/3 + 2t⁴/15 − 2t⁵/45 (truncation < 2·10⁻²⁰). g(X) is summed for X < 2 as the
//! ratio of two positive series, (X cosh X − sinh X)/X = Σ_{n≥1} 2n X^{2n}/(2n+1)! over
//! sinh X / X = Σ_{n≥0} X^{2n}/(2n+1)!, and for X ≥ 2 as X (1 + 2e^{−2X}/(−expm1(−2X))) − 1.
//! The relative error is a few ulps times (1 + α|r − R|), the conditioning of e^{α(r−R)}.
//!
//! **L² norms.** [`radial_l2_norm_squared`] integrates `fraction` · 4π ∫₀^R f(r)² r² dr by
//! 30-point Gauss–Legendre panels, four uniform ones on [0, R/2] and a geometric grading
//! [R − R 2^{−k}, R − R 2^{−k−1}] (k = 1, …, 29, then the last panel [R − R 2^{−30}, R]) that
//! resolves boundary layers e^{α(r−R)} down to widths 10⁻⁹ R. For the Dirichlet closed form it
//! agrees with the exact ∫₀^R c² r² dr = c∞² R³ (sinh 2X − 2X)/(4X sinh² X)
//! ([`linear_uptake_dirichlet_l2_norm_squared`]) to ≤ 6·10⁻¹⁶ relative for 0 ≤ X ≤ 1000
//! (measured; the test asserts 10⁻¹⁴). It is meant for the denominators of relative L² errors
//! (`fraction` = 1/8 for an octant).
//!
//! # Michaelis–Menten uptake
//!
//! r(c) = r_max c/(K + c) ([`RadialNutrient::michaelis_menten`]), r_max in concentration/time,
//! K (the half-saturation constant) in concentration; φ² = r_max R²/(DK) is its Thiele
//! modulus squared. For c ≪ K it is linear with β = r_max/K.
//!
//! **The K ≫ c limit, with bounds.** Let c_M solve the Michaelis–Menten problem, c_L the
//! linear one with β = r_max/K and the same boundary condition, and c_b ≥ 0 the boundary value
//! (c∞ or c_far). Since r_max c/(K + c) − βc = −β c²/(K + c), the difference δ = c_M − c_L solves
//!
//! > −D Δδ + β δ = β c_M²/(K + c_M) =: f,  δ(R) = 0 (or D δ′(R) + κ δ(R) = 0).
//!
//! By the maximum principle 0 ≤ c_M ≤ c_b, so 0 ≤ f ≤ β c_b²/(K + c_b) (t²/(K + t) increases),
//! and the comparison principle for −DΔ + β (the constant f_max/β is a supersolution, also for
//! the Robin condition) gives the first-order bound
//!
//! > 0 ≤ c_M − c_L ≤ c_b²/(K + c_b) < c_b · (c_b/K):
//!
//! the relative difference is at most c_b/K. Sharper, against the first-order term δ₁, the
//! solution of −DΔδ₁ + βδ₁ = β c_L²/K (0 ≤ δ₁ ≤ c_b²/K by the same argument): f ≥ β c_L²/(K + c_b)
//! (as c_L ≤ c_M ≤ c_b) and f ≤ β (c_L + δ)²/K ≤ β c_L²/K + β (2c_b Δ + Δ²)/K with
//! Δ = c_b²/(K + c_b), hence for c_b ≤ K
//!
//! > K/(K + c_b) · δ₁ ≤ c_M − c_L ≤ δ₁ + 3 c_b³/K²,
//!
//! so K (c_M − c_L)/c_b² = K δ₁/c_b² + O(c_b/K), a K-independent profile plus a first-order
//! correction. (Measured at X = 5: max K δ₁/c_b² = 0.1156 for Dirichlet, 0.0347 for Robin with
//! Bi = 2.)
//!
//! # The radial solver
//!
//! [`RadialNutrient::solve`] writes c(r) = u(s) with s = (r/R)². Then c′ = 2r u_s/R² and
//!
//! > c″ + (2/r) c′ = (4 s u_ss + 6 u_s)/R²,
//!
//! so with u a polynomial in s (c an even polynomial in r) c′(0) = 0 holds by construction and
//! the regular singular point is gone: at r = 0 the equation reads 6 u_s = R² r(c)/D, which is
//! 3 c″(0) = r(c(0))/D (the limit of c″ + 2c′/r). In y = 2s − 1 ∈ [−1, 1] the equation is
//!
//! > 8 (1 + y) u_yy + 12 u_y = (R²/D) r(u),
//!
//! and c′(R) = (4/R) u_y(1). It is collocated at the Chebyshev–Lobatto points
//! y_j = cos(jπ/N), j = 0, …, N (N = the `degree` in s, so the polynomial has degree 2N in r;
//! r_j = R cos(jπ/(2N)), clustered at r = R with spacing ~ R (π/2N)²/2 there, which resolves
//! the boundary layer), with the equation at j = 1, …, N (r_N = 0 is a node) and the boundary
//! condition at j = 0: u_0 = c∞, or 4 u_y(1) + Bi u_0 = Bi c_far. The first-derivative matrix
//! is Trefethen's (*Spectral Methods in MATLAB*, 2000, `cheb`, with the trigonometric form of
//! y_i − y_j and the negative-sum diagonal), the second Welfert's recursion
//! D2_ij = 2 D_ij (D_ii − 1/(y_i − y_j)) with a negative-sum diagonal. The residual is evaluated
//! as (L u)_i = Σ_{k≠i} L_ik (u_k − u_i) (L annihilates constants), whose rounding is
//! ~ε Σ_k |L_ik| |u_k − u_i| instead of ε N⁴ ‖u‖∞: as Newton is iterative refinement on this
//! residual, the solution's round-off stays ~10⁻¹⁵ at any degree (with the plain product it
//! grew like N², to 10⁻¹¹ at N = 256).
//!
//! **Newton.** The nonlinear system is solved by damped Newton with the exact Jacobian (dense
//! LU with partial pivoting), starting from the linear closed form with the secant rate
//! β₀ = r(c_b)/c_b when that is positive (for linear uptake the start is the closed form),
//! otherwise from the constant c_b. A step is halved (at most 40 times) until the trial
//! residual is finite and its max norm decreased by a factor (1 − 10⁻⁴ λ), or lies below the
//! residual that rounding the nodal values alone leaves, 64 ε maxⱼ (Σ_k |L_jk u_k| + (R²/D) |r(uⱼ)|).
//! The iteration has converged when a full step has ‖δu‖∞ ≤ 10⁻¹¹ max(‖u‖∞, |c_b|): by
//! quadratic convergence the remaining iteration error is then ~10⁻²² relative, far below the
//! discretisation error. Failure (a non-finite uptake at the start, a singular Jacobian, a
//! failed line search, more than 100 iterations) is a [`BenchmarkError::Breakdown`] (the
//! error type has no variant of its own for Newton). [`RadialProfile::value`] evaluates the
//! collocation polynomial by the barycentric formula (stable on Chebyshev points), so it is as
//! accurate between the nodes as at them. [`RadialProfile::surface_flux`] comes from the
//! balance R² D c′(R) = ∫₀^R r(c) r² dr (quadrature of the interpolant), as accurate as the
//! values; differentiating the polynomial at R would amplify their error ~N².
//!
//! **Accuracy (measured; [`DEFAULT_DEGREE`] = 96; max error over 201 radii and the nodes,
//! relative to the boundary value; R = 1.5, D = 2).** Linear uptake: Dirichlet 1.6·10⁻¹⁵
//! (X = 1), 1.6·10⁻¹⁵ (X = 5), 2.2·10⁻¹⁵ (X = 20); Robin with Bi = 1 / Bi = 10: 1.5 / 1.6·10⁻¹⁵,
//! 0.3 / 1.3·10⁻¹⁵, 0.2 / 1.0·10⁻¹⁵; relative L² errors ≤ 1.4·10⁻¹⁵; surface flux ≤ 10⁻¹⁵
//! relative (the tests assert 10⁻¹², the requirement being 10⁻¹⁰). At the same degree the
//! Dirichlet error is 8·10⁻¹⁵ at X = 100, 1.3·10⁻¹⁴ at X = 200 and 1.8·10⁻¹⁴ at X = 500 (the
//! conditioning of e^{α(r−R)}); the degree needed for round-off accuracy is about 5√X
//! (32 for X ≤ 50, 48 for X = 100, 64 for X = 200, 96 for X = 500; at degree 64, X = 500 is
//! only 10⁻⁸ accurate). Michaelis–Menten (K = 2, Dirichlet and Robin with Bi = 2), resolution
//! study degree 96 against 192: ≤ 6·10⁻¹⁵ relative for φ² ≤ 400 with c_b/K ≤ 100 and for
//! φ² = 2500 with c_b/K ≤ 10 (and for c_b/K = 100 with Robin), 1.5·10⁻¹¹ for φ² = 2500,
//! c_b/K = 100 with Dirichlet (a near-dead core, c(0) ≈ 0); degree 48 against 192 differs by
//! up to 1.8·10⁻¹¹ (φ² = 400, c_b/K = 100, Robin) and 3·10⁻⁹ (φ² = 2500, c_b/K = 10), so the
//! study resolves the error. Newton takes 1 iteration for linear and 3–12 for these
//! Michaelis–Menten problems. A solve at the default degree takes about 1.5 ms (linear) to
//! 7 ms (the hardest Michaelis–Menten case) in the test profile (opt-level 1).
//!
//! ```
//! use immergrow::benchmarks::nutrient::{
//!     linear_uptake_dirichlet, RadialBoundary, RadialNutrient, DEFAULT_DEGREE,
//! };
//!
//! // β = 25 D / R², so αR = 5.
//! let boundary = RadialBoundary::Dirichlet { value: 1.0 };
//! let problem = RadialNutrient::linear(1.0, 2.0, 50.0, boundary).unwrap();
//! let profile = problem.solve(DEFAULT_DEGREE).unwrap();
//! let exact = linear_uptake_dirichlet(0.3, 1.0, 5.0, 1.0);
//! assert!((profile.value(0.3) - exact).abs() < 1e-12);
//! ```

use super::BenchmarkError;
use immergrow_quadrature::gauss::gauss_legendre;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::fmt;
use std::sync::Arc;

/// Default polynomial degree N in s = (r/R)² of [`RadialNutrient::solve`] (N + 1 collocation
/// nodes): round-off accuracy (≤ 2·10⁻¹⁴ relative to the boundary value, measured) for linear
/// uptake up to αR = 500 and for Michaelis–Menten uptake with φ² = r_max R²/(DK) ≤ 400,
/// c_b/K ≤ 100 or φ² ≤ 2500, c_b/K ≤ 10 (module documentation); about 1.5 ms per solve.
pub const DEFAULT_DEGREE: usize = 96;

/// Largest degree [`RadialNutrient::solve`] accepts (the dense solve costs O(N³)).
pub const MAX_DEGREE: usize = 1024;

/// Taylor series of E(t) = (1 − e^{−2t})/(2t) below this argument.
const SERIES_LIMIT: f64 = 1e-3;

/// Gauss–Legendre points per panel of [`radial_l2_norm_squared`].
const L2_POINTS: usize = 30;

/// Uniform panels on [0, R/2] in [`radial_l2_norm_squared`].
const L2_CORE_PANELS: usize = 4;

/// Geometric levels towards r = R in [`radial_l2_norm_squared`]: the last panel has width
/// R 2^{−L2_LEVELS}.
const L2_LEVELS: i32 = 30;

/// Newton converges when a full step is at most this times max(‖u‖∞, |c_b|).
const NEWTON_TOLERANCE: f64 = 1e-11;

/// Newton iterations before giving up.
const MAX_NEWTON_ITERATIONS: usize = 100;

/// Step halvings of the line search before giving up.
const MAX_HALVINGS: usize = 40;

/// E(t) = (1 − e^{−2t})/(2t) = e^{−t} sinh(t)/t for t ≥ 0, E(0) = 1, without cancellation.
fn exp_sinhc(t: f64) -> f64 {
    if t < SERIES_LIMIT {
        // 1 − t + 2t²/3 − t³/3 + 2t⁴/15 − 2t⁵/45 (next term 4t⁶/315).
        1.0 + t * (-1.0 + t * (2.0 / 3.0 + t * (-1.0 / 3.0 + t * (2.0 / 15.0 - t * (2.0 / 45.0)))))
    } else {
        -(-2.0 * t).exp_m1() / (2.0 * t)
    }
}

/// The Dirichlet shape (R sinh(αr))/(r sinh(αR)) = e^{α(r−R)} E(αr)/E(αR), 0 ≤ r ≤ R.
fn dirichlet_shape(r: f64, radius: f64, alpha: f64) -> f64 {
    (alpha * (r - radius)).exp() * exp_sinhc(alpha * r) / exp_sinhc(alpha * radius)
}

/// g(X) = X coth X − 1 ≥ 0 without cancellation (module documentation).
fn x_coth_x_minus_one(x: f64) -> f64 {
    if x < 2.0 {
        // (X cosh X − sinh X)/X = Σ_{n≥1} 2n X^{2n}/(2n+1)!, sinh X/X = Σ_{n≥0} X^{2n}/(2n+1)!.
        let x2 = x * x;
        let mut term = 1.0; // X^{2n}/(2n+1)!
        let (mut numerator, mut denominator) = (0.0, 1.0);
        for n in 1..40 {
            let k = 2.0 * n as f64;
            term *= x2 / (k * (k + 1.0));
            numerator += k * term;
            denominator += term;
            if term < 1e-18 * denominator {
                break;
            }
        }
        numerator / denominator
    } else {
        let e = (-2.0 * x).exp();
        x * (1.0 + 2.0 * e / -(-2.0 * x).exp_m1()) - 1.0
    }
}

/// Common validation of the closed forms: 0 ≤ r ≤ R, R > 0, α ≥ 0, all finite.
fn closed_form_inputs_valid(r: f64, radius: f64, alpha: f64) -> bool {
    radius.is_finite() && radius > 0.0 && alpha.is_finite() && alpha >= 0.0 && r >= 0.0 && r <= radius
}

/// Linear uptake r = βc with a Dirichlet surface value: c(r) = c∞ R sinh(αr)/(r sinh(αR)),
/// α = √(β/D) (1/length), c(0) = c∞ αR/sinh(αR); r and `radius` (R) in the same length unit,
/// the result in the unit of `c_inf`.
///
/// Evaluated as c∞ e^{α(r−R)} E(αr)/E(αR) (module documentation): no overflow or cancellation
/// for any αR (checked to αR = 1000), a few ulps times (1 + α(R − r)) relative. Returns NaN
/// unless 0 ≤ r ≤ R, R > 0 and α ≥ 0 (α = 0 gives the constant c∞), all finite.
pub fn linear_uptake_dirichlet(r: f64, radius: f64, alpha: f64, c_inf: f64) -> f64 {
    if !closed_form_inputs_valid(r, radius, alpha) {
        return f64::NAN;
    }
    c_inf * dirichlet_shape(r, radius, alpha)
}

/// The surface value c(R) = c_far Bi/(Bi + αR coth(αR) − 1), Bi = κR/D, of the linear-uptake
/// Robin problem (module documentation); NaN for invalid inputs (as [`linear_uptake_robin`]).
pub fn linear_uptake_robin_surface_value(radius: f64, alpha: f64, diffusivity: f64, exchange: f64, c_far: f64) -> f64 {
    if !(closed_form_inputs_valid(radius, radius, alpha)
        && diffusivity.is_finite()
        && diffusivity > 0.0
        && exchange.is_finite()
        && exchange > 0.0)
    {
        return f64::NAN;
    }
    let biot = exchange * radius / diffusivity;
    c_far * biot / (biot + x_coth_x_minus_one(alpha * radius))
}

/// Linear uptake r = βc with the Robin (exchange) condition −D c′(R) = κ (c(R) − c_far):
/// c(r) = A sinh(αr)/r with A = κ c_far R² / (D (αR cosh αR − sinh αR) + κ R sinh αR)
/// (derived in the module documentation), evaluated stably as
/// c(R) e^{α(r−R)} E(αr)/E(αR) with c(R) = c_far Bi/(Bi + αR coth(αR) − 1), Bi = κR/D.
///
/// Units: r, `radius` length; `alpha` 1/length; `diffusivity` length²/time; `exchange` (κ)
/// length/time; the result in the unit of `c_far`. Returns NaN unless 0 ≤ r ≤ R, R > 0,
/// α ≥ 0, D > 0, κ > 0, all finite.
pub fn linear_uptake_robin(r: f64, radius: f64, alpha: f64, diffusivity: f64, exchange: f64, c_far: f64) -> f64 {
    if !closed_form_inputs_valid(r, radius, alpha) {
        return f64::NAN;
    }
    linear_uptake_robin_surface_value(radius, alpha, diffusivity, exchange, c_far) * dirichlet_shape(r, radius, alpha)
}

/// ∫ c² dV of the Dirichlet closed form [`linear_uptake_dirichlet`] over `fraction` of the
/// ball (1 for the ball, 1/8 for an octant): fraction · 4π c∞² R³ h(αR) with
/// h(X) = (sinh 2X − 2X)/(4X sinh² X), h(0) = 1/3. Unit: concentration² · length³.
///
/// h is summed as a positive series for X < 1 and evaluated as (coth X − X/sinh² X)/(2X) with
/// exponentially small corrections otherwise (no overflow for large X). NaN unless R > 0,
/// α ≥ 0, 0 < fraction ≤ 1, all finite.
pub fn linear_uptake_dirichlet_l2_norm_squared(radius: f64, alpha: f64, c_inf: f64, fraction: f64) -> f64 {
    if !(closed_form_inputs_valid(radius, radius, alpha) && fraction_valid(fraction)) {
        return f64::NAN;
    }
    let x = alpha * radius;
    let h = if x < 1.0 {
        // (sinh 2X − 2X)/X³ = Σ_{n≥1} 2^{2n+1} X^{2n−2}/(2n+1)!, (sinh X/X)² via E.
        let x2 = x * x;
        let mut term = 8.0 / 6.0;
        let mut sum = term;
        for n in 2..40 {
            let k = 2.0 * n as f64;
            term *= 4.0 * x2 / (k * (k + 1.0));
            sum += term;
            if term < 1e-18 * sum {
                break;
            }
        }
        let sinhc = x.exp() * exp_sinhc(x);
        sum / (4.0 * sinhc * sinhc)
    } else {
        let e = (-2.0 * x).exp();
        let one_minus_e = -(-2.0 * x).exp_m1();
        let coth = 1.0 + 2.0 * e / one_minus_e;
        let x_over_sinh2 = 4.0 * x * e / (one_minus_e * one_minus_e);
        (coth - x_over_sinh2) / (2.0 * x)
    };
    fraction * 4.0 * PI * c_inf * c_inf * radius.powi(3) * h
}

fn fraction_valid(fraction: f64) -> bool {
    fraction.is_finite() && fraction > 0.0 && fraction <= 1.0
}

/// ∫ f(|x|)² dV over `fraction` of the ball of radius R (1 for the ball, 1/8 for an octant):
/// fraction · 4π ∫₀^R f(r)² r² dr, by 30-point Gauss–Legendre panels, four uniform ones on
/// [0, R/2] and a geometric grading towards r = R (module documentation) that resolves
/// boundary layers down to widths ~10⁻⁹ R, with compensated summation (1020 evaluations of
/// f). Accurate to ~10⁻¹⁵ relative for functions smooth on the scale of R apart from a
/// boundary layer at R (e.g. the closed forms of this module for αR ≤ 1000), which is what
/// the denominators of relative L² errors need. Unit: unit(f)² · length³. Returns NaN unless
/// R > 0 and 0 < fraction ≤ 1, both finite.
pub fn radial_l2_norm_squared(f: impl Fn(f64) -> f64, radius: f64, fraction: f64) -> f64 {
    if !(radius.is_finite() && radius > 0.0 && fraction_valid(fraction)) {
        return f64::NAN;
    }
    fraction
        * 4.0
        * PI
        * radial_moment(
            |r| {
                let v = f(r);
                v * v
            },
            radius,
        )
}

/// ∫₀^R g(r) r² dr on the panels of [`radial_l2_norm_squared`], compensated summation.
fn radial_moment(g: impl Fn(f64) -> f64, radius: f64) -> f64 {
    let rule = gauss_legendre(L2_POINTS);
    // Neumaier's compensated sum.
    let (mut sum, mut compensation) = (0.0f64, 0.0f64);
    let mut panel = |a: f64, b: f64| {
        let h = b - a;
        let mut part = 0.0;
        for (t, w) in rule.nodes.iter().zip(&rule.weights) {
            let r = a + t * h;
            part += w * g(r) * r * r;
        }
        part *= h;
        let next = sum + part;
        compensation += if sum.abs() >= part.abs() {
            (sum - next) + part
        } else {
            (part - next) + sum
        };
        sum = next;
    };
    let core = 0.5 * radius;
    for p in 0..L2_CORE_PANELS {
        let step = core / L2_CORE_PANELS as f64;
        panel(p as f64 * step, (p + 1) as f64 * step);
    }
    for k in 1..L2_LEVELS {
        panel(radius - radius * 2f64.powi(-k), radius - radius * 2f64.powi(-k - 1));
    }
    panel(radius - radius * 2f64.powi(-L2_LEVELS), radius);
    sum + compensation
}

/// The surface condition of a [`RadialNutrient`] problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RadialBoundary {
    /// c(R) = `value` (concentration).
    Dirichlet {
        /// The surface concentration c∞.
        value: f64,
    },
    /// Exchange with a far field: −D c′(R) = κ (c(R) − c_far), i.e. the inflow D c′(R) equals
    /// κ (c_far − c(R)).
    Robin {
        /// The mass-transfer coefficient κ > 0 (length/time).
        exchange: f64,
        /// The far-field concentration c_far.
        far_value: f64,
    },
}

impl RadialBoundary {
    /// The prescribed concentration c_b: c∞ (Dirichlet) or c_far (Robin).
    pub fn boundary_value(&self) -> f64 {
        match *self {
            Self::Dirichlet { value } => value,
            Self::Robin { far_value, .. } => far_value,
        }
    }
}

type UptakeFn = Arc<dyn Fn(f64) -> (f64, f64) + Send + Sync>;

/// A radially symmetric steady nutrient problem D (c″ + 2c′/r) = r(c) on a ball of radius R
/// with c′(0) = 0 and a [`RadialBoundary`] at r = R (module documentation). The uptake is a
/// closure returning (r(c), dr/dc); r in concentration/time, R in length, D in length²/time.
#[derive(Clone)]
pub struct RadialNutrient {
    radius: f64,
    diffusivity: f64,
    uptake: UptakeFn,
    boundary: RadialBoundary,
}

impl fmt::Debug for RadialNutrient {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.boundary.boundary_value();
        write!(
            f,
            "RadialNutrient {{ radius: {}, diffusivity: {}, boundary: {:?}, uptake(c_b = {c}) = {:?} }}",
            self.radius,
            self.diffusivity,
            self.boundary,
            self.uptake(c)
        )
    }
}

impl RadialNutrient {
    /// Validates and stores the problem: R > 0, D > 0, finite boundary data with κ > 0. The
    /// uptake closure returns (r(c), dr/dc) and must be consistent; it is evaluated at the
    /// collocation nodes while solving (a non-finite value there makes the Newton line search
    /// shorten the step, or fails the solve).
    pub fn new(
        radius: f64,
        diffusivity: f64,
        uptake: impl Fn(f64) -> (f64, f64) + Send + Sync + 'static,
        boundary: RadialBoundary,
    ) -> Result<Self, BenchmarkError> {
        let invalid = |name, value, requirement| BenchmarkError::InvalidParameter {
            name,
            value,
            requirement,
        };
        if !(radius.is_finite() && radius > 0.0) {
            return Err(invalid("radius", radius, "finite and > 0"));
        }
        if !(diffusivity.is_finite() && diffusivity > 0.0) {
            return Err(invalid("diffusivity", diffusivity, "finite and > 0"));
        }
        match boundary {
            RadialBoundary::Dirichlet { value } if !value.is_finite() => {
                return Err(invalid("value", value, "finite"));
            }
            RadialBoundary::Robin { exchange, .. } if !(exchange.is_finite() && exchange > 0.0) => {
                return Err(invalid("exchange", exchange, "finite and > 0"));
            }
            RadialBoundary::Robin { far_value, .. } if !far_value.is_finite() => {
                return Err(invalid("far_value", far_value, "finite"));
            }
            _ => {}
        }
        Ok(Self {
            radius,
            diffusivity,
            uptake: Arc::new(uptake),
            boundary,
        })
    }

    /// Linear uptake r(c) = β c, β = `rate` ≥ 0 (1/time); its solution is
    /// [`linear_uptake_dirichlet`] or [`linear_uptake_robin`] with α = √(β/D).
    pub fn linear(radius: f64, diffusivity: f64, rate: f64, boundary: RadialBoundary) -> Result<Self, BenchmarkError> {
        if !(rate.is_finite() && rate >= 0.0) {
            return Err(BenchmarkError::InvalidParameter {
                name: "rate",
                value: rate,
                requirement: "finite and >= 0",
            });
        }
        Self::new(radius, diffusivity, move |c| (rate * c, rate), boundary)
    }

    /// Michaelis–Menten uptake r(c) = r_max c/(K + c), r_max = `max_rate` ≥ 0
    /// (concentration/time), K = `half_saturation` > 0 (concentration). Meaningful for
    /// c ≥ 0, i.e. c_b ≥ 0; for c_b ≪ K it tends to linear uptake with β = r_max/K, with the
    /// bound 0 ≤ c_MM − c_L ≤ c_b²/(K + c_b) (module documentation).
    pub fn michaelis_menten(
        radius: f64,
        diffusivity: f64,
        max_rate: f64,
        half_saturation: f64,
        boundary: RadialBoundary,
    ) -> Result<Self, BenchmarkError> {
        if !(max_rate.is_finite() && max_rate >= 0.0) {
            return Err(BenchmarkError::InvalidParameter {
                name: "max_rate",
                value: max_rate,
                requirement: "finite and >= 0",
            });
        }
        if !(half_saturation.is_finite() && half_saturation > 0.0) {
            return Err(BenchmarkError::InvalidParameter {
                name: "half_saturation",
                value: half_saturation,
                requirement: "finite and > 0",
            });
        }
        let k = half_saturation;
        let uptake = move |c: f64| {
            let denominator = k + c;
            (max_rate * c / denominator, max_rate * k / (denominator * denominator))
        };
        Self::new(radius, diffusivity, uptake, boundary)
    }

    /// Radius R.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Diffusivity D.
    pub fn diffusivity(&self) -> f64 {
        self.diffusivity
    }

    /// The surface condition.
    pub fn boundary(&self) -> RadialBoundary {
        self.boundary
    }

    /// (r(c), dr/dc).
    pub fn uptake(&self, c: f64) -> (f64, f64) {
        (self.uptake)(c)
    }

    /// Solves the boundary-value problem by Chebyshev collocation of degree `degree` in
    /// s = (r/R)² (2 ≤ degree ≤ [`MAX_DEGREE`]; [`DEFAULT_DEGREE`] is round-off accurate for
    /// αR ≤ 500, and about 5√(αR) suffices) and damped Newton (module documentation). Cost
    /// O(degree³) per Newton iteration. Errors: [`BenchmarkError::InvalidParameter`] for the degree,
    /// [`BenchmarkError::Breakdown`] if Newton fails.
    pub fn solve(&self, degree: usize) -> Result<RadialProfile, BenchmarkError> {
        if !(2..=MAX_DEGREE).contains(&degree) {
            return Err(BenchmarkError::InvalidParameter {
                name: "degree",
                value: degree as f64,
                requirement: "between 2 and MAX_DEGREE = 1024",
            });
        }
        let grid = Collocation::new(degree);
        let mut u = self.initial_guess(&grid);
        let residuals = self.newton(&grid, &mut u)?;
        let mut profile = RadialProfile {
            radius: self.radius,
            nodes: grid.y,
            values: u,
            surface_flux: f64::NAN,
            residuals,
        };
        // D R² c′(R) = ∫₀^R r(c) r² dr (integrating D (r² c′)′ = r² r(c)): as accurate as the
        // values, whereas differentiating the polynomial at R amplifies their error ~N².
        let uptake = radial_moment(|r| self.uptake(profile.value(r)).0, self.radius);
        profile.surface_flux = uptake / (self.radius * self.radius);
        Ok(profile)
    }

    /// The start of Newton's method: the linear closed form with the secant rate
    /// β₀ = r(c_b)/c_b if that is positive and finite, otherwise the constant c_b.
    fn initial_guess(&self, grid: &Collocation) -> Vec<f64> {
        let c_b = self.boundary.boundary_value();
        let beta = if c_b != 0.0 { self.uptake(c_b).0 / c_b } else { f64::NAN };
        if !(beta.is_finite() && beta > 0.0) {
            return vec![c_b; grid.y.len()];
        }
        let alpha = (beta / self.diffusivity).sqrt();
        grid.radii(self.radius)
            .map(|r| match self.boundary {
                RadialBoundary::Dirichlet { value } => linear_uptake_dirichlet(r, self.radius, alpha, value),
                RadialBoundary::Robin { exchange, far_value } => {
                    linear_uptake_robin(r, self.radius, alpha, self.diffusivity, exchange, far_value)
                }
            })
            .collect()
    }

    /// Residual F(u) of the collocation equations (row 0 the boundary condition), its
    /// round-off floor 64 ε maxⱼ (Σ_k |L_jk| |u_k| + q |r(u_j)|), q = R²/D (the residual
    /// that rounding the nodal values alone leaves), and, if asked, the diagonal uptake
    /// derivatives q r′(uⱼ). Errors carry the radius of the first node where the uptake is
    /// not finite.
    fn residual(
        &self,
        grid: &Collocation,
        u: &[f64],
        derivatives: Option<&mut Vec<f64>>,
    ) -> Result<(Vec<f64>, f64), f64> {
        let q = self.radius * self.radius / self.diffusivity;
        let n = u.len();
        let mut f = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut magnitude = 0.0f64;
        for j in 1..n {
            let (rate, slope) = self.uptake(u[j]);
            if !(rate.is_finite() && slope.is_finite()) {
                return Err(self.radius * grid.radius_factor(j));
            }
            f[j] = grid.apply_operator(j, u) - q * rate;
            d[j] = q * slope;
            let size: f64 = grid.operator.row(j).iter().zip(u).map(|(l, v)| (l * v).abs()).sum();
            magnitude = magnitude.max(size + (q * rate).abs());
        }
        f[0] = match self.boundary {
            RadialBoundary::Dirichlet { value } => u[0] - value,
            RadialBoundary::Robin { exchange, far_value } => {
                let biot = exchange * self.radius / self.diffusivity;
                4.0 * grid.surface_slope(u) + biot * (u[0] - far_value)
            }
        };
        if let Some(out) = derivatives {
            *out = d;
        }
        Ok((f, 64.0 * f64::EPSILON * magnitude))
    }

    /// The Jacobian of [`Self::residual`] given the uptake derivatives.
    fn jacobian(&self, grid: &Collocation, uptake_slopes: &[f64]) -> DMatrix<f64> {
        let n = uptake_slopes.len();
        let mut j = grid.operator.clone();
        for i in 1..n {
            j[(i, i)] -= uptake_slopes[i];
        }
        for k in 0..n {
            j[(0, k)] = 0.0;
        }
        match self.boundary {
            RadialBoundary::Dirichlet { .. } => j[(0, 0)] = 1.0,
            RadialBoundary::Robin { exchange, .. } => {
                let biot = exchange * self.radius / self.diffusivity;
                for k in 0..n {
                    j[(0, k)] = 4.0 * grid.first[(0, k)];
                }
                j[(0, 0)] += biot;
            }
        }
        j
    }

    /// Damped Newton from `u` (overwritten by the solution); returns the residual norms
    /// ‖F‖∞ of the iterates, the last one of the solution.
    fn newton(&self, grid: &Collocation, u: &mut Vec<f64>) -> Result<Vec<f64>, BenchmarkError> {
        let breakdown = |r: f64, reason: &'static str| BenchmarkError::Breakdown { r, reason };
        let max_norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let scale_of = |u: &[f64]| max_norm(u).max(self.boundary.boundary_value().abs());
        let mut slopes = Vec::new();
        let (mut f, _) = self
            .residual(grid, u, Some(&mut slopes))
            .map_err(|r| breakdown(r, "the uptake r(c) or dr/dc is not finite at the initial guess"))?;
        let mut norm = max_norm(&f);
        let mut residuals = vec![norm];
        for _ in 0..MAX_NEWTON_ITERATIONS {
            let jacobian = self.jacobian(grid, &slopes);
            let rhs = DVector::from_iterator(f.len(), f.iter().map(|v| -v));
            let step = jacobian
                .lu()
                .solve(&rhs)
                .filter(|s| s.iter().all(|v| v.is_finite()))
                .ok_or_else(|| breakdown(self.radius, "the Newton Jacobian of the collocation system is singular"))?;
            let step_norm = step.amax();
            let mut lambda = 1.0;
            let mut accepted = None;
            for _ in 0..=MAX_HALVINGS {
                let trial: Vec<f64> = u.iter().zip(step.iter()).map(|(a, d)| a + lambda * d).collect();
                if let Ok((f_trial, floor)) = self.residual(grid, &trial, Some(&mut slopes)) {
                    let trial_norm = max_norm(&f_trial);
                    if trial_norm.is_finite() && (trial_norm <= (1.0 - 1e-4 * lambda) * norm || trial_norm <= floor) {
                        accepted = Some((trial, f_trial, trial_norm));
                        break;
                    }
                }
                lambda *= 0.5;
            }
            let Some((trial, f_trial, trial_norm)) = accepted else {
                return Err(breakdown(
                    self.radius,
                    "the Newton line search failed to reduce the residual",
                ));
            };
            let converged = lambda == 1.0 && step_norm <= NEWTON_TOLERANCE * scale_of(&trial);
            *u = trial;
            (f, norm) = (f_trial, trial_norm);
            residuals.push(norm);
            if converged {
                return Ok(residuals);
            }
        }
        Err(breakdown(
            self.radius,
            "Newton's method did not converge in 100 iterations",
        ))
    }
}

/// Chebyshev–Lobatto collocation in y = 2(r/R)² − 1: nodes, first-derivative matrix and the
/// operator L = 8 (1 + y) d²/dy² + 12 d/dy.
struct Collocation {
    y: Vec<f64>,
    first: DMatrix<f64>,
    operator: DMatrix<f64>,
}

impl Collocation {
    fn new(degree: usize) -> Self {
        let n = degree;
        let m = n as f64;
        // y_j = cos(jπ/N) in the symmetric form sin(π(N − 2j)/(2N)).
        let y: Vec<f64> = (0..=n).map(|j| (PI * (m - 2.0 * j as f64) / (2.0 * m)).sin()).collect();
        let weight = |j: usize| {
            let c = if j == 0 || j == n { 2.0 } else { 1.0 };
            if j % 2 == 0 {
                c
            } else {
                -c
            }
        };
        let mut first = DMatrix::zeros(n + 1, n + 1);
        for i in 0..=n {
            let mut diagonal = 0.0;
            for j in 0..=n {
                if i != j {
                    // y_i − y_j = 2 sin(π(i+j)/(2N)) sin(π(j−i)/(2N)).
                    let difference =
                        2.0 * (PI * (i + j) as f64 / (2.0 * m)).sin() * (PI * (j as f64 - i as f64) / (2.0 * m)).sin();
                    let entry = weight(i) / weight(j) / difference;
                    first[(i, j)] = entry;
                    diagonal -= entry;
                }
            }
            first[(i, i)] = diagonal;
        }
        // D²: Welfert's recursion D2_ij = 2 D_ij (D_ii − 1/(y_i − y_j)), i ≠ j, negative-sum diagonal.
        let mut second = DMatrix::zeros(n + 1, n + 1);
        for i in 0..=n {
            let mut diagonal = 0.0;
            for j in 0..=n {
                if i != j {
                    let difference =
                        2.0 * (PI * (i + j) as f64 / (2.0 * m)).sin() * (PI * (j as f64 - i as f64) / (2.0 * m)).sin();
                    let entry = 2.0 * first[(i, j)] * (first[(i, i)] - 1.0 / difference);
                    second[(i, j)] = entry;
                    diagonal -= entry;
                }
            }
            second[(i, i)] = diagonal;
        }
        let mut operator = DMatrix::zeros(n + 1, n + 1);
        for i in 0..=n {
            // 1 + y_i = 2 cos²(iπ/(2N)).
            let one_plus_y = 2.0 * (PI * i as f64 / (2.0 * m)).cos().powi(2);
            for j in 0..=n {
                operator[(i, j)] = 8.0 * one_plus_y * second[(i, j)] + 12.0 * first[(i, j)];
            }
        }
        Self { y, first, operator }
    }

    /// (L u)_i, evaluated as Σ_{k≠i} L_ik (u_k − u_i) (L annihilates constants): the
    /// rounding error is then ~ε Σ_k |L_ik| |u_k − u_i| instead of ~ε ‖L‖∞ ‖u‖∞ ~ ε N⁴ ‖u‖∞,
    /// and Newton (which is iterative refinement on this residual) inherits that accuracy.
    fn apply_operator(&self, i: usize, u: &[f64]) -> f64 {
        let row = self.operator.row(i);
        let mut sum = 0.0;
        for (k, (&l, &v)) in row.iter().zip(u).enumerate() {
            if k != i {
                sum += l * (v - u[i]);
            }
        }
        sum
    }

    /// u_y(1) = Σ_{k≥1} D_0k (u_k − u_0), for the same reason as [`Self::apply_operator`].
    fn surface_slope(&self, u: &[f64]) -> f64 {
        let row = self.first.row(0);
        row.iter().zip(u).skip(1).map(|(&d, &v)| d * (v - u[0])).sum()
    }

    /// r_j/R = cos(jπ/(2N)).
    fn radius_factor(&self, j: usize) -> f64 {
        let m = (self.y.len() - 1) as f64;
        (PI * j as f64 / (2.0 * m)).cos()
    }

    /// The node radii r_j = R cos(jπ/(2N)), from the surface to the centre.
    fn radii(&self, radius: f64) -> impl Iterator<Item = f64> + '_ {
        (0..self.y.len()).map(move |j| radius * self.radius_factor(j))
    }
}

/// The solution of [`RadialNutrient::solve`]: the collocation polynomial in s = (r/R)², given
/// by its values at the Chebyshev–Lobatto nodes. Queries take r ∈ [0, R] (NaN outside).
#[derive(Debug, Clone)]
pub struct RadialProfile {
    radius: f64,
    /// y_j = cos(jπ/N), from the surface (y = 1) to the centre (y = −1).
    nodes: Vec<f64>,
    values: Vec<f64>,
    /// D c′(R).
    surface_flux: f64,
    residuals: Vec<f64>,
}

impl RadialProfile {
    /// Polynomial degree N in s = (r/R)² (the number of nodes is N + 1).
    pub fn degree(&self) -> usize {
        self.nodes.len() - 1
    }

    /// Radius R.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// c(r) by barycentric interpolation on the nodes (stable, as accurate as the nodal
    /// values); NaN unless 0 ≤ r ≤ R.
    pub fn value(&self, r: f64) -> f64 {
        if !(r >= 0.0 && r <= self.radius) {
            return f64::NAN;
        }
        let s = r / self.radius;
        let y = 2.0 * s * s - 1.0;
        let last = self.nodes.len() - 1;
        let (mut numerator, mut denominator) = (0.0, 0.0);
        for (j, (&yj, &uj)) in self.nodes.iter().zip(&self.values).enumerate() {
            let difference = y - yj;
            if difference == 0.0 {
                return uj;
            }
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            let w = (if j == 0 || j == last { 0.5 * sign } else { sign }) / difference;
            numerator += w * uj;
            denominator += w;
        }
        numerator / denominator
    }

    /// c(R).
    pub fn surface_value(&self) -> f64 {
        self.values[0]
    }

    /// c(0).
    pub fn centre_value(&self) -> f64 {
        self.values[self.values.len() - 1]
    }

    /// The inflow density D c′(R) (concentration · length/time), computed from the balance
    /// 4πR² D c′(R) = ∫ r(c) dV (the total uptake; [`radial_l2_norm_squared`]'s quadrature of
    /// r(c(r)) r²), so it is as accurate as the values. For the Robin condition it equals
    /// κ (c_far − c(R)).
    pub fn surface_flux(&self) -> f64 {
        self.surface_flux
    }

    /// (r_j, c(r_j)) at the collocation nodes r_j = R cos(jπ/(2N)), from the surface to the
    /// centre.
    pub fn nodal_values(&self) -> Vec<(f64, f64)> {
        let m = self.degree() as f64;
        self.values
            .iter()
            .enumerate()
            .map(|(j, &c)| (self.radius * (PI * j as f64 / (2.0 * m)).cos(), c))
            .collect()
    }

    /// The residual norms ‖F‖∞ of the Newton iterates (concentration units; the first of the
    /// initial guess, the last of the returned solution; the number of iterations is one
    /// less than the length).
    pub fn newton_residuals(&self) -> &[f64] {
        &self.residuals
    }

    /// ∫ c² dV over `fraction` of the ball ([`radial_l2_norm_squared`] of [`Self::value`]).
    pub fn l2_norm_squared(&self, fraction: f64) -> f64 {
        radial_l2_norm_squared(|r| self.value(r), self.radius, fraction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = f64::EPSILON;

    /// Max |p − exact| over 201 equispaced radii and the nodes, relative to `scale`.
    fn max_error(profile: &RadialProfile, exact: impl Fn(f64) -> f64, scale: f64) -> f64 {
        let radius = profile.radius();
        let mut error = 0.0f64;
        for i in 0..=200 {
            let r = radius * i as f64 / 200.0;
            error = error.max((profile.value(r) - exact(r)).abs());
        }
        for (r, c) in profile.nodal_values() {
            error = error.max((c - exact(r)).abs());
        }
        error / scale
    }

    /// The closed form of the linear problem with the given boundary condition.
    fn linear_exact(radius: f64, alpha: f64, diffusivity: f64, boundary: RadialBoundary) -> impl Fn(f64) -> f64 {
        move |r| match boundary {
            RadialBoundary::Dirichlet { value } => linear_uptake_dirichlet(r, radius, alpha, value),
            RadialBoundary::Robin { exchange, far_value } => {
                linear_uptake_robin(r, radius, alpha, diffusivity, exchange, far_value)
            }
        }
    }

    /// Dirichlet c∞ = 3 and Robin with Bi = 1 and Bi = 10, c_far = 3, on R = 1.5, D = 2.
    fn boundaries(radius: f64, diffusivity: f64) -> [RadialBoundary; 3] {
        [
            RadialBoundary::Dirichlet { value: 3.0 },
            RadialBoundary::Robin {
                exchange: diffusivity / radius,
                far_value: 3.0,
            },
            RadialBoundary::Robin {
                exchange: 10.0 * diffusivity / radius,
                far_value: 3.0,
            },
        ]
    }

    #[test]
    fn solver_reproduces_linear_closed_forms() {
        // Measured (module documentation): ≤ 3e-15 pointwise, ≤ 2e-15 in L²; the brief asks
        // for 1e-10, asserted here with a margin of 100 over the measured round-off still.
        let (radius, diffusivity) = (1.5, 2.0);
        for x in [1.0, 5.0, 20.0] {
            let alpha = x / radius;
            let beta = alpha * alpha * diffusivity;
            for boundary in boundaries(radius, diffusivity) {
                let exact = linear_exact(radius, alpha, diffusivity, boundary);
                let profile = RadialNutrient::linear(radius, diffusivity, beta, boundary)
                    .unwrap()
                    .solve(DEFAULT_DEGREE)
                    .unwrap();
                let error = max_error(&profile, &exact, 3.0);
                assert!(error < 1e-12, "X = {x}, {boundary:?}: max error {error:e}");
                let l2 = (radial_l2_norm_squared(|r| profile.value(r) - exact(r), radius, 1.0)
                    / radial_l2_norm_squared(&exact, radius, 1.0))
                .sqrt();
                assert!(l2 < 1e-12, "X = {x}, {boundary:?}: relative L² error {l2:e}");
                // Inflow D c′(R) = D c(R) (X coth X − 1)/R, and for Robin κ (c_far − c(R)).
                let c_surface = exact(radius);
                let flux = diffusivity * c_surface * x_coth_x_minus_one(x) / radius;
                assert!(
                    (profile.surface_flux() - flux).abs() < 1e-12 * flux,
                    "X = {x}: flux {} vs {flux}",
                    profile.surface_flux()
                );
                if let RadialBoundary::Robin { exchange, far_value } = boundary {
                    let inflow = exchange * (far_value - profile.surface_value());
                    assert!((profile.surface_flux() - inflow).abs() < 1e-12 * flux);
                }
                // A linear problem takes one Newton step (the start is the closed form, which
                // the discrete solution differs from only by round-off).
                assert_eq!(profile.newton_residuals().len(), 2);
            }
        }
    }

    #[test]
    fn affine_uptake_from_an_inexact_start() {
        // r(c) = βc + γ: c + γ/β solves the linear problem with surface value c∞ + γ/β. The
        // secant start β₀ = β + γ/c∞ is not the solution, so Newton really iterates.
        let (radius, diffusivity, c_inf, gamma) = (1.5, 2.0, 3.0, 40.0);
        for x in [1.0, 5.0, 20.0] {
            let alpha = x / radius;
            let beta = alpha * alpha * diffusivity;
            let problem = RadialNutrient::new(
                radius,
                diffusivity,
                move |c| (beta * c + gamma, beta),
                RadialBoundary::Dirichlet { value: c_inf },
            )
            .unwrap();
            let profile = problem.solve(DEFAULT_DEGREE).unwrap();
            let shift = gamma / beta;
            let exact = |r| linear_uptake_dirichlet(r, radius, alpha, c_inf + shift) - shift;
            let error = max_error(&profile, exact, c_inf + shift);
            assert!(error < 1e-12, "X = {x}: {error:e}");
            let residuals = profile.newton_residuals();
            assert!(
                residuals.len() >= 3 && residuals[1] < 1e-8 * residuals[0],
                "{residuals:?}"
            );
        }
    }

    #[test]
    fn solver_resolves_large_thiele_modulus() {
        // αR = 500 at twice the default degree (module documentation: 2e-14).
        let (radius, diffusivity, x) = (1.0, 1.0, 500.0);
        for boundary in boundaries(radius, diffusivity) {
            let exact = linear_exact(radius, x, diffusivity, boundary);
            let profile = RadialNutrient::linear(radius, diffusivity, x * x, boundary)
                .unwrap()
                .solve(2 * DEFAULT_DEGREE)
                .unwrap();
            let error = max_error(&profile, &exact, 3.0);
            assert!(error < 1e-12, "{boundary:?}: {error:e}");
        }
    }

    /// Central-difference residual D (c″ + 2c′/r) − βc of a closed form at r with step h,
    /// and the bound on it from truncation and rounding: with c = A sinh(αr)/r =
    /// A α ∫₀¹ cosh(αrt) dt, |c⁽ᵏ⁾| ≤ αᵏ c (c increasing, so ≤ αᵏ c(r + h) on the stencil);
    /// the truncation of c″ is h² c⁗/12 and of c′ h² c‴/6, the rounding of c″ 4δ/h² and of
    /// c′ δ/h, with δ = 8ε (1 + α(R − r)) c(r + h) the closed form's own error (generous).
    fn ode_check(c: &impl Fn(f64) -> f64, r: f64, h: f64, radius: f64, alpha: f64, diffusivity: f64) -> (f64, f64) {
        let beta = alpha * alpha * diffusivity;
        let (cm, c0, cp) = (c(r - h), c(r), c(r + h));
        let second = (cp - 2.0 * c0 + cm) / (h * h);
        let first = (cp - cm) / (2.0 * h);
        let residual = diffusivity * (second + 2.0 * first / r) - beta * c0;
        let truncation = diffusivity * cp * h * h * (alpha.powi(4) / 12.0 + 2.0 * alpha.powi(3) / (6.0 * r));
        let delta = 8.0 * EPS * (1.0 + alpha * (radius - r)) * cp;
        let rounding = diffusivity * (4.0 * delta / (h * h) + 2.0 * delta / (h * r)) + beta * delta;
        (residual, 2.0 * (truncation + rounding))
    }

    #[test]
    fn closed_forms_satisfy_the_ode_and_boundary_conditions() {
        let (radius, diffusivity) = (1.5, 2.0);
        for x in [1.0, 5.0, 20.0] {
            let alpha = x / radius;
            let h = 1e-3 / alpha; // balances truncation (αh)² against rounding ε/(αh)²
            for boundary in boundaries(radius, diffusivity) {
                let c = linear_exact(radius, alpha, diffusivity, boundary);
                for t in [0.25, 0.5, 0.75, 0.95, 0.999] {
                    let r = t * radius;
                    let (residual, bound) = ode_check(&c, r, h.min(0.5 * (radius - r)), radius, alpha, diffusivity);
                    assert!(
                        residual.abs() <= bound,
                        "X = {x}, r = {r}: residual {residual:e} > {bound:e}"
                    );
                    // The bound is meaningful: small against the terms of the equation.
                    assert!(bound < 1e-5 * alpha * alpha * diffusivity * c(r));
                }
                // c′(0) = 0 and 3 c″(0) = β c(0)/D: c(h) − c(0) = α² c(0) h²/6 (1 + (αh)²/20 + …);
                // the rounding of c(h) − c(0), 2 · 4ε(1 + X) c(0), relative to α²c(0)h²/6.
                let c_centre = c(0.0);
                let curvature = (c(h) - c_centre) / (0.5 * h * h);
                let expected = alpha * alpha * c_centre / 3.0;
                let ah2 = (alpha * h).powi(2);
                let tolerance = 2.0 * (ah2 / 20.0 + 48.0 * EPS * (1.0 + x) / ah2);
                assert!(
                    (curvature - expected).abs() < tolerance * expected,
                    "X = {x}: c″(0) {curvature} vs {expected}"
                );
                let c_surface = c(radius);
                match boundary {
                    RadialBoundary::Dirichlet { value } => assert!((c_surface - value).abs() <= 2.0 * EPS * value),
                    RadialBoundary::Robin { exchange, far_value } => {
                        // One-sided c′(R) ≈ (3c(R) − 4c(R−h) + c(R−2h))/(2h): truncation
                        // h² c‴/3 ≤ h² α³ c(R)/3, rounding 8δ/(2h).
                        let slope = (3.0 * c_surface - 4.0 * c(radius - h) + c(radius - 2.0 * h)) / (2.0 * h);
                        let delta = 8.0 * EPS * c_surface;
                        let bound = 2.0 * diffusivity * (h * h * alpha.powi(3) * c_surface / 3.0 + 4.0 * delta / h);
                        let robin = -diffusivity * slope - exchange * (c_surface - far_value);
                        assert!(robin.abs() <= bound, "X = {x}: Robin residual {robin:e} > {bound:e}");
                        assert!(bound < 1e-5 * exchange * far_value);
                    }
                }
            }
        }
    }

    #[test]
    fn robin_closed_form_matches_its_derivation_and_limits() {
        let (radius, diffusivity, exchange, c_far) = (1.5, 2.0, 0.7, 3.0);
        for x in [0.5f64, 1.0, 5.0, 20.0] {
            let alpha = x / radius;
            // A = κ c_far R² / (D (X cosh X − sinh X) + κ R sinh X), evaluated naively.
            let a = exchange * c_far * radius * radius
                / (diffusivity * (x * x.cosh() - x.sinh()) + exchange * radius * x.sinh());
            for t in [0.1, 0.5, 0.9, 1.0] {
                let r = t * radius;
                let naive = a * (alpha * r).sinh() / r;
                let stable = linear_uptake_robin(r, radius, alpha, diffusivity, exchange, c_far);
                assert!(
                    (stable - naive).abs() < 1e-13 * naive,
                    "X = {x}, r = {r}: {stable} vs {naive}"
                );
            }
            // Bi → ∞ gives the Dirichlet solution; c(R) = c_far Bi/(Bi + g).
            let stiff = linear_uptake_robin(0.5 * radius, radius, alpha, diffusivity, 1e12, c_far);
            let dirichlet = linear_uptake_dirichlet(0.5 * radius, radius, alpha, c_far);
            assert!((stiff - dirichlet).abs() < 1e-10 * c_far);
        }
        // No uptake: c ≡ c_far for any exchange.
        assert_eq!(linear_uptake_robin(0.3, 1.0, 0.0, 1.0, 0.1, 2.0), 2.0);
        assert_eq!(linear_uptake_dirichlet(0.3, 1.0, 0.0, 2.0), 2.0);
        // g(X) = X coth X − 1: series X²/3 − X⁴/45 + 2X⁶/945 for small X, continuous at the
        // switch X = 2 and matching the direct formula beyond.
        for x in [1e-8f64, 1e-4, 1e-2] {
            let series = x * x / 3.0 - x.powi(4) / 45.0 + 2.0 * x.powi(6) / 945.0 - x.powi(8) / 4725.0;
            assert!((x_coth_x_minus_one(x) - series).abs() < 2.0 * EPS * series);
        }
        assert_eq!(x_coth_x_minus_one(0.0), 0.0);
        let below = x_coth_x_minus_one(2.0 - 1e-15);
        assert!((below - x_coth_x_minus_one(2.0)).abs() < 8.0 * EPS * below);
        for x in [0.5f64, 1.5, 3.0, 10.0] {
            let direct = x / x.tanh() - 1.0;
            assert!((x_coth_x_minus_one(x) - direct).abs() < 8.0 * EPS * direct);
        }
    }

    #[test]
    fn centre_limit_is_continuous() {
        for x in [1e-6, 1.0, 5.0, 20.0] {
            let (radius, c_inf) = (1.5, 3.0);
            let alpha = x / radius;
            let centre = linear_uptake_dirichlet(0.0, radius, alpha, c_inf);
            let expected = c_inf * x / x.sinh();
            assert!((centre - expected).abs() < 4.0 * EPS * (1.0 + x) * expected, "X = {x}");
            for r in [1e-300, 1e-12, 1e-8] {
                let c = linear_uptake_dirichlet(r, radius, alpha, c_inf);
                let taylor = centre * (1.0 + (alpha * r).powi(2) / 6.0);
                assert!((c - taylor).abs() < 4.0 * EPS * (1.0 + x) * centre, "X = {x}, r = {r}");
            }
            // Continuity across the switch from the Taylor series of E to expm1 at αr = 1e-3
            // (up to the rounding of e^{α(r−R)}, ~ε X).
            let switch = SERIES_LIMIT / alpha;
            if switch < radius {
                let below = linear_uptake_dirichlet(f64::from_bits(switch.to_bits() - 1), radius, alpha, c_inf);
                let above = linear_uptake_dirichlet(switch, radius, alpha, c_inf);
                assert!((above - below).abs() < 4.0 * EPS * (1.0 + x) * above, "X = {x}");
            }
        }
        // E itself: the series (truncation 4t⁶/315 ~ 1e-20) meets expm1 to round-off.
        let t = SERIES_LIMIT;
        let (below, above) = (exp_sinhc(f64::from_bits(t.to_bits() - 1)), exp_sinhc(t));
        assert!((above - below).abs() < 4.0 * EPS, "{below} vs {above}");
        assert_eq!(exp_sinhc(0.0), 1.0);
        // The solver's polynomial is smooth at r = 0 (regular there by construction).
        let profile = RadialNutrient::michaelis_menten(1.0, 1.0, 50.0, 2.0, RadialBoundary::Dirichlet { value: 1.0 })
            .unwrap()
            .solve(DEFAULT_DEGREE)
            .unwrap();
        assert_eq!(profile.value(0.0), profile.centre_value());
        let (c0, c1) = (profile.value(0.0), profile.value(1e-6));
        assert!(c1 >= c0 && c1 - c0 < 1e-10 * c0);
    }

    #[test]
    fn large_thiele_modulus_is_finite_and_exact() {
        let (radius, c_inf, diffusivity, exchange) = (1.0, 3.0, 1.0, 2.0);
        for x in [500.0, 1000.0] {
            let alpha = x / radius;
            let mut previous = 0.0;
            for i in 0..=1000 {
                let r = radius * i as f64 / 1000.0;
                let c = linear_uptake_dirichlet(r, radius, alpha, c_inf);
                let robin = linear_uptake_robin(r, radius, alpha, diffusivity, exchange, c_inf);
                assert!(c.is_finite() && (0.0..=c_inf).contains(&c), "X = {x}, r = {r}: {c}");
                assert!(
                    robin.is_finite() && (0.0..=c).contains(&robin),
                    "X = {x}, r = {r}: {robin}"
                );
                assert!(c >= previous);
                previous = c;
            }
            assert_eq!(linear_uptake_dirichlet(radius, radius, alpha, c_inf), c_inf);
            // One decay length inside: c∞ R/(R − 1/α) e^{−1} (1 − e^{−2(X−1)})/(1 − e^{−2X}).
            let r = radius - 1.0 / alpha;
            let expected = c_inf * radius / r * (-1.0f64).exp();
            let c = linear_uptake_dirichlet(r, radius, alpha, c_inf);
            assert!((c - expected).abs() < 1e-14 * expected);
            // The centre, computed in logarithms: c∞ 2X e^{−X}/(1 − e^{−2X}) (underflows at 1000).
            let centre = linear_uptake_dirichlet(0.0, radius, alpha, c_inf);
            let expected = c_inf * ((2.0 * x).ln() - x).exp();
            assert!(
                (centre - expected).abs() <= 4.0 * EPS * x * expected,
                "{centre:e} vs {expected:e}"
            );
        }
    }

    #[test]
    fn l2_norm_quadrature_matches_closed_forms() {
        let (radius, c_inf) = (1.5, 3.0);
        for x in [0.0, 1e-3, 0.5, 1.0 - 1e-12, 1.0, 5.0, 20.0, 100.0, 500.0, 1000.0] {
            let alpha = x / radius;
            for fraction in [1.0, 0.125] {
                let exact = linear_uptake_dirichlet_l2_norm_squared(radius, alpha, c_inf, fraction);
                let quadrature =
                    radial_l2_norm_squared(|r| linear_uptake_dirichlet(r, radius, alpha, c_inf), radius, fraction);
                assert!(
                    (quadrature - exact).abs() < 1e-14 * exact,
                    "X = {x}: {quadrature} vs {exact}"
                );
            }
        }
        // h(0) = 1/3: the constant c∞ over the ball, c∞² 4πR³/3; and large X: ≈ c∞² 4πR³/(2X).
        let constant = linear_uptake_dirichlet_l2_norm_squared(radius, 0.0, c_inf, 1.0);
        assert!((constant - c_inf * c_inf * 4.0 * PI * radius.powi(3) / 3.0).abs() < 4.0 * EPS * constant);
        let layer = linear_uptake_dirichlet_l2_norm_squared(radius, 1e4 / radius, c_inf, 1.0);
        let asymptotic = c_inf * c_inf * 4.0 * PI * radius.powi(3) / 2e4;
        assert!((layer - asymptotic).abs() < 1e-12 * layer);
        // Polynomials are integrated exactly: f = r gives 4π R⁵/5.
        let quintic = radial_l2_norm_squared(|r| r, radius, 1.0);
        assert!((quintic - 4.0 * PI * radius.powi(5) / 5.0).abs() < 1e-14 * quintic);
        for (radius, fraction) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (1.0, 1.5),
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
        ] {
            assert!(radial_l2_norm_squared(|_| 1.0, radius, fraction).is_nan());
            assert!(linear_uptake_dirichlet_l2_norm_squared(radius, 1.0, 1.0, fraction).is_nan());
        }
    }

    /// Michaelis–Menten problems on R = 1.5, D = 2, K = 2 with Thiele modulus
    /// φ² = r_max R²/(DK) and saturation c_b/K, Dirichlet or Robin (Bi = 2).
    fn michaelis_menten(phi2: f64, saturation: f64, robin: bool) -> RadialNutrient {
        let (radius, diffusivity, k) = (1.5, 2.0, 2.0);
        let boundary = if robin {
            RadialBoundary::Robin {
                exchange: 2.0 * diffusivity / radius,
                far_value: saturation * k,
            }
        } else {
            RadialBoundary::Dirichlet { value: saturation * k }
        };
        let max_rate = phi2 * diffusivity * k / (radius * radius);
        RadialNutrient::michaelis_menten(radius, diffusivity, max_rate, k, boundary).unwrap()
    }

    #[test]
    fn michaelis_menten_resolution_study() {
        // Measured (module documentation): ≤ 6e-15 between the default and twice the default
        // degree for these cases; asserted with a margin at 1e-13. Half the default is
        // visibly worse in the hardest case, so the comparison does resolve the error.
        for (phi2, saturation) in [(1.0, 1.0), (25.0, 10.0), (400.0, 1.0), (400.0, 10.0), (400.0, 100.0)] {
            for robin in [false, true] {
                let problem = michaelis_menten(phi2, saturation, robin);
                let c_b = problem.boundary().boundary_value();
                let profile = problem.solve(DEFAULT_DEGREE).unwrap();
                let fine = problem.solve(2 * DEFAULT_DEGREE).unwrap();
                let difference = max_error(&profile, |r| fine.value(r), c_b);
                assert!(
                    difference < 1e-13,
                    "φ² = {phi2}, c/K = {saturation}, robin {robin}: {difference:e}"
                );
                // 0 ≤ c ≤ c_b and c increases outward (maximum principle, r(c) ≥ 0 for c ≥ 0).
                let mut previous = 0.0;
                for (r, c) in profile.nodal_values().into_iter().rev() {
                    assert!(c >= previous - 1e-14 * c_b && c <= c_b * (1.0 + 1e-14), "r = {r}: {c}");
                    previous = c;
                }
                // The inflow (from the uptake balance) matches the slope of the polynomial at R
                // by a fourth-order one-sided difference (truncation ~ (αh)⁴ with α ≲ 15/R
                // here), and for Robin the exchange law κ (c_far − c(R)) to round-off.
                let radius = problem.radius();
                let h = 1e-3 * radius;
                let c = |k: f64| profile.value(radius - k * h);
                let slope = (25.0 * c(0.0) - 48.0 * c(1.0) + 36.0 * c(2.0) - 16.0 * c(3.0) + 3.0 * c(4.0)) / (12.0 * h);
                let flux = profile.surface_flux();
                let diffusivity = problem.diffusivity();
                assert!(
                    (diffusivity * slope - flux).abs() < 1e-7 * diffusivity * c_b / radius * (1.0 + phi2),
                    "{} vs {flux}",
                    diffusivity * slope
                );
                if let RadialBoundary::Robin { exchange, far_value } = problem.boundary() {
                    let inflow = exchange * (far_value - profile.surface_value());
                    assert!((flux - inflow).abs() < 1e-13 * exchange * c_b, "{flux} vs {inflow}");
                }
                // Newton ended on a full step at round-off: its residual fell by many orders.
                let residuals = profile.newton_residuals();
                assert!(residuals.len() <= 20 && residuals.last().unwrap() < &(1e-6 * residuals[0]));
            }
        }
        let problem = michaelis_menten(400.0, 100.0, true);
        let coarse = problem.solve(DEFAULT_DEGREE / 2).unwrap();
        let fine = problem.solve(2 * DEFAULT_DEGREE).unwrap();
        assert!(max_error(&coarse, |r| fine.value(r), 200.0) > 1e-12);
    }

    #[test]
    fn michaelis_menten_tends_to_linear_for_large_half_saturation() {
        // Module documentation: with δ = c_MM − c_L (β = r_max/K) and the first-order term δ₁,
        // 0 ≤ δ ≤ c_b²/(K + c_b) and K/(K + c_b) δ₁ ≤ δ ≤ δ₁ + 3 c_b³/K². In the scaled form
        // d(K) = K δ/c_b² = d₁ + O(c_b/K), d₁ = K δ₁/c_b² is K-independent; it is estimated by
        // Richardson extrapolation from K = 1e3 and 1e4 (error O((c_b/K)²) ≈ 1e-6).
        let (radius, diffusivity, beta, c_b) = (1.0, 1.0, 25.0f64, 1.0);
        let ks = [1e2, 1e3, 1e4];
        for boundary in [
            RadialBoundary::Dirichlet { value: c_b },
            RadialBoundary::Robin {
                exchange: 2.0,
                far_value: c_b,
            },
        ] {
            let linear = linear_exact(radius, (beta / diffusivity).sqrt(), diffusivity, boundary);
            let radii: Vec<f64> = (0..=100).map(|i| radius * i as f64 / 100.0).collect();
            let mut scaled = Vec::new();
            for k in ks {
                let problem = RadialNutrient::michaelis_menten(radius, diffusivity, beta * k, k, boundary).unwrap();
                let profile = problem.solve(DEFAULT_DEGREE).unwrap();
                let bound = c_b * c_b / (k + c_b);
                let d: Vec<f64> = radii
                    .iter()
                    .map(|&r| {
                        let delta = profile.value(r) - linear(r);
                        assert!(delta >= -1e-14 && delta <= bound + 1e-14, "K = {k}, r = {r}: {delta:e}");
                        delta * k / (c_b * c_b)
                    })
                    .collect();
                scaled.push(d);
            }
            let first_order: Vec<f64> = scaled[1]
                .iter()
                .zip(&scaled[2])
                .map(|(a, b)| (10.0 * b - a) / 9.0)
                .collect();
            let largest = first_order.iter().fold(0.0f64, |m, v| m.max(*v));
            // d₁ ≤ 1 (δ₁ ≤ c_b²/K), and the first-order term is really there.
            assert!(largest > 1e-2 && largest <= 1.0, "max d₁ = {largest}");
            for (d, k) in scaled.iter().zip(ks) {
                for (i, (&d, &d1)) in d.iter().zip(&first_order).enumerate() {
                    let (lower, upper) = (d1 * k / (k + c_b), d1 + 3.0 * c_b / k);
                    assert!(
                        d >= lower - 1e-6 && d <= upper + 1e-6,
                        "K = {k}, r = {}: d = {d} not in [{lower}, {upper}]",
                        radii[i]
                    );
                }
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors_or_nan() {
        let dirichlet = RadialBoundary::Dirichlet { value: 1.0 };
        let invalid =
            |r: Result<RadialNutrient, BenchmarkError>| matches!(r, Err(BenchmarkError::InvalidParameter { .. }));
        for (radius, diffusivity) in [
            (0.0, 1.0),
            (-1.0, 1.0),
            (f64::NAN, 1.0),
            (1.0, 0.0),
            (1.0, f64::INFINITY),
        ] {
            assert!(invalid(RadialNutrient::linear(radius, diffusivity, 1.0, dirichlet)));
        }
        for boundary in [
            RadialBoundary::Dirichlet { value: f64::NAN },
            RadialBoundary::Robin {
                exchange: 0.0,
                far_value: 1.0,
            },
            RadialBoundary::Robin {
                exchange: f64::NAN,
                far_value: 1.0,
            },
            RadialBoundary::Robin {
                exchange: 1.0,
                far_value: f64::INFINITY,
            },
        ] {
            assert!(invalid(RadialNutrient::linear(1.0, 1.0, 1.0, boundary)), "{boundary:?}");
        }
        assert!(invalid(RadialNutrient::linear(1.0, 1.0, -1.0, dirichlet)));
        assert!(invalid(RadialNutrient::michaelis_menten(1.0, 1.0, 1.0, 0.0, dirichlet)));
        assert!(invalid(RadialNutrient::michaelis_menten(
            1.0, 1.0, -1.0, 1.0, dirichlet
        )));
        let problem = RadialNutrient::linear(1.0, 1.0, 1.0, dirichlet).unwrap();
        for degree in [0, 1, MAX_DEGREE + 1] {
            assert!(matches!(
                problem.solve(degree),
                Err(BenchmarkError::InvalidParameter { name: "degree", .. })
            ));
        }
        // An uptake that is not finite is an error, not a panic.
        let broken = RadialNutrient::new(1.0, 1.0, |_| (f64::NAN, 0.0), dirichlet).unwrap();
        assert!(matches!(broken.solve(16), Err(BenchmarkError::Breakdown { .. })));
        assert!(!format!("{broken:?}").is_empty());
        // The closed forms return NaN outside their domain.
        for (r, radius, alpha) in [
            (-0.1, 1.0, 1.0),
            (1.1, 1.0, 1.0),
            (0.5, 0.0, 1.0),
            (0.5, 1.0, -1.0),
            (f64::NAN, 1.0, 1.0),
        ] {
            assert!(linear_uptake_dirichlet(r, radius, alpha, 1.0).is_nan());
            assert!(linear_uptake_robin(r, radius, alpha, 1.0, 1.0, 1.0).is_nan());
        }
        assert!(linear_uptake_robin(0.5, 1.0, 1.0, 0.0, 1.0, 1.0).is_nan());
        assert!(linear_uptake_robin(0.5, 1.0, 1.0, 1.0, -1.0, 1.0).is_nan());
        let profile = problem.solve(16).unwrap();
        for r in [-1e-12, 1.0 + 1e-12, f64::NAN] {
            assert!(profile.value(r).is_nan());
        }
    }
}
