//! The downstream simulation's result checked by conservation: the support's reaction
//! balances the applied pressure (and contact) force, and the user's follower pressure has a
//! consistent tangent.

use scaffold_growth::{outcome, simulation, Config};

#[test]
#[allow(clippy::needless_range_loop)] // k indexes three force vectors alike
fn the_base_reaction_balances_the_applied_loads() {
    for organ in [false, true] {
        let config = Config {
            cells: 8,
            pressure: 0.05,
            organ,
            load_steps: 2,
        };
        let s = simulation(&config).unwrap();
        let result = s.solve().unwrap();
        let out = outcome(&s, &config, &result.displacement).unwrap();
        let applied: Vec<f64> = (0..3).map(|k| out.pressure_force[k] + out.contact_force[k]).collect();
        let scale = applied.iter().map(|v| v.abs()).fold(0.0, f64::max);
        eprintln!(
            "organ {organ}: applied {applied:?}, reaction {:?}, residual sum {:?}, {} contact points",
            out.reaction, out.residual_sum, out.active_contact_points
        );
        assert!(scale > 1e-4, "the test needs a load");
        for k in 0..3 {
            // Σ_a N_a = 1: the internal forces sum to zero, so Σ R = −applied up to round-off;
            // at the free dofs R ≈ 0 (Newton tolerance), so the base takes it all.
            assert!(
                (out.residual_sum[k] + applied[k]).abs() <= 1e-9 * scale,
                "component {k}"
            );
            assert!((out.reaction[k] + applied[k]).abs() <= 1e-6 * scale, "component {k}");
        }
        if organ {
            assert!(out.active_contact_points > 0, "the organ must touch");
        }
    }
}

#[test]
fn the_follower_pressure_tangent_matches_finite_differences() {
    use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
    use immergrow::solver::Problem;
    use scaffold_growth::FollowerPressure;
    let config = Config {
        cells: 6,
        pressure: 0.5,
        organ: false,
        load_steps: 1,
    };
    // The organ-free simulation's own pieces, with a material that does not grow, so that the
    // tangent checked is the elastic one plus the pressure's.
    let s = simulation(&config).unwrap();
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_, _| 1.0),
        EnergyConvention::PerReferenceVolume,
    );
    let pressure = FollowerPressure {
        pressure: 0.5,
        min_nz: 0.5,
    };
    let problem = Problem::new(s.space(), s.rules(), s.dofs(), &material)
        .unwrap()
        .with_surface_load(&pressure)
        .unwrap();
    assert!(!problem.is_symmetric());
    let dofs = s.dofs();
    let n = dofs.n_dofs();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let u: Vec<f64> = (0..n)
        .map(|d| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            if dofs.is_constrained(d) {
                0.0
            } else {
                1e-2 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            }
        })
        .collect();
    let values = problem.assemble(&u, 1.0, 1.0, true).unwrap().tangent.unwrap();
    let k = problem.matrix(&values).unwrap().to_dense();
    let eps = 1e-6;
    let (mut worst, mut largest) = (0.0_f64, 0.0_f64);
    // Every 7th free dof: enough columns to meet every kind of surface point.
    for j in (0..n).filter(|&j| !dofs.is_constrained(j)).step_by(7) {
        let (mut up, mut um) = (u.clone(), u.clone());
        up[j] += eps;
        um[j] -= eps;
        let rp = problem.residual(&up, 1.0, 1.0).unwrap();
        let rm = problem.residual(&um, 1.0, 1.0).unwrap();
        for i in 0..n {
            worst = worst.max(((rp[i] - rm[i]) / (2.0 * eps) - k[(i, j)]).abs());
            largest = largest.max(k[(i, j)].abs());
        }
    }
    eprintln!("relative tangent error {:.2e}", worst / largest);
    // Central differences: truncation O(eps²) and round-off O(1e-16/eps) relative.
    assert!(worst / largest < 1e-6, "{:e}", worst / largest);
}
