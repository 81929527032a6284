//! Scene files: the examples parse and validate, defaults are the documented ones, scenes
//! round-trip through TOML, every bad scene gives one error naming its key and line, the
//! builders give the expected geometry, and the `immergrow` program's check, quadrature and
//! usage paths behave.

use immergrow::geometry::image::{write_nifti, VoxelImage};
use immergrow::geometry::LevelSet;
use immergrow::mesh::BoxFace;
use immergrow::scene::{
    BodyLevelSet, DirichletMethod, EnergyConvention, Growth, GrowthKind, LevelSetMethod, LinearMethod, Material,
    MaterialModel, Quadrature, Scene, SceneError, SceneErrorKind, Shape, Stabilization,
};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

const SYMMETRY: &str = "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n";

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes")
}

fn example_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(examples_dir())
        .expect("examples/scenes exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// A fresh scratch directory for this test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("immergrow-scenes-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

fn parse(text: &str) -> Scene {
    Scene::from_toml_str(text, "test.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The error of a bad scene; checks that it is located and that its message names the key.
fn error(text: &str) -> SceneError {
    match Scene::from_toml_str(text, "bad.toml") {
        Ok(_) => panic!("the scene was accepted:\n{text}"),
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.starts_with("bad.toml"), "{shown}");
            assert!(shown.contains(&e.key), "{shown}");
            e
        }
    }
}

/// Asserts the key, kind, line and part of the message of an error.
#[track_caller]
fn expect(e: &SceneError, kind: SceneErrorKind, key: &str, line: u32, text: &str) {
    assert_eq!(e.kind, kind, "{e}");
    assert_eq!(e.key, key, "{e}");
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.column.is_some(), "{e}");
    assert!(e.to_string().contains(text), "`{text}` not in: {e}");
}

#[test]
fn every_example_scene_parses_and_validates() {
    let files = example_files();
    assert!(files.len() >= 4, "{files:?}");
    for file in files {
        let scene = Scene::from_path(&file).unwrap_or_else(|e| panic!("{e}"));
        let census = scene.census().unwrap_or_else(|e| panic!("{e}"));
        assert!(census.active_cells() > 0 && census.cut_cells > 0, "{}", file.display());
        assert!(census.constrained_dofs > 0, "{}", file.display());
    }
}

#[test]
fn sphere_benchmark_is_the_papers_scene() {
    let scene = Scene::from_path(&examples_dir().join("sphere_benchmark.toml")).unwrap();
    assert_eq!(scene.mesh.min, [0.0; 3]);
    assert_eq!(scene.mesh.max, [1.25; 3]);
    assert_eq!((scene.mesh.cells, scene.mesh.degree), ([8; 3], 1));
    assert_eq!(
        scene.geometry.shape,
        Shape::Sphere {
            center: [0.0; 3],
            radius: 1.0
        }
    );
    assert_eq!(
        scene.material.model,
        MaterialModel::NeoHookean { lambda: 10.0, mu: 1.0 }
    );
    assert_eq!(scene.material.energy, EnergyConvention::PerReferenceVolume);
    assert_eq!(scene.growth.theta.source(), "1 + 0.3*r");
    assert_eq!(
        scene.boundary.symmetry,
        vec![BoxFace::Min(0), BoxFace::Min(1), BoxFace::Min(2)]
    );
    assert_eq!(scene.stabilization, Stabilization::GhostPenalty { gamma: 0.1 });
    assert_eq!(scene.solver.load_steps, 2);
    // The counts of docs/geometry.md and docs/benchmarks.md: 97 cut cells, 969 unknowns.
    let census = scene.census().unwrap();
    assert_eq!((census.cut_cells, census.dofs), (97, 969));
}

#[test]
fn a_minimal_scene_takes_the_documented_defaults() {
    let scene = parse(SYMMETRY);
    assert_eq!(scene.mesh.min, [0.0; 3]);
    assert_eq!(scene.mesh.max, [1.25; 3]);
    assert_eq!(scene.mesh.cells, [8; 3]);
    assert_eq!(scene.mesh.degree, 1);
    assert_eq!(scene.geometry.levelset, LevelSetMethod::Nodal);
    assert_eq!(scene.geometry.average_order, 4);
    assert_eq!(scene.geometry.exact_degree, 4);
    assert_eq!(
        scene.geometry.shape,
        Shape::Sphere {
            center: [0.0; 3],
            radius: 1.0
        }
    );
    // Q1 without surface terms: degree + 1 points per segment.
    assert_eq!(scene.quadrature, Quadrature::Saye { order: 2 });
    assert_eq!(scene.mesh.dilatation, immergrow::scene::DilatationMethod::Auto);
    // λ/μ = 10: the projected dilatation.
    assert_eq!(scene.dilatation(), immergrow::solver::Dilatation::Projected);
    assert_eq!(scene.material, Material::default());
    assert_eq!(
        scene.material.model,
        MaterialModel::NeoHookean { lambda: 10.0, mu: 1.0 }
    );
    assert_eq!(scene.growth, Growth::default());
    assert_eq!(scene.growth.kind, GrowthKind::Isotropic);
    assert_eq!(scene.growth.theta.source(), "1 + 0.3*r");
    assert!(scene.boundary.fixed.is_empty() && scene.boundary.surface.is_none());
    assert_eq!(scene.stabilization, Stabilization::GhostPenalty { gamma: 0.1 });
    assert_eq!(scene.solver.load_steps, 1);
    assert_eq!(scene.solver.tolerance, 1e-10);
    assert_eq!(scene.solver.max_iterations, 25);
    assert_eq!(scene.solver.linear, LinearMethod::Auto);
    assert!(scene.solver.reuse_factor);
    assert_eq!(scene.solver.factor_precision, immergrow::scene::FactorPrecision::Single);
    assert_eq!(scene.output.dir, PathBuf::from("out"));
    assert!(scene.output.vtk && scene.output.probes.is_empty());
    // Defaults of the other variants.
    let s = parse(&format!("[quadrature]\nmethod = \"octree\"\n{SYMMETRY}"));
    assert_eq!(s.quadrature, Quadrature::Octree { depth: 3, order: 2 });
    // Q3 with a surface condition: degree + 2; Q3 at λ/μ = 10: pointwise.
    let s = parse(&format!("[mesh]\ndegree = 3\n{SYMMETRY}[boundary.surface]\n"));
    assert_eq!(s.quadrature, Quadrature::Saye { order: 5 });
    assert_eq!(s.dilatation(), immergrow::solver::Dilatation::Pointwise);
    let s = parse(&format!("[stabilization]\nmethod = \"alpha\"\n{SYMMETRY}"));
    assert_eq!(s.stabilization, Stabilization::Alpha { alpha: 1e-6 });
    let s = parse(&format!("{SYMMETRY}[boundary.surface]\n"));
    let surface = s.boundary.surface.unwrap();
    assert_eq!((surface.method, surface.penalty), (DirichletMethod::Nitsche, 100.0));
    assert!(surface.displacement.iter().all(|u| u.eval([0.3, 0.2, 0.1], 1.0) == 0.0));
}

