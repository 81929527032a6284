//! The finite cell method's octree rule: recursive bisection of the box, tensor Gauss
//! rules on the leaves, the indicator rule on the leaves still cut at the depth limit, and
//! a piecewise-linear reconstruction of the interface on those cut leaves for the surface.
//!
//! **Volume.** The box is bisected into 2^d children (d = `psi.dim()`), down to `depth`
//! levels. A box whose Bernstein coefficients all have one strict sign is *one-signed*: it
//! gets the full tensor Gauss rule of `order` points per axis if it lies in the wanted phase
//! (nothing otherwise) and is not subdivided further. A box not proven one-signed at the
//! depth limit is a *cut leaf* and gets the indicator rule: the Gauss points of its tensor
//! rule where `phase.contains(ψ)` holds. The inside and outside rules therefore partition
//! the tensor Gauss rules of the leaves (up to Gauss points where ψ is exactly 0, which
//! belong to neither), so together they integrate polynomials of degree ≤ 2q − 1 over the
//! box exactly. The error in the volume is O(2^−k h). Depth 0 is the indicator rule of the
//! whole box.
//!
//! **Surface.** On every cut leaf ψ is replaced by the linear interpolant of its values at
//! the leaf's 2^d corners on the Kuhn (Freudenthal) triangulation of the leaf along its
//! main diagonal: 6 tetrahedra in 3D, 2 triangles in 2D, the segment itself in 1D. The same
//! triangulation on every leaf makes neighbouring reconstructions match. The zero set of
//! each linear piece is found by marching simplices (a triangle or a quadrilateral split
//! into two triangles in 3D, a segment in 2D, a point in 1D) and gets one quadrature point
//! at its centroid with its area (length; weight 1 in 1D) as the weight and the unit
//! normal −∇ℓ/|∇ℓ| of the linear interpolant ℓ, pointing out of {ψ > 0}. The error in the
//! area is O(4^−k) for a smooth interface; a plane is reconstructed exactly. Depth 0 is the
//! reconstruction on the whole box. Corner values are those of the input polynomial at the
//! (exactly representable, dyadic) corners of the leaf, so leaves of one box sharing a
//! corner see the same value.
//!
//! **Degenerate faces.** Corner values within the zero tolerance
//! ([`ZERO_TOLERANCE`](crate::bernstein::ZERO_TOLERANCE) of ψ's largest coefficient) count
//! as zero, and a box is one-signed only when its coefficients are beyond it, as in
//! [`crate::Saye`] and the cell classification. Pieces with no area (a zero set through a
//! vertex or along an edge of a simplex) are skipped. When the linear interpolant vanishes
//! on a whole facet of a simplex (ψ ≡ 0 on a face of the box or of a leaf, or on a diagonal
//! plane of the triangulation), the facet is shared by two simplices of the Kuhn
//! triangulation of the lattice of leaves and must be counted once, by the simplex on the
//! body's side: a simplex returns the facet when the value at its own vertex off the facet
//! is > 0 and the value at the other simplex's vertex off the facet is ≤ 0. That vertex is
//! a corner of the leaf, or of the neighbouring leaf, where ψ is evaluated at the same
//! dyadic point. The test is exact (values compared with zero). Faces of the box itself on
//! which ψ ≡ 0 are treated first, by the rule of [`crate::Saye`] (the box returns the part
//! of the face on whose side ψ > 0, if ψ changes sign across it: of two boxes sharing a face
//! with one polynomial on both sides exactly one returns it, neither when the body lies on
//! both sides or on neither), with this octree's (d − 1)-dimensional volume rule on the face;
//! the reconstruction then works on ψ with those faces divided out, so that edges and
//! corners of a body lying on grid planes are exact too. (Inside the box, a simplex on
//! which the interpolant vanishes at every vertex contributes nothing: where two zero planes
//! of ψ meet inside a box, the octree may lose the facets next to their intersection.)
//! Volume rules are unaffected (a face has no volume).

use crate::bernstein::Bernstein;
use crate::cut::{check_box, tensor_gauss_into, CutQuadrature, Phase};
use crate::gauss::gauss_legendre;
use crate::rule::{SurfaceRule, VolumeRule};
use crate::QuadratureError;

/// The finite cell method's rule: bisection to `depth` levels, `order` Gauss points per
/// axis on every leaf, the indicator rule on the leaves still cut, and a piecewise-linear
/// interface on those for the surface rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Octree {
    depth: usize,
    order: usize,
}

impl Octree {
    /// Largest supported depth (8^12 ≈ 7·10^10 leaves in 3D is already far beyond use).
    pub const MAX_DEPTH: usize = 12;

    /// The octree rule with `depth` ≤ [`Octree::MAX_DEPTH`] levels of bisection and
    /// `order` ≥ 1 Gauss points per axis on every leaf.
    ///
    /// # Errors
    /// [`QuadratureError::InvalidOrder`] for `order` 0,
    /// [`QuadratureError::DepthTooLarge`] for `depth` above [`Octree::MAX_DEPTH`].
    pub fn new(depth: usize, order: usize) -> Result<Self, QuadratureError> {
        if order == 0 {
            return Err(QuadratureError::InvalidOrder { order });
        }
        if depth > Self::MAX_DEPTH {
            return Err(QuadratureError::DepthTooLarge {
                depth,
                max: Self::MAX_DEPTH,
            });
        }
        Ok(Self { depth, order })
    }

    /// Levels of bisection k.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Gauss points per axis q on every leaf.
    pub fn order(&self) -> usize {
        self.order
    }
}

impl CutQuadrature for Octree {
    fn name(&self) -> String {
        format!("octree(k={},q={})", self.depth, self.order)
    }

