//! Quadrature rules of every cell of a grid for a body {f > 0}, built once (in parallel)
//! and reused for every Newton iteration.
//!
//! Inside cells share one reference tensor Gauss rule (nothing is stored per cell);
//! outside cells have no rule; only cut cells pay for cut quadrature, and only their rules
//! are stored, as structures of arrays indexed by the cut cell's rank. Points are stored in
//! the cell's *local* coordinates ξ ∈ \[0,1\]^D (what a finite element needs); weights are
//! physical (length^D for volumes, length^(D−1) for surfaces); normals are physical unit
//! vectors pointing out of the body.
//!
//! Where the cut-cell method had to fall back to a low-order rule (Saye's method finds no
//! height direction within its bisection limits, e.g. at a singular point of the level set
//! on the interface), the count is kept ([`CellRules::quadrature_fallbacks`],
//! [`CellRules::fallback_cells`]) and one warning is logged per build.

use crate::{CellKind, GeometryError, LevelSet};
use immergrow_mesh::Grid;
use immergrow_quadrature::cut::tensor_gauss_into;
use immergrow_quadrature::gauss::gauss_legendre;
use immergrow_quadrature::{CutQuadrature, Phase, SurfaceRule, VolumeRule};
use rayon::prelude::*;

/// What to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RuleOptions {
    /// Degree per axis of the cell polynomial of an analytic level set (discrete level sets
    /// use their own, exact, cell polynomial).
    pub geometry_degree: usize,
    /// Gauss points per axis on inside cells.
    pub interior_order: usize,
    /// Whether to build surface rules on the cut cells.
    pub surface: bool,
}

impl Default for RuleOptions {
    fn default() -> Self {
        Self {
            geometry_degree: 2,
            interior_order: 3,
            surface: true,
        }
    }
}

/// A structure of arrays holding one rule per cut cell.
#[derive(Debug, Clone, Default)]
struct Packed {
    offsets: Vec<usize>,
    points: Vec<f64>,
    weights: Vec<f64>,
    normals: Vec<f64>,
}

impl Packed {
    fn new() -> Self {
        Self {
            offsets: vec![0],
            ..Default::default()
        }
    }
    fn range(&self, rank: usize) -> std::ops::Range<usize> {
        self.offsets[rank]..self.offsets[rank + 1]
    }
}

/// The volume rule of one cell: ∫_{cell ∩ body} g dV ≈ scale · Σⱼ wⱼ g(ξⱼ).
#[derive(Debug, Clone, Copy)]
pub struct CellVolumeRule<'a> {
    /// Local coordinates, D per point.
    pub points: &'a [f64],
    /// Weights (multiply by `scale`).
    pub weights: &'a [f64],
    /// The cell measure for inside cells (whose weights are the reference rule's), 1 for
    /// cut cells (whose weights are already physical).
    pub scale: f64,
}

impl CellVolumeRule<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// True for outside cells and cuts too small to hold a point.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
    /// The measure of cell ∩ body by this rule.
    pub fn measure(&self) -> f64 {
        self.scale * self.weights.iter().sum::<f64>()
    }
}

/// The surface rule of one cut cell on Γ = {f = 0}.
#[derive(Debug, Clone, Copy)]
pub struct CellSurfaceRule<'a> {
    /// Local coordinates, D per point.
    pub points: &'a [f64],
    /// Physical surface weights.
    pub weights: &'a [f64],
    /// Physical unit outward normals, D per point.
    pub normals: &'a [f64],
}

impl CellSurfaceRule<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// True when the cell has no surface point.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
    /// The area of Γ in the cell by this rule.
    pub fn measure(&self) -> f64 {
        self.weights.iter().sum()
    }
}

/// How often the cut-cell method fell back to its low-order rule while the rules of a
/// [`CellRules`] were built: sums of [`VolumeRule::fallbacks`] and
/// [`SurfaceRule::fallbacks`] over the cut cells (sub-boxes, not cells), and the number of
/// cut cells concerned. All zero means every rule has the method's full accuracy.
///
/// For [`CellRules::build_in`] the counts cover the cells built here only (one process's
/// share of a distributed run; sum them over processes).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QuadratureFallbacks {
    /// Sub-boxes with the low-order rule in the volume rules of the body {f > 0}.
    pub volume: usize,
    /// Sub-boxes with the low-order rule in the surface rules of Γ = {f = 0}.
    pub surface: usize,
    /// Sub-boxes with the low-order rule in the fictitious-part rules {f < 0}
    /// ([`CellRules::build_fictitious`]; 0 until then).
    pub fictitious: usize,
    /// Cut cells with at least one such sub-box in any of their rules.
    pub cells: usize,
}

