//! The assembly loop over this rank's elements: each element's residual
//! and Jacobian from the scaled reference pieces (`poroelastic`), in the
//! lab frame or, for steady sliding, with the transport matrix in the rate
//! slot; and the reactions at eliminated dofs.

use super::{Discretization, Frame, Reactions};
use crate::physics::poroelastic;
use crate::scene::Side;

/// What one pass of the assembly loop should produce.
pub struct Targets<'a> {
    pub residual: Option<&'a mut Vec<f64>>,
    pub jacobian: Option<&'a mut Vec<f64>>,
    pub reactions: Option<&'a mut Reactions>,
}

impl Discretization {
    /// The assembly loop. `u` and `u_t` are gathered arrays (see `gathered`);
    /// fills the residual entries and the Jacobian's COO values in the
    /// layout's order (`CooLayout`: the elements', then the contact rows'),
    /// and the reactions, as requested.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble(&self, time: f64, dt: f64, shift: f64, u: &[f64], u_t: &[f64], old: &[f64], t: Targets) {
        let n = self.n_loc;
        let (mut a, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
        let (mut ul, mut utl) = (vec![0.0; n], vec![0.0; n]);
        let Targets {
            mut residual,
            mut jacobian,
            mut reactions,
        } = t;
        if let Some(r) = residual.as_deref_mut() {
            r.clear();
        }
        if let Some(j) = jacobian.as_deref_mut() {
            j.clear();
        }
        let (e0, _) = self.dofs.elements;
        for span in self.layout.elements() {
            let k = span.element;
            let cons = &self.elem_constraint[span.residual.clone()];
            let constrained = cons.iter().any(|c| c.is_some());
            if residual.is_none() && jacobian.is_none() && !constrained {
                continue; // a reactions-only pass needs just the supported elements
            }
            let (_, h) = self.mesh.element_box(e0 + k);
            let h = &h[..self.mesh.dim];
            self.pieces.matrices(h, dt, &mut a, &mut m);
            if let Frame::Comoving { vx, supg, .. } = self.frame {
                // the rate is the transport term, linear in U itself: the
                // caller passes U as `u_t` and a shift of 1
                self.convective_matrix(e0 + k, h, vx, dt, supg, &mut m);
            }
            if residual.is_some() || reactions.is_some() {
                self.local_values(k, u, &mut ul);
                self.local_values(k, u_t, &mut utl);
                for i in 0..n {
                    let row = &a[i * n..(i + 1) * n];
                    let mrow = &m[i * n..(i + 1) * n];
                    let r: f64 = row.iter().zip(&ul).map(|(x, y)| x * y).sum::<f64>()
                        + mrow.iter().zip(&utl).map(|(x, y)| x * y).sum::<f64>();
                    if let Some(res) = residual.as_deref_mut() {
                        res.push(r);
                    }
                    if let (Some(reac), Some((side, c))) = (reactions.as_deref_mut(), cons[i]) {
                        reac[side as usize][c] += r;
                    }
                }
            }
            if let Some(res) = residual.as_deref() {
                assert_eq!(res.len(), span.residual.end, "element {k}'s residual entries");
            }
            if let Some(jac) = jacobian.as_deref_mut() {
                assert_eq!(jac.len(), span.values.start, "element {k}'s Jacobian entries");
                jac.extend(a.iter().zip(&m).map(|(x, y)| x + shift * y));
            }
        }
        self.assemble_contact(time, dt, u, old, residual, jacobian);
    }

    /// The transport matrix of element `e` in the pressure row scaling,
    /// with the outflow side's edge term where the element touches it.
    fn convective_matrix(
        &self,
        e: usize,
        h: &[f64],
        vx: f64,
        tau: f64,
        supg: bool,
        out: &mut [f64],
    ) {
        if !self.with_pressure {
            out.fill(0.0);
            return;
        }
        poroelastic::convective_matrix(&self.re, h, vx, tau, out);
        let diffusivity = self.scene.material.diffusivity();
        if supg && diffusivity > 0.0 {
            poroelastic::supg_matrix(&self.re, h, vx, tau, diffusivity, out);
        }
        // the material leaves through the right side when the indenter
        // moves left (vx < 0), and through the left one otherwise
        let (outflow, n_xi) = if vx < 0.0 {
            (Side::Right, 1.0)
        } else {
            (Side::Left, -1.0)
        };
        let [i, _, _] = self.mesh.element_ijk(e);
        let on_outflow = if n_xi > 0.0 {
            i + 1 == self.mesh.nx
        } else {
            i == 0
        };
        if on_outflow
            && self.scene.boundary.side(outflow).fluid != Some(crate::scene::FluidBc::Drained)
        {
            poroelastic::outflow_edge_matrix(&self.re, h, vx, tau, n_xi, out);
        }
        let n = self.n_loc;
        for v in &mut out[self.re.dim * self.re.n_u * n..] {
            *v *= self.pressure_scale;
        }
    }
}
