//! Assembly: the one loop over this rank's elements that builds the residual,
//! the Jacobian (as COO values) and the reaction forces, and the system that
//! TS solves.
//!
//! Each element's local values are gathered from the global vectors through a
//! scatter of the unknowns the rank's elements touch (owned or not); results
//! go back with global indices (PETSc communicates entries owned by other
//! ranks). Eliminated unknowns have index -1 and are dropped by PETSc.

use std::cell::RefCell;
use std::rc::Rc;

use crate::collective::Agreement;
use crate::condensation::{bulk_block, ContactCondensation, SchurLayout};
use crate::dofs::{DofMap, NONE};
use crate::fe::ReferenceElement;
use crate::mesh::Mesh;
use crate::petsc::{self, CallbackError, ImplicitSystem, Mat, NonlinearSystem, Scatter, Vector};
use crate::physics::contact::{self, Circle};
use crate::physics::poroelastic::{self, Constants};
use crate::scene::{Scene, Side, SolidBc};

/// Sum of internal forces at eliminated displacement dofs, per side and
/// component (this rank's elements only; sum over ranks for the total).
pub type Reactions = [[f64; 2]; 4];

/// The frame the equations are written in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Frame {
    /// The laboratory frame of the transient solver: the indenter moves
    /// along its programs, rates are TS's U_t.
    Lab,
    /// The indenter's frame, for steady sliding: the circle is fixed at
    /// `depth`, the material streams past at -`vx` (`vx` is the indenter's
    /// signed velocity ẋ_c, m/s), and the rate of a field is -vx ∂/∂ξ of it
    /// (see `poroelastic::convective_matrix`). `tau` (s) scales the mass
    /// balance rows, as Δt does in the transient rows; loads (tractions, a
    /// plate's force) are read at `time`.
    /// `supg`: streamline-upwind stabilization of the transport term.
    Comoving { vx: f64, tau: f64, depth: f64, time: f64, supg: bool },
}

/// Everything fixed by the scene and the partition.
pub struct Discretization {
    pub scene: Scene,
    pub mesh: Mesh,
    pub re: ReferenceElement,
    pub dofs: DofMap,
    pub constants: Constants,
    /// The element matrices as size-scaled pieces of the reference element
    /// (acting on the scaled pressure, see `pressure_scale`).
    pub pieces: poroelastic::ScaledPieces,
    /// The pressure unknown is p / pressure_scale, and the mass-balance rows
    /// are multiplied by it (a symmetric diagonal scaling). With the shear
    /// modulus as the scale, displacement and pressure rows of the residual
    /// have comparable size, so Newton and Krylov tolerances weigh both
    /// equations (unscaled, the mass-balance rows are ~1e-7 of the momentum
    /// rows for a gel).
    pub pressure_scale: f64,
    pub with_pressure: bool,
    /// Local dofs per element.
    pub n_loc: usize,
    /// Global dof of each local dof of each owned element, flat.
    pub elem_dofs: Vec<i32>,
    /// Side that eliminated each local dof (for reactions), flat like elem_dofs.
    pub elem_constraint: Vec<Option<(Side, usize)>>,
    /// Position of each local dof in the gathered array (u32::MAX if eliminated).
    pub elem_gather: Vec<u32>,
    /// The global dofs this rank's elements touch, sorted: the gather list.
    pub gathered: Vec<i32>,
    /// Index in the pressure split (PCFIELDSPLIT's numbering of the
    /// `pressure` field) of each owned element's 4 pressure dofs, flat.
    pub elem_p_split: Vec<i32>,
    /// Pressure unknowns owned by this rank.
    pub n_owned_pressure: usize,
    /// The contact nodes this rank owns (normal contact, with a tangential
    /// multiplier too when the indenter has friction).
    pub contact: Vec<ContactNode>,
    /// Lab (transient) or comoving (steady sliding).
    pub frame: Frame,
    /// Force control: the indenter's depth unknown (global index, position
    /// in the gathered array; every rank gathers it).
    pub depth_unknown: Option<(i32, u32)>,
}

/// A top-surface node with a normal contact multiplier.
#[derive(Debug, Clone)]
pub struct ContactNode {
    pub node: usize,
    /// Reference position X (the current one is X + u).
    pub x_ref: [f64; 2],
    /// Global [u_x, u_y, lambda_n, lambda_t] (u_x may be eliminated,
    /// lambda_t is NONE for a frictionless interface).
    pub dofs: [i32; 4],
    /// Positions of `dofs` in the gathered array.
    pub gather: [u32; 4],
    /// ∫ N_i dΓ over the surface: contact pressure = lambda_n / weight.
    pub weight: f64,
    /// A sealed contact's pressure node: global [p, q] (the node's pressure
    /// and its drainage multiplier) and their positions in the gathered
    /// array.
    pub drain: Option<([i32; 2], [u32; 2])>,
}

