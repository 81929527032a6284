//! An avascular tumour spheroid: nutrient-driven growth ϑ̇ = k(ϑ) ⟨c/c∞ − c_crit⟩
//! (docs/model.md (M62)) with the nutrient d Δₓc = β c solved on the current configuration
//! at every step (docs/model.md (M64)), staggered and iterated to 1e-6. Where the nutrient
//! is short the spheroid stops growing (a quiescent layer, c/c∞ < c_crit) and a necrotic
//! core (c < c_nec) forms as the body grows and the nutrient's reach αR₀ no longer spans it;
//! the inhomogeneous growth leaves the rim in hoop compression and the core in tension.
//!
//! An eighth of the ball R₀ = 1 on [0, 1.8]³ (symmetry on x, y, z = 0), Q1, Neo-Hookean
//! λ = 10, μ = 1; d = 1, β = 9 (αR₀ = 3), c∞ = 1, c_nec = 0.2; k₀ = 0.1, ϑ_max = 2.5, γ = 1,
//! c_crit = 0.3; time (0, 30].
//!
//! Printed and written (`out/tumour_spheroid/`):
//! - per step of the free spheroid: the radius R(t) = 1 + u_x(1, 0, 0), the necrotic radius
//!   from the necrotic volume (V = π r³/6 for the eighth), the hoop stress σ_yy at
//!   X = (1, 0, 0), the staggered iterations and the nutrient's and mechanics' seconds;
//!   plotted against time (`spheroid.svg`);
//! - R(T) for 15, 30 and 60 steps: the observed order in Δt;
//! - ϑ(r) − 1 after one short step (Δt = 0.01) at cell centres along the x-axis against
//!   k₀ Δt ⟨c(r)/c∞ − c_crit⟩ with the c reported there;
//! - the same spheroid pressed against the plane z = 1.15 (`[contact]`): R, the pole's
//!   ϑ and the contact force.
//!
//!   cargo run --release --example tumour_spheroid [-- --n 12] [--json]

use immergrow::runner::{run, Summary};
use immergrow::scene::Scene;
use std::path::Path;

const END_TIME: f64 = 30.0;
const K0: f64 = 0.1;
const C_CRIT: f64 = 0.3;

/// The scene: the spheroid on n³ cells over `end` in `steps` steps, with `extra` tables;
/// VTK output in `dir` when `vtk`.
fn scene(
    n: usize,
    (end, steps): (f64, usize),
    probes: &[[f64; 3]],
    extra: &str,
    (dir, vtk): (&str, bool),
) -> Result<Scene, String> {
    let probes: Vec<String> = probes
        .iter()
        .map(|p| format!("[{}, {}, {}]", p[0], p[1], p[2]))
        .collect();
    let text = format!(
        r#"
[mesh]
max = [1.8, 1.8, 1.8]
cells = [{n}, {n}, {n}]
[geometry]
shape = "sphere"
radius = 1.0
[material]
model = "neo_hookean"
lambda = 10.0
mu = 1.0
[growth]
law = "nutrient_driven"
k0 = {K0}
theta_max = 2.5
gamma = 1.0
c_crit = {C_CRIT}
[nutrient]
diffusivity = 1.0
uptake = "linear"
rate = 9.0
surface_value = 1.0
necrotic_threshold = 0.2
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[time]
end = {end}
steps = {steps}
[output]
dir = "{dir}"
vtk = {vtk}
probes = [{probes}]
{extra}
"#,
        probes = probes.join(", "),
    );
    Scene::from_toml_str(&text, "tumour_spheroid").map_err(|e| e.to_string())
}

/// Per step of a run: time, radius, necrotic radius, hoop stress, staggered iterations,
/// seconds of the nutrient and of the mechanics.
#[derive(Debug, Clone, serde::Serialize)]
struct History {
    case: &'static str,
    time: Vec<f64>,
    radius: Vec<f64>,
    necrotic_radius: Vec<f64>,
    hoop_stress: Vec<f64>,
    staggered: Vec<usize>,
    nutrient_seconds: Vec<f64>,
    mechanics_seconds: Vec<f64>,
    contact_force_z: Vec<f64>,
}

const SURFACE: [f64; 3] = [1.0, 0.0, 0.0];

