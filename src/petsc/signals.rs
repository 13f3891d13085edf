//! SIGINT and SIGTERM as stop requests, and SIGXFSZ ignored.
//!
//! A run that is asked to stop finishes the step it is in, writes that
//! step's outputs and checkpoint, and exits saying how to resume (the driver
//! polls [`pending`] after each step, and the ranks agree on it). The
//! handler therefore only records the signal: an atomic store is all that
//! is safe to do inside a signal handler. A second signal while a stop is
//! pending ends the process at once (`_exit`), for a user who does not
//! want to wait for the step; the outputs are still whole, since every file
//! is written to a temporary name and renamed.
//!
//! The handlers are installed after PetscInitialize, on purpose: PETSc's own
//! SIGTERM handler aborts the MPI job, and ours replaces it.
//!
//! SIGXFSZ (a file grew past RLIMIT_FSIZE) is ignored so that the write
//! fails with EFBIG and is reported like a full disk, naming the file,
//! instead of killing the process without a word.

use std::os::raw::c_int;
use std::sync::atomic::{AtomicI32, Ordering};

pub use libc::{SIGINT, SIGTERM};

/// The signal that asked for a stop (0: none).
static PENDING: AtomicI32 = AtomicI32::new(0);

extern "C" fn request_stop(signal: c_int) {
    if PENDING.swap(signal, Ordering::SeqCst) != 0 {
        // SAFETY: _exit is async-signal-safe and takes no pointers.
        unsafe { libc::_exit(128 + signal) }
    }
}

/// Install the stop handlers for SIGINT and SIGTERM and ignore SIGXFSZ.
pub fn install() -> std::io::Result<()> {
    for signal in [SIGINT, SIGTERM] {
        // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value;
        // the handler is an extern "C" fn that lives for the whole program
        // and only does async-signal-safe work.
        let code = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = request_stop as extern "C" fn(c_int) as libc::sighandler_t;
            // interrupted system calls (a write, a sleep) resume
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if code != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    // SAFETY: SIG_IGN is a valid disposition for SIGXFSZ.
    if unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) } == libc::SIG_ERR {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// The signal number of a pending stop request (0: none).
pub fn pending() -> i32 {
    PENDING.load(Ordering::SeqCst)
}

/// Send `signal` to this process (the test hook that stands for a user's
/// Ctrl-C or a batch system's SIGTERM).
pub fn raise(signal: i32) {
    // SAFETY: raise takes a signal number and no pointers.
    unsafe {
        libc::raise(signal);
    }
}

/// The signal's name, for messages.
pub fn name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}