/// The state of one contact node at a solution.
#[derive(Debug, Clone, Copy)]
pub struct ContactState {
    pub x: [f64; 2],
    pub lambda: f64,
    /// Tangential multiplier (0 when frictionless), N/m.
    pub lambda_t: f64,
    pub gap: f64,
    pub active: bool,
    /// Sticking (true) or slipping/open, for frictional contact.
    pub stick: bool,
    /// The contact force on the substrate, N/m.
    pub force: [f64; 2],
    pub weight: f64,
}

impl Discretization {
    pub fn new(scene: Scene, rank: usize, size: usize) -> Discretization {
        let mesh = Mesh::new(&scene.mesh);
        let re = ReferenceElement::new(scene.mesh.elements);
        let dofs = DofMap::new(&scene, &mesh, rank, size);
        let with_pressure = scene.material.has_pressure();
        let n_loc = poroelastic::local_size(&re, with_pressure);
        let constants = Constants {
            shear_modulus: scene.material.shear_modulus(),
            lame_lambda: scene.material.lame_lambda(),
            mobility: scene.material.mobility(),
        };
        let mut pieces = poroelastic::ScaledPieces::new(&re, &constants, with_pressure);
        let pressure_scale = constants.shear_modulus;
        pieces.scale_pressure(pressure_scale, re.n_u);
        let (e0, e1) = dofs.elements;
        let mut elem_dofs = Vec::with_capacity((e1 - e0) * n_loc);
        let mut elem_constraint = Vec::with_capacity((e1 - e0) * n_loc);
        let mut nodes = Vec::new();
        for e in e0..e1 {
            mesh.element_nodes(e, &mut nodes);
            for &n in &nodes {
                for c in 0..2 {
                    elem_dofs.push(dofs.node_dofs[n][c]);
                    elem_constraint.push(dofs.constrained_by[n][c].map(|s| (s, c)));
                }
            }
            if with_pressure {
                for n in mesh.element_corners(e) {
                    elem_dofs.push(dofs.node_dofs[n][2]);
                    elem_constraint.push(None);
                }
            }
        }
        // contact multipliers of the nodes of this rank's elements (for output)
        let mut gathered: Vec<i32> = elem_dofs.iter().copied().filter(|&g| g != NONE).collect();
        for e in e0..e1 {
            mesh.element_nodes(e, &mut nodes);
            gathered.extend(nodes.iter().flat_map(|&n| [dofs.contact_dof[n], dofs.contact_dof_t[n], dofs.drain_dof[n]]).filter(|&g| g != NONE));
        }
        gathered.extend(dofs.indenter);
        gathered.sort_unstable();
        gathered.dedup();
        let depth_unknown = dofs.indenter.map(|g| (g, gathered.binary_search(&g).unwrap() as u32));
        let elem_gather = elem_dofs
            .iter()
            .map(|&g| {
                if g == NONE {
                    u32::MAX
                } else {
                    gathered.binary_search(&g).unwrap() as u32
                }
            })
            .collect();
        // The split numbers the pressure unknowns rank by rank in increasing
        // global order, which is the global order itself (ranks own
        // contiguous ranges): a pressure dof's split index is its rank among
        // all pressure dofs.
        let mut all_p: Vec<i32> = dofs.node_dofs.iter().map(|d| d[2]).filter(|&g| g != NONE).collect();
        all_p.sort_unstable();
        let n_owned_pressure = all_p.iter().filter(|&&g| dofs.owns(g)).count();
        let mut elem_p_split = Vec::new();
        if with_pressure {
            let po = 2 * re.n_u;
            for k in 0..(e1 - e0) {
                for &g in &elem_dofs[k * n_loc + po..(k + 1) * n_loc] {
                    elem_p_split.push(if g == NONE { NONE } else { all_p.binary_search(&g).unwrap() as i32 });
                }
            }
        }
        // contact nodes owned here, with their surface weights
        let mut contact = Vec::new();
        let (_, nj) = mesh.node_grid();
        let weights = surface_weights(&mesh);
        for (n, &g) in dofs.contact_dof.iter().enumerate() {
            if g == NONE || !dofs.owns(g) {
                continue;
            }
            let (i, j) = mesh.node_ij(n);
            debug_assert_eq!(j, nj - 1);
            let d = [dofs.node_dofs[n][0], dofs.node_dofs[n][1], g, dofs.contact_dof_t[n]];
            let pos = |g: i32| if g == NONE { u32::MAX } else { gathered.binary_search(&g).unwrap() as u32 };
            let drain = (dofs.drain_dof[n] != NONE).then(|| {
                let pq = [dofs.node_dofs[n][2], dofs.drain_dof[n]];
                (pq, [pos(pq[0]), pos(pq[1])])
            });
            contact.push(ContactNode {
                node: n,
                x_ref: mesh.node_coords(n),
                dofs: d,
                gather: [pos(d[0]), pos(d[1]), pos(d[2]), pos(d[3])],
                weight: weights[i],
                drain,
            });
        }
        Discretization {
            contact,
            depth_unknown,
            frame: Frame::Lab,
            pressure_scale,
            elem_p_split,
            n_owned_pressure,
            scene,
            mesh,
            re,
            dofs,
            constants,
            pieces,
            with_pressure,
            n_loc,
            elem_dofs,
            elem_constraint,
            elem_gather,
            gathered,
        }
    }

