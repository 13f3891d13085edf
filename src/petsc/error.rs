//! Errors from PETSc calls: PETSc's own message, the call, and where it was made.
//!
//! PETSc reports an error by returning a non-zero code after calling its error
//! handler. We install a handler (see [`super::init`]) that records the first
//! message of each error instead of printing a traceback, so that the Rust side
//! can turn it into a `Result` that says what went wrong.

use std::fmt;
use std::sync::Mutex;

/// The message PETSc gave with the error being propagated (its first, "initial" message).
pub(crate) static LAST_MESSAGE: Mutex<Option<String>> = Mutex::new(None);

#[derive(Debug, Clone)]
pub struct PetscError {
    /// PETSc's error code (`PETSC_ERR_*`).
    pub code: i32,
    /// PETSc's own message, or the text of the error code when there is none.
    pub message: String,
    /// The PETSc function that failed, as written at the call site.
    pub call: &'static str,
    pub file: &'static str,
    pub line: u32,
}

impl PetscError {
    /// An option of ours with a value PETSc would not know how to read
    /// (PETSc's code for a wrong argument, and our message).
    pub fn bad_option(message: String) -> Self {
        PetscError {
            code: super::ffi::PETSC_ERR_ARG_WRONG as i32,
            message,
            call: "PetscOptionsGetString",
            file: file!(),
            line: line!(),
        }
    }

    /// A solver of ours in a state it cannot go on from (a failed solve).
    pub fn bad_state(message: String) -> Self {
        PetscError {
            code: super::ffi::PETSC_ERR_NOT_CONVERGED as i32,
            message,
            call: "KSPSolve",
            file: file!(),
            line: line!(),
        }
    }

    pub(crate) fn from_code(code: i32, call: &'static str, file: &'static str, line: u32) -> Self {
        let recorded = LAST_MESSAGE.lock().ok().and_then(|mut m| m.take());
        let message = recorded.unwrap_or_else(|| code_text(code));
        PetscError {
            code,
            message,
            call,
            file,
            line,
        }
    }
}

fn code_text(code: i32) -> String {
    let mut text: *const std::os::raw::c_char = std::ptr::null();
    // SAFETY: PetscErrorMessage writes a pointer to a static string (or leaves it null).
    unsafe {
        super::ffi::PetscErrorMessage(code, &mut text, std::ptr::null_mut());
    }
    if text.is_null() {
        format!("PETSc error code {code}")
    } else {
        // SAFETY: PETSc's error texts are static NUL-terminated strings.
        unsafe { std::ffi::CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }
}

impl fmt::Display for PetscError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "PETSc error {} in {} ({}:{}): {}",
            self.code,
            self.call,
            self.file,
            self.line,
            self.message.trim()
        )
    }
}

impl std::error::Error for PetscError {}

pub type Result<T> = std::result::Result<T, PetscError>;

/// Calls a PETSc function and turns its error code into a `Result`.
/// Only for use inside the PETSc layer: it opens an `unsafe` block.
macro_rules! call {
    ($func:ident ( $($arg:expr),* $(,)? )) => {{
        // SAFETY: the arguments are valid PETSc handles and pointers owned by
        // the wrapper that makes the call (checked at each call site).
        let code = unsafe { $crate::petsc::ffi::$func($($arg),*) };
        if code != 0 {
            Err($crate::petsc::error::PetscError::from_code(
                code as i32,
                stringify!($func),
                file!(),
                line!(),
            ))
        } else {
            Ok(())
        }
    }};
}
pub(crate) use call;