impl QuadratureFallbacks {
    /// `volume + surface + fictitious`.
    pub fn total(&self) -> usize {
        self.volume + self.surface + self.fictitious
    }
}

/// Classification and quadrature rules of all cells of a grid.
#[derive(Debug, Clone)]
pub struct CellRules<const D: usize> {
    grid: Grid<D>,
    kinds: Vec<CellKind>,
    /// Rank of each cut cell among the cut cells, `usize::MAX` for the others.
    cut_rank: Vec<usize>,
    cut_cells: Vec<usize>,
    interior: VolumeRule,
    volume: Packed,
    surface: Option<Packed>,
    /// Rules of the fictitious part (cell ∖ body) of the cut cells, for the finite cell
    /// α-method; built on request by [`CellRules::build_fictitious`].
    fictitious: Option<Packed>,
    method: String,
    /// The cells whose cut rules were built, when not all ([`CellRules::build_in`]).
    built: Option<std::ops::Range<usize>>,
    /// Low-order fallbacks of the cut-cell rules.
    fallbacks: QuadratureFallbacks,
    /// The cut cells with a fallback in their volume or surface rule, ascending.
    body_fallback_cells: Vec<usize>,
    /// The cut cells with a fallback in any of their rules (fictitious ones too), ascending.
    fallback_cells: Vec<usize>,
}

/// How many cells a fallback warning names.
const NAMED_CELLS: usize = 5;

/// The rules of one cut cell in local coordinates.
type CutCellRules = (VolumeRule, Option<SurfaceRule>);

impl<const D: usize> CellRules<D> {
    /// Classifies every cell of `grid` for the body `{level_set > 0}` and builds the rules
    /// with `method` on the cut cells, in parallel; deterministic whatever the thread count.
    pub fn build(
        grid: &Grid<D>,
        level_set: &impl LevelSet<D>,
        method: &dyn CutQuadrature,
        options: RuleOptions,
    ) -> Result<Self, GeometryError> {
        Self::build_in(grid, level_set, method, options, None)
    }

    /// As [`CellRules::build`], with the cut-cell rules built only for the cells in `cells`
    /// (all when `None`): one process's slab of a distributed run. Every cell is still
    /// classified; a cut cell outside `cells` has an empty rule here, so the active cells
    /// (cut cells with a non-empty rule) are then known only together with the other
    /// processes.
    pub fn build_in(
        grid: &Grid<D>,
        level_set: &impl LevelSet<D>,
        method: &dyn CutQuadrature,
        options: RuleOptions,
        cells: Option<std::ops::Range<usize>>,
    ) -> Result<Self, GeometryError> {
        let kinds = crate::classify_cells(grid, level_set, options.geometry_degree)?;
        Self::from_kinds(grid, level_set, method, options, kinds, cells)
    }

