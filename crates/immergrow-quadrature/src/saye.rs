//! Saye's high-order quadrature for implicitly defined volumes and surfaces in a box
//! (R. I. Saye, SIAM J. Sci. Comput. 37 (2015) A993–A1019), implemented from the paper;
//! the steps are those of docs/quadrature.md ("Saye's recursion"; outline in docs/model.md (M29)–(M31)).
//!
//! The input is a polynomial ψ in Bernstein form on the local coordinates `[0,1]^d` of a
//! physical box `[lo, hi]`. The volume rule integrates over {ψ > 0} (or {ψ < 0}); the
//! surface rule over {ψ = 0}, with unit normals pointing *out of* {ψ > 0}, i.e.
//! n = −∇ψ/|∇ψ| (ψ > 0 is the body). For a smooth ψ the error falls exponentially with the
//! order q of the one-dimensional Gauss rules.
//!
//! **Degenerate faces.** When ψ vanishes identically on a face F of the box (all the face's
//! Bernstein coefficients within the zero tolerance,
//! [`ZERO_TOLERANCE`](crate::bernstein::ZERO_TOLERANCE) of the largest), the surface lying
//! on F belongs to the box on whose side of F the body {ψ > 0} lies: with m the order to
//! which ψ vanishes on F and L_m the first non-zero coefficient layer next to F, the box
//! returns the part of F where L_m > 0 (ψ > 0 next to F inside the box) if m is odd (ψ
//! continued across F then has the opposite sign), with the outward normal of the box's
//! face and the face's measure as weights. Of two boxes sharing F with one polynomial on
//! both sides, exactly one returns each part of F; neither does where the body lies on both
//! sides or on neither (m even, or L_m < 0 in both). The rule is local: a box sees only its
//! own polynomial, so for a level set that is only continuous across F (a discrete level set
//! whose two cells are both positive next to F, as for two bodies touching along a grid
//! plane) each side judges the other by its own continuation. Edges and corners have no
//! area. The rest of the zero set is found with the zero faces divided out of ψ
//! ([`Bernstein::deflate`]), which also keeps height directions available next to them;
//! volume rules divide them out too where a box has no height direction, and are otherwise
//! unaffected (a face has no volume).

use crate::bernstein::{eval_1d, Bernstein, MAX_DEGREE};
use crate::cut::{check_box, tensor_gauss_into, CutQuadrature, Phase};
use crate::gauss::gauss_legendre;
use crate::rule::{SurfaceRule, VolumeRule};
use crate::QuadratureError;

/// Counters of what the recursion had to do; `fallbacks > 0` means some sub-box got the
/// low-order rule because no height direction was found within `max_depth` bisections or
/// the budget of [`Saye::MAX_SUBDIVISIONS`] bisections per rule was spent (e.g. at a
/// singular point of ψ lying on the interface). The same count travels with the rule
/// itself ([`VolumeRule::fallbacks`], [`SurfaceRule::fallbacks`]), so that it also reaches
/// callers that use the [`CutQuadrature`] trait.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SayeStats {
    /// Boxes bisected because no height direction existed.
    pub subdivisions: usize,
    /// Boxes past the depth limit that got the low-order rule.
    pub fallbacks: usize,
}

/// Saye's method with `order` Gauss points per one-dimensional segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Saye {
    order: usize,
    max_depth: usize,
}

/// A polynomial with the sign it must have (+1, −1) or 0 ("either sign; its roots only
/// split the integration intervals"). The polynomial is borrowed: the input, or a face or
/// half kept by a caller up the recursion.
#[derive(Debug, Clone, Copy)]
struct Constraint<'p> {
    poly: &'p Bernstein,
    sign: i8,
}

/// Buffers of the lift into boxes of one dimension, reused from box to box and from cell
/// to cell. Lifts into boxes of the same dimension are never nested (a box's reduced
/// problem has one dimension less), so one set per dimension suffices; a lift takes its
/// set out of the [`Context`] with `std::mem::take` and puts it back when done.
#[derive(Debug, Default)]
struct Level {
    /// Face polynomials of the constraints: the reduced problem's list borrows them.
    faces: Vec<Bernstein>,
    /// The rule of the reduced problem, on the box without the height axis.
    reduced: VolumeRule,
    /// Coefficients of each constraint along the current line, `stride` apart.
    lines: Vec<f64>,
    /// Sorted break points of the current line in [0, 1].
    breaks: Vec<f64>,
}

/// Scratch buffers per dimension of the lifted box (index `d − 1`).
type Levels = [Level; 3];

thread_local! {
    /// Buffers kept between rule constructions on this thread, so that building the rules
    /// of a cut cell allocates little more than the returned rule.
    static SCRATCH: std::cell::Cell<Levels> = std::cell::Cell::new(Levels::default());
}

/// Shared state of one rule construction.
struct Context<'a> {
    nodes: &'a [f64],
    weights: &'a [f64],
    max_depth: usize,
    /// Coefficients below this magnitude count as zero (1e-14 of the input's scale).
    zero_tol: f64,
    stats: SayeStats,
    levels: Levels,
}

impl Context<'_> {
    /// Hands the scratch buffers back to the thread and returns the counters.
    fn finish(self) -> SayeStats {
        SCRATCH.set(self.levels);
        self.stats
    }
}

impl Saye {
    /// Default limit on nested bisections when no height direction exists. A critical
    /// point of ψ at distance δ from the interface (a small cap poking through a face puts
    /// the centre of its footprint at δ ≈ √(2ε)) needs about d·log₂(h/δ) nested bisections,
    /// and each level costs only a few boxes near an isolated point, so the limit is
    /// generous: 64 resolves δ down to ~1e-10 h in 2D face problems.
    pub const DEFAULT_MAX_DEPTH: usize = 64;

    /// Budget of bisections for one rule: bounds the cost where a whole curve of critical
    /// points meets the interface (the depth limit alone would allow 2^depth boxes).
    pub const MAX_SUBDIVISIONS: usize = 4096;

    /// Nested bisections always allowed whatever the budget.
    pub const GUARANTEED_DEPTH: usize = 16;

    /// Saye's method with `order` ≥ 1 points per segment.
    pub fn new(order: usize) -> Result<Self, QuadratureError> {
        if order == 0 {
            return Err(QuadratureError::InvalidOrder { order });
        }
        Ok(Self {
            order,
            max_depth: Self::DEFAULT_MAX_DEPTH,
        })
    }

    /// Sets the maximum number of bisections before the low-order fallback.
    pub fn with_max_depth(mut self, max_depth: usize) -> Self {
        self.max_depth = max_depth;
        self
    }

    /// The one-dimensional order q.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The volume rule of `{ψ > 0}` (`Phase::Inside`) or `{ψ < 0}` within `[lo, hi]`,
    /// with the counters of subdivisions and fallbacks.
    pub fn volume_with_stats(
        &self,
        psi: &Bernstein,
        lo: &[f64],
        hi: &[f64],
        phase: Phase,
    ) -> Result<(VolumeRule, SayeStats), QuadratureError> {
        check_box(psi, lo, hi)?;
        let gauss = gauss_legendre(self.order);
        let mut ctx = self.context(psi, &gauss.nodes, &gauss.weights);
        let mut out = VolumeRule::new(lo.len());
        let expected = 2 * self.order.pow(lo.len() as u32);
        out.points.reserve(expected * lo.len());
        out.weights.reserve(expected);
        let list = vec![Constraint {
            poly: psi,
            sign: phase.sign(),
        }];
        volume_recursive(&mut ctx, list, lo, hi, 0, &mut out);
        let stats = ctx.finish();
        out.fallbacks = stats.fallbacks;
        Ok((out, stats))
    }