#[test]
fn scenes_round_trip_through_toml() {
    let mut scenes: Vec<Scene> = example_files().iter().map(|f| Scene::from_path(f).unwrap()).collect();
    scenes.push(parse(
        "[geometry]\nshape = \"torus\"\ncenter = [0.6, 0.6, 0.6]\nmajor_radius = 0.4\nminor_radius = 0.15\n\
         [growth]\nkind = \"fibre\"\nfibre = [0, 0, 1]\n\
         [boundary]\nfixed = [\"z_min\"]\n[boundary.surface]\nmethod = \"penalty\"\n\
         displacement = [\"0\", \"0.01*t*x\", \"0\"]\npenalty = 50\n\
         [stabilization]\nmethod = \"none\"\n[mesh]\nmin = [0, 0, 0.5]\n",
    ));
    scenes.push(parse(
        "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\npredictor = \"none\"\nlinear = \"cg\"\n",
    ));
    // [solver.petsc] is read with linear = "petsc", which needs the feature.
    if cfg!(feature = "petsc") {
        scenes.push(parse(
            "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nlinear = \"petsc\"\n[solver.petsc]\npreconditioner = \"hypre\"\nrtol = 1e-8\n\
             [solver.petsc.options]\npc_gamg_threshold = 0.02\nksp_monitor = true\nksp_type = \"gmres\"\n",
        ));
    }
    for scene in scenes {
        let text = scene.to_toml_string().unwrap();
        let again = Scene::from_toml_str(&text, "again.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(again, scene, "{text}");
    }
}

#[test]
fn petsc_settings_are_checked() {
    let petsc = "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nlinear = \"petsc\"\n";
    let options =
        format!("{petsc}[solver.petsc]\n[solver.petsc.options]\npc_gamg_threshold = 0.02\nksp_monitor = true\n");
    if cfg!(feature = "petsc") {
        let s = parse(&options);
        assert_eq!(s.solver.petsc.options["pc_gamg_threshold"], "2e-2");
        assert_eq!(s.solver.petsc.options["ksp_monitor"], "true");
    } else {
        // Valid settings: the only error is the missing feature.
        let e = error(&options);
        expect(&e, SceneErrorKind::InvalidValue, "solver.linear", 4, "`petsc` feature");
    }
    let e = error(&format!("{petsc}[solver.petsc]\nrtol = 2.0\n"));
    expect(&e, SceneErrorKind::InvalidValue, "solver.petsc.rtol", 6, "(0, 1)");
    let e = error(&format!("{petsc}[solver.petsc]\nsmoother = \"sor\"\n"));
    expect(
        &e,
        SceneErrorKind::UnknownKey,
        "solver.petsc.smoother",
        6,
        "unknown field",
    );
    let e = error(&format!("{petsc}[solver.petsc.options]\n\"-pc_type\" = \"lu\"\n"));
    expect(
        &e,
        SceneErrorKind::InvalidValue,
        "solver.petsc.options.-pc_type",
        6,
        "leading '-'",
    );
}

#[test]
fn unknown_keys_are_errors_at_the_key() {
    let e = error("[mesh]\ncells = [8, 8, 8]\ncel = 3\n");
    expect(&e, SceneErrorKind::UnknownKey, "mesh.cel", 3, "unknown field `cel`");
    let e = error("[meshes]\ncells = [8, 8, 8]\n");
    expect(&e, SceneErrorKind::UnknownKey, "meshes", 1, "unknown field `meshes`");
    // Inside a shape table of a CSG part.
    let e = error(
        "[geometry]\nshape = \"union\"\nparts = [\n  { shape = \"sphere\", radius = 1.0 },\n  \
         { shape = \"box\", min = [0, 0, 0], max = [1, 1, 1], colour = \"red\" },\n]\n",
    );
    expect(
        &e,
        SceneErrorKind::UnknownKey,
        "geometry.parts[1].colour",
        5,
        "unknown field `colour`",
    );
    // A key of another shape.
    let e = error("[geometry]\nshape = \"sphere\"\nsemi_axes = [1, 1, 1]\n");
    expect(
        &e,
        SceneErrorKind::UnknownKey,
        "geometry.semi_axes",
        3,
        "does not apply to shape `sphere` (its keys: center, radius)",
    );
    // A key of another variant elsewhere.
    let e = error("[quadrature]\nmethod = \"saye\"\ndepth = 3\n");
    expect(&e, SceneErrorKind::UnknownKey, "quadrature.depth", 3, "octree");
    let e = error("[material]\nmodel = \"neo_hookean\"\nkappa = 3\n");
    expect(&e, SceneErrorKind::UnknownKey, "material.kappa", 3, "neo_hookean");
    let e = error("[geometry]\nshape = \"union\"\nparts = [{ shape = \"sphere\", levelset = \"exact\" }]\n");
    expect(
        &e,
        SceneErrorKind::UnknownKey,
        "geometry.parts[0].levelset",
        3,
        "not of a part",
    );
}

#[test]
fn wrong_types_name_the_key_and_the_value() {
    let e = error("[geometry]\nradius = \"one\"\n");
    expect(&e, SceneErrorKind::WrongType, "geometry.radius", 2, "invalid type");
    assert_eq!(e.value.as_deref(), Some("\"one\""));
    let e = error("[mesh]\ncells = [8, 8]\n");
    expect(&e, SceneErrorKind::WrongType, "mesh.cells", 2, "length 2");
    let e = error("[mesh]\ncells = [8, -8, 8]\n");
    expect(&e, SceneErrorKind::WrongType, "mesh.cells[1]", 2, "-8");
    let e = error("[geometry]\nshape = \"cube\"\n");
    expect(
        &e,
        SceneErrorKind::WrongType,
        "geometry.shape",
        2,
        "unknown variant `cube`",
    );
    let e = error("[mesh]\ndilatation = \"mean\"\n");
    expect(
        &e,
        SceneErrorKind::WrongType,
        "mesh.dilatation",
        2,
        "unknown variant `mean`",
    );
    let e = error("[output]\nprobes = [[1, 0, 0], [0.5, 0.5]]\n");
    expect(&e, SceneErrorKind::WrongType, "output.probes[1]", 2, "length 2");
    let e = error("geometry = 5\n");
    expect(&e, SceneErrorKind::WrongType, "geometry", 1, "expected a table");
    let e = error("[solver]\nload_steps = 2.5\n");
    expect(
        &e,
        SceneErrorKind::WrongType,
        "solver.load_steps",
        2,
        "expected a non-negative integer",
    );
    let e = error("[output]\nvtk = \"yes\"\n");
    expect(&e, SceneErrorKind::WrongType, "output.vtk", 2, "expected true or false");
}

#[test]
fn syntax_errors_give_the_line() {
    let e = error("[mesh]\ncells = [8, 8, 8]\n[geometry]\nradius = \n");
    assert_eq!((e.kind, e.line), (SceneErrorKind::Syntax, Some(4)), "{e}");
    assert!(
        e.message.starts_with("invalid TOML") && e.message.ends_with("in `radius =`"),
        "{e}"
    );
    let e = error("[mesh]\ndegree = 1\n[mesh]\ndegree = 2\n");
    assert_eq!((e.kind, e.line), (SceneErrorKind::Syntax, Some(3)), "{e}");
    assert!(e.message.contains("duplicate key"), "{e}");
}

#[test]
fn out_of_range_values_name_their_key() {
    let cases: &[(&str, &str, u32, &str)] = &[
        ("[geometry]\nradius = -1.0\n", "geometry.radius", 2, "geometry.radius = -1: the radius must be a positive number"),
        (
            "[geometry]\nshape = \"union\"\nparts = [\n { shape = \"sphere\" },\n { shape = \"sphere\", radius = 0 },\n]\n",
            "geometry.parts[1].radius",
            5,
            "positive",
        ),
        ("[geometry]\nshape = \"ellipsoid\"\nsemi_axes = [1, 0, 1]\n", "geometry.semi_axes", 3, "semi-axis"),
        ("[geometry]\nshape = \"box\"\nmin = [0, 0, 0]\nmax = [1, 0, 1]\n", "geometry.max", 4, "axis 1"),
        ("[geometry]\nshape = \"plane\"\nnormal = [0, 0, 0]\n", "geometry.normal", 3, "zero vector"),
        (
            "[geometry]\nshape = \"torus\"\nmajor_radius = 0.2\nminor_radius = 0.3\n",
            "geometry.minor_radius",
            4,
            "below the major radius",
        ),
        ("[geometry]\nshape = \"difference\"\nparts = [{ shape = \"sphere\" }]\n", "geometry.parts", 3, "at least 2"),
        ("[mesh]\nmin = [0, 0, 0]\nmax = [1, 0, 1]\n", "mesh.max", 3, "on axis y"),
        ("[mesh]\ncells = [8, 0, 8]\n", "mesh.cells", 2, "at least 1 cell"),
        ("[mesh]\ndegree = 4\n", "mesh.degree", 2, "1 (Q1), 2 (Q2) or 3 (Q3)"),
        ("[quadrature]\norder = 0\n", "quadrature.order", 2, "at least 1"),
        ("[quadrature]\nmethod = \"octree\"\ndepth = 20\n", "quadrature.depth", 3, "exceeds the maximum"),
        ("[material]\nlambda = -1\n", "material.lambda", 2, "≥ 0"),
        ("[material]\nmu = 0.0\n", "material.mu", 2, "positive"),
        ("[material]\nmodel = \"nearly_incompressible\"\nkappa = -5\n", "material.kappa", 3, "positive"),
        ("[growth]\nkind = \"fibre\"\nfibre = [0, 0, 0]\n", "growth.fibre", 3, "zero vector"),
        ("[growth]\ntheta = \"1 - 2*r\"\n", "growth.theta", 2, "theta must be positive"),
        ("[stabilization]\ngamma = -0.1\n", "stabilization.gamma", 2, "positive"),
        ("[stabilization]\nmethod = \"alpha\"\nalpha = 2\n", "stabilization.alpha", 3, "between 0 and 1"),
        ("[solver]\nload_steps = 0\n", "solver.load_steps", 2, "at least 1 load step"),
        ("[solver]\ntolerance = 0.0\n", "solver.tolerance", 2, "positive"),
        ("[solver]\nmax_iterations = 0\n", "solver.max_iterations", 2, "at least 1"),
        ("[output]\nprobes = [[0.5, 0.5, 0.5], [2, 0, 0]]\n", "output.probes[1]", 2, "outside the mesh box"),
        ("[boundary.surface]\npenalty = 0\n", "boundary.surface.penalty", 2, "positive"),
    ];
    for (body, key, line, text) in cases {
        // Symmetry planes first, so that the line numbers of `body` shift by two.
        let text_with_bc = format!("{SYMMETRY}{body}");
        let e = error(&text_with_bc);
        expect(&e, SceneErrorKind::InvalidValue, key, line + 2, text);
    }
}

#[test]
fn missing_required_keys_point_at_their_table() {
    let e = error("[geometry]\nshape = \"ellipsoid\"\ncenter = [0, 0, 0]\n");
    expect(
        &e,
        SceneErrorKind::MissingKey,
        "geometry.semi_axes",
        1,
        "needs `semi_axes`",
    );
    let e = error("[geometry]\nshape = \"union\"\nparts = [{ radius = 1 }]\n");
    expect(
        &e,
        SceneErrorKind::MissingKey,
        "geometry.parts[0].shape",
        3,
        "needs a `shape`",
    );
    let e = error("[material]\nmodel = \"nearly_incompressible\"\n");
    expect(&e, SceneErrorKind::MissingKey, "material.kappa", 1, "kappa");
    let e = error("[growth]\nkind = \"fibre\"\n");
    expect(&e, SceneErrorKind::MissingKey, "growth.fibre", 1, "fibre");
}

#[test]
fn a_body_outside_the_box_is_an_error_at_its_centre() {
    let e = error(&format!(
        "{SYMMETRY}[geometry]\nshape = \"sphere\"\ncenter = [5, 5, 5]\nradius = 1\n"
    ));
    expect(
        &e,
        SceneErrorKind::Geometry,
        "geometry.center",
        5,
        "outside the mesh box",
    );
    assert_eq!(e.value.as_deref(), Some("[5, 5, 5]"));
}

#[test]
fn an_empty_body_is_an_error() {
    // Disjoint parts of an intersection: empty by their extents.
    let e = error(&format!(
        "{SYMMETRY}[geometry]\nshape = \"intersection\"\nparts = [\n {{ shape = \"sphere\", radius = 0.4 }},\n \
         {{ shape = \"sphere\", center = [1, 1, 1], radius = 0.4 }},\n]\n"
    ));
    expect(&e, SceneErrorKind::Geometry, "geometry.parts", 5, "the body is empty");
    // A ball with a larger ball removed: empty on the mesh.
    let e = error(&format!(
        "{SYMMETRY}[geometry]\nshape = \"difference\"\nparts = [\n {{ shape = \"sphere\", radius = 0.5 }},\n \
         {{ shape = \"sphere\", radius = 1.0 }},\n]\n"
    ));
    expect(&e, SceneErrorKind::Geometry, "geometry", 3, "no cell is inside or cut");
}

#[test]
fn an_unparsable_expression_points_at_the_character() {
    let e = error("[growth]\ntheta = \"1 + * r\"\n");
    expect(&e, SceneErrorKind::Expression, "growth.theta", 2, "column 5");
    // Column of the `*` in the file: `theta = "1 + * r"` has it at column 14.
    assert_eq!(e.column, Some(14), "{e}");
    let e = error(&format!(
        "{SYMMETRY}[boundary.surface]\ndisplacement = [\"0\", \"sin(x\", \"0\"]\n"
    ));
    expect(
        &e,
        SceneErrorKind::Expression,
        "boundary.surface.displacement[1]",
        4,
        "missing `)`",
    );
    let e = error("[growth]\ntheta = \"1 + 0.3*rho\"\n");
    expect(&e, SceneErrorKind::Expression, "growth.theta", 2, "unknown name `rho`");
}

#[test]
fn bad_face_names_are_errors_at_the_list_entry() {
    let e = error("[boundary]\nsymmetry = [\"x_min\", \"w_max\", \"z_min\"]\n");
    expect(
        &e,
        SceneErrorKind::InvalidValue,
        "boundary.symmetry[1]",
        2,
        "unknown box face name \"w_max\"",
    );
    assert_eq!(e.column, Some(22), "{e}");
    let e = error("[boundary]\nfixed = [\"x_min\", \"x_min\"]\n");
    expect(&e, SceneErrorKind::InvalidValue, "boundary.fixed[1]", 2, "listed twice");
}

#[test]
fn boundary_conditions_must_hold_the_body() {
    // x_max does not touch the eighth ball.
    let e = error("[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\", \"x_max\"]\n");
    expect(
        &e,
        SceneErrorKind::InvalidValue,
        "boundary.symmetry[3]",
        2,
        "does not touch the body",
    );
    // A face next to cut cells that the body does not reach: the torus spans z = 0.45..0.75.
    let e = error(
        "[mesh]\nmin = [0, 0, 0.4]\n[geometry]\nshape = \"torus\"\ncenter = [0.6, 0.6, 0.6]\nmajor_radius = 0.4\n\
         minor_radius = 0.15\n[boundary]\nfixed = [\"z_min\"]\n",
    );
    expect(
        &e,
        SceneErrorKind::InvalidValue,
        "boundary.fixed[0]",
        9,
        "z_min does not touch the body",
    );
    // Two symmetry planes leave the translation along z free.
    let e = error("[boundary]\nsymmetry = [\"x_min\", \"y_min\"]\n");
    expect(&e, SceneErrorKind::InvalidValue, "boundary.symmetry", 2, "normal to z");
    // No condition at all: reported at the [boundary] section even if it is not written.
    let e = Scene::from_toml_str("[mesh]\ncells = [4, 4, 4]\n", "bad.toml").unwrap_err();
    assert_eq!((e.key.as_str(), e.line), ("boundary.symmetry", None), "{e}");
    assert!(e.message.contains("free to move rigidly"), "{e}");
    // A fixed face or a surface condition is enough.
    parse("[boundary]\nfixed = [\"x_min\"]\n");
    parse("[boundary.surface]\nmethod = \"penalty\"\n");
    // The indicator rule has no surface rule for [boundary.surface].
    let e = error("[quadrature]\nmethod = \"indicator\"\n[boundary.surface]\n");
    expect(
        &e,
        SceneErrorKind::InvalidValue,
        "quadrature.method",
        2,
        "no surface rule",
    );
}

/// Writes a 24³ image of a ball of radius 0.6 about the origin (gray 1 inside, 0 outside)
/// with voxels of 0.05 and returns its path.
fn write_ball_image(dir: &Path) -> PathBuf {
    let image = VoxelImage::from_fn([24; 3], [0.05; 3], [0.025; 3], |x| {
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        if r < 0.6 {
            1.0
        } else {
            0.0
        }
    })
    .unwrap();
    let path = dir.join("ball.nii.gz");
    write_nifti(&path, &image).unwrap();
    path
}

#[test]
fn image_scenes_read_their_file_relative_to_the_scene() {
    let dir = scratch("image");
    write_ball_image(&dir);
    for levelset in ["nodal", "average"] {
        let scene_path = dir.join(format!("image_{levelset}.toml"));
        std::fs::write(
            &scene_path,
            format!(
                "[mesh]\nmax = [1.2, 1.2, 1.2]\ncells = [12, 12, 12]\n[geometry]\nshape = \"image\"\n\
                 path = \"ball.nii.gz\"\nthreshold = 0.5\nlevelset = \"{levelset}\"\n{SYMMETRY}"
            ),
        )
        .unwrap();
        let scene = Scene::from_path(&scene_path).unwrap_or_else(|e| panic!("{e}"));
        let f = scene.level_set().unwrap();
        assert!(f.value([0.1, 0.1, 0.1]) > 0.0 && f.value([1.0, 1.0, 1.0]) < 0.0);
        let rules = scene.cell_rules().unwrap();
        let exact = PI * 0.6f64.powi(3) / 6.0;
        let volume = rules.total_volume();
        assert!(
            (volume - exact).abs() < 0.1 * exact,
            "{levelset}: {volume} against {exact}"
        );
    }
    // A missing image is an error at its path.
    let scene_path = dir.join("missing.toml");
    std::fs::write(
        &scene_path,
        format!("{SYMMETRY}[geometry]\nshape = \"image\"\npath = \"nothing.nii\"\nthreshold = 0.5\n"),
    )
    .unwrap();
    let e = Scene::from_path(&scene_path).unwrap_err();
    expect(&e, SceneErrorKind::Image, "geometry.path", 5, "does not exist");
    assert_eq!(e.file, scene_path.display().to_string());
    // A file that is not an image.
    std::fs::write(dir.join("nothing.nii"), b"not an image").unwrap();
    let e = Scene::from_path(&scene_path).unwrap_err();
    expect(&e, SceneErrorKind::Image, "geometry.path", 5, "cannot read the image");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_scene_file_is_an_io_error() {
    let e = Scene::from_path(Path::new("/nonexistent/scene.toml")).unwrap_err();
    assert_eq!((e.kind, e.line), (SceneErrorKind::Io, None));
    assert!(e.to_string().starts_with("/nonexistent/scene.toml: cannot read"), "{e}");
}

#[test]
fn builders_give_the_body_and_its_rules() {
    let scene = Scene::from_path(&examples_dir().join("sphere_q2.toml")).unwrap();
    assert!(matches!(scene.discrete_level_set().unwrap(), BodyLevelSet::Discrete(_)));
    assert_eq!(scene.quadrature().unwrap().name(), "saye(q=4)");
    let options = scene.rule_options();
    assert_eq!(
        (options.geometry_degree, options.interior_order, options.surface),
        (2, 3, false)
    );
    let rules = scene.cell_rules().unwrap();
    assert!(
        (rules.total_volume() - PI / 6.0).abs() < 1e-3,
        "{}",
        rules.total_volume()
    );
    assert!(!rules.has_surface());
    // With the exact level set and surface rules: close to the exact volume and area.
    let mut exact = scene.clone();
    exact.geometry.levelset = LevelSetMethod::Exact;
    exact.geometry.exact_degree = 6;
    exact.validate().unwrap();
    assert!(matches!(exact.discrete_level_set().unwrap(), BodyLevelSet::Exact(_)));
    let saye = exact.quadrature().unwrap();
    let rules = exact.cell_rules_with(saye.as_ref(), true).unwrap();
    assert!(
        (rules.total_volume() - PI / 6.0).abs() < 1e-6,
        "{}",
        rules.total_volume()
    );
    assert!((rules.total_area() - PI / 2.0).abs() < 1e-5, "{}", rules.total_area());
    // A changed scene is validated again, with the error keyed but not located.
    let mut bad = scene.clone();
    bad.mesh.degree = 5;
    let e = bad.validate().unwrap_err();
    assert_eq!((e.key.as_str(), e.value.as_deref()), ("mesh.degree", Some("5")));
}

#[test]
fn theta_is_ramped_unless_it_mentions_t() {
    let ramped = parse(&format!("[growth]\ntheta = \"1 + 0.3*r\"\n{SYMMETRY}"));
    assert!((ramped.growth.theta_at([1.0, 0.0, 0.0], 0.5) - 1.15).abs() < 1e-15);
    assert_eq!(ramped.growth.theta_at([1.0, 0.0, 0.0], 0.0), 1.0);
    let explicit = parse(&format!("[growth]\ntheta = \"1 + 0.3*t^2*r\"\n{SYMMETRY}"));
    assert!((explicit.growth.theta_at([1.0, 0.0, 0.0], 0.5) - 1.075).abs() < 1e-15);
}

fn program(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_immergrow"))
        .args(args)
        .output()
        .expect("the immergrow program runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn program_check_prints_a_summary_or_the_error() {
    let benchmark = examples_dir().join("sphere_benchmark.toml");
    let (code, stdout, _) = program(&["check", benchmark.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}");
    assert!(stdout.contains("97 cut") && stdout.contains("dofs: 969"), "{stdout}");
    assert_eq!(stdout.lines().last(), Some("ok"));

    let dir = scratch("check");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[geometry]\nradius = -2\n").unwrap();
    let (code, stdout, stderr) = program(&["check", bad.to_str().unwrap()]);
    // Bad input: exit status 2.
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        stderr.contains("bad.toml:2:10: geometry.radius = -2: the radius must be a positive number"),
        "{stderr}"
    );
    assert!(stdout.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn program_quadrature_prints_one_json_line() {
    let benchmark = examples_dir().join("sphere_benchmark.toml");
    let path = benchmark.to_str().unwrap();
    let (code, stdout, stderr) = program(&["quadrature", path, "--method", "saye", "--order", "4"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stdout.lines().count(), 1);
    let line: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let volume = line["volume"].as_f64().unwrap();
    let area = line["area"].as_f64().unwrap();
    assert!(
        (volume - PI / 6.0).abs() < 0.02 && (area - PI / 2.0).abs() < 0.05,
        "{line}"
    );
    assert_eq!(line["cut_cells"], 97);
    assert!(line["points"].as_u64().unwrap() > 97 && line["seconds"].as_f64().unwrap() >= 0.0);
    assert!(stdout.starts_with("{\"volume\":"), "{stdout}");

    let (code, stdout, _) = program(&["quadrature", path, "--method", "indicator"]);
    assert_eq!(code, 0);
    let line: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(line["area"].is_null(), "{line}");

    let (code, _, stderr) = program(&["quadrature", path, "--method", "saye", "--depth", "2"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--depth applies to the octree method only"), "{stderr}");
    let (code, _, stderr) = program(&["quadrature", path, "--method", "octree", "--depth", "99"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("quadrature.depth"), "{stderr}");
}

#[test]
fn program_usage_errors_print_the_usage() {
    for args in [
        &[][..],
        &["check"],
        &["frobnicate", "a.toml"],
        &["run", "a.toml", "--bogus", "1"],
    ] {
        let (code, stdout, stderr) = program(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains("Usage:") && stdout.is_empty(), "{args:?}: {stderr}");
    }
    let (code, stdout, _) = program(&["help"]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("Usage: immergrow <COMMAND>") && stdout.contains("quadrature"),
        "{stdout}"
    );
    // Help per subcommand, and the version.
    let (code, stdout, _) = program(&["run", "--help"]);
    assert_eq!(code, 0);
    for flag in ["--out <DIR>", "--resume", "<SCENE>"] {
        assert!(stdout.contains(flag), "{flag}: {stdout}");
    }
    let (code, stdout, _) = program(&["--version"]);
    assert_eq!(
        (code, stdout.trim()),
        (0, format!("immergrow {}", env!("CARGO_PKG_VERSION")).as_str())
    );
    // An unknown flag is named.
    let (_, _, stderr) = program(&["run", "a.toml", "--bogus", "1"]);
    assert!(stderr.contains("'--bogus'"), "{stderr}");
    // `run` validates the scene before running it: bad input, exit status 2.
    let (code, _, stderr) = program(&["run", "/nonexistent/scene.toml"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("cannot read the scene file"), "{stderr}");
}

#[test]
fn contact_scenes_parse_round_trip_and_name_their_errors() {
    let text = "[contact]\nmethod = \"augmented_lagrangian\"\npenalty = 50\ntolerance = 1e-6\nmax_updates = 7\n\
                [[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 1.1]\nnormal = [0, 0, -1]\n\
                [[contact.obstacles]]\nshape = \"ellipsoid\"\ncenter = [2, 0, 0]\nsemi_axes = [0.5, 0.5, 0.5]\n";
    let scene = parse(&format!("{text}{SYMMETRY}"));
    let c = scene.contact.as_ref().expect("contact");
    assert_eq!((c.penalty, c.tolerance, c.max_updates), (50.0, 1e-6, 7));
    assert_eq!(c.method_name(), "augmented_lagrangian");
    assert!(matches!(c.obstacles[0], Shape::Plane { point, .. } if point == [0.0, 0.0, 1.1]));
    assert!(scene.needs_surface());
    let obstacles = scene.obstacles().unwrap();
    // The plane's inside is z > 1.1: a point below is outside the obstacle (d > 0).
    assert!((obstacles[0].distance([0.0, 0.0, 1.0]) - 0.1).abs() < 1e-15);
    // Ellipsoid through its level set: d = −f < 0 at its centre.
    assert!(obstacles[1].distance([2.0, 0.0, 0.0]) < 0.0);
    let again = Scene::from_toml_str(&scene.to_toml_string().unwrap(), "again.toml").unwrap();
    assert_eq!(again, scene);
    // Defaults: penalty, β̂ = 100; no contact without [contact].
    let plain = parse(&format!(
        "[[contact.obstacles]]\nshape = \"sphere\"\ncenter = [0, 0, 3]\nradius = 1\n{SYMMETRY}"
    ));
    assert_eq!(plain.contact.as_ref().unwrap().penalty, 100.0);
    assert!(parse(SYMMETRY).contact.is_none());

    let e = error(&format!(concat!("[contact]\npenalty = 10\n", "{}"), SYMMETRY));
    expect(
        &e,
        SceneErrorKind::MissingKey,
        "contact.obstacles",
        1,
        "[[contact.obstacles]]",
    );
    let e = error(&format!(
        concat!(
            "[contact]\ntolerance = 1e-3\n[[contact.obstacles]]\nshape = \"plane\"\nnormal = [0, 0, 1]\n",
            "{}"
        ),
        SYMMETRY
    ));
    expect(
        &e,
        SceneErrorKind::UnknownKey,
        "contact.tolerance",
        2,
        "augmented_lagrangian",
    );
    let e = error(&format!(
        concat!(
            "[contact]\npenalty = -1\n[[contact.obstacles]]\nshape = \"plane\"\nnormal = [0, 0, 1]\n",
            "{}"
        ),
        SYMMETRY
    ));
    expect(&e, SceneErrorKind::InvalidValue, "contact.penalty", 2, "positive");
    let e = error(&format!(
        concat!(
            "[[contact.obstacles]]\nshape = \"plane\"\nnormal = [0, 0, 1]\ncolour = 1\n",
            "{}"
        ),
        SYMMETRY
    ));
    expect(
        &e,
        SceneErrorKind::UnknownKey,
        "contact.obstacles[0].colour",
        4,
        "unknown field `colour`",
    );
    let e = error(&format!(
        concat!("[[contact.obstacles]]\nshape = \"sphere\"\nradius = 0\n", "{}"),
        SYMMETRY
    ));
    expect(
        &e,
        SceneErrorKind::InvalidValue,
        "contact.obstacles[0].radius",
        3,
        "radius",
    );
    let e = error(&format!(
        concat!("[[contact.obstacles]]\nnormal = [0, 0, 1]\n", "{}"),
        SYMMETRY
    ));
    expect(&e, SceneErrorKind::MissingKey, "contact.obstacles[0].shape", 1, "shape");
    let e = error(&format!(
        concat!(
            "[quadrature]\nmethod = \"indicator\"\n[[contact.obstacles]]\nshape = \"plane\"\nnormal = [0, 0, 1]\n",
            "{}"
        ),
        SYMMETRY
    ));
    expect(&e, SceneErrorKind::InvalidValue, "quadrature.method", 2, "surface rule");
}

#[test]
fn stage_keys_are_checked() {
    let scene = parse(&format!(
        "[stages]\ntargets = [0.5, 1.0]\nmass = \"lumped\"\n{SYMMETRY}"
    ));
    assert_eq!(scene.stages.count, 2);
    assert_eq!(scene.stages.end_of(1), 0.5);
    let again = Scene::from_toml_str(&scene.to_toml_string().unwrap(), "again.toml").unwrap();
    assert_eq!(again, scene);
    let e = error(&format!("[stages]\ncount = 0\n{SYMMETRY}"));
    expect(&e, SceneErrorKind::InvalidValue, "stages.count", 2, "at least 1");
    let e = error(&format!("[stages]\ntargets = [0.5, 0.4, 1.0]\n{SYMMETRY}"));
    expect(&e, SceneErrorKind::InvalidValue, "stages.targets", 2, "increase");
    let e = error(&format!("[stages]\ntargets = [0.5, 0.9]\n{SYMMETRY}"));
    expect(&e, SceneErrorKind::InvalidValue, "stages.targets", 2, "end at 1");
    let e = error(&format!("[stages]\ncount = 3\ntargets = [0.5, 1.0]\n{SYMMETRY}"));
    expect(&e, SceneErrorKind::InvalidValue, "stages.count", 2, "disagrees");
}

#[test]
fn solver_keys_that_do_not_apply_are_errors_at_the_key() {
    // `reuse_factor` keeps the Cholesky factor of linear = "auto" only.
    for linear in ["lu", "cholesky", "cg"] {
        for value in ["true", "false"] {
            let e = error(&format!(
                "{SYMMETRY}[solver]\nlinear = \"{linear}\"\nreuse_factor = {value}\n"
            ));
            expect(
                &e,
                SceneErrorKind::UnknownKey,
                "solver.reuse_factor",
                5,
                "applies to linear = \"auto\" only",
            );
            assert_eq!(e.column, Some(1), "{e}");
        }
    }
    // `factor_precision` applies to the Cholesky factors of "auto" and "cholesky".
    for linear in ["lu", "cg"] {
        let e = error(&format!(
            "{SYMMETRY}[solver]\nlinear = \"{linear}\"\nfactor_precision = \"single\"\n"
        ));
        expect(
            &e,
            SceneErrorKind::UnknownKey,
            "solver.factor_precision",
            5,
            "applies to linear = \"auto\" or \"cholesky\" only",
        );
    }
    parse(&format!(
        "{SYMMETRY}[solver]\nlinear = \"cholesky\"\nfactor_precision = \"single\"\n"
    ));
    let s = parse(&format!(
        "{SYMMETRY}[solver]\nreuse_factor = true\nfactor_precision = \"single\"\n"
    ));
    assert!(s.solver.reuse_factor);
    // Defaults are fine with any solver.
    parse(&format!("{SYMMETRY}[solver]\nlinear = \"lu\"\n"));
}

#[test]
fn factor_keys_are_errors_where_nitsche_makes_auto_use_lu() {
    // Nitsche's method makes the tangent unsymmetric: "auto" then solves by LU, which keeps
    // no Cholesky factor, in f64.
    let nitsche = "[boundary.surface]\nmethod = \"nitsche\"\n";
    for (key, line) in [
        ("reuse_factor = true", "solver.reuse_factor"),
        ("factor_precision = \"single\"", "solver.factor_precision"),
    ] {
        let e = error(&format!("{nitsche}[solver]\n{key}\n"));
        expect(&e, SceneErrorKind::UnknownKey, line, 4, "not symmetric");
        assert!(e.message.contains("LU"), "{e}");
        // Nitsche is the default method of [boundary.surface].
        let e = error(&format!("[boundary.surface]\n[solver]\n{key}\n"));
        expect(&e, SceneErrorKind::UnknownKey, line, 3, "nitsche");
        // The penalty method keeps the tangent symmetric.
        parse(&format!("[boundary.surface]\nmethod = \"penalty\"\n[solver]\n{key}\n"));
    }
    // "cholesky" and "cg" need a symmetric tangent: an error at solver.linear with Nitsche (it
    // was accepted, and Cholesky factored one triangle of the unsymmetric tangent).
    for linear in ["cholesky", "cg"] {
        let e = error(&format!("{nitsche}[solver]\nlinear = \"{linear}\"\n"));
        expect(
            &e,
            SceneErrorKind::InvalidValue,
            "solver.linear",
            4,
            "needs a symmetric tangent",
        );
        parse(&format!(
            "[boundary.surface]\nmethod = \"penalty\"\n[solver]\nlinear = \"{linear}\"\n"
        ));
    }
}

#[test]
fn a_petsc_table_without_linear_petsc_is_an_error() {
    for linear in ["", "linear = \"auto\"\n", "linear = \"lu\"\n", "linear = \"cg\"\n"] {
        let e = error(&format!("{SYMMETRY}[solver]\n{linear}[solver.petsc]\nrtol = 1e-8\n"));
        let line = if linear.is_empty() { 4 } else { 5 };
        expect(
            &e,
            SceneErrorKind::UnknownKey,
            "solver.petsc",
            line,
            "applies to linear = \"petsc\" only",
        );
    }
    // Options alone make the table too.
    let e = error(&format!("{SYMMETRY}[solver.petsc.options]\nksp_type = \"gmres\"\n"));
    expect(&e, SceneErrorKind::UnknownKey, "solver.petsc", 3, "linear = \"petsc\"");
    // With linear = "petsc" the table's values are checked before the build is.
    let e = error(&format!(
        "{SYMMETRY}[solver]\nlinear = \"petsc\"\n[solver.petsc]\nrtol = 2.0\n"
    ));
    expect(&e, SceneErrorKind::InvalidValue, "solver.petsc.rtol", 6, "(0, 1)");
}

#[test]
fn a_projection_mass_without_a_second_stage_is_an_error() {
    for stages in [
        "mass = \"lumped\"\n",
        "count = 1\nmass = \"consistent\"\n",
        "targets = [1.0]\nmass = \"lumped\"\n",
    ] {
        let e = error(&format!("{SYMMETRY}[stages]\n{stages}"));
        let line = 3 + stages.lines().count() as u32;
        expect(
            &e,
            SceneErrorKind::UnknownKey,
            "stages.mass",
            line,
            "more than one stage",
        );
    }
    let s = parse(&format!("{SYMMETRY}[stages]\ncount = 2\nmass = \"lumped\"\n"));
    assert_eq!(s.stages.count, 2);
}

#[test]
fn scenes_whose_keys_do_not_all_apply_round_trip_through_toml() {
    // The writer leaves out what the reader would reject: the factor keys with "lu" or
    // with Nitsche, the PETSc table without "petsc", the mass with one stage.
    for text in [
        format!("{SYMMETRY}[solver]\nlinear = \"lu\"\n"),
        format!("{SYMMETRY}[solver]\nlinear = \"cholesky\"\nfactor_precision = \"single\"\n"),
        "[boundary.surface]\n[solver]\nlinear = \"auto\"\n".to_string(),
        format!("{SYMMETRY}[solver]\nreuse_factor = true\n[stages]\ncount = 2\nmass = \"lumped\"\n"),
    ] {
        let scene = parse(&text);
        let written = scene.to_toml_string().unwrap();
        let again = Scene::from_toml_str(&written, "again.toml").unwrap_or_else(|e| panic!("{e}\n{written}"));
        assert_eq!(again, scene, "{written}");
    }
}

/// A whole ball on 12³ cells, with no boundary condition: enough to measure its quadrature,
/// not to run (nothing stops a rigid motion).
const BODY_ONLY: &str = "[mesh]\nmin = [-1.2, -1.2, -1.2]\nmax = [1.2, 1.2, 1.2]\ncells = [12, 12, 12]\n\
                         [geometry]\nshape = \"sphere\"\nradius = 1.0\n";

#[test]
fn program_quadrature_measures_a_scene_of_mesh_and_body_only() {
    let dir = scratch("body-only");
    let path = dir.join("body.toml");
    std::fs::write(&path, BODY_ONLY).unwrap();
    let path = path.to_str().unwrap();
    let (code, stdout, stderr) = program(&["quadrature", path]);
    assert_eq!(code, 0, "{stderr}");
    let line: serde_json::Value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    let volume = line["volume"].as_f64().unwrap();
    let area = line["area"].as_f64().unwrap();
    // The nodal Q1 level set on cells of 0.2 shrinks the ball by a few percent.
    assert!((volume / (4.0 * PI / 3.0) - 1.0).abs() < 0.03, "{line}");
    assert!((area / (4.0 * PI) - 1.0).abs() < 0.03, "{line}");
    // `check` validates what a run needs, and a run needs the body held.
    let (code, stdout, stderr) = program(&["check", path]);
    assert_eq!(code, 2, "{stdout}");
    assert!(
        stderr.contains("boundary.symmetry") && stderr.contains("free to move rigidly"),
        "{stderr}"
    );
    // What `quadrature` uses is still checked: the body, the rule and its overrides.
    let (code, _, stderr) = program(&["quadrature", path, "--order", "0"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("quadrature.order"), "{stderr}");
    std::fs::write(
        dir.join("far.toml"),
        BODY_ONLY.replace("radius = 1.0", "center = [5, 5, 5]"),
    )
    .unwrap();
    let (code, _, stderr) = program(&["quadrature", dir.join("far.toml").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("outside the mesh box"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scene_read_for_its_geometry_checks_the_file_and_the_body_only() {
    use immergrow::scene::Purpose;
    let scene = Scene::from_toml_str_for(BODY_ONLY, "body.toml", Purpose::Geometry).unwrap_or_else(|e| panic!("{e}"));
    assert!(scene.census().unwrap().cut_cells > 0);
    // The same scene is not valid for a run, read or validated again.
    let e = Scene::from_toml_str(BODY_ONLY, "body.toml").unwrap_err();
    assert!(e.message.contains("free to move rigidly"), "{e}");
    let e = scene.validate().unwrap_err();
    assert_eq!(e.key, "boundary.symmetry", "{e}");
    assert!(scene.validate_for(Purpose::Geometry).is_ok());
    // Sections a geometry does not use are not validated for it...
    for unused in [
        "[material]\nmu = -1\n",
        "[growth]\ntheta = \"-1\"\n",
        "[solver]\nload_steps = 0\n",
        "[output]\nprobes = [[9, 9, 9]]\n",
        "[boundary]\nsymmetry = [\"x_max\"]\n",
        "[stages]\ncount = 0\n",
    ] {
        let text = format!("{BODY_ONLY}{unused}");
        Scene::from_toml_str_for(&text, "body.toml", Purpose::Geometry).unwrap_or_else(|e| panic!("{e}"));
        assert!(Scene::from_toml_str(&text, "body.toml").is_err(), "{text}");
    }
    // ...but the whole file must still be a scene file, and the body must meet the mesh.
    let geometry = |text: &str| Scene::from_toml_str_for(text, "body.toml", Purpose::Geometry).unwrap_err();
    let e = geometry(&format!("{BODY_ONLY}[material]\nmoo = 1\n"));
    expect(&e, SceneErrorKind::UnknownKey, "material.moo", 9, "unknown field");
    let e = geometry(&format!("{BODY_ONLY}[solver]\nload_steps = \"five\"\n"));
    expect(&e, SceneErrorKind::WrongType, "solver.load_steps", 9, "invalid type");
    let e = geometry(&format!("{BODY_ONLY}[growth]\ntheta = \"1 +\"\n"));
    expect(&e, SceneErrorKind::Expression, "growth.theta", 9, "unexpected end");
    let e = geometry(&format!("{BODY_ONLY}[solver]\nlinear = \"lu\"\nreuse_factor = true\n"));
    expect(&e, SceneErrorKind::UnknownKey, "solver.reuse_factor", 10, "auto");
    let e = geometry(&BODY_ONLY.replace("radius = 1.0", "radius = -1.0"));
    expect(&e, SceneErrorKind::InvalidValue, "geometry.radius", 7, "positive");
    let e = geometry(&BODY_ONLY.replace("cells = [12, 12, 12]", "cells = [12, 0, 12]"));
    expect(&e, SceneErrorKind::InvalidValue, "mesh.cells", 4, "at least 1 cell");
    let e = geometry(&format!("{BODY_ONLY}[quadrature]\nmethod = \"octree\"\ndepth = 13\n"));
    expect(&e, SceneErrorKind::InvalidValue, "quadrature.depth", 10, "exceeds");
    // A ball inside one cell, between its nodes.
    let e = geometry(&BODY_ONLY.replace("radius = 1.0", "center = [0.1, 0.1, 0.1]\nradius = 0.01"));
    assert_eq!((e.kind, e.key.as_str()), (SceneErrorKind::Geometry, "geometry"), "{e}");
}

#[test]
fn an_image_with_gray_values_that_are_not_numbers_is_an_error_at_its_path() {
    let dir = scratch("nan-image");
    let ball = VoxelImage::from_fn([8; 3], [0.15; 3], [0.075; 3], |x| {
        if (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() < 0.8 {
            1.0
        } else {
            0.0
        }
    })
    .unwrap();
    let mut data = ball.data().to_vec();
    // Voxel (4, 1, 0): i + 8 j.
    data[4 + 8] = f32::NAN;
    let image = VoxelImage::new([8; 3], [0.15; 3], [0.075; 3], data).unwrap();
    write_nifti(&dir.join("nan.nii"), &image).unwrap();
    let scene_path = dir.join("nan.toml");
    std::fs::write(
        &scene_path,
        format!("{SYMMETRY}[geometry]\nshape = \"image\"\npath = \"nan.nii\"\nthreshold = 0.5\n"),
    )
    .unwrap();
    let e = Scene::from_path(&scene_path).unwrap_err();
    expect(&e, SceneErrorKind::Image, "geometry.path", 5, "not finite");
    assert!(e.message.contains("voxel (4, 1, 0)"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
