//! Implicit geometry.
pub mod image;
