//! Reading back the VTK XML files a run writes (shared by the integration tests).

use std::path::Path;

/// The numbers of the ASCII `DataArray` named `name` in a VTK XML file.
pub fn data_array(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = text
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("{}: no array {name}", path.display()));
    let body = &text[start..];
    let open = body.find('>').unwrap() + 1;
    let close = body.find("</DataArray>").unwrap();
    body[open..close]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}