    fn volume(&self, psi: &Bernstein, lo: &[f64], hi: &[f64], phase: Phase) -> Result<VolumeRule, QuadratureError> {
        check_box(psi, lo, hi)?;
        let d = psi.dim();
        let gauss = gauss_legendre(self.order);
        let mut out = VolumeRule::new(d);
        if is_identically_zero(psi) {
            // {ψ > 0} and {ψ < 0} are empty; skips 2^(dk) empty leaves.
            return Ok(out);
        }
        let tol = psi.zero_tolerance();
        traverse(psi, Node::ROOT, self.depth, tol, &mut |node, cell| {
            let (blo, bhi) = node.physical_box(lo, hi);
            let (blo, bhi) = (&blo[..d], &bhi[..d]);
            match cell {
                Cell::OneSigned(sign) if sign == phase.sign() => {
                    tensor_gauss_into(&gauss.nodes, &gauss.weights, blo, bhi, &mut out, |_| true);
                }
                Cell::OneSigned(_) => {}
                Cell::Cut(leaf) => {
                    tensor_gauss_into(&gauss.nodes, &gauss.weights, blo, bhi, &mut out, |xi| {
                        phase.contains(leaf.eval(xi))
                    });
                }
            }
        });
        Ok(out)
    }

    fn surface(&self, psi: &Bernstein, lo: &[f64], hi: &[f64]) -> Result<SurfaceRule, QuadratureError> {
        check_box(psi, lo, hi)?;
        let mut out = SurfaceRule::new(psi.dim());
        if is_identically_zero(psi) {
            // ψ ≡ 0 on the whole box: no well-defined surface.
            return Ok(out);
        }
        let tol = psi.zero_tolerance();
        let deflated = self.zero_faces(psi, lo, hi, tol, &mut out)?;
        let psi = deflated.as_ref().unwrap_or(psi);
        traverse(psi, Node::ROOT, self.depth, tol, &mut |node, cell| {
            if let Cell::Cut(_) = cell {
                reconstruct_leaf(psi, node, lo, hi, tol, &mut out);
            }
        });
        Ok(out)
    }
}

impl Octree {
    /// The surface on the faces of the box on which ψ ≡ 0 (within `tol`), appended to `out`
    /// by the rule of [`crate::Saye`]: with m the order to which ψ vanishes on the face and
    /// L_m the coefficient layer m from it, the box returns the part {L_m > 0} of the face
    /// when m is odd (the body lies on this side there), as this octree's (d − 1)-
    /// dimensional volume rule of {L_m > 0} with the outward normal of the face. Returns ψ
    /// with those faces divided out, whose zero set in the open box is the rest of the
    /// surface; `None` when there is no such face.
    fn zero_faces(
        &self,
        psi: &Bernstein,
        lo: &[f64],
        hi: &[f64],
        tol: f64,
        out: &mut SurfaceRule,
    ) -> Result<Option<Bernstein>, QuadratureError> {
        let Some(orders) = psi.zero_face_orders(tol) else {
            return Ok(None);
        };
        let d = psi.dim();
        let mut current = psi.clone();
        for (k, order) in orders.iter().enumerate().take(d) {
            for (side, &m) in order.iter().enumerate() {
                if m == 0 {
                    continue;
                }
                if m % 2 == 1 {
                    let mut x = [0.0; 3];
                    x[k] = if side == 0 { lo[k] } else { hi[k] };
                    let mut normal = [0.0; 3];
                    normal[k] = if side == 0 { -1.0 } else { 1.0 };
                    if d == 1 {
                        let p = current.degree()[0];
                        if current.coeffs()[if side == 0 { m } else { p - m }] > 0.0 {
                            out.push(&x[..1], 1.0, &normal[..1]);
                        }
                    } else {
                        let layer = current.layer(k, side, m);
                        let flo: Vec<f64> = (0..d).filter(|&a| a != k).map(|a| lo[a]).collect();
                        let fhi: Vec<f64> = (0..d).filter(|&a| a != k).map(|a| hi[a]).collect();
                        let face = self.volume(&layer, &flo, &fhi, Phase::Inside)?;
                        for j in 0..face.len() {
                            for (a, &y) in (0..d).filter(|&a| a != k).zip(face.point(j)) {
                                x[a] = y;
                            }
                            out.push(&x[..d], face.weights[j], &normal[..d]);
                        }
                    }
                }
                current = current.deflate(k, side, m);
            }
        }
        Ok(Some(current))
    }
}

fn is_identically_zero(psi: &Bernstein) -> bool {
    psi.coeffs().iter().all(|&c| c == 0.0)
}

/// A box of the subdivision: `idx[a]` of the `2^level` boxes along axis `a`.
#[derive(Debug, Clone, Copy)]
struct Node {
    level: usize,
    idx: [u64; 3],
}

impl Node {
    const ROOT: Node = Node { level: 0, idx: [0; 3] };

    /// The width `2^−level` in local coordinates of the root box (exact).
    fn scale(&self) -> f64 {
        0.5f64.powi(self.level as i32)
    }

    /// Local coordinate of lattice line `i` (exact: a dyadic number).
    fn local(&self, i: u64) -> f64 {
        i as f64 * self.scale()
    }

    /// Physical corners of the box. Boxes sharing a face compute it from the same lattice
    /// coordinate, so their coordinates agree bit for bit.
    fn physical_box(&self, lo: &[f64], hi: &[f64]) -> ([f64; 3], [f64; 3]) {
        let mut blo = [0.0; 3];
        let mut bhi = [0.0; 3];
        for a in 0..lo.len() {
            let h = hi[a] - lo[a];
            blo[a] = lo[a] + h * self.local(self.idx[a]);
            bhi[a] = if self.idx[a] + 1 == 1 << self.level {
                hi[a]
            } else {
                lo[a] + h * self.local(self.idx[a] + 1)
            };
        }
        (blo, bhi)
    }
}

