//! Stress + tangent per quadrature point: [`GrowthMaterial::material_point`] returning W, P,
//! the 9×9 tangent A and the updated state.
//!
//! - `neo_hookean_prescribed_isotropic`: the paper's benchmark material, Neo-Hookean (docs/model.md (M6))
//!   with prescribed isotropic growth ϑ(X) = 1 + 0.3 |X| (docs/model.md §14) — the headline figure;
//! - `neo_hookean_fixed_isotropic`: the same material evaluated by
//!   [`GrowthMaterial::fixed_growth_response`] at a given ϑ, without the growth law (so
//!   without evaluating ϑ(X) and building the state): the cost of the constitutive work alone;
//! - `neo_hookean_prescribed_fibre`: the same with fibre growth (general pull-back);
//! - `nearly_incompressible_prescribed_isotropic`: κ/μ = 10⁴, generic push-forward of ℂₑ;
//! - `neo_hookean_stress_driven_isotropic`: with the local Newton and the ∂ϑ/∂C term.
//!
//! A batch of 1024 points with varied F and X is evaluated per iteration; throughput is in
//! points per second, so the time per point is the reported time divided by 1024.
//!
//! Run: `cargo bench -p immergrow-material --bench material_point`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use immergrow_material::{
    EnergyConvention, GrowthLaw, GrowthMaterial, GrowthRate, GrowthState, GrowthTensor, Hyperelastic,
    NearlyIncompressibleNeoHookean, NeoHookean, PrescribedGrowth, StressDrivenGrowth,
};
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;

const POINTS: usize = 1024;

/// Deformation gradients near the grown state F ≈ ϑ(X) I, with shear and stretch.
fn points() -> Vec<(Matrix3<f64>, [f64; 3])> {
    (0..POINTS)
        .map(|n| {
            let s = n as f64 / POINTS as f64;
            let x = [0.8 * s, 0.5 * (1.0 - s), 0.3 * (3.0 * s).sin().abs()];
            let theta = 1.0 + 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let e = 0.05 * (7.0 * s).sin();
            let f = Matrix3::new(
                1.0 + e,
                0.1 * e,
                0.02,
                -0.03,
                1.0 - 0.5 * e,
                0.05 * e,
                0.01,
                0.02,
                1.0 + 0.2 * e,
            );
            (f * theta, x)
        })
        .collect()
}

fn sphere_growth(x: [f64; 3], t: f64) -> f64 {
    1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

fn run<H: Hyperelastic, L: GrowthLaw>(
    c: &mut Criterion,
    name: &str,
    material: &GrowthMaterial<H, L>,
    state: GrowthState,
    dt: f64,
) {
    let points = points();
    let mut group = c.benchmark_group("material_point");
    group.throughput(Throughput::Elements(POINTS as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut checksum = 0.0;
            for (f, x) in &points {
                let response = material
                    .material_point(black_box(f), black_box(&state), *x, 1.0, dt)
                    .expect("valid point");
                checksum += response.first_elasticity[(4, 4)] + response.first_piola_kirchhoff[(0, 0)];
            }
            black_box(checksum)
        })
    });
    group.finish();
}

fn bench(c: &mut Criterion) {
    let neo_hookean = NeoHookean::new(2.0, 1.0).expect("valid parameters");
    let prescribed = || PrescribedGrowth::new(sphere_growth);
    run(
        c,
        "neo_hookean_prescribed_isotropic",
        &GrowthMaterial::new(neo_hookean, prescribed(), EnergyConvention::PerReferenceVolume),
        GrowthState::default(),
        1.0,
    );
    {
        let material = GrowthMaterial::new(neo_hookean, prescribed(), EnergyConvention::PerReferenceVolume);
        let points: Vec<_> = points()
            .into_iter()
            .map(|(f, x)| {
                (
                    f,
                    GrowthTensor::isotropic(sphere_growth(x, 1.0)).expect("positive growth"),
                )
            })
            .collect();
        let mut group = c.benchmark_group("material_point");
        group.throughput(Throughput::Elements(POINTS as u64));
        group.bench_function("neo_hookean_fixed_isotropic", |b| {
            b.iter(|| {
                let mut checksum = 0.0;
                for (f, growth) in &points {
                    let response = material
                        .fixed_growth_response(black_box(f), black_box(growth))
                        .expect("valid point");
                    checksum += response.first_elasticity[(4, 4)] + response.first_piola_kirchhoff[(0, 0)];
                }
                black_box(checksum)
            })
        });
        group.finish();
    }
    let fibre = GrowthTensor::transversely_isotropic(1.0, Vector3::new(0.0, 0.6, 0.8)).expect("unit fibre");
    run(
        c,
        "neo_hookean_prescribed_fibre",
        &GrowthMaterial::new(neo_hookean, prescribed(), EnergyConvention::PerReferenceVolume),
        GrowthState::new(fibre),
        1.0,
    );
    run(
        c,
        "nearly_incompressible_prescribed_isotropic",
        &GrowthMaterial::new(
            NearlyIncompressibleNeoHookean::new(1.0, 1e4).expect("valid parameters"),
            prescribed(),
            EnergyConvention::PerReferenceVolume,
        ),
        GrowthState::default(),
        1.0,
    );
    let stress_driven =
        StressDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).expect("valid rate"), -0.5).expect("valid threshold");
    run(
        c,
        "neo_hookean_stress_driven_isotropic",
        &GrowthMaterial::new(neo_hookean, stress_driven, EnergyConvention::PerReferenceVolume),
        GrowthState::default(),
        0.1,
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
