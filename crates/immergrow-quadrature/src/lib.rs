//! Quadrature for implicitly defined domains.
pub mod bernstein;
pub mod gauss;
