//! Rule generation per cut cell: Saye (volume, volume + surface), octree and indicator, for
//! the cell polynomials of Q1 and Q2 nodal interpolants of the sphere R = 1 (docs/model.md (M23)) on the
//! 16³ grid of [0, 1.25]³ (382 cut cells). Throughput is reported in cut cells per second.
//!
//! Run: `cargo bench -p immergrow-quadrature --bench cut_cell`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use immergrow_quadrature::bernstein::Bernstein;
use immergrow_quadrature::{CutQuadrature, Indicator, Phase, Saye};
use std::hint::black_box;

/// Cut-cell polynomials of the degree-`p` nodal interpolant of 1 − |x| on n³ cells.
fn cut_cells(p: usize, n: usize) -> Vec<(Bernstein, [f64; 3], [f64; 3])> {
    let h = 1.25 / n as f64;
    let mut out = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let lo = [i as f64 * h, j as f64 * h, k as f64 * h];
                let hi = [lo[0] + h, lo[1] + h, lo[2] + h];
                let nodal = Bernstein::interpolate(3, &[p; 3], |t| {
                    let x: Vec<f64> = (0..3).map(|a| lo[a] + t[a] * h).collect();
                    1.0 - (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
                })
                .expect("valid degree");
                let (min, max) = nodal.bounds();
                if min <= 0.0 && max >= 0.0 {
                    out.push((nodal, lo, hi));
                }
            }
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    for p in [1, 2] {
        let cells = cut_cells(p, 16);
        let mut group = c.benchmark_group(format!("Q{p}"));
        group.throughput(Throughput::Elements(cells.len() as u64));
        for q in [1, 2, 4, 8] {
            let saye = Saye::new(q).unwrap();
            group.bench_with_input(BenchmarkId::new("saye_volume", q), &q, |b, _| {
                b.iter(|| {
                    for (poly, lo, hi) in &cells {
                        black_box(saye.volume(poly, lo, hi, Phase::Inside).unwrap());
                    }
                })
            });
            group.bench_with_input(BenchmarkId::new("saye_volume_surface", q), &q, |b, _| {
                b.iter(|| {
                    for (poly, lo, hi) in &cells {
                        black_box(saye.volume(poly, lo, hi, Phase::Inside).unwrap());
                        black_box(saye.surface(poly, lo, hi).unwrap());
                    }
                })
            });
            let indicator = Indicator::new(q).unwrap();
            group.bench_with_input(BenchmarkId::new("indicator_volume", q), &q, |b, _| {
                b.iter(|| {
                    for (poly, lo, hi) in &cells {
                        black_box(indicator.volume(poly, lo, hi, Phase::Inside).unwrap());
                    }
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
