//! immergrow-material inside another code's element loop: a user's own 8-node trilinear
//! hexahedron (no immergrow mesh or solver) evaluates the growth material at its 2×2×2 Gauss
//! points and assembles the element's internal force f_a = ∫ P ∇N_a dV and stiffness.
//!
//! Checks printed: the stress-free growth u = (ϑ − 1) X gives f = 0 (ϑ = 1.3); under an extra
//! homogeneous stretch the force on the nodes of the face x = 1 sums to P·e_x × area (the
//! traction of the face); the element stiffness matches central differences of the force.
//!
//!   cargo run --release -p immergrow-material --example own_element_loop

use immergrow_material::{EnergyConvention, GrowthMaterial, GrowthState, NeoHookean, PrescribedGrowth};
use nalgebra::Matrix3;

/// Corner `a` of the unit cube, a = i + 2j + 4k.
fn corner(a: usize) -> [f64; 3] {
    [(a & 1) as f64, ((a >> 1) & 1) as f64, ((a >> 2) & 1) as f64]
}

/// Trilinear shape functions and their gradients on the unit cube at ξ.
fn shape(xi: [f64; 3]) -> ([f64; 8], [[f64; 3]; 8]) {
    let (mut n, mut g) = ([0.0; 8], [[0.0; 3]; 8]);
    for a in 0..8 {
        let c = corner(a);
        let f: Vec<f64> = (0..3).map(|d| if c[d] == 1.0 { xi[d] } else { 1.0 - xi[d] }).collect();
        let df: Vec<f64> = (0..3).map(|d| if c[d] == 1.0 { 1.0 } else { -1.0 }).collect();
        n[a] = f[0] * f[1] * f[2];
        g[a] = [df[0] * f[1] * f[2], f[0] * df[1] * f[2], f[0] * f[1] * df[2]];
    }
    (n, g)
}

type Material = GrowthMaterial<NeoHookean, PrescribedGrowth>;

/// The element's internal force (24) and stiffness (24 × 24, row-major) at nodal displacements u.
fn element(material: &Material, u: &[[f64; 3]; 8]) -> Result<(Vec<f64>, Vec<f64>), Box<dyn std::error::Error>> {
    let g = 0.5 / 3f64.sqrt();
    let (mut f, mut k) = (vec![0.0; 24], vec![0.0; 576]);
    for q in 0..8 {
        let xi = corner(q).map(|c| 0.5 + if c == 1.0 { g } else { -g });
        let (_, grads) = shape(xi);
        let mut def = Matrix3::identity();
        for a in 0..8 {
            for i in 0..3 {
                for j in 0..3 {
                    def[(i, j)] += u[a][i] * grads[a][j];
                }
            }
        }
        let r = material.material_point(&def, &GrowthState::default(), xi, 1.0, 1.0)?;
        let w = 1.0 / 8.0;
        for a in 0..8 {
            for i in 0..3 {
                f[3 * a + i] += w
                    * (0..3)
                        .map(|j| r.first_piola_kirchhoff[(i, j)] * grads[a][j])
                        .sum::<f64>();
                for b in 0..8 {
                    for kk in 0..3 {
                        let mut s = 0.0;
                        for j in 0..3 {
                            for l in 0..3 {
                                s += grads[a][j] * r.first_elasticity[(3 * i + j, 3 * kk + l)] * grads[b][l];
                            }
                        }
                        k[(3 * a + i) * 24 + 3 * b + kk] += w * s;
                    }
                }
            }
        }
    }
    Ok((f, k))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0)?,
        PrescribedGrowth::new(|_, t| 1.0 + 0.3 * t),
        EnergyConvention::PerReferenceVolume,
    );
    // Stress-free growth.
    let free: [[f64; 3]; 8] = std::array::from_fn(|a| corner(a).map(|c| 0.3 * c));
    let (f, _) = element(&material, &free)?;
    println!(
        "stress-free growth: max |f| = {:.2e}",
        f.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
    );
    // An extra stretch of 5 % along x on top of the growth: F = diag(1.3 · 1.05, 1.3, 1.3).
    let stretched: [[f64; 3]; 8] = std::array::from_fn(|a| {
        let x = corner(a);
        [(1.3 * 1.05 - 1.0) * x[0], 0.3 * x[1], 0.3 * x[2]]
    });
    let (f, k) = element(&material, &stretched)?;
    let p = material
        .material_point(
            &Matrix3::from_diagonal(&nalgebra::Vector3::new(1.3 * 1.05, 1.3, 1.3)),
            &GrowthState::default(),
            [0.5; 3],
            1.0,
            1.0,
        )?
        .first_piola_kirchhoff;
    let face: f64 = (0..8).filter(|&a| corner(a)[0] == 1.0).map(|a| f[3 * a]).sum();
    println!("force on the face x = 1: {face:.12}, P_xx × area = {:.12}", p[(0, 0)]);
    // Stiffness against central differences.
    let eps = 1e-6;
    let mut worst = 0.0_f64;
    for col in 0..24 {
        let (mut up, mut um) = (stretched, stretched);
        up[col / 3][col % 3] += eps;
        um[col / 3][col % 3] -= eps;
        let (fp, _) = element(&material, &up)?;
        let (fm, _) = element(&material, &um)?;
        for row in 0..24 {
            worst = worst.max(((fp[row] - fm[row]) / (2.0 * eps) - k[row * 24 + col]).abs());
        }
    }
    let largest = k.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    println!(
        "stiffness against finite differences: relative error {:.2e}",
        worst / largest
    );
    Ok(())
}
