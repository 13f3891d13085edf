//! Linear Biot poroelasticity with incompressible constituents (paper eq. 1-3),
//! and linear elasticity as the special case without pressure.
//!
//! Weak form, for test functions (v, w) (per unit out-of-plane length in 2D):
//!
//! ```text
//! R_u(v) = ∫ ε(v) : (λ tr ε(u) I + 2G ε(u)) - p div v  dΩ  - ∫_Γt t·v dΓ
//! R_p(w) = -Δt ∫ w div(∂u/∂t) + (k/η) ∇w·∇p  dΩ
//! ```
//!
//! (the mass balance ∂ε_v/∂t + ∇·q = 0 with Darcy's q = -(k/η)∇p, zero flux
//! on impermeable sides, p = 0 on drained ones). Scaling R_p by -Δt makes the
//! backward-Euler Jacobian symmetric, [[K, -Bᵀ], [-B, -Δt H]]: the same
//! saddle-point form as incompressible elasticity, to which it reduces when
//! k = 0 (the undrained limit).
//!
//! Everything is linear, so an element is described by two constant matrices:
//! R = A U + M U_t, and the Jacobian dR/dU + shift dR/dU_t = A + shift M.
//! Local dof order: [u_x0, u_y0[, u_z0], u_x1, ..., p_0, ..., p_{n_p-1}]:
//! the displacement node by node, components interleaved, then the corners'
//! pressures. The dimension is the reference element's (2 or 3); every
//! kernel loops over it.

use crate::fe::ReferenceElement;

/// Material constants the kernels need, in SI units.
#[derive(Debug, Clone, Copy)]
pub struct Constants {
    /// G, Pa
    pub shear_modulus: f64,
    /// λ of the drained skeleton, Pa
    pub lame_lambda: f64,
    /// k/η, m²/(Pa s)
    pub mobility: f64,
}

/// Number of local dofs of an element.
pub fn local_size(re: &ReferenceElement, with_pressure: bool) -> usize {
    re.dim * re.n_u + if with_pressure { re.n_p } else { 0 }
}

/// The map of a box of size `h` (one entry per dimension) from the
/// reference element: d/dx_d = jac[d] d/dξ_d and dΩ = det dξ.
fn box_map(h: &[f64]) -> ([f64; 3], f64) {
    let (mut jac, mut det) = ([0.0; 3], 1.0);
    for (d, &hd) in h.iter().enumerate() {
        jac[d] = 2.0 / hd;
        det = det * 0.5 * hd;
    }
    (jac, det)
}

/// The physical gradients of the displacement shape functions at
/// quadrature point q, `g[k * dim + d]`.
fn u_gradients(re: &ReferenceElement, q: usize, jac: &[f64; 3], g: &mut [f64]) {
    let (d, nu) = (re.dim, re.n_u);
    for k in 0..nu {
        for e in 0..d {
            g[k * d + e] = re.u_grad[(q * nu + k) * d + e] * jac[e];
        }
    }
}

/// The isotropic stiffness ε(v):C ε(u) for test gradient `gi` in component
/// r and trial gradient `gj` in component s, as its terms: `term(a, b, v)`
/// receives each product of the test's derivative along a and the trial's
/// along b. Written term by term so that `element_matrices` and
/// `ScaledPieces` (which sorts the terms by how they scale with the box)
/// integrate the same expression.
fn stiffness_terms(gi: &[f64], gj: &[f64], r: usize, s: usize, lam: f64, g: f64, mut term: impl FnMut(usize, usize, f64)) {
    if r == s {
        term(r, r, (lam + 2.0 * g) * gi[r] * gj[r]);
        for e in (0..gi.len()).filter(|&e| e != r) {
            term(e, e, g * gi[e] * gj[e]);
        }
    } else {
        term(r, s, lam * gi[r] * gj[s]);
        term(s, r, g * gi[s] * gj[r]);
    }
}

/// Fill the element matrices A (dR/dU) and M (dR/dU_t), row-major n×n, for an
/// axis-aligned box of size h (hx, hy[, hz]) and time step dt. The plain
/// quadrature: `ScaledPieces` is checked against it.
pub fn element_matrices(
    re: &ReferenceElement,
    h: &[f64],
    c: &Constants,
    dt: f64,
    with_pressure: bool,
    a: &mut [f64],
    m: &mut [f64],
) {
    let n = local_size(re, with_pressure);
    a[..n * n].fill(0.0);
    m[..n * n].fill(0.0);
    let (g, lam) = (c.shear_modulus, c.lame_lambda);
    let (jac, det) = box_map(h);
    let (d, nu, np) = (re.dim, re.n_u, re.n_p);
    let po = d * nu; // offset of the pressure dofs
    let mut grad = vec![0.0; nu * d];
    for (q, &(_, w)) in re.qpoints.iter().enumerate() {
        let jxw = w * det;
        u_gradients(re, q, &jac, &mut grad);
        // elastic stiffness: ε(v) : C ε(u)
        for i in 0..nu {
            for j in 0..nu {
                let (gi, gj) = (&grad[i * d..(i + 1) * d], &grad[j * d..(j + 1) * d]);
                for r in 0..d {
                    for s in 0..d {
                        let mut v = 0.0;
                        stiffness_terms(gi, gj, r, s, lam, g, |_, _, t| v += t);
                        a[(d * i + r) * n + d * j + s] += v * jxw;
                    }
                }
            }
        }
        if !with_pressure {
            continue;
        }
        for b in 0..np {
            let pb = re.p_val[q * np + b];
            for i in 0..nu {
                for r in 0..d {
                    // -p div v  and  -Δt w div u_t
                    a[(d * i + r) * n + po + b] -= grad[i * d + r] * pb * jxw;
                    m[(po + b) * n + d * i + r] -= dt * pb * grad[i * d + r] * jxw;
                }
            }
            for cc in 0..np {
                let dot: f64 = (0..d)
                    .map(|e| re.p_grad[(q * np + b) * d + e] * jac[e] * (re.p_grad[(q * np + cc) * d + e] * jac[e]))
                    .sum();
                a[(po + b) * n + po + cc] -= dt * c.mobility * dot * jxw;
            }
        }
    }
}

