//! A preconditioner written in Rust (PCSHELL): PETSc calls `apply` through
//! a trampoline that borrows the Rust object and turns its error into a
//! PETSc error with the message.

use std::cell::RefCell;
use std::ffi::CString;
use std::os::raw::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::rc::Rc;

use super::error::{call, Result};
use super::ffi;
use super::ts::{callback_code, CallbackError, Pc};
use super::vector::Vector;

/// x = M^-1 r for the preconditioner M.
pub trait ShellPreconditioner {
    fn apply(&mut self, r: &Vector, x: &mut Vector) -> std::result::Result<(), CallbackError>;
}

/// What the PC's context points to; kept alive by the caller as long as
/// the PC is used (the run's solver context holds it).
pub struct ShellHandle {
    _object: Box<Rc<RefCell<dyn ShellPreconditioner>>>,
}

unsafe extern "C" fn apply_trampoline(pc: ffi::PC, r: ffi::Vec, x: ffi::Vec) -> ffi::PetscErrorCode {
    let mut ctx: *mut c_void = std::ptr::null_mut();
    // SAFETY: the context is the Box<Rc<..>> set in `install`, alive in the ShellHandle.
    let code = unsafe { ffi::PCShellGetContext(pc, &mut ctx as *mut *mut c_void as *mut c_void) };
    if code != 0 {
        return code;
    }
    // SAFETY: as above.
    let object = unsafe { &*(ctx as *const Rc<RefCell<dyn ShellPreconditioner>>) };
    let r = Vector::borrowed(r);
    let mut x = Vector::borrowed(x);
    let result = catch_unwind(AssertUnwindSafe(|| object.borrow_mut().apply(&r, &mut x)));
    callback_code(result, "preconditioner").0
}

/// Make `pc` a shell preconditioner that applies `object`.
pub fn install(pc: &Pc, name: &str, object: Rc<RefCell<dyn ShellPreconditioner>>) -> Result<ShellHandle> {
    let boxed: Box<Rc<RefCell<dyn ShellPreconditioner>>> = Box::new(object);
    let ctx = &*boxed as *const Rc<RefCell<dyn ShellPreconditioner>> as *mut c_void;
    let shell = CString::new("shell").unwrap();
    call!(PCSetType(pc.raw, shell.as_ptr()))?;
    call!(PCShellSetContext(pc.raw, ctx))?;
    call!(PCShellSetApply(pc.raw, Some(apply_trampoline)))?;
    let n = CString::new(name).unwrap_or_default();
    call!(PCShellSetName(pc.raw, n.as_ptr()))?;
    Ok(ShellHandle { _object: boxed })
}
