//! PETSc's process-wide state.
//!
//! - [`runtime`] initialises PETSc (and with it MPI, when nobody else has) on first use, and
//!   checks the library's version against the headers the crate was built with.
//! - PETSc's own error handler is replaced by one that records the message, so that PETSc
//!   prints nothing and every failed call becomes a [`PetscError::Call`] carrying it.
//! - PETSc is not thread-safe: every call in this crate is made under [`lock`].
//! - PETSc (and MPI, if PETSc started it) is finalised when the process exits (`atexit`).
//!   Objects still alive then are not destroyed.

use crate::error::PetscError;
use crate::ffi;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Mutex, MutexGuard, OnceLock};

/// Rank and size of `PETSC_COMM_WORLD`, and the library's version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Runtime {
    /// This process's rank in `PETSC_COMM_WORLD`.
    pub rank: usize,
    /// The number of processes.
    pub size: usize,
    /// (major, minor, subminor) of the loaded library.
    pub version: (i64, i64, i64),
}

static LOCK: Mutex<()> = Mutex::new(());
static RUNTIME: OnceLock<Result<Runtime, String>> = OnceLock::new();
/// The first message of the last error PETSc reported.
static LAST_ERROR: Mutex<String> = Mutex::new(String::new());

/// The lock under which every PETSc call is made (a panic elsewhere does not poison it for
/// good: the state it guards is PETSc's, not Rust's).
pub(crate) fn lock() -> MutexGuard<'static, ()> {
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Turns a PETSc error code into a `Result`, with the message the error handler recorded.
pub(crate) fn check(code: ffi::PetscErrorCode, function: &'static str) -> Result<(), PetscError> {
    if code == 0 {
        return Ok(());
    }
    let message = std::mem::take(&mut *LAST_ERROR.lock().unwrap_or_else(|p| p.into_inner()));
    Err(PetscError::Call {
        function,
        code,
        message: if message.is_empty() {
            "(no message)".to_string()
        } else {
            message
        },
    })
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: PETSc passes NUL-terminated strings that live for the call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().trim().to_string()
    }
}

/// Records the first report of an error (PETSc calls the handler again for every function
/// the error passes through) and returns the code, printing nothing.
unsafe extern "C" fn record_error(
    _comm: ffi::MPI_Comm,
    line: c_int,
    function: *const c_char,
    file: *const c_char,
    code: ffi::PetscErrorCode,
    kind: c_int,
    message: *const c_char,
    _context: *mut c_void,
) -> ffi::PetscErrorCode {
    const PETSC_ERROR_INITIAL: c_int = 0;
    if kind == PETSC_ERROR_INITIAL {
        if let Ok(mut last) = LAST_ERROR.lock() {
            *last = format!("{} (in {} at {}:{line})", text(message), text(function), text(file));
        }
    }
    code
}

extern "C" fn finalize_at_exit() {
    // Another thread may be inside PETSc while the process exits: then leave it be.
    let Ok(_guard) = LOCK.try_lock() else { return };
    let mut initialized = ffi::PETSC_FALSE;
    let mut finalized = ffi::PETSC_FALSE;
    // SAFETY: plain queries; PETSc is finalised at most once, here.
    unsafe {
        if ffi::PetscInitialized(&mut initialized) == 0
            && initialized == ffi::PETSC_TRUE
            && ffi::PetscFinalized(&mut finalized) == 0
            && finalized == ffi::PETSC_FALSE
        {
            ffi::PetscFinalize();
        }
    }
}

extern "C" {
    fn atexit(callback: extern "C" fn()) -> c_int;
}

/// Sets a PETSc option (`name` without the leading `-`) in the global database.
pub(crate) fn set_option(name: &str, value: &str) -> Result<(), PetscError> {
    let key = CString::new(format!("-{name}"))
        .map_err(|_| PetscError::Input(format!("option name {name:?} contains NUL")))?;
    let value = CString::new(value).map_err(|_| PetscError::Input(format!("option {name}: value contains NUL")))?;
    // SAFETY: NUL-terminated strings; NULL selects the global options database.
    check(
        unsafe { ffi::PetscOptionsSetValue(std::ptr::null_mut(), key.as_ptr(), value.as_ptr()) },
        "PetscOptionsSetValue",
    )
}

