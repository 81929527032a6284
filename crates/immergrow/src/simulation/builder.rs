//! [`SimulationBuilder`]: what a simulation is made of, with a scene's default for everything
//! a user does not set, and the build that turns it into a [`Simulation`].

use super::{Simulation, SimulationError, SurfaceCondition};
use crate::scene::{
    BodyLevelSet, Contact, DilatationMethod, Quadrature, Solver, Stabilization, SurfaceCondition as SceneSurface,
};
use immergrow_contact::{ContactLaw, ContactMethod, Obstacle};
use immergrow_geometry::{CellRules, DiscreteLevelSet, LevelSet, RuleOptions};
use immergrow_material::{EnergyConvention, GrowthLaw, GrowthMaterial, GrowthState, Hyperelastic, RestModuli};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::{CutQuadrature, Saye};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{ContactTerm, Dilatation, DirichletMethod, DofMap, GrowthHistory, NewtonOptions, SurfaceLoad};

/// The pieces of a [`Simulation`] before it is built. Everything but the grid, the body and
/// the material has the default of a scene file that does not write it (docs/scenes.md):
///
/// | setting | default |
/// |---|---|
/// | degree | 1 (Q1) |
/// | body | the level set interpolated at the nodes (`levelset = "nodal"`) |
/// | energy | per unit reference volume |
/// | quadrature | Saye's rule, degree + 1 points per segment, + 1 with surface terms |
/// | dilatation | `auto`: projected from λ/μ ≥ 10 (Q1, Q2) or 100 (Q3), λ and μ read from the law's tangent at rest ([`RestModuli`]) |
/// | stabilisation | ghost penalty, γ = 0.1, μ from the law |
/// | contact | penalty, β = β̂ μ / h with β̂ = 100 |
/// | embedded displacement | Nitsche, β̂ = 100 |
/// | Newton | one load step, the growth predictor (none with contact), `auto` line search, tolerance 1e-10 |
///
/// ```
/// use immergrow::prelude::*;
///
/// // An eighth of the unit ball, grown uniformly by ϑ = 1.5: stress-free, u = 0.5 X.
/// let simulation = Simulation::builder(
///     Grid::new([0.0; 3], [1.25; 3], [4; 3])?,
///     Sphere::new([0.0; 3], 1.0)?,
///     NeoHookean::new(10.0, 1.0)?,
///     PrescribedGrowth::new(|_, t| 1.0 + 0.5 * t),
/// )
/// .symmetry(&["x_min", "y_min", "z_min"])
/// .build()?;
/// let result = simulation.solve()?;
/// let u = simulation.displacement_at(&result.displacement, [0.5, 0.25, 0.0]).unwrap();
/// assert!((u[0] - 0.25).abs() < 1e-8 && (u[1] - 0.125).abs() < 1e-8);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct SimulationBuilder<H, L> {
    grid: Grid<3>,
    body: Box<dyn LevelSet<3>>,
    elastic: H,
    growth: L,
    degree: usize,
    exact_degree: Option<usize>,
    energy: EnergyConvention,
    quadrature: Option<Box<dyn CutQuadrature>>,
    dilatation: DilatationMethod,
    stabilization: Stabilization,
    symmetry: Vec<String>,
    fixed: Vec<String>,
    loads: Vec<Box<dyn SurfaceLoad + Send>>,
    obstacles: Vec<Box<dyn Obstacle>>,
    contact: Contact,
    /// The contact setting written (a penalty or the augmented Lagrangian), an error
    /// without an obstacle.
    contact_setting: Option<&'static str>,
    surface: Option<SurfaceCondition>,
    /// The embedded condition's method and penalty, an error without a surface displacement.
    surface_method: Option<(DirichletMethod, f64)>,
    initial_state: Option<GrowthState>,
    /// T of an evolving law (its history is stored); `None`: prescribed growth.
    evolving: Option<f64>,
    options: NewtonOptions,
}

