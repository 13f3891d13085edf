//! Ranks agree on failures and on stop requests, so that no rank is left
//! waiting for another.
//!
//! Why: an error on one rank (a full disk under rank 0's history.csv, a NaN
//! in rank 1's residual) must stop every rank, with the message of the rank
//! that failed and a non-zero exit, and must never leave the other ranks
//! blocked in a collective call that the failed rank will not make. So each
//! rank brings its outcome to fixed agreement points (after setup, inside
//! every residual and Jacobian evaluation, after each step's outputs, and on
//! the way out of a run), where one small allreduce tells every rank whether
//! any rank failed or was asked to stop, and a broadcast hands every rank
//! the failed rank's message.
//!
//! Two details make this safe in the cases that are not tidy:
//! - agreements travel on a communicator of their own (a duplicate of the
//!   world), so an agreement can only ever be matched with another
//!   agreement, never with a collective call of the solver or the outputs.
//!   A rank that failed half way through a step and went straight to its
//!   last agreement therefore meets the others at their next one, wherever
//!   that is, and all ranks run the same protocol there;
//! - a rank that failed waits for the others only [`TIMEOUT`]: if they do
//!   not arrive (they are stuck in a collective call the failed rank left),
//!   it prints its message and aborts the MPI job, which ends every rank.
//!   Healthy ranks wait as long as it takes (a slow rank is not a failure).

use std::fmt;
use std::time::{Duration, Instant};

use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

pub use crate::Error;

/// How long a rank that failed waits for the others to reach an agreement
/// point before it aborts the job. Long enough for the others to finish the
/// step they are in at the sizes this program runs; a shorter wait would
/// only turn a clean exit into an abort, never into a hang.
pub const TIMEOUT: Duration = Duration::from_secs(60);

/// An error that every rank knows about (the ranks agreed on it), with the
/// process exit code it calls for.
#[derive(Debug, Clone)]
pub struct Shared {
    /// 1: a failure; 2: refused input; 128 + signal: stopped by a signal.
    pub code: u8,
    pub message: String,
}

impl fmt::Display for Shared {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Shared {}

impl Shared {
    /// A shared error, boxed as the driver returns it.
    pub fn error(code: u8, message: impl Into<String>) -> Error {
        Box::new(Shared { code, message: message.into() })
    }
}

/// The exit code an error calls for (1 unless it says otherwise).
pub fn exit_code(e: &Error) -> u8 {
    if e.is::<crate::config::Refused>() {
        return 2; // a sweep or study file that was refused
    }
    e.downcast_ref::<Shared>().map_or(1, |s| s.code)
}

/// The agreement communicator and this rank's place in it.
pub struct Agreement {
    comm: SimpleCommunicator,
    rank: i32,
    size: i32,
}

impl Agreement {
    pub fn new(world: &SimpleCommunicator) -> Agreement {
        Agreement { comm: world.duplicate(), rank: world.rank(), size: world.size() }
    }

    /// Every rank calls this at the same point with its own outcome and the
    /// signal number it was asked to stop by (0: none). Returns the largest
    /// signal number any rank has pending, or, if any rank failed, the error
    /// of the lowest failed rank on every rank (a [`Shared`] error; its
    /// message starts with "rank N: " when not every rank failed).
    pub fn check(&self, local: Result<(), Error>, signal: i32) -> Result<i32, Error> {
        if self.size == 1 {
            return match local {
                Ok(()) => Ok(signal),
                Err(e) => Err(Shared::error(exit_code(&e), e.to_string())),
            };
        }
        let failed = local.is_err();
        // MIN over [first failed rank, -signal, all failed]
        let send = [if failed { self.rank } else { self.size }, -signal, failed as i32];
        let mut recv = [0i32; 3];
        self.all_reduce_min(&send, &mut recv, local.as_ref().err());
        let (first, signal, all_failed) = (recv[0], -recv[1], recv[2] == 1);
        if first == self.size {
            return Ok(signal);
        }
        // the failed rank's exit code and message, to everyone
        let (mut code, mut text) = match (&local, self.rank == first) {
            (Err(e), true) => (exit_code(e) as u64, e.to_string().into_bytes()),
            _ => (0, Vec::new()),
        };
        let root = self.comm.process_at_rank(first);
        let mut header = [code, text.len() as u64];
        root.broadcast_into(&mut header[..]);
        code = header[0];
        text.resize(header[1] as usize, 0);
        root.broadcast_into(&mut text[..]);
        let message = String::from_utf8_lossy(&text).into_owned();
        let message = if all_failed { message } else { format!("rank {first}: {message}") };
        Err(Shared::error(code as u8, message))
    }

    /// The allreduce of an agreement, non-blocking so that a failed rank can
    /// give up on ranks that will not come (see the module doc).
    fn all_reduce_min(&self, send: &[i32; 3], recv: &mut [i32; 3], failure: Option<&Error>) {
        mpi::request::scope(|scope| {
            let mut request = self.comm.immediate_all_reduce_into(scope, &send[..], &mut recv[..], SystemOperation::min());
            let Some(failure) = failure else {
                request.wait();
                return;
            };
            let deadline = Instant::now() + TIMEOUT;
            loop {
                match request.test() {
                    Ok(_) => return,
                    Err(pending) => request = pending,
                }
                if Instant::now() > deadline {
                    eprintln!(
                        "porocontact: rank {}: {failure}\nporocontact: rank {}: the other ranks did not reach the next agreement within {} s (they are stuck in a collective call): aborting all ranks",
                        self.rank,
                        self.rank,
                        TIMEOUT.as_secs()
                    );
                    self.comm.abort(1);
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        })
    }
}