/// The transport term of the mass balance in the indenter's frame, for
/// steady sliding at horizontal velocity `vx` (m/s, signed: the indenter's
/// ẋ_c), with the pressure rows scaled by the reference time `tau` (s) as
/// the transient rows are by Δt.
///
/// In the frame ξ = x - x_c(t) a steady field does not change, so the
/// material rate of the volumetric strain is ε̇_v = -vx ∂ε_v/∂ξ, and the
/// transient row -Δt ∫ w div(∂u/∂t) becomes, after an integration by parts,
///
/// ```text
/// -τ ∫ w (-vx ∂_ξ ε_v) dΩ = -τ vx ∫ (∂_ξ w) ε_v dΩ + τ vx ∮ w ε_v n_ξ dΓ
/// ```
///
/// The integrated form is the one that holds for a discontinuous ε_v (the
/// divergence of a C0 field jumps across element faces, so ∂_ξ ε_v has a
/// surface part the element-wise derivative would miss). The boundary term
/// lives on the sides x = const only (n_ξ = 0 elsewhere); it is zero on a
/// drained side (w = 0 there) and is dropped on an impermeable one, where
/// the far field (tens of contact widths away) has ε_v ≈ 0.
///
/// Fills the n×n matrix `c` (row-major, pressure rows × displacement
/// columns, zero elsewhere): R_p += c U.
pub fn convective_matrix(re: &ReferenceElement, h: &[f64], vx: f64, tau: f64, c: &mut [f64]) {
    let n = local_size(re, true);
    c[..n * n].fill(0.0);
    let (jac, det) = box_map(h);
    let (d, nu, np) = (re.dim, re.n_u, re.n_p);
    let po = d * nu;
    for (q, &(_, w)) in re.qpoints.iter().enumerate() {
        let f = -tau * vx * w * det;
        for b in 0..np {
            let wx = re.p_grad[(q * np + b) * d] * jac[0] * f;
            for i in 0..nu {
                for e in 0..d {
                    c[(po + b) * n + d * i + e] += wx * re.u_grad[(q * nu + i) * d + e] * jac[e];
                }
            }
        }
    }
}

/// The outflow face's part of the transport term: on the side x = const
/// where the material leaves the domain (n_ξ = `side`, ±1), the
/// integration by parts of `convective_matrix` leaves
///
/// ```text
/// -τ ∮_out (a·n) w ε_v dΓ,   a·n = -vx n_ξ > 0
/// ```
///
/// (a = -vx e_ξ is the material's velocity in the indenter's frame). On
/// the inflow side the term is dropped: that imposes ε_v = 0 there, weakly
/// (the material enters undisturbed). On a drained side w = 0 and the term
/// vanishes. Adds to the pressure rows of `c` (row-major n×n).
pub fn outflow_edge_matrix(re: &ReferenceElement, h: &[f64], vx: f64, tau: f64, side: f64, c: &mut [f64]) {
    let n = local_size(re, true);
    let (jac, _) = box_map(h);
    let (d, nu, np) = (re.dim, re.n_u, re.n_p);
    let po = d * nu;
    let a_n = -vx * side;
    let (mut v, mut grad) = (vec![0.0; nu], vec![0.0; nu * d]);
    let (mut pv, mut pgrad) = (vec![0.0; np], vec![0.0; np * d]);
    for (t, w) in crate::fe::gauss_tensor(d - 1, re.u_order + 1) {
        // the face point: ξ = side, the face's rule on the other axes
        let mut xi = [side, 0.0, 0.0];
        xi[1..d].copy_from_slice(&t[..d - 1]);
        crate::fe::shape(re.u_order, &xi[..d], &mut v, &mut grad);
        crate::fe::shape(1, &xi[..d], &mut pv, &mut pgrad);
        let mut f = -tau * a_n * w;
        for &he in &h[1..d] {
            f = f * 0.5 * he;
        }
        for b in 0..np {
            for i in 0..nu {
                for e in 0..d {
                    c[(po + b) * n + d * i + e] += f * pv[b] * grad[i * d + e] * jac[e];
                }
            }
        }
    }
}