/// What the Bernstein bounds say about a box of the subdivision.
enum Cell<'a> {
    /// Every coefficient has this sign (+1 or −1) beyond the zero tolerance, hence so has ψ
    /// on the box.
    OneSigned(i8),
    /// A leaf at the depth limit not proven one-signed, with ψ on its local coordinates.
    Cut(&'a Bernstein),
}

/// Visits the leaves of the subdivision of the box of `node` (with `poly` the polynomial on
/// its local coordinates): one-signed boxes (coefficients beyond `tol`) at any level, cut
/// leaves at level `depth`.
fn traverse<F: FnMut(Node, Cell<'_>)>(poly: &Bernstein, node: Node, depth: usize, tol: f64, visit: &mut F) {
    let (min, max) = poly.bounds();
    if min > tol {
        visit(node, Cell::OneSigned(1));
    } else if max < -tol {
        visit(node, Cell::OneSigned(-1));
    } else if node.level >= depth {
        visit(node, Cell::Cut(poly));
    } else {
        let d = poly.dim();
        for (c, child) in children(poly).iter().enumerate() {
            let mut idx = node.idx;
            for (a, i) in idx.iter_mut().enumerate().take(d) {
                *i = 2 * *i + ((c >> a) & 1) as u64;
            }
            let child_node = Node {
                level: node.level + 1,
                idx,
            };
            traverse(child, child_node, depth, tol, visit);
        }
    }
}

/// The 2^d children of the box by de Casteljau bisection; bit `a` of the index of a child
/// is set when it is the upper half along axis `a`.
fn children(poly: &Bernstein) -> Vec<Bernstein> {
    let d = poly.dim();
    let (l, r) = poly.split(0, 0.5);
    let mut kids = Vec::with_capacity(1 << d);
    kids.push(l);
    kids.push(r);
    for a in 1..d {
        let n = kids.len();
        for i in 0..n {
            let (l, r) = kids[i].split(a, 0.5);
            kids[i] = l;
            kids.push(r); // index i + n = i with bit a set
        }
    }
    kids
}

/// Kuhn triangulation of the unit cube: one simplex per permutation π of the axes, with
/// the vertices 0, e_π0, e_π0 + e_π1, … (corner indices with bit a for axis a).
const KUHN_1: [[usize; 3]; 1] = [[0, 0, 0]];
const KUHN_2: [[usize; 3]; 2] = [[0, 1, 0], [1, 0, 0]];
const KUHN_3: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

/// Corner values above this are scaled down (by a power of two, exactly) so that their
/// differences cannot overflow.
const HUGE: f64 = 1e300;

/// The leaf's geometry in physical coordinates.
struct LeafFrame {
    d: usize,
    lo: [f64; 3],
    width: [f64; 3],
}

impl LeafFrame {
    /// The physical point of the leaf-local point `u ∈ [0,1]^d`.
    fn physical(&self, u: &[f64; 3]) -> [f64; 3] {
        let mut x = [0.0; 3];
        for a in 0..self.d {
            x[a] = self.lo[a] + self.width[a] * u[a];
        }
        x
    }
}

/// ψ at the lattice point `node.idx + offset` of the leaves' level (local coordinates of
/// the root box, exact dyadic numbers, possibly outside [0, 1]), with values within `tol`
/// of zero set to zero. Leaves sharing a lattice point compute the same integer, hence the
/// same value.
fn lattice_value(psi: &Bernstein, node: Node, offset: [i64; 3], tol: f64) -> f64 {
    let d = psi.dim();
    let mut xi = [0.0; 3];
    for a in 0..d {
        xi[a] = (node.idx[a] as i64 + offset[a]) as f64 * node.scale();
    }
    let v = psi.eval(&xi[..d]);
    if v.abs() <= tol {
        0.0
    } else {
        v
    }
}

/// Appends the piecewise-linear reconstruction of {ψ = 0} on the cut leaf `node`; corner
/// values within `tol` of zero count as zero.
fn reconstruct_leaf(psi: &Bernstein, node: Node, lo: &[f64], hi: &[f64], tol: f64, out: &mut SurfaceRule) {
    let d = psi.dim();
    let n_corners = 1usize << d;
    let mut f = [0.0; 8];
    for (c, v) in f.iter_mut().enumerate().take(n_corners) {
        let offset = std::array::from_fn(|a| ((c >> a) & 1) as i64);
        *v = lattice_value(psi, node, offset, tol);
    }
    let f = &mut f[..n_corners];
    if f.iter().any(|v| !v.is_finite()) || f.iter().all(|&v| v > 0.0) || f.iter().all(|&v| v < 0.0) {
        return;
    }
    let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if fmax > HUGE {
        f.iter_mut().for_each(|v| *v *= 2f64.powi(-64));
    }
    let s = node.scale();
    let mut frame = LeafFrame {
        d,
        lo: [0.0; 3],
        width: [0.0; 3],
    };
    for a in 0..d {
        let h = hi[a] - lo[a];
        frame.lo[a] = lo[a] + h * node.local(node.idx[a]);
        frame.width[a] = h * s;
    }
    let perms: &[[usize; 3]] = match d {
        1 => &KUHN_1,
        2 => &KUHN_2,
        _ => &KUHN_3,
    };
    for perm in perms {
        let mut corners = [0usize; 4];
        let mut grad = [0.0; 3];
        for j in 0..d {
            corners[j + 1] = corners[j] | (1 << perm[j]);
            grad[perm[j]] = f[corners[j + 1]] - f[corners[j]];
        }
        let mut verts = [[0.0; 3]; 4];
        let mut vals = [0.0; 4];
        for j in 0..=d {
            for (a, u) in verts[j].iter_mut().enumerate().take(d) {
                *u = ((corners[j] >> a) & 1) as f64;
            }
            vals[j] = f[corners[j]];
        }
        let n_zero = vals[..=d].iter().filter(|&&v| v == 0.0).count();
        if n_zero == d {
            // ℓ vanishes on the facet opposite the one vertex w = v_j off it: returned by
            // this simplex iff ℓ(w) > 0 and ψ ≤ 0 at the vertex w' off the facet of the
            // simplex on its other side. In the Kuhn triangulation of the lattice that one
            // swaps π_{j−1} and π_j (0 < j < d: w' = v_{j−1} + e_{π_j}, a corner of this
            // leaf), or is the simplex of the next leaf along π_0 (j = 0:
            // w' = (1, …, 1) + e_{π_0}) or of the previous leaf along π_{d−1} (j = d:
            // w' = −e_{π_{d−1}}).
            let j = (0..=d).find(|&j| vals[j] != 0.0).unwrap_or(0);
            let other = if j > 0 && j < d {
                f[corners[j - 1] | (1 << perm[j])]
            } else {
                let mut offset = [0i64; 3];
                if j == 0 {
                    offset[..d].fill(1);
                    offset[perm[0]] = 2;
                } else {
                    offset[perm[d - 1]] = -1;
                }
                lattice_value(psi, node, offset, tol)
            };
            if !(vals[j] > 0.0 && other <= 0.0) {
                continue;
            }
        }
        march_simplex(&frame, &verts[..=d], &vals[..=d], &grad, out);
    }
}

