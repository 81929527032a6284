//! Tests of the VTK writers: the files are well-formed XML with VTK's structure and the
//! counts and values that were put in.

use super::*;
use crate::test_support::{Element, TestDir};
use crate::IoError;
use immergrow_mesh::{Grid, LagrangeSpace};

/// Two unit cubes side by side along x, sharing the face x = 1.
fn two_hexahedra() -> UnstructuredGrid {
    let points: Vec<[f64; 3]> = (0..12)
        .map(|i| [(i % 3) as f64, ((i / 3) % 2) as f64, (i / 6) as f64])
        .collect();
    let node = |x: usize, y: usize, z: usize| x + 3 * y + 6 * z;
    let mut cells = Cells::new();
    for x0 in 0..2 {
        let nodes = HEXAHEDRON_CORNERS.map(|[a, b, c]| node(x0 + a, b, c));
        cells.push(CellType::Hexahedron, &nodes).unwrap();
    }
    UnstructuredGrid::new(points, cells).unwrap()
}

/// The `Piece` of a dataset file of type `kind`, after checking the header.
fn piece<'a>(root: &'a Element, kind: &str) -> &'a Element {
    assert_eq!(root.name, "VTKFile");
    assert_eq!(root.attr("type"), Some(kind));
    assert_eq!(root.attr("header_type"), Some("UInt64"));
    root.child(kind).child("Piece")
}

/// Checks an ASCII `DataArray`: its type, component count and number of values.
fn check_array(array: &Element, ty: &str, components: usize, tuples: usize) -> Vec<f64> {
    assert_eq!(array.attr("type"), Some(ty));
    assert_eq!(array.attr("format"), Some("ascii"));
    assert_eq!(array.count("NumberOfComponents"), components);
    let values = array.numbers();
    assert_eq!(values.len(), tuples * components, "array {:?}", array.attr("Name"));
    values
}