    pub fn n_local_elements(&self) -> usize {
        self.dofs.elements.1 - self.dofs.elements.0
    }

    /// Local values of element k (k-th owned element) from a gathered array.
    pub fn local_values(&self, k: usize, gathered: &[f64], out: &mut [f64]) {
        let idx = &self.elem_gather[k * self.n_loc..(k + 1) * self.n_loc];
        for (o, &i) in out.iter_mut().zip(idx) {
            *o = if i == u32::MAX { 0.0 } else { gathered[i as usize] };
        }
    }

    /// Local values of element k in physical units (pressure in Pa): what
    /// output, probes and error norms read.
    pub fn physical_values(&self, k: usize, gathered: &[f64], out: &mut [f64]) {
        self.local_values(k, gathered, out);
        if self.with_pressure {
            for v in &mut out[2 * self.re.n_u..] {
                *v *= self.pressure_scale;
            }
        }
    }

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

    /// ∫ N_i dΓ along the top surface for each node column i.
    pub fn surface_weights(&self) -> Vec<f64> {
        surface_weights(&self.mesh)
    }

    /// The indenter's circle at time t, at the prescribed depth (under
    /// force control the depth is in the state: `circle_at`).
    pub fn circle(&self, t: f64) -> Option<Circle> {
        self.circle_at(t, &[])
    }

    /// The indenter's circle at time t for the gathered state `u` (which
    /// holds the depth under force control).
    pub fn circle_at(&self, t: f64, u: &[f64]) -> Option<Circle> {
        let top = self.scene.mesh.y[1];
        self.scene.indenter.as_ref().map(|ind| Circle {
            radius: ind.radius,
            centre: match self.frame {
                Frame::Lab => ind.centre_at(t, top, self.indenter_depth(u).unwrap_or(ind.depth.value(t))),
                // fixed in its own frame, at the mesh position it starts from
                Frame::Comoving { depth, .. } => [ind.x0, top + ind.radius - self.indenter_depth(u).unwrap_or(depth)],
            },
        })
    }

    /// Under force control, the indenter's depth (m) in the gathered state
    /// `u` (0 in an empty one).
    pub fn indenter_depth(&self, u: &[f64]) -> Option<f64> {
        self.depth_unknown.map(|(_, i)| u.get(i as usize).copied().unwrap_or(0.0))
    }

    /// The state of this rank's contact nodes at time t for gathered values u.
    pub fn contact_states(&self, t: f64, dt: f64, u: &[f64], old: &[f64]) -> Vec<ContactState> {
        (0..self.contact.len()).map(|k| self.contact_node(k, t, dt, u, old).0).collect()
    }

    /// The contact kernel at node k: the node's state, and its residual
    /// entries and Jacobian block (rows and columns in `dofs` order).
    /// `old` holds the gathered state at the start of the step (for the
    /// slip increment, measured relative to the indenter).
    fn contact_node(&self, k: usize, t: f64, dt: f64, u: &[f64], old: &[f64]) -> (ContactState, [f64; 4], [f64; 16]) {
        let ind = self.scene.indenter.as_ref().expect("contact needs an indenter");
        let circle = self.circle_at(t, u).unwrap();
        let cn = &self.contact[k];
        let val = |v: &[f64], i: u32| if i == u32::MAX || v.is_empty() { 0.0 } else { v[i as usize] };
        let x = [cn.x_ref[0] + val(u, cn.gather[0]), cn.x_ref[1] + val(u, cn.gather[1])];
        let (lambda, lambda_t) = (val(u, cn.gather[2]), val(u, cn.gather[3]));
        let gd = circle.gap_and_derivatives(x);
        let ncp = contact::normal_ncp(lambda, &gd, ind.complementarity);
        let fr = contact::contact_force(&circle, x, lambda, lambda_t);
        let mut res = [-fr.f[0], -fr.f[1], ncp.residual, 0.0];
        let mut jac = [
            -fr.df_du[0][0], -fr.df_du[0][1], -fr.df_dlambda_n[0], -fr.df_dlambda_t[0],
            -fr.df_du[1][0], -fr.df_du[1][1], -fr.df_dlambda_n[1], -fr.df_dlambda_t[1],
            ncp.d_u[0], ncp.d_u[1], ncp.d_lambda_n, 0.0,
            0.0, 0.0, 0.0, 1.0,
        ];
        let mut stick = false;
        if cn.dofs[3] != NONE {
            let params = contact::FrictionParams { mu: ind.friction, c_n: ind.complementarity, c_t: ind.complementarity_tangential };
            let f = match self.frame {
                Frame::Lab => {
                    let du = [val(u, cn.gather[0]) - val(old, cn.gather[0]), val(u, cn.gather[1]) - val(old, cn.gather[1])];
                    let c_old = ind.centre_at(t - dt, self.scene.mesh.y[1], self.indenter_depth(old).unwrap_or(ind.depth.value(t - dt)));
                    match ind.elastic_slip {
                        None => contact::friction_ncp(lambda, lambda_t, &circle, x, du, c_old, &params),
                        // the elastic slip at the step's start, from its multipliers
                        Some(gamma_crit) => {
                            let gamma_old = contact::elastic_slip_of(val(old, cn.gather[2]), val(old, cn.gather[3]), ind.friction, gamma_crit);
                            contact::elastic_stick_ncp(lambda, lambda_t, &circle, x, du, c_old, gamma_old, gamma_crit, &params)
                        }
                    }
                }
                // the substrate streams past at -vx: its slip along t is
                // -vx t_x (to first order in the strain), and the friction
                // force on it points the other way (`steady_slip_ncp`)
                Frame::Comoving { vx, .. } => {
                    let sigma = (vx * circle.tangent(x)[0]).signum();
                    contact::steady_slip_ncp(lambda, lambda_t, &circle, x, sigma, &params)
                }
            };
            res[3] = f.residual;
            jac[12..16].copy_from_slice(&[f.d_u[0], f.d_u[1], f.d_lambda_n, f.d_lambda_t]);
            stick = matches!(f.state, contact::FrictionState::Stick);
        }
        let state = ContactState { x, lambda, lambda_t, gap: gd.g, active: ncp.active, stick, force: fr.f, weight: cn.weight };
        (state, res, jac)
    }

