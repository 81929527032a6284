//! Building a stage: what every stage shares ([`RunContext`]), what is carried from one stage
//! to the next ([`Carried`]), and the owner of one stage's pieces ([`StageSetup`]) with the
//! [`Problem`] that borrows them.

use super::distributed;
use super::RunError;
use crate::scene::{BodyLevelSet, GrowthKind, GrowthLawKind, Scene, Stabilization};
use immergrow_contact::ContactLaw;
use immergrow_geometry::{CellRules, QuadratureFallbacks};
use immergrow_material::{GrowthLaw, GrowthMaterial, GrowthState, GrowthTensor, Hyperelastic};
use immergrow_mesh::LagrangeSpace;
use immergrow_quadrature::CutQuadrature;
use immergrow_solver::mapping::{DeformedMesh, ReferenceMap};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{
    Communicator, ContactTerm, CoupledField, DofMap, EmbeddedDirichlet, GrowthField, NewtonOptions, NutrientTransport,
    OriginalVolume, Problem, ScalarProblem, SlabPartition, TransferReport,
};
use nalgebra::Vector3;

/// What every stage of a run shares.
pub(super) struct RunContext {
    /// The displacement space on the background grid.
    pub space: LagrangeSpace<3>,
    /// The cut-cell rule.
    pub method: Box<dyn CutQuadrature>,
    /// Newton's settings from `[solver]`.
    pub options: NewtonOptions,
    /// The symmetry faces and the fixed faces (names as `x_min`).
    pub symmetry: Vec<String>,
    pub fixed: Vec<String>,
    /// The smallest cell size (length).
    pub h_min: f64,
    /// The number of stages (1 without `[stages]`).
    pub stages: usize,
}

impl RunContext {
    pub fn new(scene: &Scene) -> Result<Self, RunError> {
        let space = scene.space()?;
        let h_min = space.grid().cell_size().iter().cloned().fold(f64::INFINITY, f64::min);
        let options = scene.solver.newton_options();
        Ok(Self {
            method: scene.quadrature()?,
            options,
            symmetry: scene.boundary.symmetry.iter().map(|f| f.to_string()).collect(),
            fixed: scene.boundary.fixed.iter().map(|f| f.to_string()).collect(),
            h_min,
            stages: scene.stages.count,
            space,
        })
    }

    fn faces(names: &[String]) -> Vec<&str> {
        names.iter().map(String::as_str).collect()
    }
}

/// What is carried from stage to stage: the body, the map back to the original
/// configuration and the probes' current reference positions (`None`: not in the body).
pub(super) struct Carried {
    pub body: BodyLevelSet,
    pub map: ReferenceMap,
    pub probes: Vec<Option<[f64; 3]>>,
}

impl Carried {
    /// The state of the first stage: the scene's body, the identity map, the scene's probes.
    pub fn new(scene: &Scene, space: &LagrangeSpace<3>) -> Result<Self, RunError> {
        Ok(Self {
            body: scene.discrete_level_set()?,
            map: ReferenceMap::identity(space),
            probes: scene.output.probes.iter().map(|&p| Some(p)).collect(),
        })
    }
}

/// A stage's problem: the scene's growth law chosen at run time.
pub(super) type StageProblem<'s, H> = Problem<'s, H, Box<dyn GrowthLaw>>;

/// g(X, t) of `[boundary.surface]`.
type SurfaceDisplacement = Box<dyn Fn([f64; 3], f64) -> [f64; 3] + Sync>;

/// The owner of one stage's pieces, which its [`Problem`] borrows.
pub(super) struct StageSetup<H> {
    /// Stage number, from 1.
    pub stage: usize,
    /// The load parameter of the whole growth at the stage's start, and its span: the stage's
    /// t ∈ (0, 1] is t0 + span · t of the whole growth.
    pub t0: f64,
    pub span: f64,
    pub rules: CellRules<3>,
    /// This process's slab (a distributed run).
    pub partition: Option<SlabPartition>,
    pub dofs: DofMap,
    pub material: GrowthMaterial<H, Box<dyn GrowthLaw>>,
    /// The growth history of an evolving law (none for prescribed growth).
    pub history: Option<immergrow_solver::GrowthHistory>,
    /// Where the history's states came from when it was carried from the previous stage.
    pub growth_transfer: Option<TransferReport>,
    /// The history's points' weights and J_acc, computed at the first growth integral.
    original_volume: std::sync::OnceLock<OriginalVolume>,
    /// Newton's settings of the stage (the run's, with the stage's steps).
    pub options: NewtonOptions,
    pub ghost: Option<GhostPenalty>,
    displacement: Option<SurfaceDisplacement>,
    pub contact: Option<ContactTerm>,
    /// Low-order fallbacks of the cut-cell rule, summed
    /// over the processes.
    pub fallbacks: QuadratureFallbacks,
    /// The nutrient field of `[nutrient]` (none without it).
    pub nutrient: Option<NutrientSetup>,
}