/// Streamline-upwind Petrov-Galerkin stabilization of the transport term
/// (Brooks & Hughes 1982), for steady sliding at `vx` (the indenter's
/// velocity; the material moves at a = -vx e_ξ), rows scaled by `tau` as
/// in `convective_matrix`:
///
/// ```text
/// -τ Σ_K τ_K ∫_K (a·∇w) (a·∇ε_v - ∇·(κ∇p)) dΩ
///   = -τ Σ_K τ_K vx² ∫_K ∂_ξ w (∂_ξξ u_x + ∂_ξη u_y [+ ∂_ξζ u_z]) dΩ
/// τ_K = h_ξ / (2 |vx|) (coth Pe_K - 1/Pe_K),   Pe_K = |vx| h_ξ / (2 D)
/// ```
///
/// with h_ξ the streamwise node spacing of the displacement (half the
/// element for Q2). The weight is the strong residual of the mass balance,
/// but within an element its Darcy part is zero (∇²p = 0 for multilinear
/// p), so the term does not vanish for the exact solution where diffusion
/// balances the transport (the drainage layer): its effect on F_s is O(h)
/// (VERIFICATION.md), and τ_K ~ h_ξ makes it vanish as the mesh is
/// refined. D = (k/η)(λ + 2G) is the consolidation coefficient, the
/// diffusivity of ε_v. Adds to `c`.
pub fn supg_matrix(re: &ReferenceElement, h: &[f64], vx: f64, tau: f64, diffusivity: f64, c: &mut [f64]) {
    let n = local_size(re, true);
    // the streamwise length is the displacement's node spacing: ε_v = ∇·u
    // of a Q2 field changes over h_ξ/2, so the element's h_ξ would upwind
    // twice as much as the transport needs (and its O(h) error on F_s is
    // twice as large: at 500 mm/s on R/120 −1.1 % against −0.2 %)
    let h_xi = h[0] / re.u_order as f64;
    let pe = vx.abs() * h_xi / (2.0 * diffusivity);
    // coth(Pe) - 1/Pe, with its small-Pe series (Pe/3) where it cancels
    let upwind = if pe < 1e-3 { pe / 3.0 } else { 1.0 / pe.tanh() - 1.0 / pe };
    let tau_k = h_xi / (2.0 * vx.abs()) * upwind;
    let (jac, det) = box_map(h);
    let (d, nu, np, o) = (re.dim, re.n_u, re.n_p, re.u_order);
    let po = d * nu;
    let d2 = crate::fe::lagrange_1d_second(o);
    for (q, &(xq, w)) in re.qpoints.iter().enumerate() {
        let f1: Vec<_> = (0..d).map(|e| crate::fe::lagrange_1d(o, xq[e])).collect();
        let f = -tau * tau_k * vx * vx * w * det;
        for b in 0..np {
            let wx = re.p_grad[(q * np + b) * d] * jac[0] * f;
            for i in 0..nu {
                let t = crate::fe::tensor_index(d, o, i);
                for e in 0..d {
                    // ∂_ξ ∂_e N_i: the second derivative along ξ if e is ξ,
                    // else the first along both, in axis order
                    let factor = |a: usize| -> f64 {
                        match (a == 0, a == e) {
                            (true, true) => d2[t[0]],
                            (true, false) | (false, true) => f1[a].1[t[a]],
                            (false, false) => f1[a].0[t[a]],
                        }
                    };
                    let mut v = factor(0);
                    for a in 1..d {
                        v *= factor(a);
                    }
                    c[(po + b) * n + d * i + e] += wx * (v * jac[0] * jac[e]);
                }
            }
        }
    }
}

/// The element matrices of a box split by how they scale with its size
/// (d/dx_a = (2/h_a) d/dξ_a, dΩ = Π (h_a/2) dξ): with V = Π h_a,
///
/// ```text
/// A = Σ_{a≤b} V/(h_a h_b) K_ab + Σ_a V/h_a B_a + dt Σ_a V/h_a² H_aa
/// M = dt Σ_a V/h_a C_a
/// ```
///
/// where every piece is the matrix of the unit box's terms (K_ab: the
/// stiffness terms with derivatives along a and b; B_a, C_a: the coupling
/// with the derivative along a; H_aa: Darcy's along a). Assembling an
/// element is then a short linear combination instead of a quadrature loop
/// (the mesh has many element sizes but one reference element).
#[derive(Debug, Clone)]
pub struct ScaledPieces {
    n: usize,
    dim: usize,
    /// The stiffness pieces' direction pairs: the diagonal ones, then
    /// (0, 1)[, (0, 2), (1, 2)].
    pairs: Vec<(usize, usize)>,
    /// [K per pair..., B_a..., H_aa..., C_a...], n×n each
    pieces: Vec<Vec<f64>>,
    /// The entries (row-major k) of the uu, up + pu and pp blocks: each
    /// piece is zero outside its block, so `matrices` combines only the
    /// pieces of each block.
    blocks: [Vec<usize>; 3],
}