    /// As [`CellRules::build_in`] with the classification given (from
    /// [`classify_cells`](crate::classify_cells) with the same level set and geometry degree,
    /// or gathered from the processes of a distributed run that each classified their share).
    pub fn from_kinds(
        grid: &Grid<D>,
        level_set: &impl LevelSet<D>,
        method: &dyn CutQuadrature,
        options: RuleOptions,
        kinds: Vec<CellKind>,
        cells: Option<std::ops::Range<usize>>,
    ) -> Result<Self, GeometryError> {
        if options.interior_order == 0 {
            return Err(GeometryError::InvalidParameter {
                name: "interior_order",
                reason: "at least one Gauss point per axis is needed".into(),
            });
        }
        if kinds.len() != grid.n_cells() {
            return Err(GeometryError::InvalidParameter {
                name: "kinds",
                reason: format!("{} cell kinds for {} cells", kinds.len(), grid.n_cells()),
            });
        }
        let cut_cells: Vec<usize> = (0..grid.n_cells()).filter(|&c| kinds[c] == CellKind::Cut).collect();
        let wanted = |cell: usize| cells.as_ref().is_none_or(|r| r.contains(&cell));
        let per_cut: Vec<CutCellRules> = cut_cells
            .par_iter()
            .map(|&cell| {
                if wanted(cell) {
                    cut_cell_rules(grid, cell, level_set, method, options)
                } else {
                    Ok((VolumeRule::new(D), options.surface.then(|| SurfaceRule::new(D))))
                }
            })
            .collect::<Result<_, GeometryError>>()?;

        let mut cut_rank = vec![usize::MAX; grid.n_cells()];
        for (rank, &cell) in cut_cells.iter().enumerate() {
            cut_rank[cell] = rank;
        }
        let mut volume = Packed::new();
        let mut surface = options.surface.then(Packed::new);
        let mut fallbacks = QuadratureFallbacks::default();
        let mut fallback_cells = Vec::new();
        for (&cell, (v, s)) in cut_cells.iter().zip(per_cut) {
            let surface_fallbacks = s.as_ref().map_or(0, |s| s.fallbacks);
            fallbacks.volume += v.fallbacks;
            fallbacks.surface += surface_fallbacks;
            if v.fallbacks + surface_fallbacks > 0 {
                fallback_cells.push(cell);
            }
            volume.points.extend_from_slice(&v.points);
            volume.weights.extend_from_slice(&v.weights);
            volume.offsets.push(volume.weights.len());
            if let (Some(packed), Some(s)) = (surface.as_mut(), s) {
                packed.points.extend_from_slice(&s.points);
                packed.weights.extend_from_slice(&s.weights);
                packed.normals.extend_from_slice(&s.normals);
                packed.offsets.push(packed.weights.len());
            }
        }
        fallbacks.cells = fallback_cells.len();
        if fallbacks.total() > 0 {
            log::warn!(
                "{}: the low-order fallback rule was used in {} sub-boxes ({} of volume rules, {} of surface rules) of {} cut cells, e.g. cells {:?}; those rules are of low order there (is there a singular point of the level set on the interface?)",
                method.name(),
                fallbacks.total(),
                fallbacks.volume,
                fallbacks.surface,
                fallbacks.cells,
                &fallback_cells[..fallback_cells.len().min(NAMED_CELLS)]
            );
        }
        let g = gauss_legendre(options.interior_order);
        let mut interior = VolumeRule::new(D);
        tensor_gauss_into(&g.nodes, &g.weights, &[0.0; D], &[1.0; D], &mut interior, |_| true);
        Ok(Self {
            grid: grid.clone(),
            kinds,
            cut_rank,
            cut_cells,
            interior,
            volume,
            surface,
            fictitious: None,
            method: method.name(),
            built: cells,
            fallbacks,
            body_fallback_cells: fallback_cells.clone(),
            fallback_cells,
        })
    }

    /// Builds the rules of the fictitious part {level_set < 0} of every cut cell with
    /// `method` (same level set and geometry degree as [`CellRules::build`]), for the finite
    /// cell α-method. Points in local coordinates, physical weights.
    pub fn build_fictitious(
        &mut self,
        level_set: &impl LevelSet<D>,
        method: &dyn CutQuadrature,
        geometry_degree: usize,
    ) -> Result<(), GeometryError> {
        let grid = &self.grid;
        let built = &self.built;
        let rules: Vec<VolumeRule> = self
            .cut_cells
            .par_iter()
            .map(|&cell| {
                if built.as_ref().is_some_and(|r| !r.contains(&cell)) {
                    return Ok(VolumeRule::new(D));
                }
                let (lo, hi) = grid.cell_box(cell);
                let poly = level_set.restrict(lo, hi, geometry_degree)?;
                let mut rule = method.volume(&poly, &lo, &hi, Phase::Outside)?;
                to_local(&mut rule.points, lo, hi);
                Ok(rule)
            })
            .collect::<Result<_, GeometryError>>()?;
        let mut packed = Packed::new();
        let mut fictitious = 0;
        let mut cells = Vec::new();
        for (&cell, rule) in self.cut_cells.iter().zip(rules) {
            fictitious += rule.fallbacks;
            if rule.fallbacks > 0 {
                cells.push(cell);
            }
            packed.points.extend_from_slice(&rule.points);
            packed.weights.extend_from_slice(&rule.weights);
            packed.offsets.push(packed.weights.len());
        }
        self.fictitious = Some(packed);
        if fictitious > 0 {
            log::warn!(
                "{}: the low-order fallback rule was used in {fictitious} sub-boxes of the fictitious-part rules of {} cut cells, e.g. cells {:?}; those rules are of low order there",
                method.name(),
                cells.len(),
                &cells[..cells.len().min(NAMED_CELLS)]
            );
        }
        // A rebuild replaces the previous fictitious rules and their counts.
        let mut all = self.body_fallback_cells.clone();
        all.extend(&cells);
        all.sort_unstable();
        all.dedup();
        self.fallbacks.fictitious = fictitious;
        self.fallbacks.cells = all.len();
        self.fallback_cells = all;
        Ok(())
    }