/// The nutrient of `[nutrient]` on a stage: its law and its current values (by node rank),
/// which a nutrient-driven growth law reads.
pub(super) struct NutrientSetup {
    pub law: NutrientTransport,
    pub values: CoupledField,
}

impl NutrientSetup {
    /// The law of the scene's `[nutrient]`, starting from its reference concentration at
    /// every active node of `dofs` (none without the table; an error in a distributed run).
    fn build(scene: &Scene, dofs: &DofMap, comm: Option<&dyn Communicator>) -> Result<Option<Self>, RunError> {
        let Some(n) = &scene.nutrient else { return Ok(None) };
        if comm.is_some() {
            return Err(RunError::Unsupported {
                key: "nutrient",
                reason: "a nutrient field is solved on one process only; run the scene without mpirun".into(),
            });
        }
        let law =
            NutrientTransport::new(n.diffusivity, n.uptake, n.supply).map_err(|e| RunError::setting("nutrient", e))?;
        let values = CoupledField::new(vec![n.reference_concentration(); dofs.active_nodes().len()]);
        Ok(Some(Self { law, values }))
    }
}

/// The previous stage's growth history, to be carried onto the new stage's points.
pub(super) struct InheritedGrowth<'m> {
    /// Its committed variables as a polynomial per cell.
    pub field: GrowthField,
    /// Its mesh moved by its solution, to find the new points' pre-images.
    pub deformed: DeformedMesh<'m>,
    /// ∫ J_g dV₀ at its end (original configuration).
    pub integral: f64,
}

