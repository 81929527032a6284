//! The owning `Simulation`: with nothing set beyond the grid, the body, the material and the
//! constraints, it is the scene that writes nothing else, bit for bit (one set of defaults);
//! its reactions balance the loads; bad settings are errors that name them.

use immergrow::prelude::*;
use immergrow::runner::run;
use immergrow::scene::{MaterialModel, Scene};
use immergrow::solver::{SurfacePoint, SurfaceTraction};

/// A scene that writes only what a `Simulation` must be given, with probes.
fn scene(mesh: &str, material: &str, extra: &str) -> Scene {
    let text = format!(
        r#"
[mesh]
{mesh}
[material]
{material}
[geometry]
shape = "sphere"
radius = 1.0
[growth]
theta = "1 + 0.3*r"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
{extra}
[output]
vtk = false
probes = [[0.5, 0.0, 0.0], [0.0, 0.6, 0.3], [0.95, 0.0, 0.0], [0.0, 0.0, 0.99]]
"#
    );
    Scene::from_toml_str(&text, "simulation test").unwrap()
}

/// The scene's run and the same model as a `Simulation` with its defaults; the probes'
/// displacements and Newton's residuals must be identical.
fn same_as_the_scene(
    scene: &Scene,
    configure: impl FnOnce(
        SimulationBuilder<Box<dyn Hyperelastic>, PrescribedGrowth>,
    ) -> SimulationBuilder<Box<dyn Hyperelastic>, PrescribedGrowth>,
) {
    let dir = std::env::temp_dir().join(format!(
        "immergrow-simulation-test-{}-{:x}",
        std::process::id(),
        scene.to_toml_string().unwrap().len() * 7919 + scene.mesh.degree
    ));
    let summary = run(scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let elastic: Box<dyn Hyperelastic> = match scene.material.model {
        MaterialModel::NeoHookean { lambda, mu } => Box::new(NeoHookean::new(lambda, mu).unwrap()),
        MaterialModel::NearlyIncompressible { kappa, mu } => {
            Box::new(NearlyIncompressibleNeoHookean::new(mu, kappa).unwrap())
        }
    };
    let growth = scene.growth.clone();
    let builder = Simulation::builder(
        scene.grid().unwrap(),
        scene.level_set().unwrap(),
        elastic,
        PrescribedGrowth::new(move |x, t| growth.theta_at(x, t)),
    )
    .degree(scene.mesh.degree)
    .symmetry(&["x_min", "y_min", "z_min"]);
    let simulation = configure(builder).build().unwrap();
    assert_eq!(
        simulation.dilatation(),
        scene.dilatation(),
        "the dilatation chosen from λ/μ"
    );
    let result = simulation.solve().unwrap();
    // Every Newton residual of every step, bit for bit.
    let residuals: Vec<&Vec<f64>> = result.steps.iter().map(|s| &s.residuals).collect();
    let scene_residuals: Vec<&Vec<f64>> = summary.steps.iter().map(|s| &s.residuals).collect();
    assert_eq!(residuals, scene_residuals);
    for probe in &summary.probes {
        let x = probe.point;
        let ours = simulation.probe(&result.displacement, x).unwrap().map(|p| {
            // The runner reports x + u − X (X = x in one stage).
            [0, 1, 2].map(|k| x[k] + p.displacement[k] - x[k])
        });
        assert_eq!(ours, probe.displacement, "probe at {x:?}");
        assert!(ours.is_some(), "the probe {x:?} is in the body");
    }
}

#[test]
fn a_simulation_takes_the_defaults_of_a_scene_that_writes_nothing_else() {
    let q1 = "cells = [6, 6, 6]";
    same_as_the_scene(&scene(q1, "lambda = 10.0\nmu = 1.0", ""), |b| b);
    // λ/μ = 1000 on Q2: `auto` takes the projected dilatation, read from the law's tangent.
    let q2 = "cells = [4, 4, 4]\ndegree = 2";
    same_as_the_scene(&scene(q2, "lambda = 1000.0\nmu = 1.0", ""), |b| b);
    // λ/μ = 3: pointwise.
    same_as_the_scene(&scene(q1, "lambda = 3.0\nmu = 1.0", ""), |b| b);
    same_as_the_scene(
        &scene(q1, "model = \"nearly_incompressible\"\nkappa = 50.0\nmu = 1.0", ""),
        |b| b,
    );
}

#[test]
fn a_simulation_with_an_obstacle_takes_the_scene_contact_defaults() {
    let contact =
        "[contact]\n[[contact.obstacles]]\nshape = \"plane\"\npoint = [0.0, 0.0, 1.1]\nnormal = [0.0, 0.0, -1.0]";
    let s = scene("cells = [6, 6, 6]", "lambda = 10.0\nmu = 1.0", contact);
    same_as_the_scene(&s, |b| {
        b.obstacle(PlaneObstacle::new([0.0, 0.0, 1.1], [0.0, 0.0, -1.0]).unwrap())
    });
}

#[test]
fn a_simulation_with_a_surface_displacement_takes_the_scene_nitsche_defaults() {
    let surface = "[boundary.surface]\ndisplacement = [\"0.05*x*t\", \"0\", \"0\"]";
    let s = scene("cells = [6, 6, 6]", "lambda = 10.0\nmu = 1.0", surface);
    let g = s.boundary.surface.as_ref().unwrap().displacement.clone();
    same_as_the_scene(&s, move |b| {
        b.surface_displacement(move |x, t| [g[0].eval(x, t), g[1].eval(x, t), g[2].eval(x, t)])
    });
}

/// A dead load: the traction `traction` (stress) on the surface points whose normal has
/// N·e_z > 0.5.
#[derive(Debug, Clone, Copy)]
struct TopTraction {
    traction: [f64; 3],
}

impl SurfaceLoad for TopTraction {
    fn traction(&self, point: &SurfacePoint, t: f64) -> Result<Option<SurfaceTraction>, SolverError> {
        if point.normal[2] <= 0.5 {
            return Ok(None);
        }
        Ok(Some(SurfaceTraction {
            traction: self.traction.map(|v| t * v),
            d_displacement: [[0.0; 3]; 3],
            d_gradient: None,
        }))
    }
}

#[test]
#[allow(clippy::needless_range_loop)] // k indexes three force vectors alike
fn the_reaction_of_a_clamped_base_balances_the_applied_load() {
    // A box on the plane z = 0 (clamped there), pulled sideways and pressed on its top.
    let load = TopTraction {
        traction: [0.02, -0.01, -0.03],
    };
    let simulation = Simulation::builder(
        Grid::new([0.0; 3], [1.0; 3], [6; 3]).unwrap(),
        AxisBox::new([0.17, 0.21, -0.5], [0.83, 0.77, 0.61]).unwrap(),
        NeoHookean::new(10.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_, t| 1.0 + 0.1 * t),
    )
    .fixed(&["z_min"])
    .surface_load(load)
    .build()
    .unwrap();
    let result = simulation.solve().unwrap();
    let problem = simulation.problem().unwrap();
    let mut applied = [0.0; 3];
    for point in problem.surface_points(&result.displacement).unwrap() {
        if let Some(t) = load.traction(&point, 1.0).unwrap() {
            for k in 0..3 {
                applied[k] += point.weight * t.traction[k];
            }
        }
    }
    // A dead load of constant traction: applied = (Σ w over the loaded points) × traction.
    let area = applied[0] / load.traction[0];
    assert!(area > 0.3, "the top face is loaded: {applied:?}");
    for k in 0..3 {
        assert!((applied[k] - area * load.traction[k]).abs() < 1e-14, "{applied:?}");
    }
    let reaction = simulation.reaction(&result.displacement, 1.0).unwrap();
    // Σ_a N_a = 1: the internal forces sum to zero, so the constrained rows carry −applied;
    // the free rows are zero to Newton's tolerance (1e-10 relative).
    let scale = applied.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for k in 0..3 {
        assert!(
            (reaction[k] + applied[k]).abs() <= 1e-8 * scale,
            "{reaction:?} against {applied:?}"
        );
    }
}

#[test]
fn settings_the_mesh_or_the_law_cannot_take_are_errors_that_name_them() {
    let grid = || Grid::new([0.0; 3], [1.25; 3], [4; 3]).unwrap();
    let ball = || Sphere::new([0.0; 3], 1.0).unwrap();
    let growth = || PrescribedGrowth::new(|_, t| 1.0 + 0.1 * t);
    let law = || NeoHookean::new(10.0, 1.0).unwrap();
    let message = |b: SimulationBuilder<NeoHookean, PrescribedGrowth>| match b.build() {
        Ok(_) => "built".to_string(),
        Err(e) => {
            eprintln!("{e}");
            e.to_string()
        }
    };
    let e = message(Simulation::builder(grid(), ball(), law(), growth()).symmetry(&["x_low"]));
    assert!(e.contains("x_low"), "{e}");
    let e = message(Simulation::builder(grid(), ball(), law(), growth()).degree(4));
    assert!(e.contains("degree = 4"), "{e}");
    let e = message(Simulation::builder(grid(), ball(), law(), growth()).ghost_penalty(-1.0));
    assert!(e.contains("gamma"), "{e}");
    let e = message(
        Simulation::builder(grid(), ball(), law(), growth())
            .obstacle(PlaneObstacle::new([0.0, 0.0, 1.1], [0.0, 0.0, -1.0]).unwrap())
            .contact_penalty(0.0),
    );
    assert!(e.contains("penalty"), "{e}");
    // Settings that do not apply are errors, not ignored.
    let e = message(Simulation::builder(grid(), ball(), law(), growth()).contact_penalty(1e3));
    assert!(e.contains("contact_penalty") && e.contains("no obstacle"), "{e}");
    let e =
        message(Simulation::builder(grid(), ball(), law(), growth()).surface_method(DirichletMethod::Penalty, 10.0));
    assert!(
        e.contains("surface_method") && e.contains("no surface displacement"),
        "{e}"
    );
    let e = message(Simulation::builder(grid(), ball(), law(), growth()).alpha_method(2.0));
    assert!(e.contains("alpha_method = 2"), "{e}");
    let e = message(
        Simulation::builder(grid(), ball(), law(), growth())
            .surface_displacement(|_, _| [0.0; 3])
            .surface_method(DirichletMethod::Penalty, -1.0),
    );
    assert!(e.contains("surface_method = -1"), "{e}");
    let far = Sphere::new([5.0; 3], 1.0).unwrap();
    let e = message(Simulation::builder(grid(), far, law(), growth()));
    assert!(e.contains("covers no cell"), "{e}");
}

/// A simulation can be stored, returned and moved to another thread (it owns its pieces).
#[test]
fn a_simulation_is_send_and_sync() {
    fn owned<T: Send + Sync + 'static>() {}
    owned::<Simulation<NeoHookean, PrescribedGrowth>>();
    owned::<Simulation<Box<dyn Hyperelastic>, PrescribedGrowth>>();
}

#[test]
fn an_evolving_simulation_is_the_scene_with_its_time() {
    use immergrow::material::{GrowthRate, StressDrivenGrowth};
    let text = r#"
[mesh]
cells = [4, 4, 4]
[geometry]
shape = "sphere"
radius = 1.0
[growth]
law = "stress_driven"
k0 = 0.5
theta_max = 2.0
gamma = 1.0
p_crit = -1.0
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[contact]
[[contact.obstacles]]
shape = "plane"
point = [0.0, 0.0, 1.2]
normal = [0.0, 0.0, -1.0]
[time]
end = 2.0
steps = 4
[output]
vtk = false
probes = [[0.5, 0.0, 0.0], [0.0, 0.1, 0.9]]
"#;
    let scene = Scene::from_toml_str(text, "evolving").unwrap();
    let dir = std::env::temp_dir().join(format!("immergrow-simulation-evolving-{}", std::process::id()));
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let law = StressDrivenGrowth::new(GrowthRate::new(0.5, 2.0, 1.0).unwrap(), -1.0).unwrap();
    let simulation = Simulation::builder(
        scene.grid().unwrap(),
        scene.level_set().unwrap(),
        NeoHookean::new(10.0, 1.0).unwrap(),
        law,
    )
    .symmetry(&["x_min", "y_min", "z_min"])
    .obstacle(PlaneObstacle::new([0.0, 0.0, 1.2], [0.0, 0.0, -1.0]).unwrap())
    .evolving(2.0)
    .load_steps(4)
    .build()
    .unwrap();
    let mut thetas = Vec::new();
    let result = simulation
        .solve_observed(&mut |_, _, _| {
            let h = simulation.growth_history().unwrap();
            thetas.push(h.theta_range(1.0));
        })
        .unwrap();
    let residuals: Vec<&Vec<f64>> = result.steps.iter().map(|s| &s.residuals).collect();
    let scene_residuals: Vec<&Vec<f64>> = summary.steps.iter().map(|s| &s.residuals).collect();
    assert_eq!(residuals, scene_residuals);
    let scene_thetas: Vec<[f64; 3]> = summary.steps.iter().map(|s| s.theta.unwrap()).collect();
    assert_eq!(thetas, scene_thetas);
    for probe in &summary.probes {
        let x = probe.point;
        let ours = simulation.probe(&result.displacement, x).unwrap().unwrap();
        assert_eq!(Some(ours.theta), probe.theta, "ϑ at {x:?}");
    }
    // A second solve starts again from t = 0 and the initial state.
    let again = simulation.solve().unwrap();
    let again_residuals: Vec<&Vec<f64>> = again.steps.iter().map(|s| &s.residuals).collect();
    assert_eq!(again_residuals, scene_residuals);
}
