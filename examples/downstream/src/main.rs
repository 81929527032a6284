//! Tissue growing in a gyroid scaffold under a follower pressure, pressed against a curved
//! neighbouring organ: a simulation of a user's own crate, built from its own level set,
//! growth law, obstacle and surface load by the library's `Simulation`.
//!
//!   cargo run --release --manifest-path examples/downstream/Cargo.toml [-- --n 16]

use scaffold_growth::{outcome, simulation, Config};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n = match args.iter().position(|a| a == "--n") {
        Some(i) => args.get(i + 1).ok_or("--n needs a value")?.parse()?,
        None => 12,
    };
    let config = Config {
        cells: n,
        pressure: 0.05,
        organ: true,
        load_steps: 4,
    };
    let clock = std::time::Instant::now();
    let s = simulation(&config)?;
    println!(
        "gyroid scaffold on {n}^3 cells: {} active cells ({} cut), {} dofs, body volume {:.5}",
        s.dofs().active_cells().len(),
        s.rules().cut_cells().len(),
        s.dofs().n_dofs(),
        s.rules().total_volume()
    );
    let dir = std::path::Path::new("out/scaffold");
    let result = s.solve_with_output(dir)?;
    for step in &result.steps {
        let r: Vec<String> = step.residuals.iter().map(|r| format!("{r:.1e}")).collect();
        println!(
            "load t = {:.3}: {} Newton iterations ({:.2} s assembly, {:.2} s solve), |R| = {}",
            step.t,
            step.iterations(),
            step.assembly_seconds,
            step.solve_seconds,
            r.join(" ")
        );
    }
    let out = outcome(&s, &config, &result.displacement)?;
    println!("pressure force on the body  {:?}", out.pressure_force);
    println!(
        "contact force on the body   {:?} ({} points)",
        out.contact_force, out.active_contact_points
    );
    println!("reaction of the fixed base  {:?}", out.reaction);
    println!("balance (sum of residuals)  {:?}", out.residual_sum);
    println!(
        "wrote {}/steps.pvd (cells, interface, contact points per step); {:.1} s",
        dir.display(),
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}