    /// The surface rule of `{ψ = 0}` within `[lo, hi]`, normals out of `{ψ > 0}`, with the
    /// counters of subdivisions and fallbacks.
    pub fn surface_with_stats(
        &self,
        psi: &Bernstein,
        lo: &[f64],
        hi: &[f64],
    ) -> Result<(SurfaceRule, SayeStats), QuadratureError> {
        check_box(psi, lo, hi)?;
        let gauss = gauss_legendre(self.order);
        let mut ctx = self.context(psi, &gauss.nodes, &gauss.weights);
        let mut out = SurfaceRule::new(lo.len());
        let expected = 2 * self.order.pow(lo.len() as u32 - 1);
        out.points.reserve(expected * lo.len());
        out.normals.reserve(expected * lo.len());
        out.weights.reserve(expected);
        surface_recursive(&mut ctx, psi, lo, hi, 0, &mut out);
        let stats = ctx.finish();
        out.fallbacks = stats.fallbacks;
        Ok((out, stats))
    }

    fn context<'a>(&self, psi: &Bernstein, nodes: &'a [f64], weights: &'a [f64]) -> Context<'a> {
        let scale = psi.coeffs().iter().fold(0.0f64, |m, c| m.max(c.abs()));
        Context {
            nodes,
            weights,
            max_depth: self.max_depth,
            zero_tol: 1e-14 * scale,
            stats: SayeStats::default(),
            levels: SCRATCH.take(),
        }
    }
}

impl CutQuadrature for Saye {
    fn name(&self) -> String {
        format!("saye(q={})", self.order)
    }
    fn volume(&self, psi: &Bernstein, lo: &[f64], hi: &[f64], phase: Phase) -> Result<VolumeRule, QuadratureError> {
        Ok(self.volume_with_stats(psi, lo, hi, phase)?.0)
    }
    fn surface(&self, psi: &Bernstein, lo: &[f64], hi: &[f64]) -> Result<SurfaceRule, QuadratureError> {
        Ok(self.surface_with_stats(psi, lo, hi)?.0)
    }
}

fn is_zero(poly: &Bernstein, tol: f64) -> bool {
    poly.coeffs().iter().all(|c| c.abs() <= tol)
}

/// Whether a constraint holds on the whole box (`Some(true)`), fails on the whole box
/// (`Some(false)`), or is undecided by the Bernstein bounds (`None`), up to sets of measure
/// zero.
///
/// Coefficients ≥ 0, not all zero, prove ψ > 0 on the *open* box (every Bernstein basis
/// function is positive there), so a zero only on the boundary, as at a tangency or a
/// double root seen from one side, decides the box. With strict bounds such a box would
/// be bisected forever.
fn decided(c: &Constraint, zero_tol: f64) -> Option<bool> {
    if is_zero(c.poly, zero_tol) {
        // {ψ > 0} and {ψ < 0} are empty where ψ ≡ 0.
        return Some(c.sign == 0);
    }
    let (min, max) = c.poly.bounds();
    if min >= 0.0 {
        Some(c.sign >= 0)
    } else if max <= 0.0 {
        Some(c.sign <= 0)
    } else {
        None
    }
}

/// Whether a box without a height direction gets the low-order rule instead of being
/// bisected: past the depth limit, or past [`Saye::GUARANTEED_DEPTH`] once the budget of
/// bisections is spent (the recursion is depth-first, so the budget must not starve the
/// large boxes explored last).
fn out_of_budget(ctx: &Context, depth: usize) -> bool {
    depth >= ctx.max_depth || (depth >= Saye::GUARANTEED_DEPTH && ctx.stats.subdivisions >= Saye::MAX_SUBDIVISIONS)
}

/// Step 4: the volume rule of the reduced problem `list` on the box `[lo, hi]` with axis
/// `k` removed, written into `out` (dimension d − 1).
fn reduced_volume(
    ctx: &mut Context,
    list: Vec<Constraint>,
    lo: &[f64],
    hi: &[f64],
    k: usize,
    depth: usize,
    out: &mut VolumeRule,
) {
    let d = lo.len();
    let (rlo, rhi) = (without_axis(lo, k), without_axis(hi, k));
    volume_recursive(ctx, list, &rlo[..d - 1], &rhi[..d - 1], depth, out);
}

/// Side lengths of the box `[lo, hi]`.
fn box_lengths(lo: &[f64], hi: &[f64]) -> [f64; 3] {
    let mut l = [1.0; 3];
    for a in 0..lo.len() {
        l[a] = hi[a] - lo[a];
    }
    l
}

/// Step 1 (prune), in place and in order: drops constraints that hold on the whole box;
/// `false` when one of them fails on the whole box (the domain is empty).
fn prune(list: &mut Vec<Constraint>, zero_tol: f64) -> bool {
    let mut feasible = true;
    list.retain(|c| match decided(c, zero_tol) {
        Some(holds) => {
            feasible &= holds;
            false
        }
        None => true,
    });
    feasible
}

/// Step 2: an axis along which every polynomial of the list is strictly monotone on the
/// box (Bernstein bounds of the derivative exclude 0; see [`slope_sign`]). Axes are tried
/// in order of decreasing |∂ₖψ|/|∇ψ| at the centre, summed over the list.
fn height_direction(list: &[Constraint], dim: usize, lengths: &[f64]) -> Option<usize> {
    let mut axes = [0, 1, 2];
    if dim > 1 {
        let centre = [0.5; 3];
        let mut score = [0.0f64; 3];
        for c in list {
            let g = c.poly.gradient(&centre[..dim]);
            let n = g[..dim].iter().map(|v| v * v).sum::<f64>().sqrt();
            if n > 0.0 {
                for k in 0..dim {
                    score[k] += g[k].abs() / n;
                }
            }
        }
        // Stable: ties keep the lower axis first.
        axes[..dim].sort_by(|&a, &b| score[b].total_cmp(&score[a]));
    }
    axes[..dim].iter().copied().find(|&k| {
        list.iter()
            .all(|c| slope_sign(c.poly, k) != 0 && well_conditioned(c.poly, k, lengths))
    })
}

/// Smallest admissible ratio min|∂ₖψ| / max|∇ψ| (physical units, Bernstein bounds) for a
/// height direction. A direction that is monotone but nearly tangent to the interface
/// somewhere in the box puts a singularity of the height function just outside the box and
/// degrades the exponential convergence to an algebraic one; bisecting instead keeps the
/// graph slopes below 1/θ.
const MIN_SLOPE_RATIO: f64 = 0.5;

/// Whether |∂ₖψ| ≥ θ |∂ⱼψ| for every axis j on the whole box, by the Bernstein bounds of
/// the derivatives scaled to physical units with the box lengths.
fn well_conditioned(poly: &Bernstein, k: usize, lengths: &[f64]) -> bool {
    let magnitude = |axis: usize| {
        let (min, max) = derivative_bounds(poly, axis);
        (
            min.abs().max(max.abs()),
            if min > 0.0 {
                min
            } else if max < 0.0 {
                -max
            } else {
                0.0
            },
        )
    };
    let along_k = magnitude(k).1 / lengths[k];
    (0..lengths.len()).all(|j| j == k || along_k >= MIN_SLOPE_RATIO * magnitude(j).0 / lengths[j])
}

