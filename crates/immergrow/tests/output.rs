//! The public VTK writer (`immergrow::output`): a program of one's own, built on the crates
//! without a scene, writes the files `immergrow run` writes, with the fields it computed.

use immergrow::output::{StepLoad, VtkSeries};
use immergrow::prelude::*;

mod vtk;
use vtk::data_array;

/// Uniform growth ϑ = 1.5 of the eighth ball is stress-free, u = 0.5 X: the written cells
/// carry ϑ = 1.5, J = J_g = 3.375 and J_e = 1 in every cell, the interface file is written,
/// and the series lists both.
#[test]
fn a_program_of_its_own_writes_the_files_of_a_run() -> Result<(), Box<dyn std::error::Error>> {
    let grid = Grid::new([0.0; 3], [1.25; 3], [4; 3])?;
    let space = LagrangeSpace::new(grid.clone(), 1)?;
    let sphere = Sphere::new([0.0; 3], 1.0)?;
    let ball = DiscreteLevelSet::interpolate(space.clone(), &sphere);
    let options = RuleOptions {
        geometry_degree: 1,
        interior_order: 2,
        surface: false,
    };
    let rules = CellRules::build(&grid, &ball, &Saye::new(3)?, options)?;
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0)?,
        PrescribedGrowth::new(|_, t| 1.0 + 0.5 * t),
        EnergyConvention::PerReferenceVolume,
    );
    let problem = Problem::new(&space, &rules, &dofs, &material)?;
    let result = Newton::new(&problem, NewtonOptions::default()).run()?;

    let dir = std::env::temp_dir().join(format!("immergrow-output-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let mut series = VtkSeries::new(&dir, true);
    let load = StepLoad {
        stage: 1.0,
        global: 1.0,
    };
    series.write_step(&problem, &ball, &result.displacement, load, 1)?;
    series.collection.write(dir.join("steps.pvd"))?;
    assert_eq!(series.files, ["cells_0001.vtu", "interface_0001.vtp"]);
    let cells = dir.join("cells_0001.vtu");
    let n_cells = dofs.active_cells().len();
    for (name, value) in [("theta", 1.5), ("J", 3.375), ("J_g", 3.375), ("J_e", 1.0)] {
        let column = data_array(&cells, name);
        assert_eq!(column.len(), n_cells, "{name}");
        // Round-off of Newton's converged state (|R| ≤ 1e-10 relative) in a cell average.
        assert!(column.iter().all(|v| (v - value).abs() < 1e-8), "{name}: {column:?}");
    }
    let pvd = std::fs::read_to_string(dir.join("steps.pvd"))?;
    assert!(
        pvd.contains("cells_0001.vtu") && pvd.contains("interface_0001.vtp"),
        "{pvd}"
    );
    assert!(dir.join("interface_0001.vtp").exists());
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