impl<H, L> SimulationBuilder<H, L>
where
    H: Hyperelastic + Sync,
    L: GrowthLaw + Sync,
{
    pub(super) fn new(grid: Grid<3>, body: impl LevelSet<3> + 'static, elastic: H, growth: L) -> Self {
        Self {
            grid,
            body: Box::new(body),
            elastic,
            growth,
            degree: crate::scene::Mesh::default().degree,
            exact_degree: None,
            energy: crate::scene::Material::default().energy,
            quadrature: None,
            dilatation: DilatationMethod::default(),
            stabilization: Stabilization::default(),
            symmetry: Vec::new(),
            fixed: Vec::new(),
            loads: Vec::new(),
            obstacles: Vec::new(),
            contact: Contact::default(),
            contact_setting: None,
            surface: None,
            surface_method: None,
            initial_state: None,
            evolving: None,
            options: Solver::default().newton_options(),
        }
    }

    /// The Lagrange degree of the displacement (and of the interpolated body): 1, 2 or 3.
    pub fn degree(mut self, degree: usize) -> Self {
        self.degree = degree;
        self
    }

    /// Cuts the cells with the body's level set itself, restricted to each cell as a
    /// polynomial of `degree` per axis, instead of its interpolation at the nodes
    /// (the scene's `levelset = "exact"` with `exact_degree`).
    pub fn exact_level_set(mut self, degree: usize) -> Self {
        self.exact_degree = Some(degree);
        self
    }

    /// Which volume the strain energy is per (docs/model.md (M12)).
    pub fn energy(mut self, convention: EnergyConvention) -> Self {
        self.energy = convention;
        self
    }

    /// The cut-cell rule (default: [`Saye`] at the scene's order).
    pub fn quadrature(mut self, rule: impl CutQuadrature + 'static) -> Self {
        self.quadrature = Some(Box::new(rule));
        self
    }

    /// The dilatation element, instead of the choice from λ/μ.
    pub fn dilatation(mut self, dilatation: Dilatation) -> Self {
        self.dilatation = match dilatation {
            Dilatation::Pointwise => DilatationMethod::Pointwise,
            Dilatation::Projected => DilatationMethod::Projected,
        };
        self
    }

    /// The ghost penalty with factor γ ≥ 0 (the default, γ = 0.1).
    pub fn ghost_penalty(mut self, gamma: f64) -> Self {
        self.stabilization = Stabilization::GhostPenalty { gamma };
        self
    }

    /// The finite cell's α-method instead of the ghost penalty: the fictitious part of the
    /// cut cells with stiffness α (0 < α < 1, relative to the material).
    pub fn alpha_method(mut self, alpha: f64) -> Self {
        self.stabilization = Stabilization::Alpha { alpha };
        self
    }

    /// No stabilisation of the cut cells (the condition number is then unbounded).
    pub fn unstabilised(mut self) -> Self {
        self.stabilization = Stabilization::None;
        self
    }

    /// Symmetry planes: grid faces (`x_min`, …, `z_max`) whose normal displacement is zero.
    pub fn symmetry(mut self, faces: &[&str]) -> Self {
        self.symmetry = faces.iter().map(|f| f.to_string()).collect();
        self
    }

    /// Grid faces on which the body is clamped (u = 0).
    pub fn fixed(mut self, faces: &[&str]) -> Self {
        self.fixed = faces.iter().map(|f| f.to_string()).collect();
        self
    }

    /// A traction on the embedded surface (a pressure, a spring, a load of one's own); the
    /// surface rules are then built.
    pub fn surface_load(mut self, load: impl SurfaceLoad + Send + 'static) -> Self {
        self.loads.push(Box::new(load));
        self
    }

    /// A rigid obstacle the body may touch (contact by the penalty at the default β̂).
    pub fn obstacle(mut self, obstacle: impl Obstacle + 'static) -> Self {
        self.obstacles.push(Box::new(obstacle));
        self
    }

    /// The dimensionless contact penalty β̂ > 0: β = β̂ μ / h (docs/contact.md). Default 100.
    pub fn contact_penalty(mut self, beta_hat: f64) -> Self {
        self.contact.penalty = beta_hat;
        self.contact_setting = Some("contact_penalty");
        self
    }

    /// Contact by the augmented Lagrangian: after each converged step the multipliers are
    /// updated until the penetration is at most `tolerance` (length), at most `max_updates`
    /// times (the scene's defaults: 1e-4 and 20).
    pub fn augmented_lagrangian(mut self, tolerance: f64, max_updates: usize) -> Self {
        self.contact.method = ContactMethod::AugmentedLagrangian;
        self.contact.tolerance = tolerance;
        self.contact.max_updates = max_updates;
        self.contact_setting = Some("augmented_lagrangian");
        self
    }

    /// A prescribed displacement g(X, t) of the embedded surface, by Nitsche's method at the
    /// default β̂ = 100 (docs/model.md (M34)).
    pub fn surface_displacement(mut self, g: impl Fn([f64; 3], f64) -> [f64; 3] + Sync + Send + 'static) -> Self {
        let d = SceneSurface::default();
        self.surface = Some(SurfaceCondition {
            method: DirichletMethod::Nitsche,
            penalty: d.penalty,
            displacement: Box::new(g),
        });
        self
    }

    /// The method and dimensionless penalty β̂ of the embedded displacement (with
    /// [`SimulationBuilder::surface_displacement`]; without one, an error at build).
    pub fn surface_method(mut self, method: DirichletMethod, penalty: f64) -> Self {
        self.surface_method = Some((method, penalty));
        self
    }

    /// The growth state every point starts from (a fibre direction of a law that reads it;
    /// [`immergrow_material::FibreField`] for fibres that vary in space).
    pub fn initial_growth_state(mut self, state: GrowthState) -> Self {
        self.initial_state = Some(state);
        self
    }

    /// The growth law evolves by an equation (a stress- or strain-driven law): the state of
    /// every quadrature point is stored between steps ([`immergrow_solver::GrowthHistory`]),
    /// and the load steps cover the time (0, `end_time`], in the unit of the law's rates (the
    /// scene's `[time] end`; the steps are [`SimulationBuilder::load_steps`]).
    pub fn evolving(mut self, end_time: f64) -> Self {
        self.evolving = Some(end_time);
        self
    }

    /// Newton's settings (default: the scene's, [`Solver::newton_options`]).
    pub fn newton(mut self, options: NewtonOptions) -> Self {
        self.options = options;
        self
    }

    /// The number of equal load steps (default 1: the predictor makes one enough for growth).
    pub fn load_steps(mut self, steps: usize) -> Self {
        self.options.load_steps = steps;
        self
    }

    /// The settings that are errors before anything is built: contact settings without an
    /// obstacle, a surface method without a surface displacement, α or β̂ out of range, a
    /// degree other than 1–3. Applies the surface method to the surface condition.
    fn check_settings(&mut self) -> Result<(), SimulationError> {
        if let (Some(name), true) = (self.contact_setting, self.obstacles.is_empty()) {
            return Err(SimulationError::Setting {
                name,
                value: format!("{:?}", self.contact.method),
                reason: "there is no obstacle to contact (add one with .obstacle)",
            });
        }
        if let Some((method, penalty)) = self.surface_method {
            let Some(surface) = self.surface.as_mut() else {
                return Err(SimulationError::Setting {
                    name: "surface_method",
                    value: format!("{method:?}, {penalty}"),
                    reason: "there is no surface displacement to impose (add one with .surface_displacement)",
                });
            };
            surface.method = method;
            surface.penalty = penalty;
        }
        if let Stabilization::Alpha { alpha } = self.stabilization {
            if !(alpha > 0.0 && alpha <= 1.0) {
                return Err(SimulationError::Setting {
                    name: "alpha_method",
                    value: alpha.to_string(),
                    reason: "α must lie in (0, 1]",
                });
            }
        }
        if let Some(s) = self
            .surface
            .as_ref()
            .filter(|s| !(s.penalty > 0.0 && s.penalty.is_finite()))
        {
            return Err(SimulationError::Setting {
                name: "surface_method",
                value: s.penalty.to_string(),
                reason: "the penalty β̂ must be a positive number",
            });
        }
        if let Some(t) = self.evolving.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(SimulationError::Setting {
                name: "evolving",
                value: t.to_string(),
                reason: "the end time must be a positive number",
            });
        }
        if !(1..=3).contains(&self.degree) {
            return Err(SimulationError::Setting {
                name: "degree",
                value: self.degree.to_string(),
                reason: "the displacement is Q1, Q2 or Q3 (the degrees the solver is verified for)",
            });
        }
        Ok(())
    }

    /// Builds the space, the cut-cell rules, the dofs, the material and the terms.
    ///
    /// Errors name what is wrong: a degree or grid face the mesh does not have, a body that
    /// leaves no active cell, a law with no stiffness at rest, a parameter out of range.
    pub fn build(mut self) -> Result<Simulation<H, L>, SimulationError> {
        self.check_settings()?;
        let space = LagrangeSpace::new(self.grid.clone(), self.degree)?;
        let body = match self.exact_degree {
            None => BodyLevelSet::Discrete(Box::new(DiscreteLevelSet::interpolate(space.clone(), &self.body))),
            Some(_) => BodyLevelSet::Exact(self.body),
        };
        let surface = !self.loads.is_empty() || !self.obstacles.is_empty() || self.surface.is_some();
        let method = match self.quadrature {
            Some(q) => q,
            None => Box::new(Saye::new(Quadrature::default_order(self.degree, surface))?),
        };
        let geometry_degree = self.exact_degree.unwrap_or(self.degree);
        let options = RuleOptions {
            geometry_degree,
            interior_order: self.degree + 1,
            surface,
        };
        let mut rules = CellRules::build(&self.grid, &body, method.as_ref(), options)?;
        if let Stabilization::Alpha { .. } = self.stabilization {
            rules.build_fictitious(&body, method.as_ref(), geometry_degree)?;
        }
        fn faces(names: &[String]) -> Vec<&str> {
            names.iter().map(String::as_str).collect()
        }
        let mut dofs = DofMap::new(&space, &rules, &faces(&self.symmetry))?;
        if dofs.active_cells().is_empty() {
            return Err(SimulationError::EmptyBody {
                min: self.grid.min(),
                max: self.grid.max(),
            });
        }
        dofs.fix_faces(&space, &faces(&self.fixed))?;
        let moduli = RestModuli::of(&self.elastic)?;
        let (ghost, alpha) = match self.stabilization {
            Stabilization::GhostPenalty { gamma } => {
                (Some(GhostPenalty::new(&space, &dofs, &rules, gamma, moduli.mu)?), None)
            }
            Stabilization::Alpha { alpha } => (None, Some(alpha)),
            Stabilization::None => (None, None),
        };
        let contact = if self.obstacles.is_empty() {
            None
        } else {
            let h_min = self.grid.cell_size().into_iter().fold(f64::INFINITY, f64::min);
            let method = self.contact.method;
            let law = ContactLaw::scaled(self.contact.penalty, moduli.mu, h_min, method)?;
            Some(ContactTerm::new(self.obstacles, law))
        };
        let history = match self.evolving {
            Some(_) => {
                // The state the problem starts from: the one set for every point, or the law's
                // at the centre of the first active cell.
                let state = match self.initial_state {
                    Some(state) => state,
                    None => {
                        let centre = self.grid.to_physical(dofs.active_cells()[0], [0.5; 3]);
                        self.growth.initial_state(centre)?
                    }
                };
                Some(GrowthHistory::new(
                    &rules,
                    &dofs,
                    state.growth_tensor.variables().len(),
                )?)
            }
            None => None,
        };
        let uzawa = matches!(self.contact.method, ContactMethod::AugmentedLagrangian)
            .then_some((self.contact.tolerance, self.contact.max_updates));
        Ok(Simulation {
            dilatation: self.dilatation.solver(moduli.lambda_over_mu(), self.degree),
            material: GrowthMaterial::new(self.elastic, self.growth, self.energy),
            space,
            body,
            rules,
            dofs,
            symmetry: self.symmetry,
            ghost,
            alpha,
            loads: self.loads,
            contact,
            uzawa,
            surface: self.surface,
            initial_state: self.initial_state,
            history,
            time_scale: self.evolving,
            options: self.options,
        })
    }
}
