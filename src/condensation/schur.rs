//! The contact Jacobian's solve through one factorization of the
//! contact-free bulk per dt, with MUMPS's Schur complement over the
//! unknowns of the nodes in contact (`petsc::SchurFactor`), on one rank.
//!
//! It serves the stages whose dt changes at every step (a relaxation's
//! growing hold steps), where the columns of A⁻¹ of the condensation proper
//! would serve one step only, and every stage of the scenes whose contact
//! rows are not node-local (force control: the depth unknown couples every
//! node; a sealed contact: the drainage multipliers), which that
//! condensation does not take.
//!
//! Write the Jacobian as J = A + E: A is the bulk plus `SchurLayout::bulk`
//! on the contact entries (the identity on every multiplier row, a free
//! node's drainage row), E the rest of the contact entries. If E lives on
//! the Schur set s, the Schur complement of J over s is S_A + E_ss, and a
//! solve with J is MUMPS's forward pass, a dense LU of S_A + E_ss and its
//! backward pass: one solve per Newton iteration, exact, and no new sparse
//! factorization for a new E.
//!
//! An unknown whose rows in J and A are both the identity's (a multiplier
//! out of contact) is known before the solve, x_j = r_j: E's entries in its
//! column (the force columns) move to the right-hand side, wherever their
//! row. Every other entry of E must lie in s × s. The set is the nodes with
//! such entries, with `MARGIN` nodes either side (a larger set makes every
//! factorization dearer: its unknowns are eliminated last), and the global
//! unknowns with such entries (the depth); an entry outside it makes a new
//! set, with a new symbolic factorization.

use std::collections::HashMap;

use crate::petsc::{self, Mat, SchurFactor, Vector};

/// Nodes of the contact window added to the Schur set on either side of
/// the nodes in contact (in window order), so that an edge moving by a few
/// nodes keeps the set.
const MARGIN: usize = 4;

/// What the Schur path needs to know of the contact entries of the
/// Jacobian (one rank: global indices are local).
pub struct SchurLayout {
    /// The contact entries' (row, column), in the Jacobian's COO order
    /// after the element entries (`assembly::CooLayout`; negative: an
    /// eliminated unknown).
    pub rows: Vec<i32>,
    pub cols: Vec<i32>,
    /// A's values at those entries.
    pub bulk: Vec<f64>,
    /// Each contact-window node's unknowns (in window order), and the
    /// unknowns of no node (the depth under force control).
    pub nodes: Vec<Vec<i32>>,
    pub globals: Vec<i32>,
    /// The unknowns with no element entries (the multipliers, the depth).
    pub constraints: Vec<i32>,
}

/// Where an unknown of the contact entries belongs.
#[derive(Clone, Copy, PartialEq)]
enum Owner {
    Node(usize),
    Global(usize),
}

pub struct SchurPath {
    layout: SchurLayout,
    owner: HashMap<i32, Owner>,
    /// Constraint unknowns whose row and column in A are the identity's.
    identity_in_a: Vec<i32>,
    /// The nodes and globals the set was made for (with E entries), the
    /// nodes in it (those and `MARGIN` either side), the factor built for
    /// it, and each unknown's position in its Schur block.
    core: Vec<bool>,
    members: Vec<bool>,
    globals_in: Vec<bool>,
    factor: Option<SchurFactor>,
    position: HashMap<i32, usize>,
    /// The factor holds the current bulk.
    bulk_current: bool,
    block: Vec<f64>,
    /// E's entries in known unknowns' columns: (row, column, value), moved
    /// to the right-hand side by `solve`.
    moved: Vec<(usize, usize, f64)>,
    work: Vector,
    /// Schur sets made, factorizations and solves, over all sets.
    pub sets: usize,
    pub factorizations: usize,
    pub solves: usize,
}

impl SchurPath {
    /// For the contact entries of `layout`; `template` has the system's layout.
    pub fn new(layout: SchurLayout, template: &Vector) -> petsc::Result<SchurPath> {
        let mut owner = HashMap::new();
        for (k, unknowns) in layout.nodes.iter().enumerate() {
            owner.extend(unknowns.iter().filter(|&&g| g >= 0).map(|&g| (g, Owner::Node(k))));
        }
        owner.extend(layout.globals.iter().enumerate().map(|(k, &g)| (g, Owner::Global(k))));
        let rows_as_identity = identity_rows(&layout, &layout.bulk);
        let mut identity_in_a: Vec<i32> = layout.constraints.iter().copied().filter(|j| rows_as_identity.binary_search(j).is_ok() && zero_column(&layout, *j)).collect();
        identity_in_a.sort_unstable();
        let (n, m) = (layout.nodes.len(), layout.globals.len());
        Ok(SchurPath {
            owner,
            identity_in_a,
            core: vec![false; n],
            members: vec![false; n],
            globals_in: vec![false; m],
            factor: None,
            position: HashMap::new(),
            bulk_current: false,
            block: Vec::new(),
            moved: Vec::new(),
            work: template.duplicate()?,
            sets: 0,
            factorizations: 0,
            solves: 0,
            layout,
        })
    }