fn history(case: &'static str, summary: &Summary) -> History {
    let mut h = History {
        case,
        time: Vec::new(),
        radius: Vec::new(),
        necrotic_radius: Vec::new(),
        hoop_stress: Vec::new(),
        staggered: Vec::new(),
        nutrient_seconds: Vec::new(),
        mechanics_seconds: Vec::new(),
        contact_force_z: Vec::new(),
    };
    for step in &summary.steps {
        let probe = step.probes.as_ref().and_then(|p| p[0]);
        let nutrient = step.nutrient.as_ref();
        h.time.push(step.time.unwrap_or(step.t));
        h.radius
            .push(probe.map_or(f64::NAN, |p| SURFACE[0] + p.displacement[0]));
        h.hoop_stress.push(probe.map_or(f64::NAN, |p| p.cauchy_stress[1][1]));
        h.necrotic_radius
            .push(nutrient.map_or(f64::NAN, |n| (6.0 * n.necrotic_volume / std::f64::consts::PI).cbrt()));
        h.staggered.push(nutrient.map_or(1, |n| n.staggered_iterations));
        h.nutrient_seconds.push(nutrient.map_or(0.0, |n| n.seconds));
        h.mechanics_seconds.push(step.assembly_seconds + step.solve_seconds);
        h.contact_force_z
            .push(step.contact.as_ref().map_or(0.0, |c| c.force[2]));
    }
    h
}