    /// COO pattern of the fixed-stress Schur preconditioning matrix (pressure split numbering).
    pub fn schur_pre_pattern(&self) -> (Vec<i32>, Vec<i32>) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        for d in self.elem_p_split.chunks(4) {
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
        let mut block = [0.0; 16];
        let (e0, _) = self.dofs.elements;
        for k in 0..self.elem_p_split.len() / 4 {
            let (_, h) = self.mesh.element_box(e0 + k);
            poroelastic::fixed_stress_block(&self.re, h, &self.constants, dt, &mut block);
            let s2 = self.pressure_scale * self.pressure_scale;
            out.extend(block.iter().map(|v| v * s2));
        }
    }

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

/// A contact node's share of the force balance under force control, from
/// its residual entries `res` and Jacobian block `jac` (rows and columns
/// [u_x, u_y, λ_n, λ_t], as `contact_node` returns them).
///
/// The depth row is R_d = F_n - F(t) with F_n = -Σ f_sub,y: the node adds
/// -f_y, which is its u_y residual entry res[1] (R_u -= f_sub), and that
/// row's derivatives. Every contact quantity depends on the node's
/// position relative to the centre, x - c, and on its displacement
/// increment relative to the centre's, (u - u_old) - (c - c_old); the
/// centre is c = (.., top + R - depth), so ∂/∂depth = -∂/∂c_y = +∂/∂u_y:
/// the depth column of the node's rows is its u_y column, exactly.
///
/// Returns the residual entry for the depth row and the Jacobian values in
/// `coo_pattern` order: the node's four rows against the depth, then the
/// depth row against u_x, u_y, λ_n, λ_t and the depth.
fn force_control_entries(res: &[f64; 4], jac: &[f64; 16]) -> (f64, [f64; 9]) {
    let depth_col = [jac[1], jac[5], jac[9], jac[13]];
    (res[1], [depth_col[0], depth_col[1], depth_col[2], depth_col[3], jac[4], jac[5], jac[6], jac[7], jac[5]])
}

/// A sealed contact at one surface pressure node: zero flux while the node
/// is in contact, p = 0 while it is free, switching with the contact set
/// of the normal NCP (`active`: λ_n - c_n g > 0), so the two agree at
/// every Newton iterate.
///
/// The drained top has no pressure unknown; a sealed one keeps it at the
/// nodes the indenter can reach, with a drainage multiplier q: the flux
/// that leaves through the surface, added to the node's mass-balance row
/// (in that row's scaled units), and a row that picks the condition,
///
/// ```text
/// R_p += q
/// R_q  = q        in contact (no flux: the natural condition)
///      = p̂        free (p̂ = p / G, the scaled unknown: p = 0)
/// ```
///
/// Piecewise linear in (p̂, q), constant in the contact set: the Jacobian
/// below is exact on each piece. The free row is the scaled pressure
/// itself, not p in Pa: a node that leaves the contact with p of some kPa
/// would otherwise make a residual 1e4 times the last state's, and SNES
/// stops on its divergence tolerance (measured in a velocity continuation
/// at R/120). Returns the residual entries [R_p, R_q] and the Jacobian
/// values in `coo_pattern` order: (p, q), (q, q), (q, p).
fn drainage_entries(active: bool, p_scaled: f64, q: f64) -> ([f64; 2], [f64; 3]) {
    if active {
        ([q, q], [1.0, 1.0, 0.0])
    } else {
        ([q, p_scaled], [1.0, 0.0, 1.0])
    }
}

/// ∫ N_i dΓ along the top surface for each node column i (the consistent
/// nodal weights: a nodal force λ_i is a pressure λ_i / w_i).
fn surface_weights(mesh: &Mesh) -> Vec<f64> {
    let o = mesh.order;
    let mut weights = vec![0.0; mesh.xn.len()];
    for i in 0..mesh.nx {
        let w = poroelastic::edge_load_weights(o, mesh.xe[i + 1] - mesh.xe[i]);
        for (k, wk) in w.iter().enumerate() {
            weights[o * i + k] += wk;
        }
    }
    weights
}

/// What one pass of the assembly loop should produce.
pub struct Targets<'a> {
    pub residual: Option<&'a mut Vec<f64>>,
    pub jacobian: Option<&'a mut Vec<f64>>,
    pub reactions: Option<&'a mut Reactions>,
}

