//! Newton on a nonlinear system that is not a finite element problem: a chain of nonlinear
//! springs in 3D, built on the `NonlinearSystem` trait and the linear-algebra crate's block
//! pattern alone. Its equilibrium is known in closed form, so the load stepping, the
//! constraints and the convergence rate are checked against it.

use immergrow_solver::nonlinear::Assembled;
use immergrow_solver::{
    LoadPosition, Newton, NewtonOptions, NonlinearSystem, SolverError, SparsityPattern, StepRecord,
};

/// Nodes 0..n on a line, node 0 fixed, spring e between nodes e and e + 1 with energy
/// ψ(d) = ½ k |d|² + ¼ c |d|⁴ (d = u_{e+1} − u_e), and the load t f at the last node.
/// R = ∂Π/∂u with Π = Σ ψ(d_e) − t f · u_last; the tangent block of a spring is
/// A = (k + c |d|²) I + 2 c d dᵀ.
struct SpringChain {
    nodes: usize,
    k: f64,
    c: f64,
    f: [f64; 3],
    pattern: SparsityPattern,
    /// Rejects (non-finite residual) a state with a spring longer than this.
    max_length: f64,
}

impl SpringChain {
    fn new(nodes: usize, k: f64, c: f64, f: [f64; 3]) -> Self {
        let neighbours = (0..nodes)
            .map(|a| {
                let mut list = vec![a as u32];
                if a > 0 {
                    list.push(a as u32 - 1);
                }
                if a + 1 < nodes {
                    list.push(a as u32 + 1);
                }
                list
            })
            .collect();
        let pattern = SparsityPattern::from_node_neighbours(neighbours).unwrap();
        Self {
            nodes,
            k,
            c,
            f,
            pattern,
            max_length: f64::INFINITY,
        }
    }

    /// The spring length s of the equilibrium at load t: (k + c s²) s = t |f| (bisection).
    fn exact_length(&self, t: f64) -> f64 {
        let target = t * self.f.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (mut lo, mut hi) = (0.0, target / self.k);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (self.k + self.c * mid * mid) * mid < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    fn add_block(&self, values: &mut [f64], row: usize, col: usize, a: &[[f64; 3]; 3], sign: f64) {
        let (base, len) = self.pattern.node_block(row, col).unwrap();
        for (i, a_row) in a.iter().enumerate() {
            for (j, a_ij) in a_row.iter().enumerate() {
                values[base + j * len + i] += sign * a_ij;
            }
        }
    }
}

impl NonlinearSystem for SpringChain {
    fn n_dofs(&self) -> usize {
        3 * self.nodes
    }

    fn assemble(&self, u: &[f64], t: f64, _dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        let mut residual = vec![0.0; self.n_dofs()];
        let mut magnitudes = vec![0.0; self.n_dofs()];
        let mut values = with_tangent.then(|| vec![0.0; self.pattern.nnz()]);
        for e in 0..self.nodes - 1 {
            let d: [f64; 3] = std::array::from_fn(|i| u[3 * (e + 1) + i] - u[3 * e + i]);
            let d2 = d.iter().map(|x| x * x).sum::<f64>();
            if d2.sqrt() > self.max_length {
                residual[0] = f64::NAN;
            }
            let stiffness = self.k + self.c * d2;
            for i in 0..3 {
                let g = stiffness * d[i];
                residual[3 * (e + 1) + i] += g;
                residual[3 * e + i] -= g;
                magnitudes[3 * (e + 1) + i] += g.abs();
                magnitudes[3 * e + i] += g.abs();
            }
            if let Some(values) = values.as_mut() {
                let a: [[f64; 3]; 3] = std::array::from_fn(|i| {
                    std::array::from_fn(|j| stiffness * f64::from(u8::from(i == j)) + 2.0 * self.c * d[i] * d[j])
                });
                for (row, col, sign) in [(e + 1, e + 1, 1.0), (e, e, 1.0), (e, e + 1, -1.0), (e + 1, e, -1.0)] {
                    if row > 0 && col > 0 {
                        self.add_block(values, row, col, &a, sign);
                    }
                }
            }
        }
        let last = 3 * (self.nodes - 1);
        for i in 0..3 {
            residual[last + i] -= t * self.f[i];
            magnitudes[last + i] += (t * self.f[i]).abs();
        }
        // Node 0 is fixed: its rows hold u = 0 (zero residual, unit diagonal).
        for i in 0..3 {
            residual[i] = if residual[0].is_nan() { f64::NAN } else { 0.0 };
            magnitudes[i] = 0.0;
        }
        if let Some(values) = values.as_mut() {
            self.add_block(values, 0, 0, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], 1.0);
        }
        let force_scale = magnitudes.iter().map(|x| x * x).sum::<f64>().sqrt();
        Ok(Assembled {
            residual,
            force_scale,
            tangent: values,
        })
    }

    fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<faer::sparse::SparseColMatRef<'m, u32, f64>, SolverError> {
        Ok(self.pattern.matrix(values)?)
    }

    fn zero_constrained(&self, du: &mut [f64]) {
        du[..3].fill(0.0);
    }
}

/// The largest distance of the nodes from the exact equilibrium u_i = i s f/|f| at load t.
fn error_to_exact(chain: &SpringChain, u: &[f64], t: f64) -> f64 {
    let s = chain.exact_length(t);
    let norm_f = chain.f.iter().map(|x| x * x).sum::<f64>().sqrt();
    (0..chain.nodes)
        .flat_map(|i| (0..3).map(move |c| (i, c)))
        .map(|(i, c)| (u[3 * i + c] - i as f64 * s * chain.f[c] / norm_f).abs())
        .fold(0.0, f64::max)
}

fn chain() -> SpringChain {
    // t |f| = 1.3 at t = 1: s + 10 s³ = 1.3, s ≈ 0.43 (the cubic term dominates).
    SpringChain::new(6, 1.0, 10.0, [0.3, -0.4, 1.2])
}

#[test]
fn newton_solves_a_system_of_ones_own_to_its_exact_equilibrium() {
    let chain = chain();
    let result = Newton::new(&chain, NewtonOptions::default()).run().unwrap();
    let s = chain.exact_length(1.0);
    // The criterion ‖R‖ ≤ 1e-10 S leaves an error of about 1e-10 S / k_min in u (S ≈ 4, the
    // softest tangent k = 1): well below 1e-9 of the chain's length 5 s.
    let error = error_to_exact(&chain, &result.displacement, 1.0);
    assert!(error <= 1e-9 * 5.0 * s, "error {error:e} against the exact equilibrium");
    assert_eq!(result.cutbacks, 0);
    assert!(
        result.displacement[..3].iter().all(|&x| x == 0.0),
        "the fixed node moved"
    );
}

/// Newton with the consistent tangent converges quadratically: once in the basin,
/// ρ_{k+1} ≤ M ρ_k² for the relative residuals ρ = |R|/S with a modest M (here the
/// curvature of the cubic spring law over the softest stiffness, order 10).
#[test]
fn newton_on_the_trait_converges_quadratically() {
    let chain = chain();
    let options = NewtonOptions {
        relative_tolerance: 1e-14,
        ..NewtonOptions::default()
    };
    let result = Newton::new(&chain, options).run().unwrap();
    let record = &result.steps[0];
    let scale = record.force_scale;
    let rho: Vec<f64> = record.residuals.iter().map(|r| r / scale).collect();
    // Pairs in the quadratic regime (ρ_k < 1e-2) and above round-off (ρ_{k+1} > 1e-13).
    let pairs: Vec<(f64, f64)> = rho
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(a, b)| a < 1e-2 && b > 1e-13)
        .collect();
    assert!(!pairs.is_empty(), "no iteration in the quadratic regime: {rho:?}");
    for (a, b) in pairs {
        assert!(b <= 100.0 * a * a, "ρ {a:e} -> {b:e} is not quadratic (all: {rho:?})");
    }
}

#[test]
fn load_steps_observer_and_resume_work_on_the_trait() {
    let chain = chain();
    let options = NewtonOptions {
        load_steps: 4,
        ..NewtonOptions::default()
    };
    let mut states: Vec<(f64, Vec<f64>, LoadPosition)> = Vec::new();
    let mut observer = |record: &StepRecord, u: &[f64], position: &LoadPosition| {
        states.push((record.t, u.to_vec(), position.clone()));
    };
    let whole = Newton::new(&chain, options).observer(&mut observer).run().unwrap();
    assert_eq!(states.len(), 4);
    for (t, u, _) in &states {
        let error = error_to_exact(&chain, u, *t);
        assert!(error <= 1e-9 * 5.0 * chain.exact_length(*t), "t = {t}: error {error:e}");
    }
    // Resumed after step 2 the rest takes the same path, bit for bit.
    let (_, u2, position2) = states[1].clone();
    let rest = Newton::new(&chain, options).resume(u2, position2).run().unwrap();
    assert_eq!(rest.steps.len(), 2);
    assert_eq!(rest.displacement, whole.displacement);
}

/// A state the system rejects (a non-finite residual) is backtracked by the line search or
/// cut back; the run still ends at the exact equilibrium.
#[test]
fn rejected_states_are_cut_back_on_the_trait() {
    let mut chain = chain();
    // Every spring ends at s ≈ 0.43; the first Newton step from u = 0 overshoots (the linear
    // stiffness k = 1 alone gives |d| = 1.3).
    chain.max_length = 0.6;
    let options = NewtonOptions {
        line_search_steps: 0,
        ..NewtonOptions::default()
    };
    let result = Newton::new(&chain, options).run().unwrap();
    assert!(result.cutbacks > 0, "the overshooting step was not cut back");
    let error = error_to_exact(&chain, &result.displacement, 1.0);
    assert!(error <= 1e-9 * 5.0 * chain.exact_length(1.0), "error {error:e}");
}
