//! Unit tests, written as specifications of the public behaviour.

mod basis;
mod errors;
mod faces;
mod grid;
mod lattice;
mod space;

/// Unit round-off of `f64` (half the machine epsilon).
pub(crate) const U: f64 = f64::EPSILON / 2.0;

/// A grid used throughout: shifted, anisotropic, non-square cells.
pub(crate) fn grid_2d() -> crate::Grid<2> {
    crate::Grid::new([-1.0, 0.5], [2.0, 3.0], [3, 5]).expect("valid grid")
}

/// A 3D grid with different cell counts per axis.
pub(crate) fn grid_3d() -> crate::Grid<3> {
    crate::Grid::new([0.25, -2.0, 1.0], [1.25, 0.0, 4.0], [2, 3, 4]).expect("valid grid")
}

#[test]
fn all_public_types_are_send_and_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<crate::Grid<3>>();
    assert_send_sync::<crate::LagrangeBasis<3>>();
    assert_send_sync::<crate::LagrangeSpace<3>>();
    assert_send_sync::<crate::BoxFace>();
    assert_send_sync::<crate::InteriorFace>();
    assert_send_sync::<crate::MeshError>();
}
