//! `[output]`: what the run writes. Its typed section with the defaults, the keys as
//! written, the conversion and the checks of its values, side by side: a key of `[output]`
//! is added here (and in docs/scenes.md).

use crate::scene::convert::finite3;
use crate::scene::locate::{element, SceneProblem, Written};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `[output]`: what the run writes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Output {
    /// Output directory, relative to the working directory. Default `out`.
    pub dir: PathBuf,
    /// Whether to write VTK files. Default true.
    pub vtk: bool,
    /// Reference points (length) where displacement, ϑ and stress are reported; inside the
    /// mesh box. Default none.
    pub probes: Vec<[f64; 3]>,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("out"),
            vtk: true,
            probes: Vec::new(),
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub dir: Option<String>,
    pub vtk: Option<bool>,
    pub probes: Option<Vec<[f64; 3]>>,
}

/// The typed `[output]`, defaults where a key is not written.
pub(crate) fn convert(raw: Option<&RawOutput>) -> Output {
    let d = Output::default();
    let Some(raw) = raw else { return d };
    Output {
        dir: raw.dir.as_ref().map_or(d.dir, PathBuf::from),
        vtk: raw.vtk.unwrap_or(d.vtk),
        probes: raw.probes.clone().unwrap_or_default(),
    }
}

/// Checks `[output]`: the directory, and each probe finite and in the mesh box.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let o = &scene.output;
    if o.dir.as_os_str().is_empty() {
        return Err(SceneProblem::invalid("output.dir", "the output directory is empty"));
    }
    let (min, max) = (scene.mesh.min, scene.mesh.max);
    for (i, p) in o.probes.iter().enumerate() {
        let key = element("output.probes", i);
        finite3(&key, *p)?;
        if (0..3).any(|a| p[a] < min[a] || p[a] > max[a]) {
            return Err(SceneProblem::invalid(
                key,
                format!(
                    "the probe lies outside the mesh box {} to {}",
                    min.written(),
                    max.written()
                ),
            )
            .with_value(p));
        }
    }
    Ok(())
}
