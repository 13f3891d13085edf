//! The contact Jacobian's solve in stages whose dt changes at every step
//! (a relaxation's growing hold steps), on one rank: one factorization of
//! the contact-free bulk per dt, with MUMPS's Schur complement over the
//! unknowns of the nodes in contact (`petsc::SchurFactor`).
//!
//! There the columns of A⁻¹ of the condensation proper would serve one step
//! only, so that path factors the whole Jacobian instead and keeps the
//! factor for GMRES over the step's later Newton iterations (3-4 solves
//! each). Here a Newton iteration costs one solve and a dense LU of the
//! Schur block: the contact blocks differ from A's only on the Schur
//! unknowns, so the Schur complement of the Jacobian is S_A + E, with E the
//! blocks' differences from `bulk_block`, and the solve is exact.
//!
//! The Schur set is the nodes in contact and `MARGIN` nodes either side,
//! not the whole contact window: a larger set makes every factorization
//! dearer (its unknowns are eliminated last). A node out of contact (λ = 0,
//! its multiplier rows A's) outside the set differs from A only in its
//! force columns: its λ is r_λ, and those columns move to the right-hand
//! side before the solve. A node that comes into contact outside the set
//! makes a new set, with a new symbolic factorization.

use super::{bulk_block, is_decoupled, BLOCK};
use crate::dofs::NONE;
use crate::petsc::{self, Mat, SchurFactor, Vector};

/// Nodes of the contact window added to the Schur set on either side of
/// the nodes in contact (in window order), so that an edge moving by a few
/// nodes keeps the set.
const MARGIN: usize = 4;

pub struct SchurPath {
    /// The contact window's nodes' unknowns ([u_x, u_y, λ_n, λ_t], NONE
    /// where absent), in the condensation's order.
    nodes: Vec<[i32; 4]>,
    /// The nodes in contact when the set was made, which nodes are in it
    /// (those and `MARGIN` either side), the factor built for it, and each
    /// node's unknowns' positions in its Schur block.
    core: Vec<bool>,
    members: Vec<bool>,
    factor: Option<SchurFactor>,
    slots: Vec<[Option<usize>; 4]>,
    /// The factor holds the current bulk.
    bulk_current: bool,
    block: Vec<f64>,
    /// The force columns of the nodes outside the set: (u row, λ column,
    /// value), moved to the right-hand side by `solve`.
    moved: Vec<(usize, usize, f64)>,
    work: Vector,
    /// Schur sets made, factorizations and solves, over all sets.
    pub sets: usize,
    pub factorizations: usize,
    pub solves: usize,
}

impl SchurPath {
    /// For the window's `nodes`; `template` has the system's layout.
    pub fn new(nodes: &[[i32; 4]], template: &Vector) -> petsc::Result<SchurPath> {
        Ok(SchurPath {
            nodes: nodes.to_vec(),
            core: vec![false; nodes.len()],
            members: vec![false; nodes.len()],
            factor: None,
            slots: Vec::new(),
            bulk_current: false,
            block: Vec::new(),
            moved: Vec::new(),
            work: template.duplicate()?,
            sets: 0,
            factorizations: 0,
            solves: 0,
        })
    }

    /// The bulk matrix's values changed (a new dt).
    pub fn bulk_changed(&mut self) {
        self.bulk_current = false;
    }

    /// The Jacobian's contact blocks (every node's, in node order): a new
    /// Schur set if a node in contact lies outside it, the bulk factored if
    /// it changed, and the Schur block set to S_A + E.
    pub fn set_blocks(&mut self, bulk: &Mat, blocks: &[[f64; BLOCK]]) -> petsc::Result<()> {
        let coupled: Vec<bool> = self.nodes.iter().zip(blocks).map(|(d, b)| !is_decoupled(d, b)).collect();
        if self.factor.is_none() || coupled.iter().zip(&self.members).any(|(&c, &m)| c && !m) {
            self.new_set(bulk, &coupled)?;
        }
        if !self.bulk_current {
            if let Err(e) = self.factor.as_mut().expect("made above").factor(bulk) {
                // MUMPS keeps a failed factor's error: start afresh
                self.factor = None;
                return Err(e);
            }
            self.factorizations += 1;
            self.bulk_current = true;
        }
        let factor = self.factor.as_mut().expect("made above");
        let m = factor.size();
        self.block.clear();
        self.block.extend_from_slice(factor.bulk_schur());
        self.moved.clear();
        let t = bulk_block();
        for (k, (d, b)) in self.nodes.iter().zip(blocks).enumerate() {
            let e = |i: usize, j: usize| b[i * 4 + j] - t[i * 4 + j];
            if self.members[k] {
                let slots = &self.slots[k];
                for (i, si) in slots.iter().enumerate() {
                    for (j, sj) in slots.iter().enumerate() {
                        if let (Some(r), Some(c)) = (si, sj) {
                            self.block[c * m + r] += e(i, j);
                        }
                    }
                }
            } else {
                for i in (0..2).filter(|&i| d[i] != NONE) {
                    for j in (2..4).filter(|&j| d[j] != NONE && e(i, j) != 0.0) {
                        self.moved.push((d[i] as usize, d[j] as usize, e(i, j)));
                    }
                }
            }
        }
        factor.set_schur_block(&self.block)
    }

    /// The nodes in contact (`coupled`) and those the old set was made
    /// for, with `MARGIN` nodes either side: its symbolic factorization.
    /// With no node in contact the set is empty (a plain LU factor).
    fn new_set(&mut self, bulk: &Mat, coupled: &[bool]) -> petsc::Result<()> {
        let n = self.nodes.len();
        let core: Vec<bool> = (0..n).map(|k| coupled[k] || self.core[k]).collect();
        let mut members = vec![false; n];
        for k in (0..n).filter(|&k| core[k]) {
            members[k.saturating_sub(MARGIN)..(k + MARGIN + 1).min(n)].fill(true);
        }
        let mut unknowns: Vec<i32> = (0..n).filter(|&k| members[k]).flat_map(|k| self.nodes[k]).filter(|&g| g != NONE).collect();
        unknowns.sort_unstable();
        let position = |g: i32| (g != NONE).then(|| unknowns.binary_search(&g).expect("listed"));
        self.slots = (0..n).map(|k| if members[k] { self.nodes[k].map(position) } else { [None; 4] }).collect();
        self.factor = None;
        self.factor = Some(SchurFactor::new(bulk, &unknowns, "bulk_")?);
        self.core = core;
        self.members = members;
        self.bulk_current = false;
        self.sets += 1;
        Ok(())
    }

    /// x = J⁻¹ r with the blocks last set.
    pub fn solve(&mut self, r: &Vector, x: &mut Vector) -> petsc::Result<()> {
        let factor = self.factor.as_mut().ok_or_else(|| petsc::PetscError::bad_state("the Schur path's factor failed".into()))?;
        self.solves += 1;
        let solved = if self.moved.is_empty() {
            factor.solve(r, x)
        } else {
            self.work.copy_from(r)?;
            {
                // one rank: local positions are the global unknowns
                let rr = r.read()?;
                let mut w = self.work.write()?;
                for &(i, j, v) in &self.moved {
                    w[i] -= v * rr[j];
                }
            }
            factor.solve(&self.work, x)
        };
        if solved.is_err() {
            // a failed solve (a singular Schur block) leaves the factor's
            // state unknown: the next Jacobian builds it afresh
            self.factor = None;
        }
        solved
    }
}