    /// The bulk matrix's values changed (a new dt).
    pub fn bulk_changed(&mut self) {
        self.bulk_current = false;
    }

    /// The Jacobian's contact entries (`values`, in `layout` order; empty:
    /// A's): a new Schur set if E has entries outside it, the bulk factored
    /// if it changed, and the Schur block set to S_A + E_ss.
    pub fn set_entries(&mut self, bulk: &Mat, values: &[f64]) -> petsc::Result<()> {
        let l = &self.layout;
        let values = if values.is_empty() { &l.bulk[..] } else { values };
        assert_eq!(values.len(), l.rows.len(), "the contact entries of the Jacobian's pattern");
        let rows_as_identity = identity_rows(l, values);
        let known: Vec<i32> = self.identity_in_a.iter().copied().filter(|j| rows_as_identity.binary_search(j).is_ok()).collect();
        let entries: Vec<(i32, i32, f64)> = (0..values.len())
            .filter(|&k| l.rows[k] >= 0 && l.cols[k] >= 0 && values[k] != l.bulk[k])
            .map(|k| (l.rows[k], l.cols[k], values[k] - l.bulk[k]))
            .collect();
        let (moved, kept): (Vec<_>, Vec<_>) = entries.into_iter().partition(|(_, j, _)| known.binary_search(j).is_ok());
        let outside = kept.iter().any(|(i, j, _)| !self.position.contains_key(i) || !self.position.contains_key(j));
        if self.factor.is_none() || outside {
            self.new_set(bulk, &kept)?;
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
        for (i, j, v) in kept {
            self.block[self.position[&j] * m + self.position[&i]] += v;
        }
        self.moved = moved.into_iter().map(|(i, j, v)| (i as usize, j as usize, v)).collect();
        factor.set_schur_block(&self.block)
    }

    /// The nodes and globals of the `kept` entries and those the old set was
    /// made for, with `MARGIN` nodes either side: its symbolic
    /// factorization. With no such entry the set is empty (a plain LU).
    fn new_set(&mut self, bulk: &Mat, kept: &[(i32, i32, f64)]) -> petsc::Result<()> {
        for &g in kept.iter().flat_map(|(i, j, _)| [i, j]) {
            match self.owner.get(&g) {
                Some(Owner::Node(k)) => self.core[*k] = true,
                Some(Owner::Global(k)) => self.globals_in[*k] = true,
                None => panic!("a contact entry at unknown {g}, which belongs to no contact node"),
            }
        }
        let n = self.core.len();
        let mut members = vec![false; n];
        for k in (0..n).filter(|&k| self.core[k]) {
            members[k.saturating_sub(MARGIN)..(k + MARGIN + 1).min(n)].fill(true);
        }
        let l = &self.layout;
        let node_unknowns = (0..n).filter(|&k| members[k]).flat_map(|k| l.nodes[k].iter().copied());
        let global_unknowns = l.globals.iter().zip(&self.globals_in).filter(|(_, &i)| i).map(|(&g, _)| g);
        let mut unknowns: Vec<i32> = node_unknowns.chain(global_unknowns).filter(|&g| g >= 0).collect();
        unknowns.sort_unstable();
        unknowns.dedup();
        self.position = unknowns.iter().enumerate().map(|(p, &g)| (g, p)).collect();
        self.factor = None;
        self.factor = Some(SchurFactor::new(bulk, &unknowns, "bulk_")?);
        self.members = members;
        self.bulk_current = false;
        self.sets += 1;
        Ok(())
    }

    /// x = J⁻¹ r with the entries last set.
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

/// The constraint unknowns whose row of the contact entries with `values`
/// is the identity's (sorted). Their rows have no element entries.
fn identity_rows(l: &SchurLayout, values: &[f64]) -> Vec<i32> {
    let mut rows: HashMap<i32, (f64, bool)> = l.constraints.iter().map(|&j| (j, (0.0, false))).collect();
    for k in 0..l.rows.len() {
        if let Some((diagonal, off)) = rows.get_mut(&l.rows[k]) {
            if l.cols[k] == l.rows[k] {
                *diagonal += values[k];
            } else if l.cols[k] >= 0 && values[k] != 0.0 {
                *off = true;
            }
        }
    }
    let mut identity: Vec<i32> = rows.into_iter().filter(|(_, (d, off))| *d == 1.0 && !off).map(|(j, _)| j).collect();
    identity.sort_unstable();
    identity
}

/// Column `j` of A's contact entries is zero off the diagonal (a constraint
/// unknown has no element entries).
fn zero_column(l: &SchurLayout, j: i32) -> bool {
    (0..l.rows.len()).all(|k| l.cols[k] != j || l.rows[k] == j || l.rows[k] < 0 || l.bulk[k] == 0.0)
}