/// Removes an option set by [`set_option`] (errors ignored: the option may not be set).
pub(crate) fn clear_option(name: &str) {
    if let Ok(key) = CString::new(format!("-{name}")) {
        // SAFETY: a NUL-terminated string; NULL selects the global options database.
        unsafe { ffi::PetscOptionsClearValue(std::ptr::null_mut(), key.as_ptr()) };
    }
}

fn initialize() -> Result<Runtime, PetscError> {
    let _guard = lock();
    // Before PetscInitialize: no signal handlers of PETSc's in a Rust process, and no report
    // of unused options at finalisation.
    set_option("no_signal_handler", "true")?;
    set_option("options_left", "false")?;
    let mut initialized = ffi::PETSC_FALSE;
    // SAFETY: PETSc's documented start-up sequence; the handler only records text.
    unsafe {
        check(ffi::PetscInitialized(&mut initialized), "PetscInitialized")?;
        if initialized == ffi::PETSC_FALSE {
            check(ffi::PetscInitializeNoArguments(), "PetscInitializeNoArguments")?;
            atexit(finalize_at_exit);
        }
        check(
            ffi::PetscPushErrorHandler(record_error, std::ptr::null_mut()),
            "PetscPushErrorHandler",
        )?;
    }
    let (mut major, mut minor, mut subminor, mut release) = (0, 0, 0, 0);
    // SAFETY: four out-parameters.
    check(
        unsafe { ffi::PetscGetVersionNumber(&mut major, &mut minor, &mut subminor, &mut release) },
        "PetscGetVersionNumber",
    )?;
    let built = (
        env!("IMMERGROW_PETSC_VERSION_MAJOR").parse::<i64>().unwrap_or(-1),
        env!("IMMERGROW_PETSC_VERSION_MINOR").parse::<i64>().unwrap_or(-1),
    );
    if (i64::from(major), i64::from(minor)) != built {
        return Err(PetscError::Version {
            built: format!("{}.{}", built.0, built.1),
            found: format!("{major}.{minor}.{subminor}"),
        });
    }
    let (mut rank, mut size) = (0 as c_int, 0 as c_int);
    // SAFETY: PETSC_COMM_WORLD is valid after initialisation.
    unsafe {
        let world = ffi::PETSC_COMM_WORLD;
        if ffi::MPI_Comm_rank(world, &mut rank) != 0 || ffi::MPI_Comm_size(world, &mut size) != 0 {
            return Err(PetscError::Input("MPI_Comm_rank/MPI_Comm_size failed".into()));
        }
    }
    Ok(Runtime {
        rank: rank as usize,
        size: size as usize,
        version: (i64::from(major), i64::from(minor), i64::from(subminor)),
    })
}

/// PETSc's runtime, initialised on the first call (later calls return the same result).
pub fn runtime() -> Result<Runtime, PetscError> {
    RUNTIME
        .get_or_init(|| initialize().map_err(|e| e.to_string()))
        .clone()
        .map_err(|message| PetscError::Input(format!("PETSc initialisation failed: {message}")))
}

/// Ends every process of the MPI job with `code` (for a failure that one rank cannot
/// recover from alone: PETSc's errors are not collective, so the other ranks may wait in a
/// collective call for ever, and so would `MPI_Finalize` at exit).
pub fn abort(code: i32) -> ! {
    // SAFETY: MPI_Abort on PETSc's world communicator; it does not return.
    unsafe {
        ffi::MPI_Abort(world(), code);
    }
    std::process::exit(code)
}

/// The world communicator (valid after [`runtime`]).
pub(crate) fn world() -> ffi::MPI_Comm {
    // SAFETY: a plain read of PETSc's global, written once by PetscInitialize.
    unsafe { ffi::PETSC_COMM_WORLD }
}