impl Discretization {
    /// The assembly loop. `u` and `u_t` are gathered arrays (see `gathered`);
    /// fills element residuals (flat, n_loc per element), Jacobian COO values,
    /// and reactions, as requested.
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
        for k in 0..self.n_local_elements() {
            let cons = &self.elem_constraint[k * n..(k + 1) * n];
            let constrained = cons.iter().any(|c| c.is_some());
            if residual.is_none() && jacobian.is_none() && !constrained {
                continue; // a reactions-only pass needs just the supported elements
            }
            let (_, h) = self.mesh.element_box(e0 + k);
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
            if let Some(jac) = jacobian.as_deref_mut() {
                jac.extend(a.iter().zip(&m).map(|(x, y)| x + shift * y));
            }
        }
        self.assemble_contact(time, dt, u, old, residual, jacobian);
    }

    /// Contact: at each surface node, the force λ_n n + λ_t t on the
    /// substrate (an external force, so R_u -= f), the min-NCP row for λ_n
    /// and the Coulomb row for λ_t. Entries are appended (after the element
    /// ones), in `contact` order, indices `dofs`.
    pub fn assemble_contact(&self, time: f64, dt: f64, u: &[f64], old: &[f64], mut residual: Option<&mut Vec<f64>>, mut jacobian: Option<&mut Vec<f64>>) {
        if self.circle(time).is_none() || (residual.is_none() && jacobian.is_none()) {
            return;
        }
        for k in 0..self.contact.len() {
            let (state, res, jac) = self.contact_node(k, time, dt, u, old);
            if let Some(r) = residual.as_deref_mut() {
                r.extend_from_slice(&res);
            }
            if let Some(j) = jacobian.as_deref_mut() {
                j.extend_from_slice(&jac);
            }
            if self.depth_unknown.is_some() {
                let (r, j) = force_control_entries(&res, &jac);
                if let Some(rv) = residual.as_deref_mut() {
                    rv.push(r);
                }
                if let Some(jv) = jacobian.as_deref_mut() {
                    jv.extend_from_slice(&j);
                }
            }
            if let Some((_, at)) = self.contact[k].drain {
                let val = |i: u32| u.get(i as usize).copied().unwrap_or(0.0);
                let (r, j) = drainage_entries(state.active, val(at[0]), val(at[1]));
                if let Some(rv) = residual.as_deref_mut() {
                    rv.extend_from_slice(&r);
                }
                if let Some(jv) = jacobian.as_deref_mut() {
                    jv.extend_from_slice(&j);
                }
            }
        }
    }

    /// The number of Jacobian COO entries of this rank's elements (the
    /// contact entries follow them).
    pub fn element_jacobian_len(&self) -> usize {
        self.n_local_elements() * self.n_loc * self.n_loc
    }

    /// The transport matrix of element `e` in the pressure row scaling,
    /// with the outflow side's edge term where the element touches it.
    fn convective_matrix(&self, e: usize, h: [f64; 2], vx: f64, tau: f64, supg: bool, out: &mut [f64]) {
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
        let (outflow, n_xi) = if vx < 0.0 { (Side::Right, 1.0) } else { (Side::Left, -1.0) };
        let (i, _) = self.mesh.element_ij(e);
        let on_outflow = if n_xi > 0.0 { i + 1 == self.mesh.nx } else { i == 0 };
        if on_outflow && self.scene.boundary.side(outflow).fluid != Some(crate::scene::FluidBc::Drained) {
            poroelastic::outflow_edge_matrix(&self.re, h, vx, tau, n_xi, out);
        }
        let n = self.n_loc;
        for v in &mut out[2 * self.re.n_u * n..] {
            *v *= self.pressure_scale;
        }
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

/// The poroelastic (or elastic) system as TS sees it.
pub struct Simulation {
    pub disc: Discretization,
    scatter: Scatter,
    scatter_t: Scatter,
    /// (dt, shift) of the Jacobian now in the matrix: the operator is
    /// linear, so an unchanged pair means an unchanged matrix, and skipping
    /// the assembly lets PETSc keep the factorization.
    assembled: Option<(f64, f64)>,
    res_buf: Vec<f64>,
    jac_buf: Vec<f64>,
    res_indices: Vec<i32>,
    /// Gathered state at the start of the current step (friction).
    u_old: Vec<f64>,
    /// No contact: the operator is linear (the Jacobian depends on dt and
    /// the shift only).
    linear: bool,
    /// Number of Jacobian assemblies (for reports).
    pub jacobian_assemblies: usize,
    /// The fixed-stress preconditioning matrix of the pressure Schur
    /// complement (poroelastic scenes), refreshed with the Jacobian.
    pub schur_pre: Option<Mat>,
    /// Where the ranks agree on a failed evaluation (see `residual`).
    agreement: Rc<Agreement>,
    /// Test hook (POROCONTACT_INJECT_NAN): put a NaN into this rank's
    /// residual, as a bad value in one rank's assembly would.
    pub inject_nan: bool,
    /// The contact condensation that solves with this Jacobian, if the run
    /// uses one: it gets the bulk at a new dt and the contact blocks at
    /// every Jacobian evaluation.
    pub condensation: Option<Rc<RefCell<ContactCondensation>>>,
    /// The condensation holds the bulk of the element entries in `jac_buf`.
    condensed_bulk_current: bool,
    /// Nothing reads the Jacobian matrix itself while the condensation
    /// takes it in blocks (a `preonly` KSP on the condensation's shell PC,
    /// the `basic` line search of `newtonls`): its assembly is then skipped.
    pub matrix_unread_when_condensed: bool,
    /// The bulk's values at the contact entries (`bulk_contact_values`,
    /// fixed for the run).
    bulk_contact: Vec<f64>,
    /// The second past state of a BDF2 step (None: backward Euler).
    pub bdf2: Option<Bdf2>,
    /// Added to Newton's initial guess (the last solution) at the next step:
    /// the driver's predictor, u_n + (dt/dt_(n-1)) (u_n - u_(n-1)).
    pub guess_increment: Option<Vector>,
}

impl Simulation {
    pub fn new(disc: Discretization, template: &Vector, agreement: Rc<Agreement>) -> petsc::Result<Simulation> {
        let scatter = Scatter::new(template, &disc.gathered)?;
        let scatter_t = Scatter::new(template, &disc.gathered)?;
        let schur_pre = if disc.with_pressure {
            let (rows, cols) = disc.schur_pre_pattern();
            let mut m = Mat::new_aij_coo(petsc::comm_world(), disc.n_owned_pressure, &rows, &cols)?;
            m.set_name("fixed_stress_schur_pre")?;
            Some(m)
        } else {
            None
        };
        // a global property: the Jacobian assembly is collective
        let linear = disc.dofs.n_contact == 0;
        let res_indices = disc.residual_indices();
        Ok(Simulation {
            agreement,
            inject_nan: false,
            condensation: None,
            condensed_bulk_current: false,
            matrix_unread_when_condensed: false,
            bulk_contact: disc.bulk_contact_values(),
            bdf2: None,
            guess_increment: None,
            u_old: Vec::new(),
            schur_pre,
            linear,
            res_indices,
            disc,
            scatter,
            scatter_t,
            assembled: None,
            res_buf: Vec::new(),
            jac_buf: Vec::new(),
            jacobian_assemblies: 0,
        })
    }

    /// Remember the state a step starts from (the slip increment is
    /// measured from it).
    pub fn set_step_start(&mut self, u: &Vector) -> petsc::Result<()> {
        self.u_old = self.scatter.gather(u)?.to_vec();
        Ok(())
    }

    /// The gathered start-of-step state.
    pub fn step_start(&self) -> &[f64] {
        &self.u_old
    }

    /// Gathered local values of a global vector (for output and probes).
    pub fn gather(&mut self, v: &Vector) -> petsc::Result<Vec<f64>> {
        Ok(self.scatter.gather(v)?.to_vec())
    }

    /// Reactions of this rank's elements at state u (sum over ranks for the total).
    pub fn reactions(&mut self, u: &Vector) -> petsc::Result<Reactions> {
        let ug = self.scatter.gather(u)?.to_vec();
        let zeros = vec![0.0; ug.len()];
        let mut reac = [[0.0; 2]; 4];
        // u_t only enters the pressure rows, which carry no reactions
        self.disc.assemble(
            0.0,
            1.0,
            0.0,
            &ug,
            &zeros,
            &[],
            Targets {
                residual: None,
                jacobian: None,
                reactions: Some(&mut reac),
            },
        );
        Ok(reac)
    }
}

fn check_finite(values: &[f64], what: &str) -> Result<(), CallbackError> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!("{what} has a non-finite entry ({}) at local position {i}", values[i]).into());
    }
    Ok(())
}

