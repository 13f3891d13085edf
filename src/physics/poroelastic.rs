//! Linear Biot poroelasticity with incompressible constituents (paper eq. 1-3),
//! and linear elasticity as the special case without pressure.
//!
//! Weak form, for test functions (v, w), per unit out-of-plane length:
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
//! Local dof order: [u_x0, u_y0, u_x1, u_y1, ..., p_0, ..., p_3].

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
    2 * re.n_u + if with_pressure { re.n_p } else { 0 }
}

/// Fill the element matrices A (dR/dU) and M (dR/dU_t), row-major n×n, for an
/// axis-aligned rectangle of size h = (hx, hy) and time step dt.
pub fn element_matrices(
    re: &ReferenceElement,
    h: [f64; 2],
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
    let (jx, jy) = (2.0 / h[0], 2.0 / h[1]);
    let det = 0.25 * h[0] * h[1];
    let nu = re.n_u;
    let po = 2 * nu; // offset of the pressure dofs
    let mut gx = vec![0.0; nu];
    let mut gy = vec![0.0; nu];
    for (q, &(_, _, w)) in re.qpoints.iter().enumerate() {
        let jxw = w * det;
        for k in 0..nu {
            gx[k] = re.u_dxi[q * nu + k] * jx;
            gy[k] = re.u_deta[q * nu + k] * jy;
        }
        // elastic stiffness: ε(v) : C ε(u)
        for i in 0..nu {
            for j in 0..nu {
                let (ix, iy, jxx, jyy) = (gx[i], gy[i], gx[j], gy[j]);
                a[(2 * i) * n + 2 * j] += ((lam + 2.0 * g) * ix * jxx + g * iy * jyy) * jxw;
                a[(2 * i) * n + 2 * j + 1] += (lam * ix * jyy + g * iy * jxx) * jxw;
                a[(2 * i + 1) * n + 2 * j] += (lam * iy * jxx + g * ix * jyy) * jxw;
                a[(2 * i + 1) * n + 2 * j + 1] += ((lam + 2.0 * g) * iy * jyy + g * ix * jxx) * jxw;
            }
        }
        if !with_pressure {
            continue;
        }
        let np = re.n_p;
        for b in 0..np {
            let pb = re.p_val[q * np + b];
            let pbx = re.p_dxi[q * np + b] * jx;
            let pby = re.p_deta[q * np + b] * jy;
            for i in 0..nu {
                // -p div v  and  -Δt w div u_t
                a[(2 * i) * n + po + b] -= gx[i] * pb * jxw;
                a[(2 * i + 1) * n + po + b] -= gy[i] * pb * jxw;
                m[(po + b) * n + 2 * i] -= dt * pb * gx[i] * jxw;
                m[(po + b) * n + 2 * i + 1] -= dt * pb * gy[i] * jxw;
            }
            for cc in 0..np {
                let pcx = re.p_dxi[q * np + cc] * jx;
                let pcy = re.p_deta[q * np + cc] * jy;
                a[(po + b) * n + po + cc] -= dt * c.mobility * (pbx * pcx + pby * pcy) * jxw;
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
/// divergence of a C0 field jumps across element edges, so ∂_ξ ε_v has a
/// line part the element-wise derivative would miss). The boundary term
/// lives on the vertical sides only (n_ξ = 0 on top and bottom); it is
/// zero on a drained side (w = 0 there) and is dropped on an impermeable
/// one, where the far field (tens of contact widths away) has ε_v ≈ 0.
///
/// Fills the n×n matrix `c` (row-major, pressure rows × displacement
/// columns, zero elsewhere): R_p += c U.
pub fn convective_matrix(re: &ReferenceElement, h: [f64; 2], vx: f64, tau: f64, c: &mut [f64]) {
    let n = local_size(re, true);
    c[..n * n].fill(0.0);
    let (jx, jy) = (2.0 / h[0], 2.0 / h[1]);
    let det = 0.25 * h[0] * h[1];
    let (nu, np) = (re.n_u, re.n_p);
    let po = 2 * nu;
    for (q, &(_, _, w)) in re.qpoints.iter().enumerate() {
        let f = -tau * vx * w * det;
        for b in 0..np {
            let wx = re.p_dxi[q * np + b] * jx * f;
            for i in 0..nu {
                c[(po + b) * n + 2 * i] += wx * re.u_dxi[q * nu + i] * jx;
                c[(po + b) * n + 2 * i + 1] += wx * re.u_deta[q * nu + i] * jy;
            }
        }
    }
}

/// The outflow edge's part of the transport term: on the vertical side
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
pub fn outflow_edge_matrix(re: &ReferenceElement, h: [f64; 2], vx: f64, tau: f64, side: f64, c: &mut [f64]) {
    let n = local_size(re, true);
    let (jx, jy) = (2.0 / h[0], 2.0 / h[1]);
    let (nu, np) = (re.n_u, re.n_p);
    let po = 2 * nu;
    let a_n = -vx * side;
    let (mut v, mut dx, mut dy) = (vec![0.0; nu], vec![0.0; nu], vec![0.0; nu]);
    let (mut pv, mut pdx, mut pdy) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    for (eta, w) in crate::fe::gauss_1d(re.u_order + 1) {
        crate::fe::shape_2d(re.u_order, side, eta, &mut v, &mut dx, &mut dy);
        crate::fe::shape_2d(1, side, eta, &mut pv, &mut pdx, &mut pdy);
        let f = -tau * a_n * w * 0.5 * h[1];
        for b in 0..np {
            for i in 0..nu {
                c[(po + b) * n + 2 * i] += f * pv[b] * dx[i] * jx;
                c[(po + b) * n + 2 * i + 1] += f * pv[b] * dy[i] * jy;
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
///   = -τ Σ_K τ_K vx² ∫_K ∂_ξ w (∂_ξξ u_x + ∂_ξη u_y) dΩ
/// τ_K = h_ξ / (2 |vx|) (coth Pe_K - 1/Pe_K),   Pe_K = |vx| h_ξ / (2 D)
/// ```
///
/// with h_ξ the streamwise node spacing of the displacement (half the
/// element for Q2). The weight is the strong residual of the mass balance,
/// but within an element its Darcy part is zero (∇²p = 0 for bilinear p),
/// so the term does not vanish for the exact solution where diffusion
/// balances the transport (the drainage layer): its effect on F_s is O(h)
/// (VERIFICATION.md), and τ_K ~ h_ξ makes it vanish as the mesh is
/// refined. D = (k/η)(λ + 2G) is the consolidation coefficient, the
/// diffusivity of ε_v. Adds to `c`.
pub fn supg_matrix(re: &ReferenceElement, h: [f64; 2], vx: f64, tau: f64, diffusivity: f64, c: &mut [f64]) {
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
    let (jx, jy) = (2.0 / h[0], 2.0 / h[1]);
    let det = 0.25 * h[0] * h[1];
    let (nu, np, o) = (re.n_u, re.n_p, re.u_order);
    let po = 2 * nu;
    let m = o + 1;
    let d2 = crate::fe::lagrange_1d_second(o);
    for (q, &(xi, eta, w)) in re.qpoints.iter().enumerate() {
        let (_, dfx) = crate::fe::lagrange_1d(o, xi);
        let (fy, dfy) = crate::fe::lagrange_1d(o, eta);
        let f = -tau * tau_k * vx * vx * w * det;
        for b in 0..np {
            let wx = re.p_dxi[q * np + b] * jx * f;
            for i in 0..nu {
                let (a, bb) = (i % m, i / m);
                let dxx = d2[a] * fy[bb] * jx * jx;
                let dxy = dfx[a] * dfy[bb] * jx * jy;
                c[(po + b) * n + 2 * i] += wx * dxx;
                c[(po + b) * n + 2 * i + 1] += wx * dxy;
            }
        }
    }
}

/// The element matrices of a rectangle split by how they scale with its size:
/// with a = hy/hx and b = hx/hy (d/dx = (2/hx) d/dξ, dΩ = hx hy/4 dξ dη),
///
/// ```text
/// A = a K_xx + b K_yy + K_xy + hy B_x + hx B_y + dt (a H_xx + b H_yy)
/// M = dt (hy C_x + hx C_y)
/// ```
///
/// where every piece is the matrix of the unit square's terms. Assembling an
/// element is then a short linear combination instead of a quadrature loop
/// (the mesh has many element sizes but one reference element).
#[derive(Debug, Clone)]
pub struct ScaledPieces {
    n: usize,
    /// [K_xx, K_yy, K_xy, B_x, B_y, H_xx, H_yy, C_x, C_y]
    pieces: Vec<Vec<f64>>,
    /// The entries (row-major k) of the uu, up + pu and pp blocks: each
    /// piece is zero outside its block, so `matrices` combines only the
    /// pieces of each block (a third of the work of all nine everywhere).
    blocks: [Vec<usize>; 3],
}

impl ScaledPieces {
    /// Extract the pieces from `element_matrices` evaluated on a few rectangles.
    pub fn new(re: &ReferenceElement, c: &Constants, with_pressure: bool) -> ScaledPieces {
        let n = local_size(re, with_pressure);
        let eval = |hx: f64, hy: f64, dt: f64| {
            let (mut a, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
            element_matrices(re, [hx, hy], c, dt, with_pressure, &mut a, &mut m);
            (a, m)
        };
        let po = 2 * re.n_u;
        // split rows/columns into blocks: uu, up (+pu), pp
        let block = |i: usize, j: usize| -> u8 {
            match (i >= po, j >= po) {
                (false, false) => 0,
                (true, true) => 2,
                _ => 1,
            }
        };
        let (a11, _) = eval(1.0, 1.0, 0.0);
        let (a21, _) = eval(2.0, 1.0, 0.0);
        let (a12, _) = eval(1.0, 2.0, 0.0);
        let (h11, m11) = eval(1.0, 1.0, 1.0);
        let (h21, m21) = eval(2.0, 1.0, 1.0);
        let mut p = vec![vec![0.0; n * n]; 9];
        let mut blocks: [Vec<usize>; 3] = Default::default();
        for i in 0..n {
            for j in 0..n {
                let k = i * n + j;
                blocks[block(i, j) as usize].push(k);
                match block(i, j) {
                    0 => {
                        // a Kxx + b Kyy + Kxy at (1,1), (2,1): a=1/2,b=2, (1,2): a=2,b=1/2
                        let (f1, f2, f3) = (a11[k], a21[k], a12[k]);
                        // f1 = xx + yy + xy, f2 = xx/2 + 2 yy + xy, f3 = 2 xx + yy/2 + xy
                        let d21 = f2 - f1; // -.5 xx + yy
                        let d31 = f3 - f1; // xx - .5 yy
                        let kxx = (d31 + 0.5 * d21) / 0.75;
                        let kyy = d21 + 0.5 * kxx;
                        p[0][k] = kxx;
                        p[1][k] = kyy;
                        p[2][k] = f1 - kxx - kyy;
                    }
                    1 => {
                        // hy B_x + hx B_y at (1,1), (2,1)
                        let by = a21[k] - a11[k];
                        p[3][k] = a11[k] - by;
                        p[4][k] = by;
                        let cy = m21[k] - m11[k];
                        p[7][k] = m11[k] - cy;
                        p[8][k] = cy;
                    }
                    _ => {
                        // a Hxx + b Hyy at (1,1) and (2,1) (dt = 1)
                        let (g1, g2) = (h11[k] - a11[k], h21[k] - a21[k]);
                        let hyy = (g2 - 0.5 * g1) / 1.5;
                        p[5][k] = g1 - hyy;
                        p[6][k] = hyy;
                    }
                }
            }
        }
        ScaledPieces { n, pieces: p, blocks }
    }

    /// Scale the pressure unknowns: with p = s p̃ and the pressure rows
    /// multiplied by s, the pieces act on p̃ and stay symmetric.
    pub fn scale_pressure(&mut self, s: f64, n_u: usize) {
        let n = self.n;
        let po = 2 * n_u;
        for piece in &mut self.pieces {
            for i in 0..n {
                for j in 0..n {
                    let f = if i >= po { s } else { 1.0 } * if j >= po { s } else { 1.0 };
                    piece[i * n + j] *= f;
                }
            }
        }
    }

    /// A and M of an hx x hy rectangle with time step dt (as `element_matrices`).
    pub fn matrices(&self, h: [f64; 2], dt: f64, a: &mut [f64], m: &mut [f64]) {
        let (hx, hy) = (h[0], h[1]);
        let (ra, rb) = (hy / hx, hx / hy);
        let p = &self.pieces;
        let [uu, up, pp] = &self.blocks;
        for &k in uu {
            a[k] = ra * p[0][k] + rb * p[1][k] + p[2][k];
            m[k] = 0.0;
        }
        for &k in up {
            a[k] = hy * p[3][k] + hx * p[4][k];
            m[k] = dt * (hy * p[7][k] + hx * p[8][k]);
        }
        for &k in pp {
            a[k] = dt * (ra * p[5][k] + rb * p[6][k]);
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
/// with the plane-strain drained bulk modulus K_dr = λ + G. The true Schur
/// complement is -(Δt H + B K⁻¹ Bᵀ); B K⁻¹ Bᵀ ≈ M_p / K_dr holds exactly for a
/// uniform volumetric strain. It bridges the undrained limit (Δt H → 0: a
/// mass matrix) and the drained one (the Darcy Laplacian dominates).
pub fn fixed_stress_block(re: &ReferenceElement, h: [f64; 2], c: &Constants, dt: f64, out: &mut [f64; 16]) {
    out.fill(0.0);
    let (jx, jy) = (2.0 / h[0], 2.0 / h[1]);
    let det = 0.25 * h[0] * h[1];
    let k_dr = c.lame_lambda + c.shear_modulus;
    let np = re.n_p;
    for (q, &(_, _, w)) in re.qpoints.iter().enumerate() {
        let jxw = w * det;
        for b in 0..np {
            let (nb, bx, by) = (re.p_val[q * np + b], re.p_dxi[q * np + b] * jx, re.p_deta[q * np + b] * jy);
            for cc in 0..np {
                let (nc, cx, cy) = (re.p_val[q * np + cc], re.p_dxi[q * np + cc] * jx, re.p_deta[q * np + cc] * jy);
                out[b * np + cc] -= (nb * nc / k_dr + dt * c.mobility * (bx * cx + by * cy)) * jxw;
            }
        }
    }
}

/// Total stress (σ_xx, σ_yy, σ_xy) at reference point (xi, eta) of a
/// rectangle, from local displacements `u` (interleaved) and pressure `p`
/// (corner values, empty for elastic).
pub fn total_stress(
    re: &ReferenceElement,
    h: [f64; 2],
    c: &Constants,
    xi: f64,
    eta: f64,
    u: &[f64],
    p: &[f64],
) -> [f64; 3] {
    let nu = re.n_u;
    let mut val = vec![0.0; nu];
    let mut dxi = vec![0.0; nu];
    let mut deta = vec![0.0; nu];
    crate::fe::shape_2d(re.u_order, xi, eta, &mut val, &mut dxi, &mut deta);
    let (jx, jy) = (2.0 / h[0], 2.0 / h[1]);
    let (mut exx, mut eyy, mut gxy) = (0.0, 0.0, 0.0);
    for k in 0..nu {
        exx += dxi[k] * jx * u[2 * k];
        eyy += deta[k] * jy * u[2 * k + 1];
        gxy += deta[k] * jy * u[2 * k] + dxi[k] * jx * u[2 * k + 1];
    }
    let pressure = pressure_at(xi, eta, p);
    let (g, lam) = (c.shear_modulus, c.lame_lambda);
    let tr = exx + eyy;
    [
        lam * tr + 2.0 * g * exx - pressure,
        lam * tr + 2.0 * g * eyy - pressure,
        g * gxy,
    ]
}

/// Bilinear pressure at (xi, eta) from corner values (0 if there are none).
pub fn pressure_at(xi: f64, eta: f64, p: &[f64]) -> f64 {
    if p.is_empty() {
        return 0.0;
    }
    let (mut v, mut dx, mut dy) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    crate::fe::shape_2d(1, xi, eta, &mut v, &mut dx, &mut dy);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ElementPair;

    const C: Constants = Constants {
        shear_modulus: 3.0,
        lame_lambda: 2.0,
        mobility: 0.7,
    };

    fn matrices(pair: ElementPair, p: bool) -> (ReferenceElement, usize, Vec<f64>, Vec<f64>) {
        let re = ReferenceElement::new(pair);
        let n = local_size(&re, p);
        let (mut a, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
        element_matrices(&re, [0.3, 0.2], &C, 0.1, p, &mut a, &mut m);
        (re, n, a, m)
    }

    /// Nodal coordinates of the element [0, 0.3] x [0, 0.2].
    fn nodes(re: &ReferenceElement) -> Vec<(f64, f64)> {
        (0..re.n_u)
            .map(|k| {
                let (xi, eta) = re.u_node_ref(k);
                (0.15 * (xi + 1.0), 0.1 * (eta + 1.0))
            })
            .collect()
    }

    #[test]
    fn rigid_body_modes_give_no_force() {
        for pair in [ElementPair::Q1Q1, ElementPair::Q2Q1] {
            let (re, n, a, _) = matrices(pair, true);
            let x = nodes(&re);
            let modes: [Box<dyn Fn(f64, f64) -> (f64, f64)>; 3] =
                [Box::new(|_, _| (1.0, 0.0)), Box::new(|_, _| (0.0, 1.0)), Box::new(|x, y| (-y, x))];
            for mode in &modes {
                let mut u = vec![0.0; n];
                for (k, &(xk, yk)) in x.iter().enumerate() {
                    let (ux, uy) = mode(xk, yk);
                    u[2 * k] = ux;
                    u[2 * k + 1] = uy;
                }
                for i in 0..2 * re.n_u {
                    let r: f64 = (0..n).map(|j| a[i * n + j] * u[j]).sum();
                    assert!(r.abs() < 1e-12, "{pair:?}: rigid mode gives force {r}");
                }
            }
        }
    }

    #[test]
    fn uniform_strain_patch_gives_boundary_tractions_only() {
        // u = (e x, 0): σ_xx = (λ+2G) e, so the nodal forces sum to zero and
        // the net force on the right edge nodes is σ_xx * height.
        let e = 1e-3;
        for pair in [ElementPair::Q1Q1, ElementPair::Q2Q1] {
            let (re, n, a, _) = matrices(pair, false);
            let x = nodes(&re);
            let mut u = vec![0.0; n];
            for (k, &(xk, _)) in x.iter().enumerate() {
                u[2 * k] = e * xk;
            }
            let f: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i * n + j] * u[j]).sum()).collect();
            let right: f64 = x
                .iter()
                .enumerate()
                .filter(|(_, p)| (p.0 - 0.3).abs() < 1e-12)
                .map(|(k, _)| f[2 * k])
                .sum();
            let sxx = (C.lame_lambda + 2.0 * C.shear_modulus) * e;
            assert!((right - sxx * 0.2).abs() < 1e-14, "{pair:?}: {right}");
            let total: f64 = (0..re.n_u).map(|k| f[2 * k]).sum();
            assert!(total.abs() < 1e-15);
        }
    }

    #[test]
    fn backward_euler_jacobian_is_symmetric() {
        // with shift = 1/dt, A + shift M is symmetric (see the module docs)
        let (_, n, a, m) = matrices(ElementPair::Q2Q1, true);
        let shift = 1.0 / 0.1;
        for i in 0..n {
            for j in 0..n {
                let jij = a[i * n + j] + shift * m[i * n + j];
                let jji = a[j * n + i] + shift * m[j * n + i];
                assert!((jij - jji).abs() < 1e-12 * (1.0 + jij.abs()), "({i},{j}) {jij} vs {jji}");
            }
        }
    }

    #[test]
    fn darcy_block_annihilates_constant_pressure() {
        let (re, n, a, _) = matrices(ElementPair::Q2Q1, true);
        let po = 2 * re.n_u;
        for b in 0..4 {
            let s: f64 = (0..4).map(|c| a[(po + b) * n + po + c]).sum();
            assert!(s.abs() < 1e-15);
        }
    }

    #[test]
    fn scaled_pieces_reproduce_the_quadrature_matrices() {
        for (pair, p) in [(ElementPair::Q2Q1, true), (ElementPair::Q1Q1, true), (ElementPair::Q2Q1, false)] {
            let re = ReferenceElement::new(pair);
            let n = local_size(&re, p);
            let pieces = ScaledPieces::new(&re, &C, p);
            for (h, dt) in [([0.3, 0.2], 0.1), ([1e-3, 0.7], 3.0), ([5.0, 5.0], 1e-6)] {
                let (mut a, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
                let (mut a2, mut m2) = (vec![0.0; n * n], vec![0.0; n * n]);
                element_matrices(&re, h, &C, dt, p, &mut a, &mut m);
                pieces.matrices(h, dt, &mut a2, &mut m2);
                let scale = a.iter().chain(&m).fold(0.0f64, |s, v| s.max(v.abs()));
                for k in 0..n * n {
                    assert!((a[k] - a2[k]).abs() < 1e-12 * scale, "{pair:?} A[{k}] {} vs {}", a[k], a2[k]);
                    assert!((m[k] - m2[k]).abs() < 1e-12 * scale, "{pair:?} M[{k}]");
                }
            }
        }
    }

    #[test]
    fn fixed_stress_block_has_the_mass_and_darcy_parts() {
        let re = ReferenceElement::new(ElementPair::Q2Q1);
        let mut s = [0.0; 16];
        // dt = 0: -M_p / K_dr, whose entries sum to -area / K_dr
        fixed_stress_block(&re, [0.3, 0.2], &C, 0.0, &mut s);
        let k_dr = C.lame_lambda + C.shear_modulus;
        assert!((s.iter().sum::<f64>() + 0.06 / k_dr).abs() < 1e-15);
        // the Darcy part equals the pressure block of A (same -dt H)
        let (_, n, a, _) = matrices(ElementPair::Q2Q1, true);
        let mut s1 = [0.0; 16];
        fixed_stress_block(&re, [0.3, 0.2], &C, 0.1, &mut s1);
        let po = n - 4;
        for b in 0..4 {
            for c in 0..4 {
                assert!(((s1[b * 4 + c] - s[b * 4 + c]) - a[(po + b) * n + po + c]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn convective_matrix_integrates_the_strain_against_the_pressure_gradient() {
        // u = (x^2/2, x y) on [0, 0.3] x [0, 0.2] (exact in Q2): ε_v = 2x.
        // Row b of C U is -τ vx ∫ ∂_x w_b 2x dΩ; with w_b bilinear,
        // ∂_x w_b = ±(1/hx)(y/hy or 1 - y/hy), so ∫ = ±(1/hx)(hy/2) ∫ 2x dx
        // = ±(hy/hx) hx²/2 = ±hx hy/2 (the sign: + for the right corners).
        let re = ReferenceElement::new(ElementPair::Q2Q1);
        let n = local_size(&re, true);
        let (hx, hy, vx, tau) = (0.3, 0.2, -0.7, 2.0);
        let mut c = vec![0.0; n * n];
        convective_matrix(&re, [hx, hy], vx, tau, &mut c);
        let mut u = vec![0.0; n];
        for (k, (x, y)) in nodes(&re).into_iter().enumerate() {
            u[2 * k] = 0.5 * x * x;
            u[2 * k + 1] = x * y;
        }
        let po = 2 * re.n_u;
        for b in 0..4 {
            let r: f64 = (0..n).map(|j| c[(po + b) * n + j] * u[j]).sum();
            let (xi, _) = re.u_node_ref([0, 2, 6, 8][b]);
            let expected = -tau * vx * xi.signum() * hx * hy / 2.0;
            assert!((r - expected).abs() < 1e-14, "row {b}: {r} vs {expected}");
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

    #[test]
    fn outflow_edge_term_is_the_flux_of_the_strain() {
        // u = (c x, 0): ε_v = c. On the right edge (n_ξ = +1) the term is
        // -τ (a·n) c ∫ w_b dy with a·n = -vx: -τ (-vx) c hy/2 for the two
        // right corners, and nothing for the left ones.
        let re = ReferenceElement::new(ElementPair::Q2Q1);
        let n = local_size(&re, true);
        let (hx, hy, vx, tau, strain) = (0.3, 0.2, -0.7, 2.0, 1e-3);
        let mut c = vec![0.0; n * n];
        outflow_edge_matrix(&re, [hx, hy], vx, tau, 1.0, &mut c);
        let mut u = vec![0.0; n];
        for (k, (x, _)) in nodes(&re).into_iter().enumerate() {
            u[2 * k] = strain * x;
        }
        let po = 2 * re.n_u;
        for b in 0..4 {
            let r: f64 = (0..n).map(|j| c[(po + b) * n + j] * u[j]).sum();
            let right = re.u_node_ref([0, 2, 6, 8][b]).0 > 0.0;
            let expected = if right { -tau * (-vx) * strain * hy / 2.0 } else { 0.0 };
            assert!((r - expected).abs() < 1e-15, "row {b}: {r} vs {expected}");
        }
    }

    #[test]
    fn supg_weighs_the_streamwise_change_of_the_strain() {
        // u = (x^3/6, 0) is not in Q2; use u = (x^2/2, x y) again: ε_v = 2x,
        // ∂_ξ ε_v = 2: row b is -τ τ_K vx² ∫ ∂_x w_b 2 dΩ = -τ τ_K vx² 2 (±hy/2).
        // A uniform strain (u = (c x, c y)) gives nothing: the term is
        // consistent with a field that does not change along the flow.
        let re = ReferenceElement::new(ElementPair::Q2Q1);
        let n = local_size(&re, true);
        let (hx, hy, vx, tau, d) = (0.3, 0.2, -0.7, 2.0, 0.01);
        let mut c = vec![0.0; n * n];
        supg_matrix(&re, [hx, hy], vx, tau, d, &mut c);
        // the streamwise node spacing of Q2: hx / 2
        let pe: f64 = 0.7 * (hx / 2.0) / (2.0 * d);
        let tau_k = (hx / 2.0) / (2.0 * 0.7) * (1.0 / pe.tanh() - 1.0 / pe);
        let x = nodes(&re);
        let po = 2 * re.n_u;
        let apply = |u: &dyn Fn(f64, f64) -> (f64, f64), b: usize| -> f64 {
            let mut v = vec![0.0; n];
            for (k, &(xk, yk)) in x.iter().enumerate() {
                (v[2 * k], v[2 * k + 1]) = u(xk, yk);
            }
            (0..n).map(|j| c[(po + b) * n + j] * v[j]).sum()
        };
        for b in 0..4 {
            let right = re.u_node_ref([0, 2, 6, 8][b]).0 > 0.0;
            let sign = if right { 1.0 } else { -1.0 };
            let expected = -tau * tau_k * vx * vx * 2.0 * sign * hy / 2.0;
            let r = apply(&|x, y| (0.5 * x * x, x * y), b);
            assert!((r - expected).abs() < 1e-12 * expected.abs(), "row {b}: {r} vs {expected}");
            assert!(apply(&|x, y| (1e-3 * x, 1e-3 * y), b).abs() < 1e-18);
        }
    }

    #[test]
    fn edge_weights_are_the_consistent_loads() {
        // Q1: (1/2, 1/2) L; Q2: (1/6, 2/3, 1/6) L (Simpson)
        let w = edge_load_weights(1, 2.0);
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[1] - 1.0).abs() < 1e-15);
        let w = edge_load_weights(2, 6.0);
        assert!((w[0] - 1.0).abs() < 1e-14 && (w[1] - 4.0).abs() < 1e-14 && (w[2] - 1.0).abs() < 1e-14);
    }

    #[test]
    fn stress_of_uniform_strain() {
        let re = ReferenceElement::new(ElementPair::Q2Q1);
        let x = nodes(&re);
        let mut u = vec![0.0; 2 * re.n_u];
        for (k, &(_, yk)) in x.iter().enumerate() {
            u[2 * k] = 2e-3 * yk; // pure shear γ = 2e-3
        }
        let s = total_stress(&re, [0.3, 0.2], &C, 0.2, -0.4, &u, &[5.0; 4]);
        assert!((s[2] - C.shear_modulus * 2e-3).abs() < 1e-15);
        assert!((s[0] + 5.0).abs() < 1e-14 && (s[1] + 5.0).abs() < 1e-14);
    }
}