#[test]
fn unstructured_grid_file_has_the_counts_and_exact_values_put_in() {
    let dir = TestDir::new("vtu");
    let mut grid = two_hexahedra();
    // Values that need all 17 significant digits, and extreme magnitudes.
    let psi: Vec<f64> = (0..12).map(|i| 0.1 * i as f64 + 1.0 / 3.0).collect();
    let u: Vec<[f64; 3]> = (0..12).map(|i| [i as f64, -1e-300, 1e300]).collect();
    let sigma = vec![[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]; 2];
    grid.add_point_field(Field::scalar("psi", psi.clone())).unwrap();
    grid.add_point_field(Field::vector("u", u.clone())).unwrap();
    grid.add_cell_field(Field::tensor("sigma", sigma)).unwrap();
    grid.write(dir.path().join("two.vtu")).unwrap();

    let root = dir.parse("two.vtu");
    let piece = piece(&root, "UnstructuredGrid");
    assert_eq!((piece.count("NumberOfPoints"), piece.count("NumberOfCells")), (12, 2));
    let points = check_array(piece.child("Points").array("Points"), "Float64", 3, 12);
    assert_eq!(points[3 * 7..3 * 8], [1.0, 0.0, 1.0]);
    let cells = piece.child("Cells");
    let connectivity = check_array(cells.array("connectivity"), "Int64", 1, 16);
    assert_eq!(connectivity[..8], [0.0, 1.0, 4.0, 3.0, 6.0, 7.0, 10.0, 9.0]);
    assert_eq!(check_array(cells.array("offsets"), "Int64", 1, 2), [8.0, 16.0]);
    assert_eq!(check_array(cells.array("types"), "UInt8", 1, 2), [12.0, 12.0]);
    let point_data = piece.child("PointData");
    assert_eq!(check_array(point_data.array("psi"), "Float64", 1, 12), psi);
    let written_u = check_array(point_data.array("u"), "Float64", 3, 12);
    assert_eq!(written_u, u.as_flattened());
    let written_sigma = check_array(piece.child("CellData").array("sigma"), "Float64", 9, 2);
    assert_eq!(written_sigma[..9], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
}

#[test]
fn field_names_are_escaped() {
    let dir = TestDir::new("escape");
    let mut grid = two_hexahedra();
    let name = r#"a<b & "c"'"#;
    grid.add_cell_field(Field::scalar(name, vec![1.0, 2.0])).unwrap();
    grid.write(dir.path().join("e.vtu")).unwrap();
    let root = dir.parse("e.vtu");
    let array = piece(&root, "UnstructuredGrid").child("CellData").array(name);
    assert_eq!(array.numbers(), [1.0, 2.0]);
}

#[test]
fn bad_fields_and_cells_are_rejected_with_their_names() {
    let mut grid = two_hexahedra();
    let e = grid.add_point_field(Field::scalar("psi", vec![0.0; 11])).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::FieldLength {
                expected: 12,
                actual: 11,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("psi"));
    let e = grid
        .add_cell_field(Field::vector("u", vec![[0.0, f64::NAN, 0.0]; 2]))
        .unwrap_err();
    assert!(matches!(e, IoError::NonFinite { index: 1, .. }), "{e}");
    grid.add_cell_field(Field::scalar("theta", vec![1.0; 2])).unwrap();
    let e = grid.add_cell_field(Field::scalar("theta", vec![1.0; 2])).unwrap_err();
    assert!(matches!(e, IoError::FieldName { .. }), "{e}");
    assert!(grid.add_point_field(Field::scalar("", vec![1.0; 12])).is_err());
    assert!(matches!(
        Field::from_components("F", 4, vec![0.0; 8]),
        Err(IoError::Components { components: 4, .. })
    ));
    assert!(Field::from_components("F", 9, vec![0.0; 10]).is_err());

    let mut cells = Cells::new();
    assert!(matches!(
        cells.push(CellType::Tetra, &[0, 1, 2]),
        Err(IoError::Connectivity { cell: 0, .. })
    ));
    cells.push(CellType::Triangle, &[0, 1, 3]).unwrap();
    let e = UnstructuredGrid::new(vec![[0.0; 3]; 3], cells).unwrap_err();
    assert!(e.to_string().contains("node 3"), "{e}");
    assert!(UnstructuredGrid::new(vec![[0.0, f64::INFINITY, 0.0]], Cells::new()).is_err());
}

#[test]
fn writes_are_atomic_and_errors_name_the_path() {
    let dir = TestDir::new("atomic");
    let grid = two_hexahedra();
    let path = dir.path().join("grid.vtu");
    grid.write(&path).unwrap();
    // Overwriting replaces the file and leaves no temporary file behind.
    let mut bigger = two_hexahedra();
    bigger.add_cell_field(Field::scalar("c", vec![0.0, 1.0])).unwrap();
    bigger.write(&path).unwrap();
    assert_eq!(dir.files(), ["grid.vtu"]);
    assert!(std::fs::read_to_string(&path).unwrap().contains(r#"Name="c""#));

    // A failing body removes the temporary file and leaves the old content.
    let failed = crate::atomic::write_atomically(&path, |w| {
        w.write_all(b"partial")?;
        Err(std::io::Error::other("disk full"))
    });
    assert!(matches!(failed, Err(IoError::Write { .. })));
    assert_eq!(dir.files(), ["grid.vtu"]);
    assert!(std::fs::read_to_string(&path).unwrap().contains(r#"Name="c""#));

    let missing = dir.path().join("no-such-directory").join("grid.vtu");
    let e = grid.write(&missing).unwrap_err();
    assert!(e.to_string().contains(&missing.display().to_string()), "{e}");
    assert!(matches!(grid.write("/"), Err(IoError::NotAFile { .. })));
    assert_eq!(dir.files(), ["grid.vtu"]);
}

#[test]
fn poly_data_file_has_vertices_triangles_and_point_data() {
    let dir = TestDir::new("vtp");
    let points = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut data = PolyData::new(points).unwrap();
    data.set_vertices(true);
    data.set_triangles(vec![[0, 2, 1], [0, 1, 3]]).unwrap();
    data.add_point_field(Field::scalar("w", vec![0.25; 4])).unwrap();
    data.write(dir.path().join("s.vtp")).unwrap();

    let root = dir.parse("s.vtp");
    let piece = piece(&root, "PolyData");
    assert_eq!(piece.count("NumberOfPoints"), 4);
    assert_eq!(piece.count("NumberOfVerts"), 4);
    assert_eq!(piece.count("NumberOfPolys"), 2);
    check_array(piece.child("Points").array("Points"), "Float64", 3, 4);
    let verts = piece.child("Verts");
    assert_eq!(
        check_array(verts.array("connectivity"), "Int64", 1, 4),
        [0.0, 1.0, 2.0, 3.0]
    );
    assert_eq!(check_array(verts.array("offsets"), "Int64", 1, 4), [1.0, 2.0, 3.0, 4.0]);
    let polys = piece.child("Polys");
    assert_eq!(
        check_array(polys.array("connectivity"), "Int64", 1, 6),
        [0.0, 2.0, 1.0, 0.0, 1.0, 3.0]
    );
    assert_eq!(check_array(polys.array("offsets"), "Int64", 1, 2), [3.0, 6.0]);
    check_array(piece.child("PointData").array("w"), "Float64", 1, 4);

    let e = data.set_triangles(vec![[0, 1, 4]]).unwrap_err();
    assert!(matches!(e, IoError::Connectivity { cell: 0, .. }), "{e}");
}

#[test]
fn collection_lists_times_parts_and_files() {
    let dir = TestDir::new("pvd");
    let mut series = Collection::new();
    series.push(0.0, "step_0000.vtu").unwrap();
    series.push_part(0.5, 1, "surface & more.vtp").unwrap();
    assert!(series.push(f64::NAN, "x.vtu").is_err());
    assert!(series.push(1.0, "").is_err());
    series.write(dir.path().join("run.pvd")).unwrap();

    let root = dir.parse("run.pvd");
    assert_eq!(root.attr("type"), Some("Collection"));
    let sets = &root.child("Collection").children;
    assert_eq!(sets.len(), 2);
    assert!(sets.iter().all(|s| s.name == "DataSet"));
    assert_eq!(sets[1].attr("timestep").map(|t| t.parse::<f64>().unwrap()), Some(0.5));
    assert_eq!(sets[1].attr("part"), Some("1"));
    assert_eq!(sets[1].attr("file"), Some("surface & more.vtp"));
    assert_eq!(series.entries()[0].file, "step_0000.vtu");
}

#[test]
fn q1_background_cells_share_their_corner_points() {
    let grid = Grid::new([0.0; 3], [2.0, 1.0, 1.0], [2, 1, 1]).unwrap();
    let space = LagrangeSpace::new(grid, 1).unwrap();
    let mut mesh = BackgroundMesh::new(&space, &[1, 0]).unwrap();
    let vtu = mesh.unstructured_grid();
    assert_eq!((vtu.n_points(), vtu.n_cells()), (12, 2));
    // Points are the space's nodes at the same coordinates; every hexahedron is positively
    // oriented in VTK's node order.
    for (point, &node) in vtu.points().iter().zip(mesh.node_of_point()) {
        assert_eq!(*point, space.node_coords(node));
    }
    for cell in 0..2 {
        let (kind, nodes) = vtu.cells().get(cell).unwrap();
        assert_eq!(kind, CellType::Hexahedron);
        let p = |i: usize| vtu.points()[nodes[i]];
        let e = |i: usize| -> [f64; 3] { std::array::from_fn(|k| p(i)[k] - p(0)[k]) };
        let (a, b, c) = (e(1), e(3), e(4));
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        assert!(det > 0.0);
    }
    // Node fields are gathered from the global node numbering, cell fields follow the
    // order of the given cells.
    let x: Vec<f64> = (0..space.n_nodes()).map(|n| space.node_coords(n)[0]).collect();
    mesh.add_node_field(&Field::scalar("x", x)).unwrap();
    mesh.add_cell_field(&Field::scalar("given", vec![10.0, 20.0])).unwrap();
    let vtu = mesh.unstructured_grid();
    for (value, point) in vtu.point_fields()[0].values().iter().zip(vtu.points()) {
        assert_eq!(*value, point[0]);
    }
    let cell_fields = vtu.cell_fields();
    assert_eq!(cell_fields[0].name(), BACKGROUND_CELL_FIELD);
    assert_eq!(cell_fields[0].values(), [1.0, 0.0]);
    assert_eq!(cell_fields[1].values(), [10.0, 20.0]);

    assert!(mesh.add_node_field(&Field::scalar("short", vec![0.0; 3])).is_err());
    assert!(mesh.add_cell_field(&Field::scalar("long", vec![0.0; 3])).is_err());
    assert!(matches!(
        BackgroundMesh::new(&space, &[0, 0]),
        Err(IoError::BackgroundCell { cell: 0, .. })
    ));
    assert!(matches!(
        BackgroundMesh::new(&space, &[2]),
        Err(IoError::BackgroundCell { cell: 2, .. })
    ));
}

#[test]
fn q2_cell_is_written_as_eight_hexahedra_through_its_27_nodes() {
    let grid = Grid::new([0.0; 3], [1.0; 3], [2; 3]).unwrap();
    let space = LagrangeSpace::new(grid, 2).unwrap();
    let mesh = BackgroundMesh::new(&space, &[0, 1]).unwrap();
    let vtu = mesh.unstructured_grid();
    assert_eq!(vtu.n_cells(), 16);
    assert_eq!(vtu.n_points(), 27 + 18); // the second cell shares a face of 9 nodes
    assert_eq!(
        vtu.cell_fields()[0].values()[..9],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    );
    let volume: f64 = (0..vtu.n_cells())
        .map(|c| {
            let (_, nodes) = vtu.cells().get(c).unwrap();
            let (lo, hi) = (vtu.points()[nodes[0]], vtu.points()[nodes[6]]);
            (0..3).map(|k| hi[k] - lo[k]).product::<f64>()
        })
        .sum();
    assert!((volume - 0.25).abs() < 1e-15);
}

#[test]
fn write_grid_cells_writes_vertex_and_cell_fields() {
    let dir = TestDir::new("grid-cells");
    let grid = Grid::new([0.0; 3], [1.0; 3], [2; 3]).unwrap();
    let cells = [0, 3, 7];
    let psi = Field::scalar("psi", (0..27).map(|i| i as f64).collect());
    let u = Field::vector("u", vec![[0.5, 0.0, -0.5]; 27]);
    let j = Field::scalar("J", vec![1.0, 1.1, 1.2]);
    write_grid_cells(dir.path().join("g.vtu"), &grid, &cells, &[psi, u], &[j]).unwrap();
    let root = dir.parse("g.vtu");
    let piece = piece(&root, "UnstructuredGrid");
    let n_points = piece.count("NumberOfPoints");
    assert_eq!(piece.count("NumberOfCells"), 3);
    // Inclusion-exclusion: cells 0 and 3 share an edge (2 points), 3 and 7 a face (4), 0 and
    // 7 a corner (1), which all three share.
    assert_eq!(n_points, 3 * 8 - 2 - 4 - 1 + 1);
    check_array(piece.child("PointData").array("psi"), "Float64", 1, n_points);
    check_array(piece.child("PointData").array("u"), "Float64", 3, n_points);
    let cell_data = piece.child("CellData");
    assert_eq!(check_array(cell_data.array("J"), "Float64", 1, 3), [1.0, 1.1, 1.2]);
    assert_eq!(
        check_array(cell_data.array(BACKGROUND_CELL_FIELD), "Float64", 1, 3),
        [0.0, 3.0, 7.0]
    );
}
