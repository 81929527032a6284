//! Reference solutions for the benchmarks of the paper (docs/model.md §14, (M59)–(M61)).
//! The nutrient (oxygen) diffusion–uptake references are in [`nutrient`].
//!
//! # The growing ball as a radial boundary-value problem
//!
//! A ball of reference radius R grows isotropically, F_g = ϑ(r) I, with r = |X|. By symmetry
//! the motion is radial, x = x(r) X/r with x(0) = 0, and in spherical coordinates
//! F = diag(x′, x/r, x/r). With Fₑ = F/ϑ the elastic principal stretches are
//!
//! > a = x′/ϑ (radial),  b = x/(r ϑ) (hoop),  Jₑ = a b²,  L := ln Jₑ = ln a + 2 ln b,
//!
//! and the Neo-Hookean of docs/model.md (M6), ψ = λ/8 ln²I₃ + μ/2 (I₁ − 3 − ln I₃) with
//! I₁ = a² + 2b², I₃ = a²b⁴, becomes
//!
//! > ψ(a, b) = λ/2 L² + μ/2 (a² + 2b² − 3 − 2L),
//! > ψ_a = λL/a + μ(a − 1/a),  ψ_b = 2λL/b + 2μ(b − 1/b),
//! > ψ_aa = (λ(1 − L) + μ(1 + a²))/a²,  ψ_ab = 2λ/(ab).
//!
//! The energy per unit reference volume is W = c ψ with c = 1 ([`PerReferenceVolume`], the
//! paper's default) or c = J_g = ϑ³ ([`PerIntermediateVolume`]). Write g := c/ϑ = ϑᵏ, k = −1
//! or k = 2. The total energy is 4π ∫₀^R W(x′, x/r, r) r² dr, and
//!
//! > P_rr = ∂W/∂x′ = g ψ_a,  2 P_θθ = ∂W/∂(x/r) = g ψ_b.
//!
//! Its Euler–Lagrange equation (equivalently div P = 0 in spherical coordinates,
//! (r² P_rr)′ = 2 r P_θθ) and natural boundary condition are
//!
//! > (r² g ψ_a)′ = r g ψ_b  on (0, R),  P_rr(R) = g ψ_a(R) = 0.
//!
//! In s = ln r (d/ds = r d/dr, a dot), with η := r ϑ′/ϑ (ϑ enters also through ϑ′), the
//! definition of b gives x′ = ϑ a ⇔ ḃ = a − (1 + η) b, and expanding the equilibrium,
//! r g′/g = kη, gives the final first-order system
//!
//! > ḃ = a − (1 + η) b,
//! > ȧ = [ψ_b − (2 + kη) ψ_a − ψ_ab ḃ] / ψ_aa.
//!
//! **Regularity.** No term is singular at r = 0: η = rϑ′/ϑ → 0, and the only division is by
//! ψ_aa, the radial stiffness, which is positive as long as λ(L − 1) < μ(1 + a²) (always for
//! Jₑ < e; beyond it the ln² term loses convexity and the ODE can break down, reported as
//! [`BenchmarkError::Breakdown`]). At r = 0 (s → −∞, η = 0) every point a = b is a fixed point,
//! because ψ_b = 2ψ_a when a = b. Linearising there with δ = a − b, and using that
//! ψ_b − 2ψ_a vanishes on the diagonal (so its differential is (ψ_ab − 2ψ_aa) δ), gives
//! ḃ = δ, ȧ = −2δ, δ̇ = −3δ: eigenvalues 0 (along the diagonal, the free centre stretch b₀)
//! and −3, whatever the material. The regular solutions are the one-parameter family leaving
//! the fixed points (b₀, b₀); the −3 mode decays outward like (r₀/r)³, so integrating outward
//! is stable.
//!
//! **Start.** We start at r₀ = 1e-8 R with a = b = b₀. The true regular solution has
//! a − b = O(r₀) there; that mismatch lies in the −3 mode and has decayed to O(r₀⁴/r³) at r
//! (its component along the diagonal is absorbed into the shooting parameter), so the
//! start error is ~1e-32 at r ~ R and at most O(r₀²) ~ 1e-16 R in u anywhere. Below r₀ the
//! solution is reported as a = b = b₀, x = ϑ(r) b₀ r.
//!
//! **Shooting.** The unknown b₀ (the elastic stretch at the centre, Jₑ(0) = b₀³) is found
//! from P_rr(R) = 0: ln b₀ is bracketed from 0 (b₀ = 1 is exact for constant ϑ and for the
//! incompressible limit) and refined by Brent's method to round-off. Uniform growth ϑ = c
//! gives η = 0 and ψ_a = ψ_b = 0 at a = b = 1, hence x = c r exactly, stress free.
//!
//! **Integrator.** Adaptive Dormand–Prince 5(4) (written here, no dependency), integrating (a, b) together with
//! q = ∫₀^r u² r² dr (q̇ = u² r³, u = r(ϑb − 1)) so that
//! ‖u‖_L²(eighth ball) = sqrt(π/2 · q(R)) comes at the integrator's accuracy. Values between
//! the accepted steps are obtained by re-integrating from the step before.
//!
//! **Cauchy stresses.** J = x′(x/r)² gives σ_rr = P_rr x′/J = g ψ_a/(ϑ²b²) and
//! σ_θθ = P_θθ (x/r)/J = g ψ_b/(2ϑ²ab).
//!
//! The incompressible limit λ/μ → ∞ (Jₑ = 1) has the closed form x³ = 3∫₀ʳ ϑ³s² ds ((M60)),
//! [`incompressible_displacement`]; at λ/μ = 1e4 the compressible solution still differs from
//! it by about 4e-4 relative at r = R/4 (docs/benchmarks.md, "Reference values").
//!
//! ```
//! use immergrow::benchmarks::GrowingSphere;
//! use immergrow::material::EnergyConvention;
//!
//! let ball = GrowingSphere::paper(10.0, 1.0, EnergyConvention::PerReferenceVolume).unwrap();
//! let solution = ball.solve(1e-12).unwrap();
//! assert!((solution.displacement(1.0) - 2.266332627386e-01).abs() < 1e-11);
//! ```
//!
//! [`PerReferenceVolume`]: immergrow_material::EnergyConvention::PerReferenceVolume
//! [`PerIntermediateVolume`]: immergrow_material::EnergyConvention::PerIntermediateVolume

pub mod growing_sphere;
pub mod nutrient;
pub(crate) mod ode;

pub use growing_sphere::{
    incompressible_displacement, BenchmarkError, GrowingSphere, Growth, RadialSolution, Stretches,
};