impl ScaledPieces {
    /// Integrate the pieces on the unit box, term by term.
    pub fn new(re: &ReferenceElement, c: &Constants, with_pressure: bool) -> ScaledPieces {
        let n = local_size(re, with_pressure);
        let (d, nu, np) = (re.dim, re.n_u, re.n_p);
        let po = d * nu;
        let mut pairs: Vec<(usize, usize)> = (0..d).map(|a| (a, a)).collect();
        for a in 0..d {
            pairs.extend((a + 1..d).map(|b| (a, b)));
        }
        let pair_index = |a: usize, b: usize| pairs.iter().position(|&p| p == (a.min(b), a.max(b))).unwrap();
        let (np_uu, b0) = (pairs.len(), pairs.len());
        let (h0, c0) = (b0 + d, b0 + 2 * d);
        let mut p = vec![vec![0.0; n * n]; np_uu + 3 * d];
        let (jac, det) = box_map(&[1.0; 3][..d]);
        let (g, lam) = (c.shear_modulus, c.lame_lambda);
        let mut grad = vec![0.0; nu * d];
        for (q, &(_, w)) in re.qpoints.iter().enumerate() {
            let jxw = w * det;
            u_gradients(re, q, &jac, &mut grad);
            for i in 0..nu {
                for j in 0..nu {
                    let (gi, gj) = (&grad[i * d..(i + 1) * d], &grad[j * d..(j + 1) * d]);
                    for r in 0..d {
                        for s in 0..d {
                            let k = (d * i + r) * n + d * j + s;
                            stiffness_terms(gi, gj, r, s, lam, g, |a, b, t| p[pair_index(a, b)][k] += t * jxw);
                        }
                    }
                }
            }
            if !with_pressure {
                continue;
            }
            for b in 0..np {
                let pb = re.p_val[q * np + b];
                for i in 0..nu {
                    for r in 0..d {
                        p[b0 + r][(d * i + r) * n + po + b] -= grad[i * d + r] * pb * jxw;
                        p[c0 + r][(po + b) * n + d * i + r] -= pb * grad[i * d + r] * jxw;
                    }
                }
                for cc in 0..np {
                    for e in 0..d {
                        let t = re.p_grad[(q * np + b) * d + e] * jac[e] * (re.p_grad[(q * np + cc) * d + e] * jac[e]);
                        p[h0 + e][(po + b) * n + po + cc] -= c.mobility * t * jxw;
                    }
                }
            }
        }
        let mut blocks: [Vec<usize>; 3] = Default::default();
        for i in 0..n {
            for j in 0..n {
                blocks[(i >= po) as usize + (j >= po) as usize].push(i * n + j);
            }
        }
        ScaledPieces { n, dim: d, pairs, pieces: p, blocks }
    }

    /// Scale the pressure unknowns: with p = s p̃ and the pressure rows
    /// multiplied by s, the pieces act on p̃ and stay symmetric.
    pub fn scale_pressure(&mut self, s: f64, n_u: usize) {
        let n = self.n;
        let po = self.dim * n_u;
        for piece in &mut self.pieces {
            for i in 0..n {
                for j in 0..n {
                    let f = if i >= po { s } else { 1.0 } * if j >= po { s } else { 1.0 };
                    piece[i * n + j] *= f;
                }
            }
        }
    }

    /// A and M of a box of size h with time step dt (as `element_matrices`).
    pub fn matrices(&self, h: &[f64], dt: f64, a: &mut [f64], m: &mut [f64]) {
        let d = self.dim;
        // V / (h_a h_b) as the product of the other sides (over h_a when
        // a = b), and V / h_a likewise: no division where none is needed
        let others = |skip: &[usize]| -> f64 {
            let mut v = 1.0;
            for (e, &he) in h.iter().enumerate() {
                if !skip.contains(&e) {
                    v *= he;
                }
            }
            v
        };
        let k_scale: Vec<f64> = self
            .pairs
            .iter()
            .map(|&(x, y)| if x == y { others(&[x]) / h[x] } else { others(&[x, y]) })
            .collect();
        let b_scale: Vec<f64> = (0..d).map(|x| others(&[x])).collect();
        let p = &self.pieces;
        let (np_uu, b0) = (self.pairs.len(), self.pairs.len());
        let [uu, up, pp] = &self.blocks;
        for &k in uu {
            let mut v = k_scale[0] * p[0][k];
            for (s, piece) in k_scale.iter().zip(&p[..np_uu]).skip(1) {
                v += s * piece[k];
            }
            a[k] = v;
            m[k] = 0.0;
        }
        for &k in up {
            let (mut v, mut w) = (b_scale[0] * p[b0][k], b_scale[0] * p[b0 + 2 * d][k]);
            for x in 1..d {
                v += b_scale[x] * p[b0 + x][k];
                w += b_scale[x] * p[b0 + 2 * d + x][k];
            }
            a[k] = v;
            m[k] = dt * w;
        }
        for &k in pp {
            let mut v = k_scale[0] * p[b0 + d][k];
            for x in 1..d {
                v += k_scale[x] * p[b0 + d + x][k];
            }
            a[k] = dt * v;
            m[k] = 0.0;
        }
    }
}

/// The pressure block used to precondition the Schur complement: the
/// fixed-stress approximation (Kim, Tchelepi & Juanes 2011; White,
/// Castelletto & Tchelepi 2016), in our row scaling,
///
/// ```text
/// S ≈ -( M_p / K_dr + Δt H ),   M_p = ∫ N_b N_c,   H = (k/η) ∫ ∇N_b·∇N_c,
/// ```
///
/// with the drained bulk modulus K_dr = λ + 2G/d (λ + G in plane strain,
/// λ + 2G/3 in 3D). The true Schur complement is -(Δt H + B K⁻¹ Bᵀ);
/// B K⁻¹ Bᵀ ≈ M_p / K_dr holds exactly for a uniform volumetric strain. It
/// bridges the undrained limit (Δt H → 0: a mass matrix) and the drained
/// one (the Darcy Laplacian dominates). `out` is n_p × n_p, row-major.
pub fn fixed_stress_block(re: &ReferenceElement, h: &[f64], c: &Constants, dt: f64, out: &mut [f64]) {
    let (d, np) = (re.dim, re.n_p);
    out[..np * np].fill(0.0);
    let (jac, det) = box_map(h);
    let k_dr = c.lame_lambda + 2.0 * c.shear_modulus / d as f64;
    for (q, &(_, w)) in re.qpoints.iter().enumerate() {
        let jxw = w * det;
        for b in 0..np {
            let nb = re.p_val[q * np + b];
            for cc in 0..np {
                let nc = re.p_val[q * np + cc];
                let dot: f64 = (0..d)
                    .map(|e| re.p_grad[(q * np + b) * d + e] * jac[e] * (re.p_grad[(q * np + cc) * d + e] * jac[e]))
                    .sum();
                out[b * np + cc] -= (nb * nc / k_dr + dt * c.mobility * dot) * jxw;
            }
        }
    }
}

