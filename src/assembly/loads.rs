//! External loads: the nodal forces of the traction sides.

use super::Discretization;
use crate::dofs::NONE;
use crate::fe::tensor_index;
use crate::physics::poroelastic;
use crate::scene::SolidBc;

impl Discretization {
    /// External nodal loads of the traction sides at time t, as (global dof, value).
    pub fn traction_loads(&self, t: f64) -> Vec<(i32, f64)> {
        let mut loads = Vec::new();
        let (e0, e1) = self.dofs.elements;
        let (o, dim) = (self.mesh.order, self.mesh.dim);
        let mut nodes = Vec::new();
        for &side in self.scene.boundary.sides() {
            let SolidBc::Traction { x, y, z } = &self.scene.boundary.side(side).solid else {
                continue;
            };
            let tr = [
                x.value(t),
                y.value(t),
                z.as_ref().map_or(0.0, |z| z.value(t)),
            ];
            // the side's normal axis, and the face's (edge's) axes in order
            let normal = side.normal_component();
            let at = if side.is_max() { o } else { 0 };
            let along: Vec<usize> = (0..dim).filter(|&a| a != normal).collect();
            for e in self.mesh.side_elements(side) {
                if e < e0 || e >= e1 {
                    continue;
                }
                let (_, h) = self.mesh.element_box(e);
                self.mesh.element_nodes(e, &mut nodes);
                // the consistent weights of the face's nodes, first axis fastest
                let w = match along[..] {
                    [a] => poroelastic::edge_load_weights(o, h[a]),
                    [a, b] => poroelastic::face_load_weights(o, [h[a], h[b]]),
                    _ => unreachable!("a side of a {dim}D element"),
                };
                for (local, &n) in nodes.iter().enumerate() {
                    let ti = tensor_index(dim, o, local);
                    if ti[normal] != at {
                        continue;
                    }
                    let k = along.iter().rev().fold(0, |k, &a| k * (o + 1) + ti[a]);
                    for (&g, &t) in self.dofs.node_dofs[n].iter().zip(&tr) {
                        if g != NONE && t != 0.0 {
                            loads.push((g, w[k] * t));
                        }
                    }
                }
            }
        }
        loads
    }
}