impl ImplicitSystem for Simulation {
    fn initial_guess(&mut self, x: &mut Vector) -> Result<(), CallbackError> {
        if let Some(d) = &self.guess_increment {
            x.axpy(1.0, d)?;
        }
        self.disc.seed_depth(x)?;
        Ok(())
    }

    fn residual(&mut self, t: f64, dt: f64, u: &Vector, u_t: &Vector, f: &mut Vector) -> Result<(), CallbackError> {
        let ug = self.scatter.gather(u)?.to_vec();
        let mut utg = self.scatter_t.gather(u_t)?.to_vec();
        if let Some(b) = &self.bdf2 {
            b.rate(dt, &self.u_old, &mut utg);
        }
        self.residual_at(t, dt, &ug, &utg, f)
    }

    fn jacobian(
        &mut self,
        t: f64,
        dt: f64,
        u: &Vector,
        _u_t: &Vector,
        shift: f64,
        jac: &mut Mat,
    ) -> Result<(), CallbackError> {
        let shift = self.bdf2.as_ref().map_or(shift, |b| b.shift_factor(dt) * shift);
        self.jacobian_at(t, dt, shift, u, jac)
    }
}

/// Variable-step BDF2 on backward Euler's step: TS solves F(t, U, U_t) = 0
/// with U_t = (U - U_n)/dt; BDF2 replaces that rate by
///
///   U_t = [(1 + 2ω)/(1 + ω) (U - U_n) - ω²/(1 + ω) (U_n - U_(n-1))] / dt,
///
/// ω = dt/dt_(n-1), and the Jacobian's shift 1/dt by (1 + 2ω)/(1 + ω)/dt.
/// The driver holds the past states (the step start U_n and this
/// U_(n-1)), so a cut step, a checkpoint and a resumed run keep them.
#[derive(Debug, Clone)]
pub struct Bdf2 {
    /// dt_(n-1), the previous accepted step.
    pub previous_dt: f64,
    /// U_(n-1), gathered like the state.
    pub previous: Vec<f64>,
}

