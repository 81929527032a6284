//! Structured background grids and tensor-product Lagrange bases.