/// The six components of a symmetric tensor, in VTK's order: xx, yy, zz,
/// xy, yz, xz.
pub type Tensor6 = [f64; 6];

/// Total stress at reference point `xi` of a box of size h, from local
/// displacements `u` (interleaved by component) and pressure `p` (corner
/// values, empty for elastic). In plane strain (2D) ε_zz = 0, so
/// σ_zz = λ tr ε - p and the shears out of the plane vanish.
pub fn total_stress(re: &ReferenceElement, h: &[f64], c: &Constants, xi: &[f64], u: &[f64], p: &[f64]) -> Tensor6 {
    let (d, nu) = (re.dim, re.n_u);
    let (mut val, mut grad) = (vec![0.0; nu], vec![0.0; nu * d]);
    re.u_shape(xi, &mut val, &mut grad);
    let (jac, _) = box_map(h);
    // the displacement gradient ∂u_r/∂x_e
    let mut du = [[0.0; 3]; 3];
    for k in 0..nu {
        for r in 0..d {
            for e in 0..d {
                du[r][e] += grad[k * d + e] * jac[e] * u[d * k + r];
            }
        }
    }
    let pressure = pressure_at(&xi[..d], p);
    let (g, lam) = (c.shear_modulus, c.lame_lambda);
    let tr = du[0][0] + du[1][1] + du[2][2];
    let normal = |r: usize| lam * tr + 2.0 * g * du[r][r] - pressure;
    let shear = |r: usize, e: usize| g * (du[r][e] + du[e][r]);
    [normal(0), normal(1), normal(2), shear(0, 1), shear(1, 2), shear(0, 2)]
}

/// Multilinear pressure at reference point `xi` (its length is the
/// dimension) from corner values (0 if there are none).
pub fn pressure_at(xi: &[f64], p: &[f64]) -> f64 {
    if p.is_empty() {
        return 0.0;
    }
    let n = p.len();
    let (mut v, mut grad) = (vec![0.0; n], vec![0.0; n * xi.len()]);
    crate::fe::shape(1, xi, &mut v, &mut grad);
    v.iter().zip(p).map(|(a, b)| a * b).sum()
}

/// ∫ N_k dΓ over an element edge of length `len` for the `order + 1` nodes
/// along it: the consistent nodal loads of a uniform traction.
pub fn edge_load_weights(order: usize, len: f64) -> Vec<f64> {
    let g = crate::fe::gauss_1d(order + 1);
    let mut w = vec![0.0; order + 1];
    for &(x, wq) in &g {
        let (f, _) = crate::fe::lagrange_1d(order, x);
        for k in 0..=order {
            w[k] += f[k] * wq * 0.5 * len;
        }
    }
    w
}

