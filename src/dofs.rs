//! Degrees of freedom: which node carries which unknowns, who owns them, and
//! their global numbers.
//!
//! Parallel layout: elements are split into contiguous ranges, one per rank
//! (vertical strips, since element (i, j) has index i*ny + j). A node belongs
//! to the rank of the first element that touches it. Each rank's unknowns are
//! numbered contiguously, rank by rank, so PETSc's ownership ranges are
//! ours. Every rank computes the same map from the (replicated, cheap)
//! structured mesh, so no communication is needed to build it.
//!
//! Eliminated unknowns (Dirichlet zero: fixed/roller displacements, drained
//! pressures) get index -1, which PETSc ignores in assembly. The normal
//! displacement of a rigid plate's nodes maps to one shared global unknown.

use crate::mesh::Mesh;
use crate::scene::{FluidBc, Scene, Side, SolidBc};

/// No unknown here (eliminated).
pub const NONE: i32 = -1;

/// Contiguous element range of `rank` among `size` ranks.
pub fn element_range(n_elements: usize, rank: usize, size: usize) -> (usize, usize) {
    (n_elements * rank / size, n_elements * (rank + 1) / size)
}

fn element_owner(n_elements: usize, size: usize, e: usize) -> usize {
    // the largest r with n_elements*r/size <= e
    let mut r = (e * size) / n_elements.max(1);
    while r + 1 < size && element_range(n_elements, r + 1, size).0 <= e {
        r += 1;
    }
    while r > 0 && element_range(n_elements, r, size).0 > e {
        r -= 1;
    }
    r
}

#[derive(Debug, Clone)]
pub struct DofMap {
    pub rank: usize,
    pub size: usize,
    /// Global indices [u_x, u_y, p] per node (NONE where eliminated or absent).
    pub node_dofs: Vec<[i32; 3]>,
    /// The side whose condition eliminated a displacement component (for reactions).
    pub constrained_by: Vec<[Option<Side>; 2]>,
    /// Owner rank of each node.
    pub node_owner: Vec<u32>,
    /// Global number of each node in the node-wise layout (owned nodes contiguous per rank).
    pub node_global: Vec<i32>,
    /// First unknown of each rank, and the total, length size + 1.
    pub rank_start: Vec<usize>,
    /// First node of each rank in the node-wise layout, length size + 1.
    pub node_rank_start: Vec<usize>,
    /// The plate's unknown and its side.
    pub plate: Option<(i32, Side)>,
    /// The indenter's depth under force control (m): one global unknown,
    /// the last of the last rank, with the force balance as its row.
    pub indenter: Option<i32>,
    /// The normal contact multiplier of each node (NONE off the contact
    /// window): top-surface nodes the indenter can reach.
    pub contact_dof: Vec<i32>,
    /// The tangential (friction) multiplier of each contact node; NONE
    /// everywhere for a frictionless interface.
    pub contact_dof_t: Vec<i32>,
    /// Per node: the drainage multiplier of a sealed contact (a flux, in
    /// the mass balance's scaled units), NONE elsewhere.
    pub drain_dof: Vec<i32>,
    pub n_contact: usize,
    pub n_contact_t: usize,
    pub n_displacement: usize,
    pub n_pressure: usize,
    pub has_pressure: bool,
    /// This rank's elements.
    pub elements: (usize, usize),
}