fn plot(cases: &[History], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (900, 900)).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(450);
        let colours = [BLUE, RED];
        let mut chart = ChartBuilder::on(&top)
            .caption("Tumour spheroid: radius and necrotic radius", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..END_TIME, 0.0..1.8)?;
        chart.configure_mesh().x_desc("time").y_desc("radius").draw()?;
        for (case, colour) in cases.iter().zip(colours) {
            let radius: Vec<(f64, f64)> = case.time.iter().cloned().zip(case.radius.iter().cloned()).collect();
            let core: Vec<(f64, f64)> = case
                .time
                .iter()
                .cloned()
                .zip(case.necrotic_radius.iter().cloned())
                .collect();
            chart
                .draw_series(LineSeries::new(radius, colour.stroke_width(2)))?
                .label(format!("{}: R(t)", case.case))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            chart
                .draw_series(LineSeries::new(core, colour.stroke_width(1)))?
                .label(format!("{}: necrotic radius", case.case))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(1)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()?;
        let (lo, hi) = cases
            .iter()
            .flat_map(|c| c.hoop_stress.iter().cloned())
            .filter(|s| s.is_finite())
            .fold((0.0f64, 0.0f64), |(a, b), s| (a.min(s), b.max(s)));
        let mut chart = ChartBuilder::on(&bottom)
            .caption("Hoop stress σ_yy at X = (1, 0, 0)", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..END_TIME, (lo * 1.1 - 1e-3)..(hi * 1.1 + 1e-3))?;
        chart
            .configure_mesh()
            .x_desc("time")
            .y_desc("stress (units of μ)")
            .draw()?;
        for (case, colour) in cases.iter().zip(colours) {
            let s: Vec<(f64, f64)> = case
                .time
                .iter()
                .cloned()
                .zip(case.hoop_stress.iter().cloned())
                .collect();
            chart.draw_series(LineSeries::new(s, colour.stroke_width(2)))?;
        }
        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = match args.iter().position(|a| a == "--n") {
        Some(i) => args.get(i + 1).ok_or("--n needs a value")?.parse()?,
        None => 12,
    };
    let json = args.iter().any(|a| a == "--json");
    let out = Path::new("out/tumour_spheroid");
    let quiet = &mut |_| {};

    // The free spheroid and the pressed one.
    let free = scene(n, (END_TIME, 30), &[SURFACE], "", ("out/tumour_spheroid/free", true))?;
    let start = std::time::Instant::now();
    let free_summary = run(&free, Path::new("out/tumour_spheroid/free"), quiet)?;
    let free_seconds = start.elapsed().as_secs_f64();
    let plane =
        "[contact]\n[[contact.obstacles]]\nshape = \"plane\"\npoint = [0.0, 0.0, 1.15]\nnormal = [0.0, 0.0, -1.0]";
    let pressed = scene(
        n,
        (END_TIME, 30),
        &[SURFACE, [0.0, 0.0, 0.95]],
        plane,
        ("out/tumour_spheroid/pressed", true),
    )?;
    let pressed_summary = run(&pressed, Path::new("out/tumour_spheroid/pressed"), quiet)?;
    let cases = [history("free", &free_summary), history("pressed", &pressed_summary)];
    println!(
        "Q1 n = {n}, {} dofs; free run {free_seconds:.1} s (2-core machine)",
        free_summary.dofs
    );
    println!("| case | time | R | necrotic r | σ_yy(1,0,0) | staggered | nutrient s | mechanics s | F_z |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for case in &cases {
        for k in (0..case.time.len()).filter(|k| (k + 1) % 5 == 0) {
            println!(
                "| {} | {:.0} | {:.4} | {:.3} | {:.4} | {} | {:.3} | {:.3} | {:.4} |",
                case.case,
                case.time[k],
                case.radius[k],
                case.necrotic_radius[k],
                case.hoop_stress[k],
                case.staggered[k],
                case.nutrient_seconds[k],
                case.mechanics_seconds[k],
                case.contact_force_z[k]
            );
        }
    }
    if let Some(probes) = pressed_summary.steps.last().and_then(|s| s.probes.as_ref()) {
        if let Some(Some(pole)) = probes.get(1) {
            println!("pressed pole X = (0, 0, 0.95) at T: ϑ = {:.4}", pole.theta);
        }
    }
    let nutrient: f64 = cases[0].nutrient_seconds.iter().sum();
    let mechanics: f64 = cases[0].mechanics_seconds.iter().sum();
    println!(
        "free: nutrient {nutrient:.2} s against mechanics (assembly + solve) {mechanics:.2} s over {} steps ({:.0} %)",
        cases[0].time.len(),
        100.0 * nutrient / mechanics
    );

    // First order in Δt: R(T) for 15, 30 and 60 steps.
    let mut radii = Vec::new();
    for steps in [15, 30, 60] {
        let s = run(
            &scene(n, (END_TIME, steps), &[SURFACE], "", ("out/tumour_spheroid/dt", false))?,
            &out.join("dt"),
            quiet,
        )?;
        radii.push((steps, history("dt", &s).radius.last().copied().unwrap_or(f64::NAN)));
    }
    let order = ((radii[0].1 - radii[1].1) / (radii[1].1 - radii[2].1)).log2();
    for (steps, r) in &radii {
        println!("R(T) with {steps} steps: {r:.6}");
    }
    println!("observed order in Δt: {order:.2}");

    // ϑ(r) after one short step at cell centres along the x-axis.
    let h = 1.8 / n as f64;
    let centres: Vec<[f64; 3]> = (0..n)
        .map(|i| [(i as f64 + 0.5) * h, 0.5 * h, 0.5 * h])
        .filter(|x| x[0] < 1.0 - h)
        .collect();
    let dt = 0.01;
    let short = run(
        &scene(n, (dt, 1), &centres, "", ("out/tumour_spheroid/short", false))?,
        &out.join("short"),
        quiet,
    )?;
    println!("| r | c/c∞ | ϑ − 1 | k₀ Δt ⟨c/c∞ − c_crit⟩ | relative difference |\n|---|---|---|---|---|");
    if let Some(probes) = short.steps.last().and_then(|s| s.probes.as_ref()) {
        for (x, p) in centres.iter().zip(probes) {
            let Some(p) = p else { continue };
            let c = p.concentration.unwrap_or(f64::NAN);
            let predicted = K0 * dt * (c - C_CRIT).max(0.0);
            let grown = p.theta - 1.0;
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let relative = if predicted > 0.0 {
                format!("{:.2e}", (grown - predicted).abs() / predicted)
            } else {
                format!("{grown:.1e} (no growth predicted)")
            };
            println!("| {r:.3} | {c:.4} | {grown:.4e} | {predicted:.4e} | {relative} |");
        }
    }
    std::fs::remove_dir_all(out.join("dt")).ok();
    std::fs::remove_dir_all(out.join("short")).ok();
    plot(&cases, &out.join("spheroid.svg"))?;
    println!("plot: {}", out.join("spheroid.svg").display());
    if json {
        println!("{}", serde_json::to_string(&cases)?);
    }
    Ok(())
}
