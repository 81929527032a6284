//! Validation of lists of background-grid cells.

use crate::IoError;

/// Checks that every entry of `cells` is below `n_cells` and that none is listed twice.
pub(crate) fn check_cells(cells: &[usize], n_cells: usize) -> Result<(), IoError> {
    let mut seen = vec![false; n_cells];
    for &cell in cells {
        let slot = seen.get_mut(cell).ok_or_else(|| IoError::BackgroundCell {
            cell,
            reason: format!("the grid has {n_cells} cells"),
        })?;
        if *slot {
            return Err(IoError::BackgroundCell {
                cell,
                reason: "listed twice".into(),
            });
        }
        *slot = true;
    }
    Ok(())
}
