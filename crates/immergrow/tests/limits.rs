//! Sizes that no run could finish are errors at their key before validation allocates or
//! loops: a grid beyond `MAX_GRID_NODES`, rules beyond `MAX_ORDER` points, and bodies or
//! growth fields whose checks would take more than `MAX_EVALUATIONS` evaluations. Each of
//! these scenes made validation (or the run's first rule) allocate terabytes and abort, or
//! run for hours, before the limits.

use immergrow::scene::limits::{MAX_EVALUATIONS, MAX_GRID_NODES, MAX_ORDER};
use immergrow::scene::{Purpose, Scene, SceneError, SceneErrorKind};
use std::time::{Duration, Instant};

const SYMMETRY: &str = "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n";

/// The error of `text` for `purpose`, which must come quickly.
#[track_caller]
fn rejected(text: &str, purpose: Purpose) -> SceneError {
    let start = Instant::now();
    let result = Scene::from_toml_str_for(text, "big.toml", purpose);
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?} to reject:\n{text}",
        start.elapsed()
    );
    match result {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[track_caller]
fn expect(e: &SceneError, key: &str, line: Option<u32>, text: &str) {
    assert_eq!(
        (e.kind, e.key.as_str(), e.line),
        (SceneErrorKind::InvalidValue, key, line),
        "{e}"
    );
    assert!(e.message.contains(text), "`{text}` not in: {e}");
}

#[test]
fn grids_beyond_the_node_limit_are_errors_at_mesh_cells() {
    assert_eq!(MAX_GRID_NODES, 1 << 24);
    for (cells, degree) in [
        ("[100000, 100000, 100000]", 1),
        ("[1, 1, 1099511627776]", 1),
        ("[18446744073709551615, 18446744073709551615, 18446744073709551615]", 3),
        // Just beyond: 257 x 256 x 256 nodes of Q1, 257³ of Q2.
        ("[256, 255, 255]", 1),
        ("[128, 128, 128]", 2),
    ] {
        for purpose in [Purpose::Run, Purpose::Geometry] {
            let text = format!("{SYMMETRY}[mesh]\ncells = {cells}\ndegree = {degree}\n");
            let e = rejected(&text, purpose);
            expect(&e, "mesh.cells", Some(4), "16777216 (2^24)");
            assert_eq!(e.value.as_deref(), Some(cells), "{e}");
        }
    }
}

#[test]
fn rule_orders_beyond_the_limit_are_errors() {
    for method in ["saye", "octree", "indicator"] {
        for order in [MAX_ORDER + 1, 1_000_000_000] {
            let e = rejected(
                &format!("{SYMMETRY}[quadrature]\nmethod = \"{method}\"\norder = {order}\n"),
                Purpose::Geometry,
            );
            expect(&e, "quadrature.order", Some(5), "at most 32 Gauss points");
        }
    }
    let e = rejected(
        &format!("{SYMMETRY}[geometry]\nlevelset = \"average\"\naverage_order = 100000\n"),
        Purpose::Run,
    );
    expect(&e, "geometry.average_order", Some(5), "at most 32 Gauss points");
    // At the limit both are accepted.
    Scene::from_toml_str(
        &format!("{SYMMETRY}[quadrature]\norder = {MAX_ORDER}\n[mesh]\ncells = [4, 4, 4]\n"),
        "ok.toml",
    )
    .unwrap();
}

#[test]
fn bodies_too_costly_to_build_are_errors_at_the_key_that_makes_them_so() {
    assert_eq!(MAX_EVALUATIONS, 1 << 32);
    // 2.6e5 cells of the exact level set at degree 31: 32³ points each.
    let e = rejected(
        &format!("{SYMMETRY}[mesh]\ncells = [64, 64, 64]\n[geometry]\nlevelset = \"exact\"\nexact_degree = 31\n"),
        Purpose::Geometry,
    );
    expect(&e, "geometry.exact_degree", Some(7), "units of work");
    assert!(
        e.message.contains("32^3 interpolation points") && e.message.contains("32^4"),
        "{e}"
    );
    // 2.6e5 cells x 32³ Gauss points of the average.
    let e = rejected(
        &format!("{SYMMETRY}[mesh]\ncells = [64, 64, 64]\n[geometry]\nlevelset = \"average\"\naverage_order = 32\n"),
        Purpose::Run,
    );
    expect(&e, "geometry.average_order", Some(7), "32^3 Gauss points");
    // The average's Gauss points cost their basis functions too: order 8 on 6e5 cells would
    // take some two minutes (it passed when only the level set's evaluations were counted).
    let e = rejected(
        &format!("{SYMMETRY}[mesh]\ncells = [10, 10000, 6]\n[geometry]\nlevelset = \"average\"\naverage_order = 8\n"),
        Purpose::Geometry,
    );
    expect(&e, "geometry.average_order", Some(7), "8 basis functions");
    // A union of 300 balls on 255³ Q1 cells (within the node limit): 300 shapes at 1.7e7 nodes.
    let parts = vec!["{ shape = \"sphere\", radius = 0.5 }"; 300].join(", ");
    let e = rejected(
        &format!("{SYMMETRY}[mesh]\ncells = [255, 255, 255]\n[geometry]\nshape = \"union\"\nparts = [{parts}]\n"),
        Purpose::Geometry,
    );
    expect(&e, "mesh.cells", Some(4), "300 shape(s)");
    // The conversion to Bernstein form counts: 1331 cells at degree 31 would take some 19 s.
    let e = rejected(
        &format!("{SYMMETRY}[mesh]\ncells = [11, 11, 11]\n[geometry]\nlevelset = \"exact\"\nexact_degree = 31\n"),
        Purpose::Geometry,
    );
    expect(&e, "geometry.exact_degree", Some(7), "to convert them");
    // Fewer cells pass.
    Scene::from_toml_str(
        &format!("{SYMMETRY}[mesh]\ncells = [3, 3, 3]\n[geometry]\nlevelset = \"exact\"\nexact_degree = 31\n"),
        "ok.toml",
    )
    .unwrap();
}

#[test]
fn growth_checks_too_costly_to_make_are_errors() {
    // theta mentions t, so it is checked at every load step.
    let e = rejected(
        &format!("{SYMMETRY}[growth]\ntheta = \"1 + 0.3*t*r\"\n[solver]\nload_steps = 1000000000000\n"),
        Purpose::Run,
    );
    expect(
        &e,
        "solver.load_steps",
        Some(6),
        "at each of the 1000000000000 load steps",
    );
    // Without t one evaluation per node, but 600 000 operations each on 48³ cells.
    let theta = format!("1{}", " + 0*r".repeat(150_000));
    let e = rejected(
        &format!("{SYMMETRY}[mesh]\ncells = [48, 48, 48]\n[growth]\ntheta = \"{theta}\"\n"),
        Purpose::Run,
    );
    expect(&e, "growth.theta", Some(6), "operations of the expression");
    // Many load steps with a theta of x alone are cheap: it is checked once.
    Scene::from_toml_str(
        &format!("{SYMMETRY}[growth]\ntheta = \"1 + 0.3*r\"\n[solver]\nload_steps = 1000000000000\n"),
        "ok.toml",
    )
    .unwrap();
    // The growth field is no concern of the geometry.
    Scene::from_toml_str_for(
        &format!("{SYMMETRY}[growth]\ntheta = \"1 + 0.3*t*r\"\n[solver]\nload_steps = 1000000000000\n"),
        "ok.toml",
        Purpose::Geometry,
    )
    .unwrap();
}