impl<H: Hyperelastic + Sync + Send + Clone + 'static> StageSetup<H> {
    /// Cell rules of `body`, dofs, the stage's material, stabilisation, surface condition and
    /// contact of stage `stage`; an evolving law's history carried from `inherited`.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        scene: &Scene,
        context: &RunContext,
        body: &BodyLevelSet,
        stage: usize,
        elastic: H,
        comm: Option<&dyn Communicator>,
        inherited: Option<&InheritedGrowth<'_>>,
    ) -> Result<Self, RunError> {
        let space = &context.space;
        let (rules, partition) = cell_rules(scene, context, body, comm)?;
        let fallbacks = fallbacks(&rules, comm)?;
        let symmetry = RunContext::faces(&context.symmetry);
        let mut dofs = match (&partition, comm) {
            (Some(p), Some(c)) => {
                DofMap::from_active_cells(space, distributed::active_cells(&rules, p, c)?, &symmetry)?
            }
            _ => DofMap::new(space, &rules, &symmetry)?,
        };
        dofs.fix_faces(space, &RunContext::faces(&context.fixed))?;
        // Stage k runs the load parameter of the whole growth from its start to its end
        // ((k − 1)/N to k/N, or the scene's targets).
        let t0 = scene.stages.end_of(stage - 1);
        let span = scene.stages.end_of(stage) - t0;
        let material = GrowthMaterial::new(elastic, scene.growth_law(t0, span)?, scene.material.energy);
        let history = match scene.growth.law.is_evolving() {
            true => Some(immergrow_solver::GrowthHistory::new(&rules, &dofs, 1)?),
            false => None,
        };
        let growth_transfer = match (&history, inherited) {
            (Some(h), Some(i)) => Some(h.transfer_from(&i.field, &i.deformed, &rules, super::MAPPING_REACH_CELLS)?),
            _ => None,
        };
        let options = NewtonOptions {
            load_steps: scene.stage_steps(stage),
            ..context.options
        };
        let ghost = match scene.stabilization {
            Stabilization::GhostPenalty { gamma } => {
                let penalty = GhostPenalty::new(space, &dofs, &rules, gamma, scene.material.model.mu())?;
                Some(match &partition {
                    Some(p) => penalty.restricted_to(p),
                    None => penalty,
                })
            }
            _ => None,
        };
        let displacement = scene.boundary.surface.as_ref().map(|c| {
            let e = c.displacement.clone();
            Box::new(move |x: [f64; 3], t: f64| [e[0].eval(x, t), e[1].eval(x, t), e[2].eval(x, t)])
                as SurfaceDisplacement
        });
        Ok(Self {
            stage,
            t0,
            span,
            rules,
            partition,
            material,
            history,
            growth_transfer,
            original_volume: std::sync::OnceLock::new(),
            options,
            ghost,
            displacement,
            contact: contact_term(scene, context.h_min)?,
            fallbacks,
            nutrient: NutrientSetup::build(scene, &dofs, comm)?,
            dofs,
        })
    }

    /// The stage's problem, borrowing this set-up, the context's space and the map back to
    /// the original configuration (used from stage 2 on); with the stabilisation's
    /// description for the summary.
    pub fn problem<'s>(
        &'s self,
        scene: &Scene,
        context: &'s RunContext,
        map: &'s ReferenceMap,
        comm: Option<&'s dyn Communicator>,
    ) -> Result<(StageProblem<'s, H>, String), RunError> {
        let space = &context.space;
        let mut problem = match (&self.partition, comm) {
            (Some(p), Some(c)) => Problem::new_partitioned(space, &self.rules, &self.dofs, &self.material, p, c)?,
            _ => Problem::new(space, &self.rules, &self.dofs, &self.material)?,
        }
        .with_dilatation(scene.dilatation());
        if self.stage > 1 {
            problem = problem.with_reference_map(map)?;
        }
        if let Some(history) = self.history.as_ref() {
            // The evolving law's states, over the stage's share of the time (0, T] of `[time]`
            // (T = 1 without it).
            let end = scene.time.map_or(1.0, |t| t.end);
            problem = problem
                .with_growth_history(history)?
                .with_time_window(end * self.t0, end * self.span)?;
        }
        if let (GrowthKind::Fibre { fibre }, false) = (scene.growth.kind, scene.growth.law.is_evolving()) {
            // F_g = I + (ϑ − 1) d₀ ⊗ d₀ with the scene's (uniform) fibre d₀.
            let tensor = GrowthTensor::transversely_isotropic(1.0, Vector3::from(fibre))
                .map_err(|e| RunError::setting("growth.fibre", e))?;
            problem = problem.with_initial_growth_state(GrowthState::new(tensor));
        }
        let mut stabilization = "none".to_string();
        if let Some(g) = self.ghost.as_ref() {
            problem = problem.with_constant_form(g)?;
            let mut faces = [g.faces() as f64];
            if let Some(c) = comm {
                c.sum(&mut faces)?;
            }
            stabilization = format!("ghost_penalty ({} faces)", faces[0]);
        }
        if let Stabilization::Alpha { alpha } = scene.stabilization {
            problem = problem.with_fictitious_material(alpha)?;
            stabilization = format!("alpha ({alpha:e})");
        }
        if let (Some(c), Some(g)) = (scene.boundary.surface.as_ref(), self.displacement.as_ref()) {
            problem = problem.with_embedded_dirichlet(EmbeddedDirichlet {
                method: c.method,
                penalty: c.penalty,
                displacement: g.as_ref(),
            })?;
        }
        if let Some(c) = self.contact.as_ref() {
            problem = problem.with_surface_load(c)?;
        }
        if let (Some(n), GrowthLawKind::NutrientDriven) = (self.nutrient.as_ref(), scene.growth.law) {
            problem = problem.with_coupled_field(&n.values)?;
        }
        Ok((problem, stabilization))
    }

    /// The nutrient's field on this stage's body (none without `[nutrient]`): the scene's
    /// stabilisation (the ghost penalty or the α-method) and its surface condition.
    pub fn nutrient_problem<'s>(
        &'s self,
        scene: &Scene,
        space: &'s LagrangeSpace<3>,
    ) -> Result<Option<ScalarProblem<'s>>, RunError> {
        let (Some(n), Some(section)) = (self.nutrient.as_ref(), scene.nutrient.as_ref()) else {
            return Ok(None);
        };
        let mut field = ScalarProblem::new(space, &self.rules, &self.dofs, &n.law)?
            .with_dirichlet_method(section.method, section.penalty)
            .map_err(|e| RunError::setting("nutrient.penalty", e))?;
        field = match scene.stabilization {
            Stabilization::GhostPenalty { gamma } => field.with_ghost_penalty(gamma)?,
            Stabilization::Alpha { alpha } => field.with_fictitious_material(alpha)?,
            _ => field,
        };
        Ok(Some(field))
    }
}

