//! Accuracy of the cell polynomial of an analytic level set against the geometry order:
//! interpolation at equispaced nodes (`Bernstein::interpolate`, the construction used up to
//! this version) against interpolation at Chebyshev–Lobatto nodes (`LevelSet::restrict`,
//! `Bernstein::interpolate_chebyshev`), degrees 1..=31.
//!
//! For each shape, a cubic cell of side h whose centre lies near the zero set (on the crease
//! for the CSG union); the error is max |p(ξ) − f(x(ξ))| / h over 15³ points of the cell
//! (a tensor grid off the interpolation nodes of both constructions), in units of the cell
//! size (f is a distance, or for the ellipsoid has |∇f| ≤ 1 near the cell). A second table
//! gives, for the quadratic level set of the ellipsoid, the largest deviation of the
//! Bernstein coefficients from the exact ones (the degree-2 coefficients elevated), relative
//! to the largest coefficient: what the bounds of the cut-cell quadrature see.
//!
//! Run with `cargo run --release -p immergrow-geometry --example restriction_accuracy`.
//! The table it prints is in docs/geometry.md.

use immergrow_geometry::{DynLevelSet, Ellipsoid, GeometryError, LevelSet, Sphere, Torus, Union};
use immergrow_quadrature::bernstein::{Bernstein, MAX_DEGREE};

/// A shape and a point on (or near) its zero set.
struct Case {
    name: &'static str,
    level_set: Box<dyn LevelSet<3>>,
    surface_point: [f64; 3],
}

fn cases() -> Result<Vec<Case>, GeometryError> {
    let s = 0.2f64.sqrt();
    Ok(vec![
        Case {
            name: "sphere R = 1",
            level_set: Box::new(Sphere::new([0.0; 3], 1.0)?),
            surface_point: [0.6, 0.48, 0.64],
        },
        Case {
            name: "ellipsoid (1, 0.7, 0.5)",
            level_set: Box::new(Ellipsoid::new([0.0; 3], [1.0, 0.7, 0.5])?),
            surface_point: [0.6, 0.485, 0.2],
        },
        Case {
            name: "torus R = 1, r = 0.3",
            level_set: Box::new(Torus::new([0.0; 3], [0.0, 0.0, 1.0], 1.0, 0.3)?),
            surface_point: [0.8, 0.6, 0.3],
        },
        Case {
            name: "union (max) of two balls r = 0.6 at (±0.4, 0, 0), on the crease",
            level_set: Box::new(Union::new(vec![
                Box::new(Sphere::new([-0.4, 0.0, 0.0], 0.6)?) as DynLevelSet<3>,
                Box::new(Sphere::new([0.4, 0.0, 0.0], 0.6)?),
            ])?),
            surface_point: [0.0, 0.6 * s, 0.8 * s],
        },
    ])
}

/// max over the sample points of |p − f| / h.
fn error(poly: &Bernstein, f: &dyn LevelSet<3>, lo: [f64; 3], h: f64) -> f64 {
    // 15 points per axis at (i + 0.382)/15: none is a node of either construction.
    let m = 15;
    let t = |i: usize| (i as f64 + 0.382) / m as f64;
    let mut worst = 0.0f64;
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let xi = [t(i), t(j), t(k)];
                let x = [lo[0] + h * xi[0], lo[1] + h * xi[1], lo[2] + h * xi[2]];
                worst = worst.max((poly.eval(&xi) - f.value(x)).abs() / h);
            }
        }
    }
    worst
}

