//! Tractions on the embedded surface: the extension point for contact, follower pressure and
//! any other surface physics (docs/model.md (M40)).
//!
//! A [`SurfaceLoad`] gives, at each point of the surface rules of the cut cells, the
//! traction t acting **on the body** per unit reference area (stress), as a function of the
//! displacement u there and of F = I + ∇u, with its derivatives. The assembler adds
//!
//!   R_{ai} −= w t_i N_a,
//!   K_{(ai)(bk)} −= w N_a (∂t_i/∂u_k N_b + Σ_L ∂t_i/∂F_kL ∂N_b/∂X_L),
//!
//! w the reference surface weight (length²), i.e. the external virtual work ∫_Γ₀ t · δu dA
//! is subtracted from the internal one. Points are numbered globally (active cells in
//! order, points of each cell's surface rule in order): [`SurfacePoint::index`] lets a load
//! keep per-point state such as contact multipliers.

use crate::SolverError;
use nalgebra::Matrix3;

/// One point of the embedded surface Γ₀ with the current solution there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Global index of the point (see the module docs).
    pub index: usize,
    /// Background cell holding it.
    pub cell: usize,
    /// Reference position X (length).
    pub position: [f64; 3],
    /// Unit outward normal N of the body in the reference configuration.
    pub normal: [f64; 3],
    /// Reference surface weight (length²).
    pub weight: f64,
    /// Displacement u(X) (length); the spatial position is X + u.
    pub displacement: [f64; 3],
    /// F = I + ∇u at X.
    pub deformation_gradient: Matrix3<f64>,
}

impl SurfacePoint {
    /// The spatial position x = X + u (length).
    pub fn spatial_position(&self) -> [f64; 3] {
        [
            self.position[0] + self.displacement[0],
            self.position[1] + self.displacement[1],
            self.position[2] + self.displacement[2],
        ]
    }
}

/// A traction and its derivatives at one surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceTraction {
    /// t, force on the body per unit reference area (stress).
    pub traction: [f64; 3],
    /// ∂t_i/∂u_k (stress/length), row i.
    pub d_displacement: [[f64; 3]; 3],
    /// ∂t_i/∂F_kL (stress), row i, column 3k + L; `None` when t does not depend on F.
    pub d_gradient: Option<[[f64; 9]; 3]>,
}

/// A traction on the embedded surface (contact, pressure, ...). See the module docs.
pub trait SurfaceLoad: Sync {
    /// The traction at `point` for load parameter `t`, or `None` where the load does not act
    /// (nothing is assembled there).
    fn traction(&self, point: &SurfacePoint, t: f64) -> Result<Option<SurfaceTraction>, SolverError>;

    /// Whether the tangent contribution is symmetric (∂t/∂u symmetric and t independent of
    /// F); a non-symmetric load makes the solver use LU.
    fn is_symmetric(&self) -> bool {
        true
    }

    /// Whether the load is contact: it switches on and off with the state, so that Newton's
    /// automatic settings take the energy line search and no growth predictor
    /// ([`NonlinearSystem::has_contact`](crate::NonlinearSystem::has_contact)).
    fn is_contact(&self) -> bool {
        false
    }
}
