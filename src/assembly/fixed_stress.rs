//! The fixed-stress preconditioning matrix of the pressure Schur
//! complement (poroelastic scenes): one n_p x n_p block per element on its
//! pressure corners (4 in 2D, 8 in 3D), in the pressure split's numbering.

use super::Discretization;
use crate::dofs::NONE;
use crate::physics::poroelastic;

impl Discretization {
    /// COO pattern of the fixed-stress Schur preconditioning matrix (pressure split numbering).
    pub fn schur_pre_pattern(&self) -> (Vec<i32>, Vec<i32>) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        for d in self.elem_p_split.chunks(self.re.n_p) {
            for &r in d {
                for &c in d {
                    rows.push(r);
                    cols.push(if r == NONE { NONE } else { c });
                }
            }
        }
        (rows, cols)
    }

    /// Values of the fixed-stress matrix for step dt, in pattern order.
    pub fn schur_pre_values(&self, dt: f64, out: &mut Vec<f64>) {
        out.clear();
        let np = self.re.n_p;
        let mut block = vec![0.0; np * np];
        let (e0, _) = self.dofs.elements;
        for k in 0..self.elem_p_split.len() / np {
            let (_, h) = self.mesh.element_box(e0 + k);
            poroelastic::fixed_stress_block(
                &self.re,
                &h[..self.mesh.dim],
                &self.constants,
                dt,
                &mut block,
            );
            let s2 = self.pressure_scale * self.pressure_scale;
            out.extend(block.iter().map(|v| v * s2));
        }
    }
}
