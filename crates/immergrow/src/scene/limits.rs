//! The bounds validation puts on a scene's sizes, so that no scene file can make reading
//! and validating it allocate without bound or run for hours (docs/scenes.md, "Limits").
//!
//! Validation builds the body on the whole grid: it evaluates the level set at every node
//! (or at `average_order`³ Gauss points of every cell), restricts it to every cell at the
//! geometry degree to classify the cells, and evaluates ϑ at the nodes in the body at every
//! load step. A run does all of that too, and far more per active node, so the bounds below
//! reject only scenes that no run could finish.

/// The most nodes the displacement space may have on the whole grid,
/// (cells_x·p + 1)(cells_y·p + 1)(cells_z·p + 1) for degree p: 2²⁴ = 16 777 216 (a Q1 grid
/// of 255³ cells, Q2 127³, Q3 84³).
///
/// Why: validation and a run keep arrays over every node and cell of the grid (the level
/// set's coefficients, the classification, the numbering of the unknowns; for
/// `levelset = "average"` 16 bytes per node of every cell), about 2 GB at this limit. And
/// the run's tangent, whose entries are indexed by 32-bit integers, holds at most
/// 4 294 967 295 of them: 243 per active Q1 node, so 17.7 million active Q1 nodes at most
/// (fewer for Q2 and Q3), whatever the grid; its factor needs far more memory still.
pub const MAX_GRID_NODES: usize = 1 << 24;

/// The most Gauss points per axis (or per segment, for Saye's rule) a rule may have:
/// `quadrature.order` and `geometry.average_order`. 32 points integrate polynomials of
/// degree 63 exactly per axis, far beyond every cell polynomial here (degree ≤ 31).
pub const MAX_ORDER: usize = 32;

/// The most time steps of `[time]`: each writes a summary entry and a checkpoint, and 10⁶
/// of them take hours on the smallest grid.
pub const MAX_TIME_STEPS: usize = 1_000_000;

/// The most work validation spends on one phase, in units of about 4 ns (one evaluation of a
/// primitive shape, one operation of an expression): 2³² ≈ 4.3·10⁹, some 17 s on one core.
/// The phases are building and classifying the body (nodal: nodes × shapes; average:
/// cells × `average_order`³ × (64 + 4 (p + 1)³ + shapes), a Gauss point with its basis
/// functions; exact: cells × ((d + 1)³ × shapes + 4 (d + 1)⁴) for `exact_degree` d, the
/// interpolation and its conversion to Bernstein form; plus 256 + (p + 1)³ per cell to
/// classify it) and checking ϑ and the surface data (nodes in the body × operations of the
/// expressions × load steps when ϑ mentions t). The weights were measured on the release
/// build.
pub const MAX_EVALUATIONS: u64 = 1 << 32;
