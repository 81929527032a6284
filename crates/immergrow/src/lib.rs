//! immergrow facade.