/// The sign σ of ∂ψ/∂x_axis when the Bernstein bounds of the derivative prove it strict on
/// the closed box, else 0.
///
/// Strictness on the *closed* box matters for accuracy, not only for correctness: with
/// ∂ₖψ ≥ 0 vanishing on the boundary the lift would still find one root per line, but
/// where that zero meets the interface the height function has a square-root singularity
/// and Gauss quadrature converges only algebraically (a quarter disc with the height
/// direction tangent at its end loses 12 digits at q = 10).
fn slope_sign(poly: &Bernstein, axis: usize) -> i8 {
    let (min, max) = derivative_bounds(poly, axis);
    if min > 0.0 {
        1
    } else if max < 0.0 {
        -1
    } else {
        0
    }
}

/// The two axes other than `axis`, the faster-varying one (in storage order) first.
fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// Bounds of the Bernstein coefficients of ∂ψ/∂x_axis, without forming the derivative:
/// the coefficients are p (c_{i+1} − c_i) along the axis.
fn derivative_bounds(poly: &Bernstein, axis: usize) -> (f64, f64) {
    let deg = poly.degree();
    let p = deg[axis];
    if p == 0 {
        return (0.0, 0.0);
    }
    let strides = [1, deg[0] + 1, (deg[0] + 1) * (deg[1] + 1)];
    let step = strides[axis];
    let (a1, a2) = other_axes(axis);
    let c = poly.coeffs();
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for i2 in 0..=deg[a2] {
        for i1 in 0..=deg[a1] {
            let start = i1 * strides[a1] + i2 * strides[a2];
            for i in 0..p {
                let d = c[start + (i + 1) * step] - c[start + i * step];
                min = min.min(d);
                max = max.max(d);
            }
        }
    }
    (p as f64 * min, p as f64 * max)
}

/// The root in [0, 1] of a univariate Bernstein polynomial that is strictly monotone on
/// [0, 1] (guaranteed along a height direction), or `None` when the end values c₀ and c_p
/// have the same strict sign. Closed form for degree 1; otherwise Newton safeguarded by
/// bisection on the bracket, to full precision. (Inline: for the common degree 1 the call
/// cost more than the root.)
#[inline]
fn monotone_root(c: &[f64]) -> Option<f64> {
    let (a, b) = (c[0], c[c.len() - 1]);
    if a == 0.0 {
        return Some(0.0);
    }
    if b == 0.0 {
        return Some(1.0);
    }
    if (a > 0.0) == (b > 0.0) {
        return None;
    }
    if c.len() == 2 {
        return Some((a / (a - b)).clamp(0.0, 1.0));
    }
    Some(polished_root(c))
}

/// The root of [`monotone_root`] for degree ≥ 2, whose end values `c₀`, `c_p` are nonzero
/// and of opposite signs.
fn polished_root(c: &[f64]) -> f64 {
    let (a, b) = (c[0], c[c.len() - 1]);
    let mut t = a / (a - b);
    if c.len() == 3 {
        t = quadratic_root_guess(c).unwrap_or(t);
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..64 {
        let (f, df) = eval_with_derivative(c, t);
        if f == 0.0 {
            return t;
        }
        if (f > 0.0) == (a > 0.0) {
            lo = t;
        } else {
            hi = t;
        }
        // Converged when the Newton step is below round-off. (Testing the step before the
        // bracket matters: a sub-ulp step lands on the bracket's end, and bisecting there
        // would throw the converged iterate away.)
        let step = f / df;
        if step.abs() <= 4.0 * f64::EPSILON {
            return (t - step).clamp(lo, hi);
        }
        let newton = t - step;
        t = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 4.0 * f64::EPSILON {
            return t;
        }
    }
    t
}

/// The root in [0, 1] of the quadratic with Bernstein coefficients `c` (monotone on
/// [0, 1], end values of opposite signs) by the cancellation-free quadratic formula; the
/// caller polishes it with Newton.
fn quadratic_root_guess(c: &[f64]) -> Option<f64> {
    // f(t) = A t² + B t + C in the power basis.
    let (cc, bb, aa) = (c[0], 2.0 * (c[1] - c[0]), c[0] - 2.0 * c[1] + c[2]);
    let disc = (bb * bb - 4.0 * aa * cc).max(0.0);
    let q = -0.5 * (bb + bb.signum() * disc.sqrt());
    let candidates = [
        if aa != 0.0 { q / aa } else { f64::NAN },
        if q != 0.0 { cc / q } else { f64::NAN },
    ];
    candidates
        .into_iter()
        .find(|t| (-1e-12..=1.0 + 1e-12).contains(t))
        .map(|t| t.clamp(0.0, 1.0))
}

/// Value and derivative of a univariate Bernstein polynomial at t (de Casteljau; the last
/// two intermediate values give both).
fn eval_with_derivative(c: &[f64], t: f64) -> (f64, f64) {
    if c.len() <= 8 {
        let mut b = [0.0; 8];
        de_casteljau_pair(c, t, &mut b)
    } else {
        let mut b = [0.0; MAX_DEGREE + 1];
        de_casteljau_pair(c, t, &mut b)
    }
}

/// Value of a univariate Bernstein polynomial at t.
fn eval_line(c: &[f64], t: f64) -> f64 {
    match c.len() {
        1 => c[0],
        2 => (1.0 - t) * c[0] + t * c[1],
        3 => {
            let s = 1.0 - t;
            s * s * c[0] + 2.0 * s * t * c[1] + t * t * c[2]
        }
        _ => eval_1d(c, t),
    }
}

fn de_casteljau_pair(c: &[f64], t: f64, b: &mut [f64]) -> (f64, f64) {
    let p = c.len() - 1;
    b[..=p].copy_from_slice(c);
    let s = 1.0 - t;
    for r in 1..p {
        for i in 0..=p - r {
            b[i] = s * b[i] + t * b[i + 1];
        }
    }
    (s * b[0] + t * b[1], p as f64 * (b[1] - b[0]))
}

/// `v` without entry `k`, in the first `v.len() − 1` entries.
fn without_axis(v: &[f64], k: usize) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (a, &x) in v.iter().enumerate() {
        if a != k {
            out[a - usize::from(a > k)] = x;
        }
    }
    out
}

fn longest_axis(lo: &[f64], hi: &[f64]) -> usize {
    (0..lo.len())
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0)
}

/// The tensor Gauss rule of the box, filtered by `keep` (local coordinates).
fn tensor_gauss(ctx: &Context, lo: &[f64], hi: &[f64], out: &mut VolumeRule, keep: impl FnMut(&[f64]) -> bool) {
    tensor_gauss_into(ctx.nodes, ctx.weights, lo, hi, out, keep);
}

/// The halves along `axis` of every polynomial of the list.
fn split_list(list: &[Constraint], axis: usize) -> (Vec<Bernstein>, Vec<Bernstein>) {
    list.iter().map(|c| c.poly.split(axis, 0.5)).unzip()
}

/// The constraints of `list` with their polynomials replaced by `polys`.
fn with_polys<'p>(list: &[Constraint], polys: &'p [Bernstein]) -> Vec<Constraint<'p>> {
    list.iter()
        .zip(polys)
        .map(|(c, poly)| Constraint { poly, sign: c.sign })
        .collect()
}