impl<H> StageSetup<H> {
    /// ∫ J_g dV₀ of the history's committed states (`None` for prescribed growth), with
    /// `map` the stage's map to the original configuration (used from stage 2 on); the
    /// points' weights and J_acc are computed once per stage.
    pub fn growth_integral(&self, scene: &Scene, map: &ReferenceMap) -> Result<Option<f64>, RunError> {
        let Some(history) = self.history.as_ref() else {
            return Ok(None);
        };
        let volume = match self.original_volume.get() {
            Some(volume) => volume,
            None => {
                let volume = history.original_volume(&self.rules, (self.stage > 1).then_some(map))?;
                self.original_volume.get_or_init(|| volume)
            }
        };
        Ok(Some(history.growth_integral_over(
            volume,
            scene.growth.is_isotropic(),
            1.0,
        )))
    }
}

/// The cell rules of `body` (of this process's slab in a distributed run, with the slab),
/// with the fictitious-part rules of the α-method.
fn cell_rules(
    scene: &Scene,
    context: &RunContext,
    body: &BodyLevelSet,
    comm: Option<&dyn Communicator>,
) -> Result<(CellRules<3>, Option<SlabPartition>), RunError> {
    let method = context.method.as_ref();
    let Some(c) = comm else {
        let mut rules = scene.cell_rules_for(body, method, scene.needs_surface())?;
        if let Stabilization::Alpha { .. } = &scene.stabilization {
            fictitious_rules(scene, body, method, &mut rules)?;
        }
        return Ok((rules, None));
    };
    let grid = context.space.grid();
    let (kinds, seconds) = super::timing::timed(|| distributed::classification(scene, body, grid, c));
    let kinds = kinds?;
    let partition = SlabPartition::balanced(grid, &kinds, c.rank(), c.size())?;
    log::debug!(
        "rank {}: classified in {seconds:.2} s, slab layers {:?}",
        c.rank(),
        partition.layers_of(c.rank())
    );
    let cells = partition.cells();
    let (rules, seconds) = super::timing::timed(|| {
        let mut rules = scene
            .cell_rules_from_kinds(body, method, scene.needs_surface(), kinds, cells)
            .map_err(RunError::from);
        if let (Ok(r), Stabilization::Alpha { .. }) = (rules.as_mut(), &scene.stabilization) {
            if let Err(e) = fictitious_rules(scene, body, method, r) {
                rules = Err(e);
            }
        }
        distributed::agree(c, rules)
    });
    log::debug!("rank {}: rules in {seconds:.2} s", c.rank());
    Ok((rules?, Some(partition)))
}

/// The finite cell's fictitious-part rules of the cut cells (of a process's slab in a
/// distributed run).
fn fictitious_rules(
    scene: &Scene,
    body: &BodyLevelSet,
    method: &dyn CutQuadrature,
    rules: &mut CellRules<3>,
) -> Result<(), RunError> {
    rules
        .build_fictitious(body, method, scene.geometry_degree())
        .map_err(|e| RunError::Unsupported {
            key: "stabilization",
            reason: format!("fictitious-domain rules: {e}"),
        })
}

/// Low-order fallbacks of the cut-cell rule (CellRules logs a warning at build), summed over
/// the processes.
fn fallbacks(rules: &CellRules<3>, comm: Option<&dyn Communicator>) -> Result<QuadratureFallbacks, RunError> {
    let f = rules.quadrature_fallbacks();
    let Some(c) = comm else { return Ok(f) };
    let mut counts = [f.volume, f.surface, f.fictitious, f.cells].map(|c| c as f64);
    c.sum(&mut counts)?;
    let [volume, surface, fictitious, cells] = counts.map(|c| c as usize);
    Ok(QuadratureFallbacks {
        volume,
        surface,
        fictitious,
        cells,
    })
}

/// The contact term of `[contact]`: the scene's obstacles, β = β̂ μ / h_min.
fn contact_term(scene: &Scene, h_min: f64) -> Result<Option<ContactTerm>, RunError> {
    let Some(c) = &scene.contact else { return Ok(None) };
    let method = c.method;
    let law = ContactLaw::scaled(c.penalty, scene.material.model.mu(), h_min, method)
        .map_err(|e| RunError::setting("contact.penalty", e))?;
    Ok(Some(ContactTerm::new(scene.obstacles()?, law)))
}