/// Marching simplices on one simplex of the leaf (`d + 1` leaf-local vertices with the
/// values of the linear interpolant ℓ, whose leaf-local gradient is `grad`). A facet on
/// which ℓ vanishes is returned: the caller has decided that this simplex owns it.
fn march_simplex(frame: &LeafFrame, verts: &[[f64; 3]], vals: &[f64], grad: &[f64; 3], out: &mut SurfaceRule) {
    let d = frame.d;
    let n_zero = vals.iter().filter(|&&v| v == 0.0).count();
    if n_zero == d + 1 {
        return; // ℓ ≡ 0 on the simplex: no well-defined surface
    }
    // The vertices of the zero set: the zero vertices, and one point on every edge from a
    // positive to a negative vertex (none when ℓ vanishes on a facet).
    let mut pts = [[0.0; 3]; 4];
    let mut n_pts = 0;
    for (v, _) in verts.iter().zip(vals).filter(|(_, &p)| p == 0.0) {
        pts[n_pts] = *v;
        n_pts += 1;
    }
    for (vp, &fp) in verts.iter().zip(vals).filter(|(_, &p)| p > 0.0) {
        for (vn, &fn_) in verts.iter().zip(vals).filter(|(_, &p)| p < 0.0) {
            // fp > 0 > fn_: the denominator is a sum of magnitudes, t ∈ [0, 1].
            let t = fp / (fp - fn_);
            let mut p = [0.0; 3];
            for a in 0..d {
                p[a] = vp[a] + t * (vn[a] - vp[a]);
            }
            pts[n_pts] = p;
            n_pts += 1;
        }
    }
    if n_pts == 4 {
        // Two positive (a, b), two negative (c, e) vertices: the points come as ac, ae,
        // bc, be; the quadrilateral's cyclic order is ac, ae, be, bc.
        pts.swap(2, 3);
    }
    if n_pts < d {
        return; // a point or an edge: no area
    }
    let Some(normal) = unit_normal(frame, grad) else {
        return;
    };
    if n_pts == 4 {
        push_piece(frame, &[pts[0], pts[1], pts[2]], &normal, out);
        push_piece(frame, &[pts[0], pts[2], pts[3]], &normal, out);
    } else {
        push_piece(frame, &pts[..d], &normal, out);
    }
}

/// −∇ℓ/|∇ℓ| in physical coordinates, or `None` for a vanishing or non-finite gradient.
fn unit_normal(frame: &LeafFrame, grad: &[f64; 3]) -> Option<[f64; 3]> {
    let d = frame.d;
    let mut g = [0.0; 3];
    for a in 0..d {
        g[a] = grad[a] / frame.width[a];
    }
    let m = g[..d].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let norm = g[..d].iter().map(|v| (v / m) * (v / m)).sum::<f64>().sqrt();
    let mut n = [0.0; 3];
    for a in 0..d {
        n[a] = -(g[a] / m) / norm;
    }
    Some(n)
}

