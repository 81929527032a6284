//! The scene's sections, one file per table (deal.II step-44's `Parameters::*` pattern). Each
//! holds, side by side, the typed section with its defaults and docs (re-exported as
//! `immergrow::scene::*`), its keys as written (the `Raw*` serde structs, every key optional,
//! unknown keys rejected), `convert` (raw → typed: the keys that apply to the selected
//! variant, defaults, expressions) and `validate` (the checks of its values). A new key
//! touches its section's file and docs/scenes.md.
//!
//! Shared by all sections: locating keys and problems (`locate.rs`, `error.rs`), expressions
//! (`expr.rs`), the size limits (`limits.rs`), the [`Scene`](super::Scene) itself and
//! [`Purpose`](super::Purpose) (`mod.rs`), parsing the file and the helpers of conversion
//! and validation (`convert.rs`), the checks that need several sections and the body
//! against the mesh (`validate.rs`), and the objects built from a scene (`build.rs`).

pub(crate) mod boundary;
pub(crate) mod contact;
pub(crate) mod geometry;
pub(crate) mod growth;
pub(crate) mod material;
pub(crate) mod mesh;
pub(crate) mod nutrient;
pub(crate) mod output;
pub(crate) mod quadrature;
pub(crate) mod solver;
pub(crate) mod stabilization;
pub(crate) mod stages;
pub(crate) mod time;