    /// How often the cut-cell method used its low-order fallback rule in the rules built so
    /// far (volume and surface rules at build, fictitious-part rules once
    /// [`CellRules::build_fictitious`] ran), and in how many cut cells; see
    /// [`QuadratureFallbacks`]. Only these cells' rules lack the method's full accuracy.
    pub fn quadrature_fallbacks(&self) -> QuadratureFallbacks {
        self.fallbacks
    }

    /// The cut cells counted in [`QuadratureFallbacks::cells`], ascending.
    pub fn fallback_cells(&self) -> &[usize] {
        &self.fallback_cells
    }

    /// The cells whose cut rules were built, `None` for all ([`CellRules::build_in`]).
    pub fn built_cells(&self) -> Option<std::ops::Range<usize>> {
        self.built.clone()
    }

    /// Whether fictitious-part rules were built.
    pub fn has_fictitious(&self) -> bool {
        self.fictitious.is_some()
    }

    /// The rule of the fictitious part cell ∖ body: empty unless the cell is cut and
    /// [`CellRules::build_fictitious`] was called.
    pub fn fictitious_volume(&self, cell: usize) -> CellVolumeRule<'_> {
        match (&self.fictitious, self.kinds[cell]) {
            (Some(packed), CellKind::Cut) => {
                let r = packed.range(self.cut_rank[cell]);
                CellVolumeRule {
                    points: &packed.points[r.start * D..r.end * D],
                    weights: &packed.weights[r],
                    scale: 1.0,
                }
            }
            _ => CellVolumeRule {
                points: &[],
                weights: &[],
                scale: 1.0,
            },
        }
    }

    /// The grid the rules belong to.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The name of the cut-cell method used.
    pub fn method(&self) -> &str {
        &self.method
    }

    /// The classification of every cell.
    pub fn kinds(&self) -> &[CellKind] {
        &self.kinds
    }

    /// The cut cells, ascending.
    pub fn cut_cells(&self) -> &[usize] {
        &self.cut_cells
    }

    /// Cells that meet the body (inside or cut), ascending: the active cells.
    pub fn active_cells(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.kinds.len()).filter(|&c| self.kinds[c] != CellKind::Outside)
    }

    /// The volume rule of `cell` (empty for outside cells).
    pub fn volume(&self, cell: usize) -> CellVolumeRule<'_> {
        match self.kinds[cell] {
            CellKind::Inside => CellVolumeRule {
                points: &self.interior.points,
                weights: &self.interior.weights,
                scale: self.grid.cell_measure(),
            },
            CellKind::Outside => CellVolumeRule {
                points: &[],
                weights: &[],
                scale: 1.0,
            },
            CellKind::Cut => {
                let r = self.volume.range(self.cut_rank[cell]);
                CellVolumeRule {
                    points: &self.volume.points[r.start * D..r.end * D],
                    weights: &self.volume.weights[r],
                    scale: 1.0,
                }
            }
        }
    }

    /// The surface rule of `cell`: empty unless the cell is cut and surfaces were built.
    pub fn surface(&self, cell: usize) -> CellSurfaceRule<'_> {
        match (&self.surface, self.kinds[cell]) {
            (Some(packed), CellKind::Cut) => {
                let r = packed.range(self.cut_rank[cell]);
                CellSurfaceRule {
                    points: &packed.points[r.start * D..r.end * D],
                    weights: &packed.weights[r.clone()],
                    normals: &packed.normals[r.start * D..r.end * D],
                }
            }
            _ => CellSurfaceRule {
                points: &[],
                weights: &[],
                normals: &[],
            },
        }
    }

    /// Whether surface rules were built.
    pub fn has_surface(&self) -> bool {
        self.surface.is_some()
    }

    /// The measure of the body: Σ over all cells of their volume rules.
    pub fn total_volume(&self) -> f64 {
        let inside = self.kinds.iter().filter(|k| **k == CellKind::Inside).count() as f64;
        inside * self.grid.cell_measure() + self.volume.weights.iter().sum::<f64>()
    }

    /// The area of Γ: Σ of all surface weights (0 without surface rules).
    pub fn total_area(&self) -> f64 {
        self.surface.as_ref().map_or(0.0, |s| s.weights.iter().sum())
    }

    /// Stored points of the cut cells: (volume, surface).
    pub fn cut_points(&self) -> (usize, usize) {
        (
            self.volume.weights.len(),
            self.surface.as_ref().map_or(0, |s| s.weights.len()),
        )
    }
}

