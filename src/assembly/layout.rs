//! Where the entries of the Jacobian (COO values) and of the residual
//! go: their global rows and columns, in the order the assembly fills them.

use super::contact_rows::drainage_entries;
use super::Discretization;
use crate::condensation::{bulk_block, SchurLayout};
use crate::dofs::NONE;

impl Discretization {
    /// The COO pattern of the Jacobian: every (row, col) of every owned
    /// element matrix, in the order `jacobian` fills the values.
    pub fn coo_pattern(&self) -> (Vec<i32>, Vec<i32>) {
        let n = self.n_loc;
        let ne = self.n_local_elements();
        let mut rows = Vec::with_capacity(ne * n * n);
        let mut cols = Vec::with_capacity(ne * n * n);
        for k in 0..ne {
            let d = &self.elem_dofs[k * n..(k + 1) * n];
            for &r in d {
                for &c in d {
                    // keep the pattern position even for eliminated entries so
                    // that values line up; PETSc ignores negative indices
                    rows.push(r);
                    cols.push(if r == NONE { NONE } else { c });
                }
            }
        }
        for cn in &self.contact {
            for &r in &cn.dofs {
                for &c in &cn.dofs {
                    rows.push(r);
                    cols.push(if r == NONE { NONE } else { c });
                }
            }
            if let Some((d, _)) = self.depth_unknown {
                // in `force_control_entries` order: the node's rows against
                // the depth, then the force balance against the node and the depth
                for &r in &cn.dofs {
                    rows.push(r);
                    cols.push(if r == NONE { NONE } else { d });
                }
                for &c in cn.dofs.iter().chain(&[d]) {
                    rows.push(d);
                    cols.push(c);
                }
            }
            if let Some(([p, q], _)) = cn.drain {
                // in `drainage_entries` order
                rows.extend([p, q, q]);
                cols.extend([q, q, p]);
            }
        }
        (rows, cols)
    }

    /// The contact-free bulk's values at the contact entries of
    /// `coo_pattern` (after the element entries), in its order: the
    /// identity on each node's multiplier rows (`bulk_block`), on the depth
    /// row under force control, and a free node's drainage rows (p = 0), so
    /// that out of contact only the force columns differ from the Jacobian.
    pub fn bulk_contact_values(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for (k, cn) in self.contact.iter().enumerate() {
            v.extend(bulk_block());
            if self.depth_unknown.is_some() {
                // the depth's diagonal once (the first node's entry)
                v.extend([0.0; 8]);
                v.push(if k == 0 { 1.0 } else { 0.0 });
            }
            if cn.drain.is_some() {
                v.extend(drainage_entries(false, 0.0, 0.0).1);
            }
        }
        v
    }

    /// The contact entries as the Schur path sees them (one rank: the
    /// depth's diagonal in A is the first contact node's entry).
    pub fn schur_layout(&self) -> SchurLayout {
        assert!(self.dofs.size == 1 && (self.depth_unknown.is_none() || !self.contact.is_empty()), "the Schur path runs on one rank, with a contact window");
        let (rows, cols) = self.coo_pattern();
        let el = self.element_jacobian_len();
        let nodes: Vec<Vec<i32>> = self.contact.iter().map(|cn| cn.dofs.iter().copied().chain(cn.drain.iter().flat_map(|(pq, _)| *pq)).collect()).collect();
        let globals: Vec<i32> = self.depth_unknown.iter().map(|(d, _)| *d).collect();
        let multipliers = self.contact.iter().flat_map(|cn| [cn.dofs[2], cn.dofs[3]].into_iter().chain(cn.drain.map(|([_, q], _)| q)));
        let constraints = multipliers.chain(globals.iter().copied()).filter(|&g| g >= 0).collect();
        SchurLayout {
            rows: rows[el..].to_vec(),
            cols: cols[el..].to_vec(),
            bulk: self.bulk_contact_values(),
            nodes,
            globals,
            constraints,
        }
    }

    /// The number of Jacobian COO entries of this rank's elements (the
    /// contact entries follow them).
    pub fn element_jacobian_len(&self) -> usize {
        self.n_local_elements() * self.n_loc * self.n_loc
    }

    /// Global indices of the residual entries `assemble` produces, in order.
    pub fn residual_indices(&self) -> Vec<i32> {
        let mut idx = self.elem_dofs.clone();
        for cn in &self.contact {
            idx.extend_from_slice(&cn.dofs);
            if let Some((d, _)) = self.depth_unknown {
                idx.push(d);
            }
            if let Some(([p, q], _)) = cn.drain {
                idx.extend([p, q]);
            }
        }
        idx
    }
}