fn main() -> Result<(), GeometryError> {
    let sizes = [0.4, 0.1, 0.025];
    for case in cases()? {
        println!("\n{}", case.name);
        print!("| p |");
        for h in sizes {
            print!(" equispaced h = {h} | Chebyshev h = {h} |");
        }
        println!();
        println!("|---|{}", "---|---|".repeat(sizes.len()));
        let boxes: Vec<([f64; 3], [f64; 3])> = sizes
            .iter()
            .map(|&h| {
                // Off-centre, so that no node falls on a symmetry of the shape.
                let lo: [f64; 3] = std::array::from_fn(|a| case.surface_point[a] - (0.5 - [0.1, 0.05, 0.02][a]) * h);
                (lo, std::array::from_fn(|a| lo[a] + h))
            })
            .collect();
        for p in 1..=MAX_DEGREE {
            print!("| {p} |");
            for (&h, &(lo, hi)) in sizes.iter().zip(&boxes) {
                let f = case.level_set.as_ref();
                let old = Bernstein::interpolate(3, &[p; 3], |xi| {
                    f.value(std::array::from_fn(|a| lo[a] + xi[a] * (hi[a] - lo[a])))
                })?;
                let new = f.restrict(lo, hi, p)?;
                print!(" {:.1e} | {:.1e} |", error(&old, f, lo, h), error(&new, f, lo, h));
            }
            println!();
        }
    }
    // Size of the Chebyshev construction's Bernstein coefficients against the values.
    println!("\nmax |c| / max |f| on the cell, Chebyshev construction");
    let degrees = [4, 8, 16, 24, MAX_DEGREE];
    print!("| shape | h |");
    for p in degrees {
        print!(" p = {p} |");
    }
    println!();
    println!("|---|---|{}", "---|".repeat(degrees.len()));
    for case in cases()? {
        for h in [sizes[0], sizes[2]] {
            let lo: [f64; 3] = std::array::from_fn(|a| case.surface_point[a] - (0.5 - [0.1, 0.05, 0.02][a]) * h);
            let hi: [f64; 3] = std::array::from_fn(|a| lo[a] + h);
            let f = case.level_set.as_ref();
            let mut f_max = 0.0f64;
            for i in 0..=20 {
                for j in 0..=20 {
                    for k in 0..=20 {
                        let xi = [i as f64 / 20.0, j as f64 / 20.0, k as f64 / 20.0];
                        f_max = f_max.max(f.value(std::array::from_fn(|a| lo[a] + xi[a] * h)).abs());
                    }
                }
            }
            print!("| {} | {h} |", case.name);
            for p in degrees {
                let c_max = f
                    .restrict(lo, hi, p)?
                    .coeffs()
                    .iter()
                    .fold(0.0f64, |m, c| m.max(c.abs()));
                print!(" {:.2} |", c_max / f_max);
            }
            println!();
        }
    }
    // Coefficients of the quadratic level set against the exact ones.
    let ellipsoid = Ellipsoid::new([0.0; 3], [1.0, 0.7, 0.5])?;
    println!("\nellipsoid (1, 0.7, 0.5): max |c − c_exact| / max |c_exact| of the Bernstein coefficients");
    print!("| p |");
    for h in sizes {
        print!(" equispaced h = {h} | Chebyshev h = {h} |");
    }
    println!();
    println!("|---|{}", "---|---|".repeat(sizes.len()));
    for p in [2, 4, 8, 12, 16, 20, 24, 28, MAX_DEGREE] {
        print!("| {p} |");
        for h in sizes {
            let lo: [f64; 3] = std::array::from_fn(|a| [0.6, 0.485, 0.2][a] - 0.4 * h);
            let hi: [f64; 3] = std::array::from_fn(|a| lo[a] + h);
            let exact = elevate(&ellipsoid.restrict(lo, hi, 2)?, p);
            let scale = exact.coeffs().iter().fold(0.0f64, |m, c| m.max(c.abs()));
            let old = Bernstein::interpolate(3, &[p; 3], |xi| {
                ellipsoid.value(std::array::from_fn(|a| lo[a] + xi[a] * (hi[a] - lo[a])))
            })?;
            let new = ellipsoid.restrict(lo, hi, p)?;
            let deviation = |b: &Bernstein| {
                b.coeffs()
                    .iter()
                    .zip(exact.coeffs())
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
                    / scale
            };
            print!(" {:.1e} | {:.1e} |", deviation(&old), deviation(&new));
        }
        println!();
    }
    Ok(())
}

/// Degree elevation of a 3-D polynomial to degree `p` on every axis, one degree at a time:
/// c'_i = (i/(q+1)) c_{i−1} + (1 − i/(q+1)) c_i (convex combinations, exact to round-off).
fn elevate(b: &Bernstein, p: usize) -> Bernstein {
    let mut degree = b.degree();
    let mut c = b.coeffs().to_vec();
    let strides = |d: [usize; 3]| [1, d[0] + 1, (d[0] + 1) * (d[1] + 1)];
    for axis in 0..3 {
        while degree[axis] < p {
            let q = degree[axis];
            let mut next = degree;
            next[axis] = q + 1;
            let (old, new) = (strides(degree), strides(next));
            let mut out = vec![0.0; (next[0] + 1) * (next[1] + 1) * (next[2] + 1)];
            for i2 in 0..=next[2] {
                for i1 in 0..=next[1] {
                    for i0 in 0..=next[0] {
                        let idx = [i0, i1, i2];
                        let at = |j: usize| {
                            let mut m = idx;
                            m[axis] = j;
                            c[m[0] * old[0] + m[1] * old[1] + m[2] * old[2]]
                        };
                        let i = idx[axis];
                        let t = i as f64 / (q + 1) as f64;
                        out[idx[0] * new[0] + idx[1] * new[1] + idx[2] * new[2]] = if i == 0 {
                            at(0)
                        } else if i == q + 1 {
                            at(q)
                        } else {
                            t * at(i - 1) + (1.0 - t) * at(i)
                        };
                    }
                }
            }
            c = out;
            degree = next;
        }
    }
    // Same shape and finite coefficients as the input: cannot fail.
    Bernstein::new(3, &[p; 3], c).unwrap_or_else(|_| b.clone())
}
