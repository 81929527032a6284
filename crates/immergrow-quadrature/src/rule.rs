//! Quadrature rules stored as structures of arrays.
//!
//! A rule also says how it was made: `fallbacks` counts the sub-boxes for which the method
//! had to give up its accuracy and use a low-order rule ([`crate::Saye`]: no height
//! direction within its bisection limits). Methods without such a fallback leave it 0.

/// A volume rule in `dim` dimensions: ∫ g dV ≈ Σⱼ wⱼ g(xⱼ).
/// Point j occupies `points[j*dim .. (j+1)*dim]`; weights are in the units of the box
/// (length^dim).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumeRule {
    /// Spatial dimension.
    pub dim: usize,
    /// Point coordinates, `dim` per point.
    pub points: Vec<f64>,
    /// One weight per point.
    pub weights: Vec<f64>,
    /// Sub-boxes that got the method's low-order fallback rule while this rule was built
    /// (0: the rule has the method's full accuracy).
    pub fallbacks: usize,
}

impl VolumeRule {
    /// An empty rule in `dim` dimensions.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            points: Vec::new(),
            weights: Vec::new(),
            fallbacks: 0,
        }
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// True when the rule has no point (a normal outcome for an empty domain).
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
    /// Point j.
    pub fn point(&self, j: usize) -> &[f64] {
        &self.points[j * self.dim..(j + 1) * self.dim]
    }
    /// Appends a point.
    pub fn push(&mut self, x: &[f64], w: f64) {
        debug_assert_eq!(x.len(), self.dim);
        self.points.extend_from_slice(x);
        self.weights.push(w);
    }
    /// Σⱼ wⱼ g(xⱼ).
    pub fn integrate(&self, mut g: impl FnMut(&[f64]) -> f64) -> f64 {
        (0..self.len()).map(|j| self.weights[j] * g(self.point(j))).sum()
    }
    /// Σⱼ wⱼ: the measure of the domain.
    pub fn measure(&self) -> f64 {
        self.weights.iter().sum()
    }
}

/// A surface rule on {f = 0}: ∫ g dS ≈ Σⱼ wⱼ g(xⱼ), with the unit normal nⱼ pointing out
/// of the body {f > 0}, i.e. nⱼ = −∇f/|∇f|. Weights have units of length^(dim−1).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceRule {
    /// Spatial dimension.
    pub dim: usize,
    /// Point coordinates, `dim` per point.
    pub points: Vec<f64>,
    /// One weight per point.
    pub weights: Vec<f64>,
    /// Unit outward normals, `dim` per point.
    pub normals: Vec<f64>,
    /// Sub-boxes that got the method's low-order fallback rule while this rule was built
    /// (0: the rule has the method's full accuracy).
    pub fallbacks: usize,
}

impl SurfaceRule {
    /// An empty rule in `dim` dimensions.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            ..Default::default()
        }
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// True when the rule has no point.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
    /// Point j.
    pub fn point(&self, j: usize) -> &[f64] {
        &self.points[j * self.dim..(j + 1) * self.dim]
    }
    /// Unit outward normal at point j.
    pub fn normal(&self, j: usize) -> &[f64] {
        &self.normals[j * self.dim..(j + 1) * self.dim]
    }
    /// Appends a point with its outward normal.
    pub fn push(&mut self, x: &[f64], w: f64, n: &[f64]) {
        self.points.extend_from_slice(x);
        self.weights.push(w);
        self.normals.extend_from_slice(n);
    }
    /// Σⱼ wⱼ g(xⱼ, nⱼ).
    pub fn integrate(&self, mut g: impl FnMut(&[f64], &[f64]) -> f64) -> f64 {
        (0..self.len())
            .map(|j| self.weights[j] * g(self.point(j), self.normal(j)))
            .sum()
    }
    /// Σⱼ wⱼ: the area of the surface.
    pub fn measure(&self) -> f64 {
        self.weights.iter().sum()
    }
}