impl DofMap {
    pub fn new(scene: &Scene, mesh: &Mesh, rank: usize, size: usize) -> DofMap {
        let n_nodes = mesh.n_nodes();
        let ne = mesh.n_elements();
        let has_pressure = scene.material.has_pressure();
        let q1q1 = mesh.order == 1;
        let plate_side = scene.boundary.plate().map(|(s, _)| s);

        // What each node carries: eliminated (false) or free (true).
        #[derive(Clone, Copy)]
        enum U {
            Free,
            Eliminated(Side),
            Plate,
        }
        let mut kind = vec![[U::Free, U::Free]; n_nodes];
        let mut has_p = vec![false; n_nodes];
        for n in 0..n_nodes {
            has_p[n] = has_pressure && (q1q1 || mesh.is_vertex(n));
            for side in mesh.node_sides(n) {
                let bc = scene.boundary.side(side);
                let c = side.normal_component();
                if let SolidBc::Plate { .. } = bc.solid {
                    kind[n][c] = U::Plate;
                }
                if bc.fluid == Some(FluidBc::Drained) {
                    has_p[n] = false;
                }
            }
        }
        // Dirichlet wins over a plate link at corners: eliminations come last.
        for (n, k) in kind.iter_mut().enumerate() {
            for side in mesh.node_sides(n) {
                let c = side.normal_component();
                match scene.boundary.side(side).solid {
                    SolidBc::Fixed => *k = [U::Eliminated(side), U::Eliminated(side)],
                    SolidBc::Roller => k[c] = U::Eliminated(side),
                    _ => {}
                }
            }
        }

        let node_owner: Vec<u32> = (0..n_nodes)
            .map(|n| element_owner(ne, size, mesh.first_element_of_node(n)) as u32)
            .collect();
        let mut by_rank: Vec<Vec<usize>> = vec![Vec::new(); size];
        for n in 0..n_nodes {
            by_rank[node_owner[n] as usize].push(n);
        }

        let (_, nj) = mesh.node_grid();
        let is_contact = |n: usize| -> bool {
            let (i, j) = mesh.node_ij(n);
            scene.indenter.as_ref().is_some_and(|ind| j == nj - 1 && mesh.xn[i] >= ind.window[0] && mesh.xn[i] <= ind.window[1])
        };
        let frictional = scene.indenter.as_ref().is_some_and(|ind| ind.is_frictional());
        // a sealed contact: the drained top's pressure nodes the indenter
        // can reach keep their pressure unknown and get a drainage row
        // (assembly::drainage_entries); corners keep their sides' condition
        let sealed = |n: usize| {
            scene.indenter.as_ref().is_some_and(|ind| ind.sealed) && has_pressure && (q1q1 || mesh.is_vertex(n)) && is_contact(n) && mesh.node_sides(n).all(|s| s == Side::Top)
        };
        for (n, p) in has_p.iter_mut().enumerate() {
            *p |= sealed(n);
        }
        let mut drain_dof = vec![NONE; n_nodes];
        let mut contact_dof = vec![NONE; n_nodes];
        let mut contact_dof_t = vec![NONE; n_nodes];
        let mut n_contact = 0;
        let mut n_contact_t = 0;
        let mut node_dofs = vec![[NONE; 3]; n_nodes];
        let mut constrained_by = vec![[None; 2]; n_nodes];
        let mut node_global = vec![NONE; n_nodes];
        let mut rank_start = Vec::with_capacity(size + 1);
        let mut node_rank_start = Vec::with_capacity(size + 1);
        let mut next = 0i32;
        let mut next_node = 0i32;
        let mut plate = None;
        let mut indenter = None;
        let (mut n_u, mut n_p) = (0, 0);
        for (r, nodes) in by_rank.iter().enumerate() {
            rank_start.push(next as usize);
            node_rank_start.push(next_node as usize);
            for &n in nodes {
                node_global[n] = next_node;
                next_node += 1;
                for c in 0..2 {
                    match kind[n][c] {
                        U::Free => {
                            node_dofs[n][c] = next;
                            next += 1;
                            n_u += 1;
                        }
                        U::Eliminated(side) => constrained_by[n][c] = Some(side),
                        U::Plate => {}
                    }
                }
                if has_p[n] {
                    node_dofs[n][2] = next;
                    next += 1;
                    n_p += 1;
                }
                if sealed(n) {
                    drain_dof[n] = next;
                    next += 1;
                }
                if is_contact(n) {
                    contact_dof[n] = next;
                    next += 1;
                    n_contact += 1;
                    if frictional {
                        contact_dof_t[n] = next;
                        next += 1;
                        n_contact_t += 1;
                    }
                }
            }
            if r == size - 1 {
                if let Some(side) = plate_side {
                    plate = Some((next, side));
                    next += 1;
                    n_u += 1;
                }
                if scene.indenter.as_ref().is_some_and(|ind| ind.is_force_controlled()) {
                    indenter = Some(next);
                    next += 1;
                }
            }
        }
        rank_start.push(next as usize);
        node_rank_start.push(next_node as usize);
        if let Some((index, side)) = plate {
            let c = side.normal_component();
            for n in 0..n_nodes {
                if matches!(kind[n][c], U::Plate) {
                    node_dofs[n][c] = index;
                }
            }
        }
        DofMap {
            rank,
            size,
            node_dofs,
            constrained_by,
            node_owner,
            node_global,
            rank_start,
            node_rank_start,
            plate,
            indenter,
            contact_dof,
            contact_dof_t,
            drain_dof,
            n_contact,
            n_contact_t,
            n_displacement: n_u,
            n_pressure: n_p,
            has_pressure,
            elements: element_range(ne, rank, size),
        }
    }

    pub fn n_global(&self) -> usize {
        self.rank_start[self.size]
    }

    pub fn n_owned(&self) -> usize {
        self.rank_start[self.rank + 1] - self.rank_start[self.rank]
    }

    pub fn n_owned_nodes(&self) -> usize {
        self.node_rank_start[self.rank + 1] - self.node_rank_start[self.rank]
    }

    pub fn owns(&self, index: i32) -> bool {
        index >= 0
            && (index as usize) >= self.rank_start[self.rank]
            && (index as usize) < self.rank_start[self.rank + 1]
    }

    /// This rank's owned contact multipliers.
    pub fn owned_contact(&self) -> Vec<i32> {
        self.contact_dof.iter().copied().filter(|&g| self.owns(g)).collect()
    }

    /// This rank's owned unknowns of each field: (displacement, pressure).
    /// The contact multipliers (normal and tangential) go with the
    /// displacement: they constrain it node by node, and PCFIELDSPLIT needs
    /// every unknown in a split; a sealed contact's drainage multipliers go
    /// with the pressure.
    pub fn owned_fields(&self) -> (Vec<i32>, Vec<i32>) {
        let mut u = Vec::new();
        let mut p = Vec::new();
        for d in &self.node_dofs {
            for (c, &g) in d.iter().enumerate() {
                if self.owns(g) && self.plate.map(|(i, _)| i) != Some(g) {
                    if c < 2 {
                        u.push(g);
                    } else {
                        p.push(g);
                    }
                }
            }
        }
        // the rigid plate's and the indenter's position belong with the
        // displacements
        for i in self.plate.map(|(i, _)| i).into_iter().chain(self.indenter) {
            if self.owns(i) {
                u.push(i);
            }
        }
        u.extend(self.contact_dof.iter().chain(&self.contact_dof_t).copied().filter(|&g| g != NONE && self.owns(g)));
        // a sealed contact's drainage multipliers are fluxes, paired with
        // the surface pressures
        p.extend(self.drain_dof.iter().copied().filter(|&g| g != NONE && self.owns(g)));
        u.sort_unstable();
        p.sort_unstable();
        (u, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_owner_matches_ranges() {
        for size in 1..5 {
            for ne in [1usize, 7, 10, 101] {
                if ne < size {
                    continue;
                }
                for r in 0..size {
                    let (lo, hi) = element_range(ne, r, size);
                    for e in lo..hi {
                        assert_eq!(element_owner(ne, size, e), r);
                    }
                }
            }
        }
    }
}