fn halves(lo: &[f64], hi: &[f64], axis: usize) -> [(Vec<f64>, Vec<f64>); 2] {
    let mid = 0.5 * (lo[axis] + hi[axis]);
    let mut left_hi = hi.to_vec();
    left_hi[axis] = mid;
    let mut right_lo = lo.to_vec();
    right_lo[axis] = mid;
    [(lo.to_vec(), left_hi), (right_lo, hi.to_vec())]
}

fn satisfies(list: &[Constraint], xi: &[f64]) -> bool {
    list.iter().all(|c| {
        let v = c.poly.eval(xi);
        c.sign == 0 || (c.sign > 0 && v > 0.0) || (c.sign < 0 && v < 0.0)
    })
}

/// Makes `faces` hold at least `n` polynomials (their storage is then reused).
fn ensure_len(faces: &mut Vec<Bernstein>, n: usize) {
    while faces.len() < n {
        faces.push(Bernstein::constant(1, 0.0));
    }
}

/// Empties `rule` and sets its dimension, keeping its storage.
fn reset(rule: &mut VolumeRule, dim: usize) {
    rule.dim = dim;
    rule.points.clear();
    rule.weights.clear();
}

/// Steps 1–5 for a volume: appends to `out` (physical points of the box `[lo, hi]`) the
/// rule of the set where every constraint of `list` has its sign.
fn volume_recursive(
    ctx: &mut Context,
    mut list: Vec<Constraint>,
    lo: &[f64],
    hi: &[f64],
    depth: usize,
    out: &mut VolumeRule,
) {
    if !prune(&mut list, ctx.zero_tol) {
        return;
    }
    if list.is_empty() {
        tensor_gauss(ctx, lo, hi, out, |_| true);
        return;
    }
    let d = lo.len();
    match height_direction(&list, d, &box_lengths(lo, hi)[..d]) {
        Some(k) => {
            let mut level = std::mem::take(&mut ctx.levels[d - 1]);
            reset(&mut level.reduced, d - 1);
            if d == 1 {
                level.reduced.push(&[], 1.0);
            } else {
                // Step 3, volume: a sign is required on the face where the set must
                // reach, nothing on the other (its roots still split intervals).
                ensure_len(&mut level.faces, 2 * list.len());
                for (c, faces) in list.iter().zip(level.faces.chunks_exact_mut(2)) {
                    c.poly.face_into(k, 0, &mut faces[0]);
                    c.poly.face_into(k, 1, &mut faces[1]);
                }
                let mut reduced_list = Vec::with_capacity(2 * list.len());
                for (c, faces) in list.iter().zip(level.faces.chunks_exact(2)) {
                    let sigma = slope_sign(c.poly, k);
                    let lower = if c.sign == -sigma { c.sign } else { 0 };
                    let upper = if c.sign == sigma { c.sign } else { 0 };
                    reduced_list.push(Constraint {
                        poly: &faces[0],
                        sign: lower,
                    });
                    reduced_list.push(Constraint {
                        poly: &faces[1],
                        sign: upper,
                    });
                }
                reduced_volume(ctx, reduced_list, lo, hi, k, depth, &mut level.reduced);
            }
            lift_volume(ctx, &list, k, lo, hi, &mut level, out);
            ctx.levels[d - 1] = level;
        }
        None if deflate_zero_faces(ctx, &list, lo, hi, depth, out) => {}
        None if out_of_budget(ctx, depth) => {
            ctx.stats.fallbacks += 1;
            tensor_gauss(ctx, lo, hi, out, |xi| satisfies(&list, xi));
        }
        None => {
            ctx.stats.subdivisions += 1;
            let axis = longest_axis(lo, hi);
            let (left, right) = split_list(&list, axis);
            let [(llo, lhi), (rlo, rhi)] = halves(lo, hi, axis);
            volume_recursive(ctx, with_polys(&list, &left), &llo, &lhi, depth + 1, out);
            volume_recursive(ctx, with_polys(&list, &right), &rlo, &rhi, depth + 1, out);
        }
    }
}

/// For a box without a height direction: when a constraint vanishes on a face of the box
/// (which leaves no height direction near that face but the face's normal, and none at all
/// along an edge of two such faces), appends the volume rule of `list` with those faces
/// divided out of the constraints ([`Bernstein::without_zero_faces`]: the same signs and
/// zero sets in the open box) and returns `true`; `false` when no constraint has such a
/// face. (Where a height direction exists a zero face needs nothing: its roots lie on the
/// box's boundary.)
fn deflate_zero_faces(
    ctx: &mut Context,
    list: &[Constraint],
    lo: &[f64],
    hi: &[f64],
    depth: usize,
    out: &mut VolumeRule,
) -> bool {
    if !list.iter().any(|c| c.poly.may_vanish_on_a_face(ctx.zero_tol)) {
        return false;
    }
    let deflated: Vec<Option<Bernstein>> = list.iter().map(|c| c.poly.without_zero_faces(ctx.zero_tol)).collect();
    if deflated.iter().all(Option::is_none) {
        return false;
    }
    let list = list
        .iter()
        .zip(&deflated)
        .map(|(c, p)| Constraint {
            poly: p.as_ref().unwrap_or(c.poly),
            sign: c.sign,
        })
        .collect();
    volume_recursive(ctx, list, lo, hi, depth, out);
    true
}

/// Local coordinates of the line through the reduced point `xt` (physical, axis k removed).
fn line_base(xt: &[f64], k: usize, lo: &[f64], hi: &[f64], xi: &mut [f64]) {
    let mut r = 0;
    for a in 0..lo.len() {
        if a == k {
            xi[a] = 0.0;
        } else {
            xi[a] = (xt[r] - lo[a]) / (hi[a] - lo[a]);
            r += 1;
        }
    }
}

