//! Tissue growing in a gyroid scaffold under a follower pressure, pressed against a curved
//! neighbouring organ: a simulation composed from immergrow's traits in a user's own crate.
//!
//!   cargo run --release --manifest-path examples/downstream/Cargo.toml [-- --n 16]

use immergrow_io::vtk::{BackgroundMesh, Field};
use scaffold_growth::{setup, simulate, Config};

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
    let s = setup(&config)?;
    println!(
        "gyroid scaffold on {n}^3 cells: {} active cells ({} cut), {} dofs, body volume {:.5}",
        s.dofs.active_cells().len(),
        s.rules.cut_cells().len(),
        s.dofs.n_dofs(),
        s.rules.total_volume()
    );
    let out = simulate(&s, &config)?;
    for step in &out.result.steps {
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
    println!("pressure force on the body  {:?}", out.pressure_force);
    println!(
        "contact force on the body   {:?} ({} points)",
        out.contact_force, out.active_contact_points
    );
    println!("reaction of the fixed base  {:?}", out.reaction);
    println!("balance (sum of residuals)  {:?}", out.residual_sum);
    let mut mesh = BackgroundMesh::new(&s.space, s.dofs.active_cells())?;
    mesh.add_node_field(&Field::vector(
        "u",
        s.dofs.nodal_displacements(&out.result.displacement),
    ))?;
    std::fs::create_dir_all("out")?;
    mesh.write("out/scaffold.vtu")?;
    println!("wrote out/scaffold.vtu; {:.1} s", clock.elapsed().as_secs_f64());
    Ok(())
}