impl Bdf2 {
    fn omega(&self, dt: f64) -> f64 {
        dt / self.previous_dt
    }

    /// (1 + 2ω)/(1 + ω): BDF2's shift over backward Euler's.
    pub fn shift_factor(&self, dt: f64) -> f64 {
        let w = self.omega(dt);
        (1.0 + 2.0 * w) / (1.0 + w)
    }

    /// Turn backward Euler's rate `u_t` into BDF2's, given U_n (`start`).
    pub fn rate(&self, dt: f64, start: &[f64], u_t: &mut [f64]) {
        let w = self.omega(dt);
        let (a, c) = (self.shift_factor(dt), w * w / ((1.0 + w) * dt));
        for ((r, &un), &um) in u_t.iter_mut().zip(start).zip(&self.previous) {
            *r = a * *r - c * (un - um);
        }
    }
}

impl Discretization {
    /// Under force control, Newton's start must touch the substrate: with
    /// the indenter at or above the flat surface (depth ≤ 0) no node is in
    /// contact, nothing depends on the depth, and the Jacobian is singular
    /// in its column. The guess is then moved down to the depth at which
    /// the surface nodes within one element of the centre touch,
    /// h_min² / (2R); Newton finds the force balance from there. A guess in
    /// contact (every step after the first) is left alone.
    pub fn seed_depth(&self, x: &mut Vector) -> petsc::Result<()> {
        let (Some((g, _)), Some(ind)) = (self.depth_unknown, self.scene.indenter.as_ref()) else { return Ok(()) };
        if !self.dofs.owns(g) {
            return Ok(());
        }
        let i = g as usize - self.dofs.rank_start[self.dofs.rank];
        let mut a = x.write()?;
        if a[i] <= 0.0 {
            a[i] = self.scene.mesh.h_min * self.scene.mesh.h_min / (2.0 * ind.radius);
        }
        Ok(())
    }
}

/// The evaluations both solvers share: TS's F(t, U, U_t) and, in the
/// comoving frame, SNES's F(U) (the rate term is then a function of U).
impl Simulation {
    fn residual_at(&mut self, t: f64, dt: f64, ug: &[f64], utg: &[f64], f: &mut Vector) -> Result<(), CallbackError> {
        let mut res = std::mem::take(&mut self.res_buf);
        self.disc.assemble(
            t,
            dt,
            0.0,
            ug,
            utg,
            &self.u_old,
            Targets {
                residual: Some(&mut res),
                jacobian: None,
                reactions: None,
            },
        );
        if self.inject_nan {
            if let Some(r) = res.first_mut() {
                *r = f64::NAN;
            }
        }
        // A bad value on one rank fails the evaluation on every rank, with
        // that rank's message: the others would otherwise go on into the
        // vector assembly below and wait there for it.
        self.agreement.check(check_finite(&res, "the residual"), 0)?;
        f.set_all(0.0)?;
        f.set_values(&self.res_indices, &res, true)?;
        self.res_buf = res;
        // external loads: tractions, and the plate's force (added once, by rank 0)
        let loads = self.disc.traction_loads(t);
        let (idx, vals): (Vec<i32>, Vec<f64>) = loads.iter().map(|&(g, v)| (g, -v)).unzip();
        f.set_values(&idx, &vals, true)?;
        if let (Some((index, _)), Some((_, force))) = (self.disc.dofs.plate, self.disc.scene.boundary.plate()) {
            if self.disc.dofs.rank == 0 {
                f.set_values(&[index], &[-force.value(t)], true)?;
            }
        }
        // force control: R_d = F_n - F(t), the F_n part from the contact nodes
        if let (Some((index, _)), Some(force)) = (self.disc.depth_unknown, self.disc.scene.indenter.as_ref().and_then(|i| i.force.as_ref())) {
            if self.disc.dofs.rank == 0 {
                f.set_values(&[index], &[-force.value(t)], true)?;
            }
        }
        f.assemble()?;
        Ok(())
    }