/// Appends the centroid of the (d−1)-simplex with leaf-local vertices `pts` (d of them),
/// weighted by its physical measure, unless that measure is zero or not finite.
fn push_piece(frame: &LeafFrame, pts: &[[f64; 3]], normal: &[f64; 3], out: &mut SurfaceRule) {
    let d = frame.d;
    let edge = |k: usize| {
        let mut e = [0.0; 3];
        for a in 0..d {
            e[a] = (pts[k][a] - pts[0][a]) * frame.width[a];
        }
        e
    };
    let measure = match d {
        1 => 1.0,
        2 => {
            let e = edge(1);
            e[0].hypot(e[1])
        }
        _ => {
            let (e1, e2) = (edge(1), edge(2));
            let c = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            0.5 * c[0].hypot(c[1]).hypot(c[2])
        }
    };
    if !(measure > 0.0 && measure.is_finite()) {
        return;
    }
    let mut centroid = [0.0; 3];
    for p in pts {
        for a in 0..d {
            centroid[a] += p[a];
        }
    }
    for c in centroid.iter_mut().take(d) {
        *c /= d as f64;
    }
    let x = frame.physical(&centroid);
    out.push(&x[..d], measure, &normal[..d]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Indicator;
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

    /// ψ = a·x + b on the box, exactly as a multilinear Bernstein polynomial.
    fn plane(a: &[f64], b: f64, lo: &[f64], hi: &[f64]) -> Bernstein {
        let d = lo.len();
        Bernstein::interpolate(d, &vec![1; d], |xi| {
            b + (0..d).map(|k| a[k] * (lo[k] + xi[k] * (hi[k] - lo[k]))).sum::<f64>()
        })
        .unwrap()
    }

    /// Exact measure of {a·x + b = 0} ∩ [lo, hi] for a with no zero component:
    /// |a| d/db of the volume Σ_ε (−1)^(d−|ε|) (a·x_ε + b)₊^d / (d! Π aᵢ) of {a·x + b > 0}.
    /// Returns the measure and the sum of the magnitudes of the terms (its round-off scale).
    fn plane_measure(a: &[f64], b: f64, lo: &[f64], hi: &[f64]) -> (f64, f64) {
        let d = lo.len();
        let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        let denom: f64 = a.iter().product::<f64>() * (1..d).product::<usize>() as f64;
        let (mut sum, mut scale) = (0.0, 0.0);
        for eps in 0..1usize << d {
            let ones = eps.count_ones() as usize;
            let v = b
                + (0..d)
                    .map(|k| a[k] * if eps >> k & 1 == 1 { hi[k] } else { lo[k] })
                    .sum::<f64>();
            let term = v.max(0.0).powi(d as i32 - 1) * (-1f64).powi((d - ones) as i32);
            sum += term;
            scale += term.abs();
        }
        (norm * sum / denom, (norm * scale / denom).abs())
    }

    fn monomial_integral(lo: &[f64], hi: &[f64], e: &[i32]) -> f64 {
        (0..lo.len())
            .map(|a| (hi[a].powi(e[a] + 1) - lo[a].powi(e[a] + 1)) / (e[a] + 1) as f64)
            .product()
    }

    proptest! {
        #[test]
        fn inside_and_outside_rules_partition_the_gauss_rules_of_the_leaves(
            coeffs in prop::collection::vec(-1.0..1.0f64, 27),
            e in prop::array::uniform3(0i32..8),
            q in 1usize..5,
            k in 0usize..4,
        ) {
            let (lo, hi) = ([0.1, -0.2, 0.3], [0.6, 0.4, 1.0]);
            let psi = Bernstein::new(3, &[2, 2, 2], coeffs).unwrap();
            let oct = Octree::new(k, q).unwrap();
            let ein: Vec<i32> = e.iter().map(|&m| m.min(2 * q as i32 - 1)).collect();
            let g = |x: &[f64]| (0..3).map(|a| x[a].powi(ein[a])).product::<f64>();
            let inside = oct.volume(&psi, &lo, &hi, Phase::Inside).unwrap();
            let outside = oct.volume(&psi, &lo, &hi, Phase::Outside).unwrap();
            let sum = inside.integrate(g) + outside.integrate(g);
            let exact = monomial_integral(&lo, &hi, &ein);
            // Each leaf's tensor rule is exact for this degree: only round-off remains,
            // relative to Σ w |g|.
            let scale = inside.integrate(|x| g(x).abs()) + outside.integrate(|x| g(x).abs());
            prop_assert!((sum - exact).abs() <= 1e-12 * scale, "{} vs {}", sum, exact);
            prop_assert!(inside.weights.iter().chain(&outside.weights).all(|w| *w > 0.0));
            let volume = 0.5 * 0.6 * 0.7;
            prop_assert!((inside.measure() + outside.measure() - volume).abs() <= 1e-12 * volume);
        }
    }

    #[test]
    fn depth_zero_volume_is_the_indicator_rule() {
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        let psi = unit_ball(&lo, &hi);
        for phase in [Phase::Inside, Phase::Outside] {
            let oct = Octree::new(0, 3).unwrap().volume(&psi, &lo, &hi, phase).unwrap();
            let ind = Indicator::new(3).unwrap().volume(&psi, &lo, &hi, phase).unwrap();
            assert_eq!(oct, ind);
        }
    }

    #[test]
    fn half_space_volume_error_is_bounded_by_the_layer_of_cut_leaves() {
        // ψ = 0.3 − x: 0.3 is not dyadic, so exactly one layer of 2^(2k) leaves of width 2^−k
        // is cut; the indicator rule errs by less than their volume 2^−k.
        let psi = Bernstein::new(3, &[1, 0, 0], vec![0.3, -0.7]).unwrap();
        for k in 0..=5 {
            let v = Octree::new(k, 2)
                .unwrap()
                .volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside)
                .unwrap()
                .measure();
            assert!((v - 0.3).abs() <= 0.5f64.powi(k as i32), "k={k}: {v}");
        }
    }

    /// Relative errors of the volume and area of the eighth ball |x| < 1 in [0, 1.25]³.
    fn eighth_ball_errors(k: usize, q: usize) -> (f64, f64) {
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        let psi = unit_ball(&lo, &hi);
        let oct = Octree::new(k, q).unwrap();
        let v = oct.volume(&psi, &lo, &hi, Phase::Inside).unwrap().measure();
        let a = oct.surface(&psi, &lo, &hi).unwrap().measure();
        ((v - PI / 6.0).abs() / (PI / 6.0), (a - PI / 2.0).abs() / (PI / 2.0))
    }

    #[test]
    fn eighth_ball_volume_converges_like_two_and_area_like_four_to_the_minus_depth() {
        let errors: Vec<(f64, f64)> = (2..=6).map(|k| eighth_ball_errors(k, 2)).collect();
        for (k, (ev, ea)) in (2..).zip(&errors) {
            println!("k={k}: volume {ev:.3e}, area {ea:.3e}");
        }
        let (first, last) = (errors[0], errors[4]);
        assert!(last.0 < first.0 && last.1 < first.1, "{errors:?}");
        // Average ratio per level over k = 2..6: 1/2 for the volume, 1/4 for the area.
        assert!((last.0 / first.0).powf(0.25) < 0.7, "{errors:?}");
        assert!((last.1 / first.1).powf(0.25) < 0.4, "{errors:?}");
    }

    #[test]
    fn sphere_reconstruction_lies_near_the_sphere_with_outward_normals() {
        // For ψ = 1 − |x|² the interpolant ℓ satisfies ψ − ℓ = Σ λᵢ |vᵢ − x|² ∈ [0, 3h²]
        // (h the leaf width), so the pieces lie in 1 − 3h² ≤ |x|² ≤ 1; the gradient of ℓ is
        // −2y with each yₐ a coordinate of a point of the leaf, so the normal deviates from
        // x/|x| by an angle with sine ≤ √3 h / |x|.
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        let psi = unit_ball(&lo, &hi);
        for k in [2usize, 4] {
            let h = 1.25 * 0.5f64.powi(k as i32);
            let surf = Octree::new(k, 1).unwrap().surface(&psi, &lo, &hi).unwrap();
            assert!(!surf.is_empty());
            for j in 0..surf.len() {
                let x = surf.point(j);
                let r2: f64 = x.iter().map(|c| c * c).sum();
                assert!(r2 <= 1.0 + 1e-14 && r2 >= 1.0 - 3.0 * h * h, "k={k}: |x|² = {r2}");
                let cos: f64 = surf.normal(j).iter().zip(x).map(|(n, c)| n * c).sum::<f64>() / r2.sqrt();
                assert!(cos >= (1.0 - 3.0 * h * h / r2).sqrt() - 1e-14, "k={k}: cos = {cos}");
            }
        }
    }

    #[test]
    fn flux_of_x_through_the_reconstruction_is_three_times_the_enclosed_volume() {
        // Divergence theorem for G = x on {ℓ > 0}: the coordinate faces contribute nothing
        // (x·n = 0) and the centroid rule is exact for linear G on flat pieces, so the flux
        // is 3 vol{ℓ > 0}, and {|x|² < 1 − 3h²} ⊂ {ℓ > 0} ⊂ {|x|² < 1}.
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        let psi = unit_ball(&lo, &hi);
        for k in [1usize, 3, 5] {
            let h = 1.25 * 0.5f64.powi(k as i32);
            let surf = Octree::new(k, 1).unwrap().surface(&psi, &lo, &hi).unwrap();
            let flux = surf.integrate(|x, n| x.iter().zip(n).map(|(a, b)| a * b).sum());
            let vol = flux / 3.0;
            let inner = PI / 6.0 * (1.0 - 3.0 * h * h).max(0.0).powf(1.5);
            assert!(vol <= PI / 6.0 + 1e-13 && vol >= inner - 1e-13, "k={k}: {vol}");
        }
    }

    /// Checks a plane's reconstruction against its exact measure and normal.
    fn assert_plane_exact(a: &[f64], b: f64, lo: &[f64], hi: &[f64], exact: f64, tol: f64) {
        let psi = plane(a, b, lo, hi);
        let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
        for k in 0..=4 {
            let surf = Octree::new(k, 2).unwrap().surface(&psi, lo, hi).unwrap();
            let area = surf.measure();
            assert!((area - exact).abs() <= tol, "a={a:?} b={b} k={k}: {area} vs {exact}");
            for j in 0..surf.len() {
                let x = surf.point(j);
                let scale = norm * x.iter().map(|c| c.abs()).sum::<f64>() + b.abs();
                let value = b + a.iter().zip(x).map(|(p, c)| p * c).sum::<f64>();
                assert!(value.abs() <= 1e-14 * scale, "point off the plane: {value}");
                for (n, c) in surf.normal(j).iter().zip(a) {
                    assert!((n + c / norm).abs() <= 1e-13, "normal {:?}", surf.normal(j));
                }
            }
        }
    }

    #[test]
    fn planes_are_reconstructed_exactly_at_every_depth_in_three_dimensions() {
        let (lo, hi) = ([0.1, -0.2, 0.3], [0.6, 0.4, 1.0]);
        let a = [0.3, -0.7, 0.55];
        let centre = [0.35, 0.1, 0.65];
        for shift in [-0.2, 0.0, 0.05, 0.3] {
            let b = shift - (0..3).map(|k| a[k] * centre[k]).sum::<f64>();
            let (exact, scale) = plane_measure(&a, b, &lo, &hi);
            assert!(exact > 0.0);
            assert_plane_exact(&a, b, &lo, &hi, exact, 1e-13 * exact + 16.0 * f64::EPSILON * scale);
        }
        // Through three corners of the cube: the triangle of area √3/2.
        let (lo, hi) = ([0.0; 3], [1.0; 3]);
        assert_plane_exact(&[-1.0, -1.0, -1.0], 1.0, &lo, &hi, 3f64.sqrt() / 2.0, 1e-13);
        // Through the corner (1, 0, 0) only.
        let (a, b) = ([0.25, 0.5, 0.75], -0.25);
        let (exact, scale) = plane_measure(&a, b, &lo, &hi);
        assert_plane_exact(&a, b, &lo, &hi, exact, 1e-13 * exact + 16.0 * f64::EPSILON * scale);
        // Along diagonal planes of the Kuhn triangulation (ℓ ≡ 0 on internal facets, which
        // must be counted once): x = y and y = z in a cube of side 2, area 4√2.
        let (lo, hi) = ([0.0; 3], [2.0; 3]);
        assert_plane_exact(&[1.0, -1.0, 0.0], 0.0, &lo, &hi, 4.0 * 2f64.sqrt(), 1e-13);
        assert_plane_exact(&[0.0, -1.0, 1.0], 0.0, &lo, &hi, 4.0 * 2f64.sqrt(), 1e-13);
        // The anti-diagonal plane x + y = 2 through two opposite edges of the cube.
        assert_plane_exact(&[1.0, 1.0, 0.0], -2.0, &lo, &hi, 4.0 * 2f64.sqrt(), 1e-13);
    }

    #[test]
    fn planes_are_reconstructed_exactly_at_every_depth_in_two_dimensions() {
        let (lo, hi) = ([0.1, -0.2], [0.6, 0.4]);
        let a = [0.3, -0.7];
        for shift in [-0.1, 0.0, 0.1] {
            let b = shift - (0.3 * 0.35 - 0.7 * 0.1);
            let (exact, scale) = plane_measure(&a, b, &lo, &hi);
            assert_plane_exact(&a, b, &lo, &hi, exact, 1e-13 * exact + 16.0 * f64::EPSILON * scale);
        }
        let (lo, hi) = ([0.0; 2], [1.0; 2]);
        // The anti-diagonal through two corners, the diagonal along the triangulation's edges.
        assert_plane_exact(&[1.0, 1.0], -1.0, &lo, &hi, 2f64.sqrt(), 1e-13);
        assert_plane_exact(&[1.0, -1.0], 0.0, &lo, &hi, 2f64.sqrt(), 1e-13);
        assert_plane_exact(&[-1.0, 1.0], 0.0, &lo, &hi, 2f64.sqrt(), 1e-13);
    }

    #[test]
    fn one_dimensional_root_is_one_point_of_weight_one() {
        // ψ = 0.3 − x on [0, 2]: the root x = 0.3, normal +1 (out of {x < 0.3}).
        let psi = Bernstein::new(1, &[1], vec![0.3, -1.7]).unwrap();
        for k in 0..=6 {
            let surf = Octree::new(k, 1).unwrap().surface(&psi, &[0.0], &[2.0]).unwrap();
            assert_eq!(surf.len(), 1, "k={k}");
            assert!((surf.point(0)[0] - 0.3).abs() < 1e-15);
            assert_eq!((surf.weights[0], surf.normal(0)[0]), (1.0, 1.0));
        }
    }

    #[test]
    fn surface_on_a_shared_face_is_owned_by_the_box_on_the_body_side() {
        // ψ = ±(0.5 − x_axis) vanishes on the face x_axis = 0.5 shared by the boxes
        // [0.25, 0.5] and [0.5, 0.75] along that axis (extent 0.25 along the others): the
        // box holding the body {ψ > 0} (below for +, above for −) returns it.
        for d in 1..=3 {
            for axis in 0..d {
                for sign in [1.0, -1.0] {
                    for k in 0..=3 {
                        let oct = Octree::new(k, 2).unwrap();
                        let area = |start: f64| {
                            let mut lo = vec![0.0; d];
                            let mut hi = vec![0.25; d];
                            lo[axis] = start;
                            hi[axis] = start + 0.25;
                            let mut a = vec![0.0; d];
                            a[axis] = -sign;
                            let surf = oct.surface(&plane(&a, 0.5 * sign, &lo, &hi), &lo, &hi).unwrap();
                            for j in 0..surf.len() {
                                assert_eq!(surf.point(j)[axis], 0.5);
                                assert_eq!(surf.normal(j)[axis], sign);
                            }
                            surf.measure()
                        };
                        let (below, above) = (area(0.25), area(0.5));
                        let (owner, other) = if sign > 0.0 { (below, above) } else { (above, below) };
                        let face = 0.25f64.powi(d as i32 - 1);
                        let case = format!("d={d} axis={axis} sign={sign} k={k}");
                        assert!((owner - face).abs() <= 1e-15, "{case}: {owner}");
                        assert_eq!(other, 0.0, "{case}");
                    }
                }
            }
        }
    }

    #[test]
    fn plane_on_a_face_belongs_to_this_box_exactly_when_the_body_is_inside_it() {
        // ψ = x (body x > 0, inside the box) and ψ = 1 − z (body z < 1, inside): the lower
        // and the upper face are returned; ψ = −x and ψ = z − 1 (body outside): nothing.
        let oct = Octree::new(2, 2).unwrap();
        let (lo, hi) = ([0.0; 3], [1.0; 3]);
        for (a, b, owned) in [
            ([1.0, 0.0, 0.0], 0.0, true),
            ([0.0, 0.0, -1.0], 1.0, true),
            ([-1.0, 0.0, 0.0], 0.0, false),
            ([0.0, 0.0, 1.0], -1.0, false),
        ] {
            let surf = oct.surface(&plane(&a, b, &lo, &hi), &lo, &hi).unwrap();
            let expected = if owned { 1.0 } else { 0.0 };
            assert!(
                (surf.measure() - expected).abs() < 1e-15,
                "a={a:?} b={b}: {}",
                surf.measure()
            );
        }
    }

    #[test]
    fn zero_faces_with_the_body_on_both_sides_or_neither_belong_to_no_box() {
        // ψ = ±(x − 0.5)²: zero on the face x = 0.5 shared by [0, 0.5] and [0.5, 1], one sign
        // on both sides: no boundary there, neither box returns it; the cube ψ = (x − 0.5)³
        // has the body above: the box above returns it.
        for k in 0..=2 {
            let oct = Octree::new(k, 2).unwrap();
            for (power, sign) in [(2, 1.0), (2, -1.0), (3, 1.0)] {
                let area = |start: f64| {
                    let (lo, hi) = ([start, 0.0, 0.0], [start + 0.5, 1.0, 1.0]);
                    let psi = Bernstein::interpolate(3, &[power, 1, 1], |xi| {
                        sign * (lo[0] + xi[0] * (hi[0] - lo[0]) - 0.5).powi(power as i32)
                    })
                    .unwrap();
                    oct.surface(&psi, &lo, &hi).unwrap().measure()
                };
                let (below, above) = (area(0.0), area(0.5));
                let case = format!("k={k} power={power} sign={sign}: {below} + {above}");
                if power == 3 {
                    assert!((above - 1.0).abs() < 1e-15 && below == 0.0, "{case}");
                } else {
                    assert_eq!(below + above, 0.0, "{case}");
                }
                // The same plane inside the box [0, 1]³, on the faces of the leaves.
                let (lo, hi) = ([0.0; 3], [1.0; 3]);
                let psi =
                    Bernstein::interpolate(3, &[power, 1, 1], |xi| sign * (xi[0] - 0.5).powi(power as i32)).unwrap();
                let inner = oct.surface(&psi, &lo, &hi).unwrap();
                // (k = 0: one leaf, whose corner values give the plane x = 0.5 exactly.)
                let expected = if power == 3 { 1.0 } else { 0.0 };
                assert!(
                    (inner.measure() - expected).abs() < 1e-15,
                    "inside, {case}: {}",
                    inner.measure()
                );
                for j in 0..inner.len() {
                    assert_eq!(inner.point(j)[0], 0.5);
                    assert_eq!(inner.normal(j), &[-1.0, 0.0, 0.0]);
                }
            }
        }
    }

    #[test]
    fn tiny_cuts_give_tiny_finite_volumes_and_the_full_face() {
        // Plane x = 1 − ε through the unit cube: {ψ > 0} with ψ = x − (1 − ε) has volume ε,
        // the indicator rule on the cut layer errs by at most its volume 2^−k.
        for eps in [1e-4, 1e-8, 1e-12, 1e-16] {
            let psi = Bernstein::new(3, &[1, 0, 0], vec![-(1.0 - eps), eps]).unwrap();
            for k in [0, 2, 4] {
                let oct = Octree::new(k, 2).unwrap();
                let inside = oct.volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside).unwrap();
                let outside = oct.volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Outside).unwrap();
                let v = inside.measure();
                assert!(
                    v.is_finite() && (v - eps).abs() <= 0.5f64.powi(k as i32),
                    "eps={eps} k={k}: {v}"
                );
                assert!((v + outside.measure() - 1.0).abs() <= 1e-15);
                // Below the zero tolerance the plane counts as lying on the face x = 1, which
                // then belongs to the box above (the body's side): found once over the two.
                let surf = oct.surface(&psi, &[0.0; 3], &[1.0; 3]).unwrap();
                let next = Bernstein::new(3, &[1, 0, 0], vec![eps, 1.0 + eps]).unwrap();
                let above = oct.surface(&next, &[1.0, 0.0, 0.0], &[2.0, 1.0, 1.0]).unwrap();
                assert!(
                    (surf.measure() + above.measure() - 1.0).abs() < 1e-13,
                    "eps={eps} k={k}: {} + {}",
                    surf.measure(),
                    above.measure()
                );
                assert!(surf.is_empty() || above.is_empty(), "eps={eps} k={k}");
                assert!(surf.points.iter().chain(&surf.normals).all(|c| c.is_finite()));
                for j in 0..surf.len() {
                    assert_eq!(surf.normal(j), &[-1.0, 0.0, 0.0]);
                }
            }
        }
    }

    #[test]
    fn constant_polynomials_give_the_full_box_or_nothing_and_no_surface() {
        let (lo, hi) = ([0.0; 2], [2.0, 1.0]);
        for k in [0, 3] {
            let oct = Octree::new(k, 3).unwrap();
            for (value, inside_measure, outside_measure) in [(1.5, 2.0, 0.0), (-1.0, 0.0, 2.0), (0.0, 0.0, 0.0)] {
                let psi = Bernstein::constant(2, value);
                let inside = oct.volume(&psi, &lo, &hi, Phase::Inside).unwrap();
                let outside = oct.volume(&psi, &lo, &hi, Phase::Outside).unwrap();
                assert!((inside.measure() - inside_measure).abs() < 1e-14);
                assert!((outside.measure() - outside_measure).abs() < 1e-14);
                assert_eq!(inside.len() + outside.len(), if value == 0.0 { 0 } else { 9 });
                assert!(oct.surface(&psi, &lo, &hi).unwrap().is_empty());
            }
        }
    }

    #[test]
    fn bad_parameters_and_inputs_are_errors() {
        assert_eq!(
            Octree::new(13, 2),
            Err(QuadratureError::DepthTooLarge { depth: 13, max: 12 })
        );
        assert_eq!(Octree::new(2, 0), Err(QuadratureError::InvalidOrder { order: 0 }));
        let oct = Octree::new(Octree::MAX_DEPTH, 1).unwrap();
        assert_eq!((oct.depth(), oct.order()), (12, 1));
        assert_eq!(Octree::new(3, 4).unwrap().name(), "octree(k=3,q=4)");
        let psi = Bernstein::constant(2, 1.0);
        let oct = Octree::new(2, 2).unwrap();
        assert!(oct.volume(&psi, &[0.0; 2], &[0.0, 1.0], Phase::Inside).is_err());
        assert!(oct.volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside).is_err());
        assert!(oct.surface(&psi, &[f64::NAN, 0.0], &[1.0; 2]).is_err());
    }

    #[test]
    fn huge_coefficients_give_finite_rules() {
        let psi = Bernstein::new(2, &[1, 1], vec![1.7e308, -1.7e308, 1.7e308, -1.7e308]).unwrap();
        let oct = Octree::new(3, 2).unwrap();
        let surf = oct.surface(&psi, &[0.0; 2], &[1.0; 2]).unwrap();
        assert!((surf.measure() - 1.0).abs() < 1e-13, "{}", surf.measure());
        assert!(surf.points.iter().chain(&surf.normals).all(|c| c.is_finite()));
        let v = oct.volume(&psi, &[0.0; 2], &[1.0; 2], Phase::Inside).unwrap().measure();
        assert!((v - 0.5).abs() < 1e-14);
    }
}
