//! The indenter's frame of a steady scene, as pure functions of the scene:
//! the frame's velocity, depth and reference time ([`frame`]), and the
//! scene as the comoving equations see it ([`comoving_scene`]). The set-up
//! (`setup.rs`), `plan` and the steady solve (`comoving.rs`) all read it.

use crate::assembly::Frame;
use crate::scene::{FluidBc, Scene};

/// The comoving frame of a steady scene: the indenter's signed velocity, the
/// final depth of its program, and the reference time of the mass-balance
/// rows, the time to cross the smallest element (as a transient step of
/// one element's sliding would be).
pub fn frame(scene: &Scene) -> Option<Frame> {
    let (ind, st) = (scene.indenter.as_ref()?, scene.steady.as_ref()?);
    // under force control the depth is an unknown, and the loads are read
    // at the end of the force program
    let (time, depth) = match &ind.force {
        Some(force) => (force.points.last()?.0, 0.0),
        None => *ind.depth.points.last()?,
    };
    Some(Frame::Comoving { vx: ind.direction * st.velocity, tau: scene.mesh.h_min / st.velocity, depth, time, supg: st.supg })
}

/// The scene as the comoving frame solves it: the side where the material
/// enters carries the transport's inflow condition, the material arrives
/// undisturbed (ε_v = 0, imposed weakly by the integrated transport term),
/// in place of a drained condition.
///
/// Why: the transport term -vx ∂_ξ ε_v is first order along ξ and needs an
/// inflow value; a drained side (p = 0) removes the pressure test
/// functions there, so nothing would fix the part of ε_v that is constant
/// along a streamline (measured: the undrained limit 3 % too compliant on a
/// 0.6 m domain, 0.7 % on the paper's; with the inflow condition 0.1 %).
/// Far upstream (tens of contact widths) p = 0 and ε_v = 0 both hold; the
/// transient solver gets ε_v = 0 from its initial state instead.
pub fn comoving_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    let moving_left = s.indenter.as_ref().is_some_and(|i| i.direction < 0.0);
    let inflow = if moving_left { &mut s.boundary.left } else { &mut s.boundary.right };
    if inflow.fluid == Some(FluidBc::Drained) {
        inflow.fluid = Some(FluidBc::Impermeable);
    }
    s
}