/// Builds the volume (and surface) rule of one cut cell and maps its points to local
/// coordinates.
fn cut_cell_rules<const D: usize>(
    grid: &Grid<D>,
    cell: usize,
    level_set: &impl LevelSet<D>,
    method: &dyn CutQuadrature,
    options: RuleOptions,
) -> Result<CutCellRules, GeometryError> {
    let (lo, hi) = grid.cell_box(cell);
    let poly = level_set.restrict(lo, hi, options.geometry_degree)?;
    let mut volume = method.volume(&poly, &lo, &hi, Phase::Inside)?;
    to_local(&mut volume.points, lo, hi);
    let surface = if options.surface {
        let mut s = method.surface(&poly, &lo, &hi)?;
        to_local(&mut s.points, lo, hi);
        Some(s)
    } else {
        None
    };
    Ok((volume, surface))
}

fn to_local<const D: usize>(points: &mut [f64], lo: [f64; D], hi: [f64; D]) {
    for p in points.chunks_exact_mut(D) {
        for a in 0..D {
            p[a] = (p[a] - lo[a]) / (hi[a] - lo[a]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AxisBox, DiscreteLevelSet, Ellipsoid, HalfSpace};
    use immergrow_mesh::LagrangeSpace;
    use immergrow_quadrature::{Indicator, Octree, Saye};
    use std::f64::consts::PI;

    #[test]
    fn eighth_ball_volume_and_area_from_the_quadratic_level_set() {
        // (1 − |x|²)/2 is exactly quadratic: geometry degree 2 represents the sphere exactly.
        let grid = Grid::new([0.0; 3], [1.25; 3], [8; 3]).unwrap();
        let ball = Ellipsoid::new([0.0; 3], [1.0; 3]).unwrap();
        let rules = CellRules::build(&grid, &ball, &Saye::new(10).unwrap(), RuleOptions::default()).unwrap();
        assert!((rules.total_volume() - PI / 6.0).abs() < 1e-12 * PI);
        assert!((rules.total_area() - PI / 2.0).abs() < 1e-12 * PI);
        // Local coordinates lie in the reference cell; normals are unit and radial.
        for &cell in rules.cut_cells() {
            let s = rules.surface(cell);
            for j in 0..s.len() {
                let xi = &s.points[3 * j..3 * j + 3];
                assert!(xi.iter().all(|t| (-1e-14..=1.0 + 1e-14).contains(t)));
                let x = grid.to_physical(cell, [xi[0], xi[1], xi[2]]);
                for (n, c) in s.normals[3 * j..3 * j + 3].iter().zip(x) {
                    assert!((n - c).abs() < 1e-10);
                }
            }
        }
    }

    #[test]
    fn fictitious_and_physical_parts_tile_every_cut_cell() {
        // Saye integrates constants exactly on both phases (exact quadratic level set), so the
        // two parts add up to the cell measure to round-off.
        let grid = Grid::new([0.0; 3], [1.25; 3], [6; 3]).unwrap();
        let ball = Ellipsoid::new([0.0; 3], [1.0; 3]).unwrap();
        let saye = Saye::new(6).unwrap();
        let mut rules = CellRules::build(&grid, &ball, &saye, RuleOptions::default()).unwrap();
        assert!(!rules.has_fictitious());
        rules.build_fictitious(&ball, &saye, 2).unwrap();
        assert!(rules.has_fictitious());
        for &cell in rules.cut_cells() {
            let sum = rules.volume(cell).measure() + rules.fictitious_volume(cell).measure();
            assert!(
                (sum - grid.cell_measure()).abs() < 1e-13 * grid.cell_measure(),
                "cell {cell}: {sum}"
            );
        }
        let outside: f64 = rules
            .cut_cells()
            .iter()
            .map(|&c| rules.fictitious_volume(c).measure())
            .sum();
        let cut_measure = rules.cut_cells().len() as f64 * grid.cell_measure();
        let inside_cut: f64 = rules.cut_cells().iter().map(|&c| rules.volume(c).measure()).sum();
        assert!((outside + inside_cut - cut_measure).abs() < 1e-12);
        // Inside cells have no fictitious part.
        let inside = (0..grid.n_cells())
            .find(|&c| rules.kinds()[c] == CellKind::Inside)
            .unwrap();
        assert!(rules.fictitious_volume(inside).is_empty());
    }

    #[test]
    fn plane_on_a_grid_plane_is_counted_once() {
        // x = 0.5 is a node plane of the 8³ grid of the unit cube: area exactly 1, volume 1/2.
        let grid = Grid::new([0.0; 3], [1.0; 3], [8; 3]).unwrap();
        let plane = HalfSpace::new([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
        for degree in [1, 2] {
            let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid.clone(), degree).unwrap(), &plane);
            let rules = CellRules::build(&grid, &f_h, &Saye::new(3).unwrap(), RuleOptions::default()).unwrap();
            assert!(
                (rules.total_area() - 1.0).abs() < 1e-13,
                "Q{degree}: {}",
                rules.total_area()
            );
            assert!((rules.total_volume() - 0.5).abs() < 1e-13);
        }
    }

    /// Surface points of `rules` whose normal is ±e_axis (sign `side` 0: −, 1: +), with the
    /// coordinate `plane` along that axis: (area, points, whether every owning cell holds
    /// body volume).
    fn face_area<const D: usize>(rules: &CellRules<D>, axis: usize, side: usize, plane: f64) -> (f64, usize, bool) {
        let grid = rules.grid();
        let (mut area, mut points, mut owners_hold_volume) = (0.0, 0, true);
        for &cell in rules.cut_cells() {
            let s = rules.surface(cell);
            for j in 0..s.len() {
                let n = &s.normals[D * j..D * j + D];
                let expected = if side == 0 { -1.0 } else { 1.0 };
                if n[axis] != expected {
                    continue;
                }
                let xi: [f64; D] = std::array::from_fn(|a| s.points[D * j + a]);
                let x = grid.to_physical(cell, xi);
                assert!(
                    (x[axis] - plane).abs() <= 1e-15,
                    "cell {cell}: point {x:?} off the plane {plane}"
                );
                area += s.weights[j];
                points += 1;
                owners_hold_volume &= !rules.volume(cell).is_empty();
            }
        }
        (area, points, owners_hold_volume)
    }

    /// Checks the six faces of the box body [a, b]³ and its volume: each face is counted
    /// exactly once, by cells on the body's side, to round-off.
    fn assert_box_rules(rules: &CellRules<3>, a: f64, b: f64, case: &str) {
        let face = (b - a) * (b - a);
        let mut total_points = 0;
        for axis in 0..3 {
            for (side, plane) in [(0, a), (1, b)] {
                let (area, points, on_body_side) = face_area(rules, axis, side, plane);
                // Sum of `points` positive weights, each a product of a few Gauss weights and
                // lengths (relative error ≤ 4ε): error ≤ (points + 4) ε × area.
                let tol = (points + 4) as f64 * f64::EPSILON * face;
                assert!(
                    (area - face).abs() <= tol,
                    "{case}: face axis {axis} side {side}: area {area} vs {face}"
                );
                assert!(
                    on_body_side,
                    "{case}: face axis {axis} side {side} owned by an empty cell"
                );
                total_points += points;
            }
        }
        let (_, surface_points) = rules.cut_points();
        assert_eq!(total_points, surface_points, "{case}: surface points off the box faces");
        let volume = (b - a).powi(3);
        assert!(
            (rules.total_volume() - volume).abs() <= 1e3 * f64::EPSILON * volume,
            "{case}: volume {} vs {volume}",
            rules.total_volume()
        );
    }

    #[test]
    fn box_faces_on_grid_planes_are_counted_once_by_the_cells_inside_the_body() {
        // The box [0.25, 0.625]³ on the 8³ grid of the unit cube: all six faces lie on node
        // planes, three are lower faces of the cells inside, three upper faces. The nodal
        // interpolants (Q1, Q2) of its signed distance vanish exactly on the faces and are
        // positive inside, so the discrete body is the box itself.
        let grid = Grid::new([0.0; 3], [1.0; 3], [8; 3]).unwrap();
        let (a, b) = (0.25, 0.625);
        let body = AxisBox::new([a; 3], [b; 3]).unwrap();
        for degree in [1, 2] {
            let options = RuleOptions {
                geometry_degree: degree,
                ..Default::default()
            };
            let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid.clone(), degree).unwrap(), &body);
            for q in [1, 3] {
                let saye = Saye::new(q).unwrap();
                let rules = CellRules::build(&grid, &f_h, &saye, options).unwrap();
                assert_box_rules(&rules, a, b, &format!("Q{degree} saye q={q}"));
                let rules = CellRules::build(&grid, &body, &saye, options).unwrap();
                assert_box_rules(&rules, a, b, &format!("analytic degree {degree} saye q={q}"));
            }
            let rules = CellRules::build(&grid, &f_h, &Octree::new(2, 2).unwrap(), options).unwrap();
            assert_box_rules(&rules, a, b, &format!("Q{degree} octree"));
        }
    }

    #[test]
    fn slab_faces_off_and_on_grid_planes_are_exact() {
        // Control: the slab a < x_axis < b across the whole grid, with faces off the node
        // planes (cut cells) and on them; the nodal interpolant is exact (linear across each
        // face), so the area is 2 and the volume b − a, to round-off.
        let grid = Grid::new([0.0; 3], [1.0; 3], [8; 3]).unwrap();
        for (a, b) in [(0.3, 0.7), (0.25, 0.625)] {
            for axis in 0..3 {
                let mut lo = [-1.0; 3];
                let mut hi = [2.0; 3];
                lo[axis] = a;
                hi[axis] = b;
                let slab = AxisBox::new(lo, hi).unwrap();
                for degree in [1, 2] {
                    let options = RuleOptions {
                        geometry_degree: degree,
                        ..Default::default()
                    };
                    let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid.clone(), degree).unwrap(), &slab);
                    let rules = CellRules::build(&grid, &f_h, &Saye::new(3).unwrap(), options).unwrap();
                    let case = format!("slab ({a}, {b}) axis {axis} Q{degree}");
                    for (side, plane) in [(0, a), (1, b)] {
                        let (area, points, on_body_side) = face_area(&rules, axis, side, plane);
                        let tol = (points + 4) as f64 * f64::EPSILON;
                        assert!((area - 1.0).abs() <= tol, "{case} side {side}: {area}");
                        assert!(on_body_side, "{case} side {side}");
                    }
                    let tol = 1e3 * f64::EPSILON;
                    assert!(
                        (rules.total_area() - 2.0).abs() <= tol,
                        "{case}: {}",
                        rules.total_area()
                    );
                    assert!((rules.total_volume() - (b - a)).abs() <= tol, "{case}");
                }
            }
        }
    }

    /// The double cone f = x² + y² − z² (the body is the outside of the cone about the z
    /// axis): a singular point of f, the apex at the origin, lies on the interface. No height
    /// direction exists near it at any depth, so Saye's rule falls back to its low-order
    /// rule in the boxes that contain it.
    struct Cone;

    impl LevelSet<3> for Cone {
        fn value(&self, x: [f64; 3]) -> f64 {
            x[0] * x[0] + x[1] * x[1] - x[2] * x[2]
        }
        fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
            [2.0 * x[0], 2.0 * x[1], -2.0 * x[2]]
        }
    }

    /// Records the warnings logged by each thread.
    struct Recorder(std::sync::Mutex<Vec<(std::thread::ThreadId, String)>>);

    impl log::Log for Recorder {
        fn enabled(&self, metadata: &log::Metadata) -> bool {
            metadata.level() <= log::Level::Warn
        }
        fn log(&self, record: &log::Record) {
            if self.enabled(record.metadata()) {
                if let Ok(mut v) = self.0.lock() {
                    v.push((std::thread::current().id(), record.args().to_string()));
                }
            }
        }
        fn flush(&self) {}
    }

    static RECORDER: Recorder = Recorder(std::sync::Mutex::new(Vec::new()));

    /// The warnings logged by this thread while `f` ran.
    fn warnings_of<T>(f: impl FnOnce() -> T) -> (T, Vec<String>) {
        // Another test may have installed the recorder already; that is fine.
        let _ = log::set_logger(&RECORDER);
        log::set_max_level(log::LevelFilter::Warn);
        let me = std::thread::current().id();
        let count = |v: &Vec<(std::thread::ThreadId, String)>| v.iter().filter(|(t, _)| *t == me).count();
        let before = RECORDER.0.lock().map(|v| count(&v)).unwrap_or(0);
        let out = f();
        let mine: Vec<String> = RECORDER
            .0
            .lock()
            .map(|v| v.iter().filter(|(t, _)| *t == me).map(|(_, m)| m.clone()).collect())
            .unwrap_or_default();
        (out, mine[before..].to_vec())
    }

    #[test]
    fn fallbacks_of_the_cut_cell_rules_are_counted_and_reported() {
        // The apex of the cone is the central node of the 4³ grid of [−0.5, 0.5]³: the eight
        // cells around it get fallbacks, in their volume, surface and fictitious rules.
        let grid = Grid::new([-0.5; 3], [0.5; 3], [4; 3]).unwrap();
        let saye = Saye::new(3).unwrap();
        let (mut rules, warnings) =
            warnings_of(|| CellRules::build(&grid, &Cone, &saye, RuleOptions::default()).unwrap());
        let counts = rules.quadrature_fallbacks();
        assert!(counts.volume > 0 && counts.surface > 0, "{counts:?}");
        assert_eq!((counts.fictitious, counts.cells), (0, 8), "{counts:?}");
        let around_apex: Vec<usize> = (0..grid.n_cells())
            .filter(|&c| grid.cell_multi_index(c).iter().all(|&i| i == 1 || i == 2))
            .collect();
        assert_eq!(rules.fallback_cells(), &around_apex[..]);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].contains(&counts.total().to_string()) && warnings[0].contains(&around_apex[0].to_string()),
            "{}",
            warnings[0]
        );
        let ((), warnings) = warnings_of(|| rules.build_fictitious(&Cone, &saye, 2).unwrap());
        let with_fictitious = rules.quadrature_fallbacks();
        assert!(with_fictitious.fictitious > 0, "{with_fictitious:?}");
        assert_eq!(
            (with_fictitious.volume, with_fictitious.surface, with_fictitious.cells),
            (counts.volume, counts.surface, 8)
        );
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        // A smooth sphere needs none, and nothing is logged.
        let ball = Ellipsoid::new([0.0; 3], [1.0; 3]).unwrap();
        let grid = Grid::new([0.0; 3], [1.25; 3], [8; 3]).unwrap();
        let (mut rules, warnings) =
            warnings_of(|| CellRules::build(&grid, &ball, &saye, RuleOptions::default()).unwrap());
        rules.build_fictitious(&ball, &saye, 2).unwrap();
        assert_eq!(rules.quadrature_fallbacks(), QuadratureFallbacks::default());
        assert!(rules.fallback_cells().is_empty() && warnings.is_empty(), "{warnings:?}");
    }

    #[test]
    fn only_cut_cells_store_rules() {
        let grid = Grid::new([0.0; 3], [1.25; 3], [8; 3]).unwrap();
        let ball = Ellipsoid::new([0.0; 3], [1.0; 3]).unwrap();
        let rules = CellRules::build(
            &grid,
            &ball,
            &Indicator::new(2).unwrap(),
            RuleOptions {
                surface: false,
                ..Default::default()
            },
        )
        .unwrap();
        let (v, s) = rules.cut_points();
        assert!(v <= 8 * rules.cut_cells().len() && s == 0);
        let outside = (0..grid.n_cells())
            .find(|&c| rules.kinds()[c] == CellKind::Outside)
            .unwrap();
        assert!(rules.volume(outside).is_empty() && rules.surface(outside).is_empty());
        let inside = (0..grid.n_cells())
            .find(|&c| rules.kinds()[c] == CellKind::Inside)
            .unwrap();
        assert!((rules.volume(inside).measure() - grid.cell_measure()).abs() < 1e-15);
        // The indicator method has no surface rule: asking for one is an error.
        assert!(CellRules::build(&grid, &ball, &Indicator::new(2).unwrap(), RuleOptions::default()).is_err());
    }
}