    fn jacobian_at(&mut self, t: f64, dt: f64, shift: f64, u: &Vector, jac: &mut Mat) -> Result<(), CallbackError> {
        if self.linear && self.bulk_assembled_at(dt, shift) {
            return Ok(());
        }
        // the element part is linear; only the contact rows need the state
        let ug = if self.linear { Vec::new() } else { self.scatter.gather(u)?.to_vec() };
        let mut vals = std::mem::take(&mut self.jac_buf);
        let bulk_unchanged = self.bulk_assembled_at(dt, shift) && vals.len() >= self.disc.element_jacobian_len();
        if bulk_unchanged {
            // the same dt and shift: the element entries of the last
            // assembly stand, only the contact entries are new
            vals.truncate(self.disc.element_jacobian_len());
            self.disc.assemble_contact(t, dt, &ug, &self.u_old, None, Some(&mut vals));
        } else {
            self.disc.assemble(
                t,
                dt,
                shift,
                &ug,
                &[],
                &self.u_old,
                Targets {
                    residual: None,
                    jacobian: Some(&mut vals),
                    reactions: None,
                },
            );
        }
        // the element entries kept from the last assembly were checked then
        let fresh = if bulk_unchanged { self.disc.element_jacobian_len() } else { 0 };
        self.agreement.check(check_finite(&vals[fresh..], "the Jacobian"), 0)?;
        let in_blocks = self.condensation.as_ref().is_some_and(|c| c.borrow().takes_blocks());
        if !(in_blocks && self.matrix_unread_when_condensed) {
            jac.set_values_coo(&vals)?;
        }
        if let Some(c) = self.condensation.as_ref().filter(|_| in_blocks) {
            // a new dt, or the first condensed Jacobian after a stage that
            // solved directly: the bulk is new to the condensation
            let new_bulk = !bulk_unchanged || !self.condensed_bulk_current;
            self.condense(&mut c.borrow_mut(), &mut vals, new_bulk)?;
            self.condensed_bulk_current = true;
        } else {
            if let Some(c) = &self.condensation {
                c.borrow_mut().direct_jacobian(shift);
            }
            self.condensed_bulk_current = false;
        }
        if let Some(sp) = self.schur_pre.as_mut().filter(|_| !bulk_unchanged) {
            let mut pre = Vec::new();
            self.disc.schur_pre_values(dt, &mut pre);
            sp.set_values_coo(&pre)?;
        }
        self.jac_buf = vals;
        self.assembled = Some((dt, shift));
        self.jacobian_assemblies += 1;
        Ok(())
    }

    /// The element part was last assembled for this dt and shift. The
    /// scheduled steps of a stage differ in their last bits (dt is a
    /// difference of planned times), which is no change of the matrix.
    fn bulk_assembled_at(&self, dt: f64, shift: f64) -> bool {
        self.assembled.is_some_and(|(d, s)| crate::petsc::reuse::same_step(d, dt) && crate::petsc::reuse::same_step(s, shift))
    }

    /// Hand the condensation this Jacobian: the bulk (the element entries
    /// and A's part of each contact block) when it changed, and the
    /// contact blocks.
    fn condense(&self, c: &mut ContactCondensation, vals: &mut Vec<f64>, new_bulk: bool) -> petsc::Result<()> {
        let el = self.disc.element_jacobian_len();
        let bulk_contact = &self.bulk_contact;
        let contact: Vec<f64> = if vals.len() == el { bulk_contact.clone() } else { vals[el..].to_vec() };
        if new_bulk {
            // the bulk's values in place of the contact entries, in the
            // same buffer (no copy of the element entries)
            vals.truncate(el);
            vals.extend_from_slice(bulk_contact);
            let set = c.set_bulk(vals);
            vals.truncate(el);
            vals.extend_from_slice(&contact);
            set?;
        }
        if c.schur_active() {
            c.set_contact_entries(&contact)
        } else {
            c.set_contact_blocks(&contact)
        }
    }

    /// The comoving frame's (time, reference time): loads at the end of
    /// their programs, and τ for the mass-balance rows.
    fn steady_times(&self) -> (f64, f64) {
        match self.disc.frame {
            Frame::Comoving { tau, time, .. } => (time, tau),
            Frame::Lab => panic!("a steady solve needs the comoving frame"),
        }
    }
}

/// Steady sliding as SNES sees it: F(U) = A U + C U with the transport
/// matrix C in the rate slot (`Frame::Comoving`).
impl NonlinearSystem for Simulation {
    fn residual(&mut self, u: &Vector, f: &mut Vector) -> Result<(), CallbackError> {
        let (t, tau) = self.steady_times();
        let ug = self.scatter.gather(u)?.to_vec();
        self.residual_at(t, tau, &ug, &ug, f)
    }

    fn jacobian(&mut self, u: &Vector, jac: &mut Mat) -> Result<(), CallbackError> {
        let (t, tau) = self.steady_times();
        self.jacobian_at(t, tau, 1.0, u, jac)
    }
}
