//! Wall-clock timing of the run's phases.

use std::time::Instant;

/// Runs `f` and returns its value with the wall-clock seconds it took.
pub(super) fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let clock = Instant::now();
    let value = f();
    (value, clock.elapsed().as_secs_f64())
}