/// ∫ N_k dΓ over a rectangular element face of sides `len` for its
/// (order + 1)² nodes (tensor order, first side fastest): the products of
/// the edges' weights, since the face's shape functions are products.
pub fn face_load_weights(order: usize, len: [f64; 2]) -> Vec<f64> {
    let (wa, wb) = (edge_load_weights(order, len[0]), edge_load_weights(order, len[1]));
    wb.iter().flat_map(|b| wa.iter().map(move |a| a * b)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ElementPair;

    const C: Constants = Constants {
        shear_modulus: 3.0,
        lame_lambda: 2.0,
        mobility: 0.7,
    };

    /// The test box: [0, 0.3] x [0, 0.2] (x [0, 0.25] in 3D).
    const H: [f64; 3] = [0.3, 0.2, 0.25];

    fn matrices(pair: ElementPair, dim: usize, p: bool) -> (ReferenceElement, usize, Vec<f64>, Vec<f64>) {
        let re = ReferenceElement::new(pair, dim);
        let n = local_size(&re, p);
        let (mut a, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
        element_matrices(&re, &H[..dim], &C, 0.1, p, &mut a, &mut m);
        (re, n, a, m)
    }

    /// Nodal coordinates of the test box's displacement nodes.
    fn nodes(re: &ReferenceElement) -> Vec<[f64; 3]> {
        (0..re.n_u)
            .map(|k| {
                let xi = re.u_node_ref(k);
                let mut x = [0.0; 3];
                for d in 0..re.dim {
                    x[d] = 0.5 * H[d] * (xi[d] + 1.0);
                }
                x
            })
            .collect()
    }

    /// The nodal vector of a displacement field (and zero pressure).
    fn interpolate(re: &ReferenceElement, n: usize, f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
        let mut u = vec![0.0; n];
        for (k, x) in nodes(re).into_iter().enumerate() {
            let v = f(x);
            u[re.dim * k..re.dim * (k + 1)].copy_from_slice(&v[..re.dim]);
        }
        u
    }

    fn apply(a: &[f64], n: usize, u: &[f64]) -> Vec<f64> {
        (0..n).map(|i| (0..n).map(|j| a[i * n + j] * u[j]).sum()).collect()
    }

    const PAIRS: [ElementPair; 2] = [ElementPair::Q1Q1, ElementPair::Q2Q1];

    #[test]
    fn rigid_body_modes_give_no_force() {
        // three modes in the plane, six in space; the rotations are exact
        // in Q1, and all entries are O(G) = 3, so 1e-12 is round-off
        let modes: [fn([f64; 3]) -> [f64; 3]; 6] = [
            |_| [1.0, 0.0, 0.0],
            |_| [0.0, 1.0, 0.0],
            |x| [-x[1], x[0], 0.0],
            |_| [0.0, 0.0, 1.0],
            |x| [0.0, -x[2], x[1]],
            |x| [x[2], 0.0, -x[0]],
        ];
        for dim in [2, 3] {
            for pair in PAIRS {
                let (re, n, a, _) = matrices(pair, dim, true);
                for mode in &modes[..if dim == 2 { 3 } else { 6 }] {
                    let f = apply(&a, n, &interpolate(&re, n, mode));
                    for (i, r) in f[..dim * re.n_u].iter().enumerate() {
                        assert!(r.abs() < 1e-12, "{pair:?} {dim}D: rigid mode gives force {r} at {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn uniform_strain_patch_gives_boundary_tractions_only() {
        // u = (e x, 0[, 0]): σ_xx = (λ+2G) e, so the nodal forces sum to
        // zero and the net force on the face x = hx is σ_xx times its area
        let e = 1e-3;
        for dim in [2, 3] {
            for pair in PAIRS {
                let (re, n, a, _) = matrices(pair, dim, false);
                let f = apply(&a, n, &interpolate(&re, n, |x| [e * x[0], 0.0, 0.0]));
                let x = nodes(&re);
                let right: f64 = (0..re.n_u).filter(|&k| (x[k][0] - H[0]).abs() < 1e-12).map(|k| f[dim * k]).sum();
                let area: f64 = H[1..dim].iter().product();
                let sxx = (C.lame_lambda + 2.0 * C.shear_modulus) * e;
                assert!((right - sxx * area).abs() < 1e-14, "{pair:?} {dim}D: {right}");
                let total: f64 = (0..re.n_u).map(|k| f[dim * k]).sum();
                assert!(total.abs() < 1e-15);
            }
        }
    }

    #[test]
    fn a_z_independent_field_on_a_brick_is_the_plane_strain_element() {
        // For u = (u_x(x, y), u_y(x, y), 0) and p(x, y), the 3D element's
        // rows summed over each node column (test functions N_ab(x, y),
        // since the 1D functions along z sum to one) are hz times the 2D
        // element's rows, and the z rows sum to zero (σ_xz = σ_yz = 0):
        // the 3D kernel against the 2D one, to round-off.
        let hz = H[2];
        for pair in PAIRS {
            let (r2, n2, a2, m2) = matrices(pair, 2, true);
            let (r3, n3, a3, m3) = matrices(pair, 3, true);
            let field = |x: [f64; 3]| [0.3 * x[0] * x[0] - 0.1 * x[1], 0.2 * x[0] * x[1] + 0.05, 0.0];
            let pres = |x: [f64; 3]| 1.0 + 2.0 * x[0] - x[1];
            let fill = |re: &ReferenceElement, n: usize| {
                let mut u = interpolate(re, n, field);
                for c in 0..re.n_p {
                    u[re.dim * re.n_u + c] = pres(nodes(re)[re.corner_node(c)]);
                }
                u
            };
            let (u2, u3) = (fill(&r2, n2), fill(&r3, n3));
            let (f2, g2) = (apply(&a2, n2, &u2), apply(&m2, n2, &u2));
            let (f3, g3) = (apply(&a3, n3, &u3), apply(&m3, n3, &u3));
            let m = r2.u_order + 1;
            let scale = f2.iter().chain(&g2).fold(0.0f64, |s, v| s.max(v.abs()));
            for k2 in 0..r2.n_u {
                for comp in 0..3 {
                    let sum = |f: &[f64]| -> f64 { (0..m).map(|c| f[3 * (c * m * m + k2) + comp]).sum() };
                    let expect = if comp < 2 { hz * f2[2 * k2 + comp] } else { 0.0 };
                    assert!((sum(&f3) - expect).abs() < 1e-13 * scale, "{pair:?} node {k2} comp {comp}");
                }
            }
            for c2 in 0..4 {
                let rows = |f: &[f64]| f[3 * r3.n_u + c2] + f[3 * r3.n_u + c2 + 4];
                assert!((rows(&f3) - hz * f2[2 * r2.n_u + c2]).abs() < 1e-13 * scale, "{pair:?} A pressure row {c2}");
                assert!((rows(&g3) - hz * g2[2 * r2.n_u + c2]).abs() < 1e-13 * scale, "{pair:?} M pressure row {c2}");
            }
        }
    }

    #[test]
    fn backward_euler_jacobian_is_symmetric() {
        // with shift = 1/dt, A + shift M is symmetric (see the module docs)
        for dim in [2, 3] {
            let (_, n, a, m) = matrices(ElementPair::Q2Q1, dim, true);
            let shift = 1.0 / 0.1;
            for i in 0..n {
                for j in 0..n {
                    let jij = a[i * n + j] + shift * m[i * n + j];
                    let jji = a[j * n + i] + shift * m[j * n + i];
                    assert!((jij - jji).abs() < 1e-12 * (1.0 + jij.abs()), "{dim}D ({i},{j}) {jij} vs {jji}");
                }
            }
        }
    }

    #[test]
    fn darcy_block_annihilates_constant_pressure() {
        for dim in [2, 3] {
            let (re, n, a, _) = matrices(ElementPair::Q2Q1, dim, true);
            let po = dim * re.n_u;
            for b in 0..re.n_p {
                let s: f64 = (0..re.n_p).map(|c| a[(po + b) * n + po + c]).sum();
                assert!(s.abs() < 1e-15);
            }
        }
    }

    #[test]
    fn scaled_pieces_reproduce_the_quadrature_matrices() {
        for dim in [2, 3] {
            for (pair, p) in [(ElementPair::Q2Q1, true), (ElementPair::Q1Q1, true), (ElementPair::Q2Q1, false)] {
                let re = ReferenceElement::new(pair, dim);
                let n = local_size(&re, p);
                let pieces = ScaledPieces::new(&re, &C, p);
                for (h, dt) in [([0.3, 0.2, 0.4], 0.1), ([1e-3, 0.7, 2e-2], 3.0), ([5.0, 5.0, 5.0], 1e-6)] {
                    let (mut a, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
                    let (mut a2, mut m2) = (vec![0.0; n * n], vec![0.0; n * n]);
                    element_matrices(&re, &h[..dim], &C, dt, p, &mut a, &mut m);
                    pieces.matrices(&h[..dim], dt, &mut a2, &mut m2);
                    let scale = a.iter().chain(&m).fold(0.0f64, |s, v| s.max(v.abs()));
                    for k in 0..n * n {
                        assert!((a[k] - a2[k]).abs() < 1e-12 * scale, "{pair:?} {dim}D A[{k}] {} vs {}", a[k], a2[k]);
                        assert!((m[k] - m2[k]).abs() < 1e-12 * scale, "{pair:?} {dim}D M[{k}]");
                    }
                }
            }
        }
    }

    #[test]
    fn fixed_stress_block_has_the_mass_and_darcy_parts() {
        for dim in [2, 3] {
            let re = ReferenceElement::new(ElementPair::Q2Q1, dim);
            let np = re.n_p;
            let mut s = vec![0.0; np * np];
            // dt = 0: -M_p / K_dr, whose entries sum to -volume / K_dr
            fixed_stress_block(&re, &H[..dim], &C, 0.0, &mut s);
            let k_dr = C.lame_lambda + 2.0 * C.shear_modulus / dim as f64;
            let volume: f64 = H[..dim].iter().product();
            assert!((s.iter().sum::<f64>() + volume / k_dr).abs() < 1e-15);
            // the Darcy part equals the pressure block of A (same -dt H)
            let (_, n, a, _) = matrices(ElementPair::Q2Q1, dim, true);
            let mut s1 = vec![0.0; np * np];
            fixed_stress_block(&re, &H[..dim], &C, 0.1, &mut s1);
            let po = n - np;
            for b in 0..np {
                for c in 0..np {
                    assert!(((s1[b * np + c] - s[b * np + c]) - a[(po + b) * n + po + c]).abs() < 1e-14);
                }
            }
        }
    }

    /// +1 for a corner on the face x = hx, -1 on x = 0.
    fn corner_side(re: &ReferenceElement, b: usize) -> f64 {
        re.u_node_ref(re.corner_node(b))[0].signum()
    }

    /// Π (h_e / 2) over the axes other than x: the integral of a corner's
    /// function over a face x = const.
    fn face_integral(dim: usize) -> f64 {
        H[1..dim].iter().map(|h| 0.5 * h).product()
    }

    #[test]
    fn convective_matrix_integrates_the_strain_against_the_pressure_gradient() {
        // u = (x^2/2, x y[, 0]) (exact in Q2): ε_v = 2x. Row b of C U is
        // -τ vx ∫ ∂_x w_b 2x dΩ; with w_b multilinear, ∂_x w_b = ±(1/hx)
        // times the corner's function on the other axes, so the integral
        // is ±(1/hx) hx² Π_{e≠x} (h_e/2) (+ for the corners at x = hx).
        for dim in [2, 3] {
            let re = ReferenceElement::new(ElementPair::Q2Q1, dim);
            let n = local_size(&re, true);
            let (vx, tau) = (-0.7, 2.0);
            let mut c = vec![0.0; n * n];
            convective_matrix(&re, &H[..dim], vx, tau, &mut c);
            let u = interpolate(&re, n, |x| [0.5 * x[0] * x[0], x[0] * x[1], 0.0]);
            let po = dim * re.n_u;
            let r = apply(&c, n, &u);
            for b in 0..re.n_p {
                let expected = -tau * vx * corner_side(&re, b) * H[0] * face_integral(dim);
                assert!((r[po + b] - expected).abs() < 1e-14, "{dim}D row {b}: {} vs {expected}", r[po + b]);
            }
            // nothing outside the pressure-displacement block
            for i in 0..n {
                for j in 0..n {
                    if i < po || j >= po {
                        assert_eq!(c[i * n + j], 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn outflow_edge_term_is_the_flux_of_the_strain() {
        // u = (c x, 0[, 0]): ε_v = c. On the face x = hx (n_ξ = +1) the
        // term is -τ (a·n) c ∫ w_b dΓ with a·n = -vx: -τ (-vx) c times the
        // face integral for the corners on it, and nothing for the others.
        for dim in [2, 3] {
            let re = ReferenceElement::new(ElementPair::Q2Q1, dim);
            let n = local_size(&re, true);
            let (vx, tau, strain) = (-0.7, 2.0, 1e-3);
            let mut c = vec![0.0; n * n];
            outflow_edge_matrix(&re, &H[..dim], vx, tau, 1.0, &mut c);
            let u = interpolate(&re, n, |x| [strain * x[0], 0.0, 0.0]);
            let po = dim * re.n_u;
            let r = apply(&c, n, &u);
            for b in 0..re.n_p {
                let right = corner_side(&re, b) > 0.0;
                let expected = if right { -tau * (-vx) * strain * face_integral(dim) } else { 0.0 };
                assert!((r[po + b] - expected).abs() < 1e-15, "{dim}D row {b}: {} vs {expected}", r[po + b]);
            }
        }
    }

    #[test]
    fn supg_weighs_the_streamwise_change_of_the_strain() {
        // u = (x^2/2, x y[, 0]): ε_v = 2x, ∂_ξ ε_v = 2: row b is
        // -τ τ_K vx² ∫ ∂_x w_b 2 dΩ = -τ τ_K vx² 2 (± the face integral).
        // A uniform strain gives nothing: the term is consistent with a
        // field that does not change along the flow. In 3D a field
        // (0, 0, x z) checks the ∂_ξζ u_z term: ∂_ξ ε_v = 1.
        for dim in [2, 3] {
            let re = ReferenceElement::new(ElementPair::Q2Q1, dim);
            let n = local_size(&re, true);
            let (vx, tau, d) = (-0.7, 2.0, 0.01);
            let mut c = vec![0.0; n * n];
            supg_matrix(&re, &H[..dim], vx, tau, d, &mut c);
            // the streamwise node spacing of Q2: hx / 2
            let pe: f64 = 0.7 * (H[0] / 2.0) / (2.0 * d);
            let tau_k = (H[0] / 2.0) / (2.0 * 0.7) * (1.0 / pe.tanh() - 1.0 / pe);
            let po = dim * re.n_u;
            let quad = apply(&c, n, &interpolate(&re, n, |x| [0.5 * x[0] * x[0], x[0] * x[1], 0.0]));
            let uniform = apply(&c, n, &interpolate(&re, n, |x| [1e-3 * x[0], 1e-3 * x[1], 1e-3 * x[2]]));
            let out_of_plane = apply(&c, n, &interpolate(&re, n, |x| [0.0, 0.0, x[0] * x[2]]));
            for b in 0..re.n_p {
                let unit = -tau * tau_k * vx * vx * corner_side(&re, b) * face_integral(dim);
                let expected = 2.0 * unit;
                assert!((quad[po + b] - expected).abs() < 1e-12 * expected.abs(), "{dim}D row {b}: {} vs {expected}", quad[po + b]);
                assert!(uniform[po + b].abs() < 1e-18);
                if dim == 3 {
                    assert!((out_of_plane[po + b] - unit).abs() < 1e-12 * unit.abs(), "3D row {b}: ∂_ξζ u_z");
                }
            }
        }
    }

    #[test]
    fn edge_and_face_weights_are_the_consistent_loads() {
        // Q1: (1/2, 1/2) L; Q2: (1/6, 2/3, 1/6) L (Simpson); a face's are
        // the products, and they sum to its area
        let w = edge_load_weights(1, 2.0);
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[1] - 1.0).abs() < 1e-15);
        let w = edge_load_weights(2, 6.0);
        assert!((w[0] - 1.0).abs() < 1e-14 && (w[1] - 4.0).abs() < 1e-14 && (w[2] - 1.0).abs() < 1e-14);
        let f = face_load_weights(2, [6.0, 3.0]);
        assert!((f.iter().sum::<f64>() - 18.0).abs() < 1e-13);
        assert!((f[4] - 4.0 * 2.0).abs() < 1e-14 && (f[1] - 4.0 * 0.5).abs() < 1e-14);
    }

    #[test]
    fn stress_of_uniform_strain() {
        // pure shear γ_xy = 2e-3 with p = 5 in both dimensions; in 3D also
        // γ_yz = 1e-3 and a normal strain ε_zz = 1e-3 (σ_zz = (λ+2G) ε_zz - p)
        for dim in [2, 3] {
            let re = ReferenceElement::new(ElementPair::Q2Q1, dim);
            let u = interpolate(&re, dim * re.n_u, |x| [2e-3 * x[1], if dim == 3 { 1e-3 * x[2] } else { 0.0 }, 1e-3 * x[2]]);
            let s = total_stress(&re, &H[..dim], &C, &[0.2, -0.4, 0.1][..dim], &u, &vec![5.0; re.n_p]);
            let g = C.shear_modulus;
            assert!((s[3] - g * 2e-3).abs() < 1e-15);
            if dim == 3 {
                assert!((s[4] - g * 1e-3).abs() < 1e-15 && s[5].abs() < 1e-15);
                let ezz = 1e-3;
                assert!((s[2] - ((C.lame_lambda + 2.0 * g) * ezz - 5.0)).abs() < 1e-14);
                assert!((s[0] - (C.lame_lambda * ezz - 5.0)).abs() < 1e-14);
                assert!((s[1] - (C.lame_lambda * ezz - 5.0)).abs() < 1e-14);
            } else {
                assert!((s[0] + 5.0).abs() < 1e-14 && (s[1] + 5.0).abs() < 1e-14);
                assert!((s[2] + 5.0).abs() < 1e-14 && s[4] == 0.0 && s[5] == 0.0);
            }
        }
    }
}
