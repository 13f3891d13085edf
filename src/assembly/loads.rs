//! External loads: the nodal forces of the traction sides.

use super::Discretization;
use crate::dofs::NONE;
use crate::physics::poroelastic;
use crate::scene::{Side, SolidBc};

impl Discretization {
    /// External nodal loads of the traction sides at time t, as (global dof, value).
    pub fn traction_loads(&self, t: f64) -> Vec<(i32, f64)> {
        let mut loads = Vec::new();
        let (e0, e1) = self.dofs.elements;
        let o = self.mesh.order;
        let mut nodes = Vec::new();
        for side in Side::ALL {
            let SolidBc::Traction { x, y } = &self.scene.boundary.side(side).solid else {
                continue;
            };
            let tr = [x.value(t), y.value(t)];
            for e in self.mesh.side_elements(side) {
                if e < e0 || e >= e1 {
                    continue;
                }
                let (_, h) = self.mesh.element_box(e);
                self.mesh.element_nodes(e, &mut nodes);
                let m = o + 1;
                // local tensor indices of the nodes on this side, along the side
                let on_side: Vec<usize> = match side {
                    Side::Left => (0..m).map(|b| b * m).collect(),
                    Side::Right => (0..m).map(|b| b * m + o).collect(),
                    Side::Bottom => (0..m).collect(),
                    Side::Top => (0..m).map(|a| o * m + a).collect(),
                };
                let len = if matches!(side, Side::Left | Side::Right) { h[1] } else { h[0] };
                let w = poroelastic::edge_load_weights(o, len);
                for (k, &local) in on_side.iter().enumerate() {
                    let n = nodes[local];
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