/// Sorts a handful of numbers in ascending order (no NaN occurs), inline: a call to the
/// library sort costs more than sorting the two to six break points of a line.
fn insertion_sort(v: &mut [f64]) {
    for i in 1..v.len() {
        let mut j = i;
        while j > 0 && v[j - 1] > v[j] {
            v.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// Step 5 for a volume: on each line above a point of `level.reduced`, splits [0, 1] at
/// the roots of every constraint and puts the Gauss rule on the sub-intervals where all
/// signs hold.
fn lift_volume(
    ctx: &Context,
    list: &[Constraint],
    k: usize,
    lo: &[f64],
    hi: &[f64],
    level: &mut Level,
    out: &mut VolumeRule,
) {
    let Level {
        reduced, lines, breaks, ..
    } = level;
    let d = lo.len();
    let hk = hi[k] - lo[k];
    let stride = list.iter().map(|c| c.poly.degree()[k] + 1).max().unwrap_or(1);
    lines.resize(list.len() * stride, 0.0);
    let mut xi = [0.0; 3];
    let mut x = [0.0; 3];
    for j in 0..reduced.len() {
        line_base(reduced.point(j), k, lo, hi, &mut xi[..d]);
        breaks.clear();
        breaks.push(0.0);
        // (Explicit offsets: `chunks_exact` would divide by `stride` on every line.)
        for (i, c) in list.iter().enumerate() {
            let line = &mut lines[i * stride..(i + 1) * stride];
            let n = c.poly.line_into(k, &xi[..d], line);
            breaks.extend(monotone_root(&line[..n]));
        }
        breaks.push(1.0);
        breaks.iter_mut().for_each(|t| *t = t.clamp(0.0, 1.0));
        insertion_sort(breaks);
        for a in 0..d {
            x[a] = lo[a] + xi[a] * (hi[a] - lo[a]);
        }
        for seg in breaks.windows(2) {
            let (t0, t1) = (seg[0], seg[1]);
            if t1 <= t0 {
                continue;
            }
            let tm = 0.5 * (t0 + t1);
            let ok = list.iter().enumerate().all(|(i, c)| {
                let v = eval_line(&lines[i * stride..=i * stride + c.poly.degree()[k]], tm);
                c.sign == 0 || (c.sign > 0 && v > 0.0) || (c.sign < 0 && v < 0.0)
            });
            if !ok {
                continue;
            }
            for (t, w) in ctx.nodes.iter().zip(ctx.weights) {
                let xk = lo[k] + (t0 + t * (t1 - t0)) * hk;
                push_line_point(out, &x, d, k, xk, reduced.weights[j] * w * (t1 - t0) * hk);
            }
        }
    }
}

/// The surface analogue of [`volume_recursive`] for a single polynomial.
fn surface_recursive(ctx: &mut Context, psi: &Bernstein, lo: &[f64], hi: &[f64], depth: usize, out: &mut SurfaceRule) {
    if is_zero(psi, ctx.zero_tol) {
        // ψ ≡ 0 on a d-dimensional box: no well-defined surface.
        return;
    }
    let (min, max) = psi.bounds();
    if min > ctx.zero_tol || max < -ctx.zero_tol {
        return; // one-signed, no face within round-off of ψ ≡ 0
    }
    // The surface on faces where ψ ≡ 0, then the rest of the zero set from ψ with those
    // faces divided out (same zero set, sign and normals in the open box).
    let deflated = degenerate_faces(ctx, psi, lo, hi, depth, out);
    let psi = deflated.as_ref().unwrap_or(psi);
    let (min, max) = psi.bounds();
    if min >= 0.0 || max <= 0.0 {
        // Coefficients ≥ 0, not all zero: ψ > 0 on the open box (and so on for ≤ 0); a
        // zero on the boundary that is not a whole face has no area.
        return;
    }
    let d = lo.len();
    let list = [Constraint { poly: psi, sign: 0 }];
    match height_direction(&list, d, &box_lengths(lo, hi)[..d]) {
        Some(k) => {
            let mut level = std::mem::take(&mut ctx.levels[d - 1]);
            reset(&mut level.reduced, d - 1);
            if d == 1 {
                level.reduced.push(&[], 1.0);
            } else if !reduce_surface(ctx, psi, k, lo, hi, depth, &mut level) {
                ctx.levels[d - 1] = level;
                return; // ψ ≡ 0 on a face normal to k: no root off that face
            }
            lift_surface(psi, k, lo, hi, &level.reduced, &mut level.lines, out);
            ctx.levels[d - 1] = level;
        }
        None if out_of_budget(ctx, depth) => {
            ctx.stats.fallbacks += 1;
            surface_fallback(psi, lo, hi, out);
        }
        None => {
            ctx.stats.subdivisions += 1;
            let axis = longest_axis(lo, hi);
            let (l, r) = psi.split(axis, 0.5);
            let [(llo, lhi), (rlo, rhi)] = halves(lo, hi, axis);
            surface_recursive(ctx, &l, &llo, &lhi, depth + 1, out);
            surface_recursive(ctx, &r, &rlo, &rhi, depth + 1, out);
        }
    }
}

/// The surface lying on the faces of the box on which ψ ≡ 0 (within the zero tolerance),
/// appended to `out`; returns ψ with those faces divided out ([`Bernstein::deflate`]), or
/// `None` when there is no such face.
///
/// Ownership (see the module documentation): with m the order to which ψ vanishes on the
/// face F and L_m the first non-zero coefficient layer next to it, ψ ≈ C(p, m) s^m L_m
/// near F (s ≥ 0 the distance into the box), and the polynomial continued across F has the
/// sign (−1)^m L_m there. For odd m the body {ψ > 0} lies on this side where L_m > 0 and on
/// the other side where L_m < 0, so this box returns the part {L_m > 0} of F, as the
/// (d − 1)-dimensional volume rule of {L_m > 0} with the outward normal of the face. The
/// box on the other side sees the opposite sign and returns the rest: of two boxes sharing
/// F, exactly one returns each part of it. For even m the body lies on both sides of F or
/// on neither, and F is no boundary: neither box returns it.
fn degenerate_faces(
    ctx: &mut Context,
    psi: &Bernstein,
    lo: &[f64],
    hi: &[f64],
    depth: usize,
    out: &mut SurfaceRule,
) -> Option<Bernstein> {
    let orders = psi.zero_face_orders(ctx.zero_tol)?;
    let mut current: Option<Bernstein> = None;
    for (k, order) in orders.iter().enumerate().take(lo.len()) {
        for (side, &m) in order.iter().enumerate() {
            if m == 0 {
                continue;
            }
            let poly = current.as_ref().unwrap_or(psi);
            if m % 2 == 1 {
                face_rule(ctx, poly, k, side, m, lo, hi, depth, out);
            }
            current = Some(poly.deflate(k, side, m));
        }
    }
    current
}

/// Appends the part {L_m > 0} of the face `x_k = side` (L_m the coefficient layer `m` from
/// that face), with weights of the face's measure and the unit normal ∓e_k pointing out of
/// the box (the body lies inside it there).
#[allow(clippy::too_many_arguments)]
fn face_rule(
    ctx: &mut Context,
    psi: &Bernstein,
    k: usize,
    side: usize,
    m: usize,
    lo: &[f64],
    hi: &[f64],
    depth: usize,
    out: &mut SurfaceRule,
) {
    let d = lo.len();
    let mut normal = [0.0; 3];
    normal[k] = if side == 0 { -1.0 } else { 1.0 };
    let mut x = [0.0; 3];
    x[k] = if side == 0 { lo[k] } else { hi[k] };
    if d == 1 {
        let p = psi.degree()[0];
        let layer = psi.coeffs()[if side == 0 { m } else { p - m }];
        if layer > 0.0 {
            out.push(&x[..1], 1.0, &normal[..1]);
        }
        return;
    }
    let layer = psi.layer(k, side, m);
    let (flo, fhi) = (without_axis(lo, k), without_axis(hi, k));
    let mut face = VolumeRule::new(d - 1);
    let list = vec![Constraint { poly: &layer, sign: 1 }];
    volume_recursive(ctx, list, &flo[..d - 1], &fhi[..d - 1], depth, &mut face);
    for j in 0..face.len() {
        let y = face.point(j);
        for (a, &ya) in (0..d).filter(|&a| a != k).zip(y) {
            x[a] = ya;
        }
        push_coordinates(&mut out.points, &x, d);
        push_coordinates(&mut out.normals, &normal, d);
        out.weights.push(face.weights[j]);
    }
}

/// Steps 3–4 for the surface: the reduced volume rule, in `level.reduced`, of the points
/// above which ψ changes sign between the faces along `k`; `false` when ψ ≡ 0 on one of
/// the two faces. (ψ is strictly monotone along k, so its only root on each line is then
/// on that face; [`surface_recursive`] has divided such faces out before, and a face of a
/// sub-box that still vanishes is handled there too.)
fn reduce_surface(
    ctx: &mut Context,
    psi: &Bernstein,
    k: usize,
    lo: &[f64],
    hi: &[f64],
    depth: usize,
    level: &mut Level,
) -> bool {
    let sigma = slope_sign(psi, k);
    ensure_len(&mut level.faces, 2);
    let [lower, upper] = &mut level.faces[..2] else {
        unreachable!("two faces were ensured")
    };
    psi.face_into(k, 0, lower);
    psi.face_into(k, 1, upper);
    if is_zero(lower, ctx.zero_tol) || is_zero(upper, ctx.zero_tol) {
        return false;
    }
    let reduced_list = vec![
        Constraint {
            poly: lower,
            sign: -sigma,
        },
        Constraint {
            poly: upper,
            sign: sigma,
        },
    ];
    reduced_volume(ctx, reduced_list, lo, hi, k, depth, &mut level.reduced);
    true
}

/// Physical gradient of ψ at local point `xi` of the box.
fn physical_gradient(psi: &Bernstein, xi: &[f64], lo: &[f64], hi: &[f64]) -> [f64; 3] {
    let g = psi.gradient(xi);
    let mut out = [0.0; 3];
    for a in 0..lo.len() {
        out[a] = g[a] / (hi[a] - lo[a]);
    }
    out
}

fn push_surface_point(
    psi: &Bernstein,
    xi: &[f64],
    lo: &[f64],
    hi: &[f64],
    weight_factor: impl Fn(&[f64; 3], f64) -> f64,
    out: &mut SurfaceRule,
) {
    let d = lo.len();
    let g = physical_gradient(psi, xi, lo, hi);
    let norm = g[..d].iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm == 0.0 {
        return;
    }
    let mut x = [0.0; 3];
    let mut n = [0.0; 3];
    for a in 0..d {
        x[a] = lo[a] + xi[a] * (hi[a] - lo[a]);
        n[a] = -g[a] / norm;
    }
    push_coordinates(&mut out.points, &x, d);
    push_coordinates(&mut out.normals, &n, d);
    out.weights.push(weight_factor(&g, norm));
}

/// Appends the first `d` entries of `x`; the copy of a whole `[f64; 3]` has a length known
/// at compile time, so the common 3D case is a few moves rather than a `memcpy` call (which
/// dominated the profile).
fn push_coordinates(v: &mut Vec<f64>, x: &[f64; 3], d: usize) {
    if d == 3 {
        v.extend_from_slice(x);
    } else {
        v.extend_from_slice(&x[..d]);
    }
}

/// [`VolumeRule::push`] of the point `x` of the line along `k` with `x_k = xk`. The line's
/// `x` is copied unchanged and `xk` stored afterwards: writing `xk` into `x` first and then
/// copying `x` made each point wait for a store to be forwarded (a stall that took an
/// eighth of the whole time).
fn push_line_point(out: &mut VolumeRule, x: &[f64; 3], d: usize, k: usize, xk: f64, w: f64) {
    debug_assert_eq!(out.dim, d);
    let start = out.points.len();
    push_coordinates(&mut out.points, x, d);
    out.points[start + k] = xk;
    out.weights.push(w);
}

/// Step 5 for the surface: the root on each line, weight w̃ |∇ψ| / |∂ₖψ| (physical).
/// `line` is scratch space for the line's coefficients.
fn lift_surface(
    psi: &Bernstein,
    k: usize,
    lo: &[f64],
    hi: &[f64],
    reduced: &VolumeRule,
    line: &mut Vec<f64>,
    out: &mut SurfaceRule,
) {
    let d = lo.len();
    let mut xi = [0.0; 3];
    line.resize(psi.degree()[k] + 1, 0.0);
    for j in 0..reduced.len() {
        line_base(reduced.point(j), k, lo, hi, &mut xi[..d]);
        let n = psi.line_into(k, &xi[..d], line);
        // Monotone along k: at most one root.
        let Some(t) = monotone_root(&line[..n]) else {
            continue;
        };
        xi[k] = t.clamp(0.0, 1.0);
        let w = reduced.weights[j];
        push_surface_point(psi, &xi[..d], lo, hi, |g, norm| w * norm / g[k].abs(), out);
    }
}

/// Low-order surface rule on a tiny box: one point at the zero of the linearisation
/// through the centre, weighted with the area of a plane with that normal through a box,
/// estimated as V / Σₐ |nₐ| hₐ (exact for axis-aligned normals).
fn surface_fallback(psi: &Bernstein, lo: &[f64], hi: &[f64], out: &mut SurfaceRule) {
    let d = lo.len();
    let centre = [0.5; 3];
    let v = psi.eval(&centre[..d]);
    let g = physical_gradient(psi, &centre[..d], lo, hi);
    let g2: f64 = g[..d].iter().map(|c| c * c).sum();
    if g2 == 0.0 {
        return;
    }
    let mut xi = [0.0; 3];
    for a in 0..d {
        let h = hi[a] - lo[a];
        xi[a] = (0.5 - v * g[a] / g2 / h).clamp(0.0, 1.0);
    }
    let volume: f64 = (0..d).map(|a| hi[a] - lo[a]).product();
    push_surface_point(
        psi,
        &xi[..d],
        lo,
        hi,
        |g, norm| volume / (0..d).map(|a| g[a].abs() / norm * (hi[a] - lo[a])).sum::<f64>(),
        out,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CutQuadrature;

    proptest! {
        #[test]
        fn monotone_root_is_accurate_to_round_off(r in 0.0..1.0f64, s in 1.0..10.0f64, p in 2usize..6) {
            // (t − r)(s + t)^(p−1) is increasing on [0, 1] with its single root at r.
            let c = Bernstein::interpolate(1, &[p], |t| (t[0] - r) * (s + t[0]).powi(p as i32 - 1)).unwrap();
            let t = monotone_root(c.coeffs()).unwrap();
            prop_assert!((t - r).abs() < 1e-13, "{} vs {}", t, r);
            let flipped: Vec<f64> = c.coeffs().iter().map(|v| -v).collect();
            prop_assert!((monotone_root(&flipped).unwrap() - t).abs() < 1e-15);
        }
    }

    #[test]
    fn monotone_root_reports_no_root_for_one_signed_ends() {
        assert_eq!(monotone_root(&[0.5, 1.0, 2.0]), None);
        assert_eq!(monotone_root(&[-2.0, -1.0]), None);
        assert_eq!(monotone_root(&[0.0, 1.0, 2.0]), Some(0.0));
        assert_eq!(monotone_root(&[-1.0, 0.0]), Some(1.0));
    }
    use proptest::prelude::*;
    use std::f64::consts::PI;

    /// ψ = 1 − |x|² on the box, exactly as a degree-2 Bernstein polynomial.
    fn unit_ball(lo: &[f64], hi: &[f64]) -> Bernstein {
        let d = lo.len();
        Bernstein::interpolate(d, &vec![2; d], |xi| {
            1.0 - (0..d).map(|a| (lo[a] + xi[a] * (hi[a] - lo[a])).powi(2)).sum::<f64>()
        })
        .unwrap()
    }

    #[test]
    fn eighth_ball_volume_and_area_converge_exponentially_with_the_order() {
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        let psi = unit_ball(&lo, &hi);
        let mut last = (1.0, 1.0);
        for q in [2, 4, 8, 12] {
            let saye = Saye::new(q).unwrap();
            let (vol, _) = saye.volume_with_stats(&psi, &lo, &hi, Phase::Inside).unwrap();
            let (surf, _) = saye.surface_with_stats(&psi, &lo, &hi).unwrap();
            let ev = (vol.measure() - PI / 6.0).abs() / (PI / 6.0);
            let ea = (surf.measure() - PI / 2.0).abs() / (PI / 2.0);
            assert!(ev < last.0 && ea < last.1, "q={q}: not decreasing ({ev:e}, {ea:e})");
            last = (ev.max(1e-16), ea.max(1e-16));
        }
        assert!(last.0 < 1e-12 && last.1 < 1e-12, "order 12: {last:?}");
    }

    #[test]
    fn normals_of_the_sphere_point_outwards() {
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        let surf = Saye::new(4).unwrap().surface(&unit_ball(&lo, &hi), &lo, &hi).unwrap();
        for j in 0..surf.len() {
            let x = surf.point(j);
            let r = x.iter().map(|c| c * c).sum::<f64>().sqrt();
            assert!((r - 1.0).abs() < 1e-12);
            for (n, c) in surf.normal(j).iter().zip(x) {
                assert!((n - c).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn quarter_disc_in_two_dimensions() {
        let (lo, hi) = ([0.0; 2], [1.1, 1.3]);
        let psi = unit_ball(&lo, &hi);
        let saye = Saye::new(10).unwrap();
        let area = saye.volume(&psi, &lo, &hi, Phase::Inside).unwrap().measure();
        let arc = saye.surface(&psi, &lo, &hi).unwrap().measure();
        assert!((area - PI / 4.0).abs() < 1e-12, "{area}");
        assert!((arc - PI / 2.0).abs() < 1e-12, "{arc}");
    }

    /// Monomial x^e over the box, exactly.
    fn monomial_integral(lo: &[f64], hi: &[f64], e: &[i32]) -> f64 {
        (0..lo.len())
            .map(|a| (hi[a].powi(e[a] + 1) - lo[a].powi(e[a] + 1)) / (e[a] + 1) as f64)
            .product()
    }

    proptest! {
        #[test]
        fn inside_and_outside_rules_partition_the_box(
            coeffs in prop::collection::vec(-1.0..1.0f64, 27),
            e in prop::array::uniform3(0i32..8),
            q in 4usize..8,
        ) {
            let (lo, hi) = ([0.1, -0.2, 0.3], [0.6, 0.4, 1.0]);
            let psi = Bernstein::new(3, &[2, 2, 2], coeffs).unwrap();
            let saye = Saye::new(q).unwrap();
            let ein: Vec<i32> = e.iter().map(|&k| k.min(2 * q as i32 - 1)).collect();
            let g = |x: &[f64]| (0..3).map(|a| x[a].powi(ein[a])).product::<f64>();
            let inside = saye.volume(&psi, &lo, &hi, Phase::Inside).unwrap();
            let outside = saye.volume(&psi, &lo, &hi, Phase::Outside).unwrap();
            let sum = inside.integrate(g) + outside.integrate(g);
            let exact = monomial_integral(&lo, &hi, &ein);
            // Each sub-rule is exact for this degree; round-off of a few thousand terms.
            prop_assert!((sum - exact).abs() <= 1e-12 * exact.abs().max(1e-3), "{} vs {}", sum, exact);
            prop_assert!(inside.weights.iter().all(|w| *w > 0.0));
        }
    }

    /// ψ = g(x) on the box, interpolated exactly at degree `degree` per axis.
    fn on_box(lo: &[f64], hi: &[f64], degree: usize, g: impl Fn(&[f64]) -> f64) -> Bernstein {
        let d = lo.len();
        Bernstein::interpolate(d, &vec![degree; d], |xi| {
            let x: Vec<f64> = (0..d).map(|a| lo[a] + xi[a] * (hi[a] - lo[a])).collect();
            g(&x)
        })
        .unwrap()
    }

    #[test]
    fn surface_on_a_shared_face_is_owned_by_the_box_on_the_body_side() {
        // ψ = ±(0.5 − x_axis) vanishes on the face x_axis = 0.5 shared by the boxes
        // [0.25, 0.5] and [0.5, 0.75] along that axis (extent 0.25 along the others): the
        // box holding the body {ψ > 0} returns the face, with the normal out of the body.
        let saye = Saye::new(3).unwrap();
        for d in 1..=3 {
            for axis in 0..d {
                for sign in [1.0, -1.0] {
                    let rule = |start: f64| {
                        let mut lo = vec![0.0; d];
                        let mut hi = vec![0.25; d];
                        lo[axis] = start;
                        hi[axis] = start + 0.25;
                        let psi = on_box(&lo, &hi, 1, |x| sign * (0.5 - x[axis]));
                        let (rule, stats) = saye.surface_with_stats(&psi, &lo, &hi).unwrap();
                        assert_eq!(stats.fallbacks, 0);
                        rule
                    };
                    let (below, above) = (rule(0.25), rule(0.5));
                    let (owner, other) = if sign > 0.0 { (&below, &above) } else { (&above, &below) };
                    let face = 0.25f64.powi(d as i32 - 1);
                    let case = format!("d={d} axis={axis} sign={sign}");
                    // Products of Gauss weights and lengths, summed: a few ε.
                    assert!(
                        (owner.measure() - face).abs() <= 8.0 * f64::EPSILON * face,
                        "{case}: {}",
                        owner.measure()
                    );
                    assert!(other.is_empty(), "{case}: the empty side returned {}", other.measure());
                    for j in 0..owner.len() {
                        assert_eq!(owner.point(j)[axis], 0.5, "{case}");
                        let n: Vec<f64> = (0..d).map(|a| if a == axis { sign } else { 0.0 }).collect();
                        assert_eq!(owner.normal(j), &n[..], "{case}");
                    }
                }
            }
        }
    }

    #[test]
    fn zero_faces_with_the_body_on_both_sides_or_neither_belong_to_no_box() {
        // ψ = ±(x − 0.5)^m vanishes to order m on x = 0.5. Odd m: the body lies on one
        // side, whose box returns the face; even m: on both sides or on neither, and the
        // plane is no boundary.
        let saye = Saye::new(3).unwrap();
        for m in 1..=4 {
            for sign in [1.0, -1.0] {
                let rule = |start: f64| {
                    let (lo, hi) = ([start, 0.0], [start + 0.5, 1.0]);
                    let psi = on_box(&lo, &hi, m, |x| sign * (x[0] - 0.5).powi(m as i32));
                    let (rule, stats) = saye.surface_with_stats(&psi, &lo, &hi).unwrap();
                    assert_eq!(stats.fallbacks, 0, "m={m} sign={sign}");
                    rule.measure()
                };
                let (below, above) = (rule(0.0), rule(0.5));
                let case = format!("m={m} sign={sign}: {below} + {above}");
                if m % 2 == 1 {
                    let (owner, other) = if sign > 0.0 { (above, below) } else { (below, above) };
                    assert!((owner - 1.0).abs() <= 8.0 * f64::EPSILON, "{case}");
                    assert_eq!(other, 0.0, "{case}");
                } else {
                    assert_eq!(below + above, 0.0, "{case}");
                }
            }
        }
    }

    #[test]
    fn faces_at_edges_and_corners_of_a_box_body_are_returned_whole_and_exactly() {
        // ψ = x y (z) on the unit box: the body fills the box and ψ ≡ 0 on the lower faces
        // (the box is the corner cell of a box body); ψ has no height direction near the
        // edge, which is no reason for a fallback. −ψ: the box is outside, nothing.
        for q in [1, 4] {
            let saye = Saye::new(q).unwrap();
            for d in 2..=3 {
                let (lo, hi) = (vec![0.0; d], vec![1.0, 0.5, 0.25][..d].to_vec());
                for sign in [1.0, -1.0] {
                    let psi = on_box(&lo, &hi, 1, |x| sign * x.iter().product::<f64>());
                    let (surf, stats) = saye.surface_with_stats(&psi, &lo, &hi).unwrap();
                    let (vol, vstats) = saye.volume_with_stats(&psi, &lo, &hi, Phase::Inside).unwrap();
                    assert_eq!((stats.fallbacks, vstats.fallbacks), (0, 0), "q={q} d={d}");
                    let volume: f64 = hi.iter().product();
                    if sign < 0.0 {
                        assert!(surf.is_empty() && vol.is_empty(), "q={q} d={d}");
                        continue;
                    }
                    assert!((vol.measure() - volume).abs() <= 8.0 * f64::EPSILON * volume);
                    // The lower face normal to each axis, with the outward normal −e_axis.
                    for (axis, length) in hi.iter().enumerate() {
                        let face = volume / length;
                        let area: f64 = (0..surf.len())
                            .filter(|&j| surf.normal(j)[axis] == -1.0)
                            .map(|j| {
                                assert_eq!(surf.point(j)[axis], 0.0);
                                surf.weights[j]
                            })
                            .sum();
                        assert!(
                            (area - face).abs() <= 8.0 * f64::EPSILON * face,
                            "q={q} d={d} axis={axis}: {area}"
                        );
                    }
                    let faces: f64 = (0..d).map(|a| volume / hi[a]).sum();
                    assert!(
                        (surf.measure() - faces).abs() <= 16.0 * f64::EPSILON * faces,
                        "q={q} d={d}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_zero_face_met_by_a_transversal_surface_is_split_between_the_boxes() {
        // ψ = x (y − 0.3) on [−1, 1] × [0, 1]: ψ ≡ 0 on the plane x = 0, the body {ψ > 0} is
        // above it (x > 0) for y > 0.3 and below it for y < 0.3; the line y = 0.3 crosses.
        // Right box [0, 1]²: the face part y > 0.3 (length 0.7) and the line (length 1);
        // left box [−1, 0] × [0, 1]: the part y < 0.3 and its line. Volumes 0.7 and 0.3.
        for q in [2, 5] {
            let saye = Saye::new(q).unwrap();
            for (lo, hi, face, volume) in [([0.0, 0.0], [1.0, 1.0], 0.7, 0.7), ([-1.0, 0.0], [0.0, 1.0], 0.3, 0.3)] {
                let psi = on_box(&lo, &hi, 1, |x| x[0] * (x[1] - 0.3));
                let (surf, stats) = saye.surface_with_stats(&psi, &lo, &hi).unwrap();
                let (vol, vstats) = saye.volume_with_stats(&psi, &lo, &hi, Phase::Inside).unwrap();
                assert_eq!((stats.fallbacks, vstats.fallbacks), (0, 0), "q={q} box {lo:?}");
                let on_face: f64 = (0..surf.len())
                    .filter(|&j| surf.point(j)[0] == 0.0 && surf.normal(j)[1] == 0.0)
                    .map(|j| surf.weights[j])
                    .sum();
                // Points and weights from one root per line (exact for this plane) and a
                // Gauss rule: round-off of a few ε per point.
                let tol = 64.0 * f64::EPSILON;
                assert!((on_face - face).abs() <= tol, "q={q} box {lo:?}: face {on_face}");
                assert!(
                    (surf.measure() - face - 1.0).abs() <= tol,
                    "q={q} box {lo:?}: {}",
                    surf.measure()
                );
                assert!(
                    (vol.measure() - volume).abs() <= tol,
                    "q={q} box {lo:?}: volume {}",
                    vol.measure()
                );
            }
        }
    }

    #[test]
    fn tiny_cuts_give_tiny_finite_rules() {
        // Plane x = 1 − ε through the unit cube: volume ε of {ψ > 0} with ψ = x − (1 − ε).
        // For ε below the zero tolerance (1e-14 of the coefficients) the plane counts as
        // lying on the face x = 1, which then belongs to the box [1, 2] above, where the body
        // is: the area is found once over the two boxes.
        for eps in [1e-4, 1e-8, 1e-12, 1e-16] {
            let psi = Bernstein::new(3, &[1, 0, 0], vec![-(1.0 - eps), eps]).unwrap();
            let next = Bernstein::new(3, &[1, 0, 0], vec![eps, 1.0 + eps]).unwrap();
            let saye = Saye::new(2).unwrap();
            let v = saye
                .volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside)
                .unwrap()
                .measure();
            let a = saye.surface(&psi, &[0.0; 3], &[1.0; 3]).unwrap().measure();
            let b = saye
                .surface(&next, &[1.0, 0.0, 0.0], &[2.0, 1.0, 1.0])
                .unwrap()
                .measure();
            assert!((v - eps).abs() <= 4.0 * f64::EPSILON, "eps={eps}: {v}");
            assert!((a + b - 1.0).abs() < 1e-14, "eps={eps}: {a} + {b}");
            assert!(a == 0.0 || b == 0.0, "eps={eps}: {a} + {b}");
        }
    }

    #[test]
    fn constant_and_double_root_polynomials_are_handled() {
        let saye = Saye::new(3).unwrap();
        let one = Bernstein::constant(2, 1.0);
        let v = saye.volume(&one, &[0.0; 2], &[2.0; 2], Phase::Inside).unwrap();
        assert!((v.measure() - 4.0).abs() < 1e-14);
        assert!(saye
            .volume(&one, &[0.0; 2], &[2.0; 2], Phase::Outside)
            .unwrap()
            .is_empty());
        assert!(saye.surface(&one, &[0.0; 2], &[2.0; 2]).unwrap().is_empty());
        // ψ = (x − 0.5)² ≥ 0 touches zero along a line: the whole box is {ψ > 0} up to measure zero.
        let sq = Bernstein::interpolate(2, &[2, 0], |x| (x[0] - 0.5).powi(2)).unwrap();
        let (v, stats) = saye
            .volume_with_stats(&sq, &[0.0; 2], &[1.0; 2], Phase::Inside)
            .unwrap();
        assert!((v.measure() - 1.0).abs() < 1e-12, "{} {stats:?}", v.measure());
        let zero = Bernstein::constant(3, 0.0);
        assert!(saye
            .volume(&zero, &[0.0; 3], &[1.0; 3], Phase::Inside)
            .unwrap()
            .is_empty());
    }

    #[test]
    fn bad_boxes_and_orders_are_errors() {
        assert!(Saye::new(0).is_err());
        let psi = Bernstein::constant(2, 1.0);
        let saye = Saye::new(2).unwrap();
        assert!(saye.volume(&psi, &[0.0; 2], &[0.0, 1.0], Phase::Inside).is_err());
        assert!(saye.volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside).is_err());
        assert!(saye.surface(&psi, &[f64::NAN, 0.0], &[1.0; 2]).is_err());
    }
}
