//! Rigid indenter on the substrate's top surface, a cylinder (the circle
//! of plane strain, axis along z) or a sphere: exact contact geometry and
//! the semismooth-Newton complementarity rows for frictionless and
//! Coulomb-frictional contact with nodal Lagrange multipliers. The
//! geometry works in space (a plane point is the z = 0 slice's, `Point`);
//! friction has one tangential multiplier, along the cylinder's tangent
//! `t = (-n_y, n_x, 0)`, and the notes below are written for the plane,
//! where all of it was derived: on a sphere the normal rows are the same
//! with 3-vectors (`(I - n nᵀ)/r` is then the sphere's curvature).
//!
//! Pure functions on small fixed-size arrays, the tangent next to the
//! residual. No mesh, no PETSc, no MPI here.
//!
//! # Frame and unknowns (SI units)
//!
//! Plane strain, `x` horizontal, `y` vertical up, substrate below `y = 0`.
//! The indenter is a rigid circle of radius `R` (m) with centre `c` (m). A
//! top-surface node has reference position `X` (on `y = 0`), displacement
//! `u` (m) and current position `x = X + u`, so `∂x/∂u = I` and every
//! derivative with respect to `x` below is also the derivative with respect
//! to the node's displacement dofs.
//!
//! ```text
//! r = |x - c|                  distance from the centre, m
//! g = r - R                    exact gap, m (g < 0: penetration)
//! n = (x - c) / r              unit normal, from the centre towards the node
//! t = (-n_y, n_x)              unit tangent: n rotated by +90 degrees
//! ∂n/∂x = (I - n nᵀ) / r = t tᵀ / r        (= ∂²g/∂x²)
//! ∂t/∂x = J ∂n/∂x,  J = [[0, -1], [1, 0]]
//! ```
//!
//! At the bottom of the circle `n = (0, -1)` (pointing into the substrate)
//! and `t = (+1, 0)`.
//!
//! Per contact node there are two multipliers, both nodal forces per unit
//! out-of-plane length (N/m): `λ_n` (normal, `λ_n ≥ 0` compressive) and
//! `λ_t` (tangential). The force ON THE SUBSTRATE at the node is
//!
//! ```text
//! f_sub = λ_n n + λ_t t            (N/m)
//! ```
//!
//! so a compressive `λ_n > 0` pushes the node away from the centre (down,
//! at the bottom of the circle). The force on the indenter is `-Σ f_sub`.
//!
//! # Residual convention and assembly
//!
//! The substrate's momentum residual is `R_u = f_int - f_ext`; the contact
//! force is an external force on the substrate, so for every contact node
//!
//! ```text
//! R_u    -= f_sub                  J_uu   -= ∂f_sub/∂u
//!                                  J_uλn  -= ∂f_sub/∂λ_n = -n
//!                                  J_uλt  -= ∂f_sub/∂λ_t = -t
//! R_λn    = C_n   (normal_ncp)     J_λn,* = NcpRow derivatives
//! R_λt    = C_t   (friction_ncp)   J_λt,* = FrictionRow derivatives
//! ```
//!
//! (`contact_force` returns `f_sub` and its derivatives; the subtraction is
//! the caller's.) The multiplier rows have the units of `λ` (N/m) and enter
//! the Jacobian with entries of the order of the substrate stiffness, which
//! keeps the saddle-point matrix well scaled for a direct solver.
//!
//! # Complementarity functions
//!
//! ```text
//! a   = λ_n - c_n g                         augmented normal multiplier, N/m
//! C_n = λ_n - max(0, a)                     = c_n g if a > 0, λ_n otherwise
//! ξ   = max(0, a)                           friction bound base, N/m
//! s   = ((u - u_old) - (c - c_old)) · t     slip increment, m
//! C_t = λ_t - P_[-μ ξ, μ ξ](λ_t - c_t s)    P: projection onto the interval
//! ```
//!
//! `C_n = 0` iff `g ≥ 0, λ_n ≥ 0, λ_n g = 0` (for any `c_n > 0`), and
//! `C_t = 0` is the backward-Euler Coulomb law: stick (`s = 0`,
//! `|λ_t| ≤ μ λ_n`) or slip (`λ_t = -μ λ_n sign(s)`), with `λ_t = 0` when
//! the node is out of contact. Both are piecewise smooth (semismooth), so
//! Newton with the generalized derivatives returned here converges locally
//! quadratically once the active and stick/slip sets have settled.
//!
//! Active-set convention at the kinks: the node is in contact iff `a > 0`
//! strictly, and sticks iff `|λ_t - c_t s| < μ ξ` strictly. At `a = 0`
//! (e.g. a node exactly touching with zero force) the inactive row
//! `C_n = λ_n` is used, so a zero-force node does not acquire a constraint
//! row or a tangential row; at `|λ_t - c_t s| = μ ξ` the slip row is used,
//! which makes `μ = 0` reduce exactly to `C_t = λ_t` (state `Slip`).
//!
//! # Units and scaling of the complementarity constants `c_n`, `c_t`
//!
//! `c_n g` and `c_t s` must be forces per length like `λ`, so `c_n` and
//! `c_t` have units N/m per m of gap = Pa. They do not change the solution
//! (the zero set of `C` is the same for any positive constant); they change
//! how Newton predicts the contact and stick sets from iterates that are not
//! yet consistent (the start of every time step, the curvature error of the
//! linearized exact gap, the stick/slip trial `λ_t - c_t s`) and they scale
//! the active rows of the Jacobian. `c_n g` should be commensurate with the
//! force the substrate needs to close a gap `g`: if `c_n` is far below the
//! stiffness, the prediction `a = λ_n - c_n g` is dominated by stale
//! multipliers (separating nodes stay glued with tension for extra
//! iterations); if it is far above, it is dominated by round-off- and
//! curvature-level gaps, and nodes at the contact edge can flip in and out of
//! the active set from one iterate to the next (cycling). deal.II step-41
//! makes a related observation for the obstacle problem: its constant
//! "needs to be chosen large enough"; it uses `c = 100` and reports no
//! convergence with `c = 1` on 7 global refinements.
//!
//! With nodal forces in plane strain, the assembled stiffness entries
//! `∂f/∂u` are (shear modulus) × (a dimensionless number): N/m per m = Pa,
//! independent of the element size `h` (for elements of aspect ratio near
//! one; strongly stretched surface elements scale it by the aspect ratio).
//! Hence a mesh-independent choice is
//!
//! ```text
//! c_n = E* = 2 G / (1 - ν)     (drained plane-strain contact modulus, Pa)
//! c_t = E* / 10                (the scene's default, `indenter.complementarity_tangential`)
//! ```
//!
//! (the undrained, instantaneous value is `4 G`; `G`, `2G` or `4G` work
//! equally well for `c_n`, the order of magnitude is what matters). For the
//! tangential row the default is ten times smaller (scene/validate.rs):
//! measured with mu = 0.2 (VERIFICATION.md), `c_t = E*` makes semismooth
//! Newton cycle between stick and slip (steps cut up to 10 times), `E*/10`
//! needs no cuts and gives the same force, and `10 E*` fails.
//! Had the multipliers been contact pressures (Pa, e.g. mortar), the
//! matching constant would be `E*/h` (Pa/m) instead. On quadratic (Q2)
//! surfaces the consistent nodal forces of a uniform pressure are in the
//! ratio 1/6 : 2/3 : 1/6 of the edge length between vertex, midside and
//! vertex nodes; a per-node constant `c_n,i = E* w_i / h_i` (with `w_i` the
//! node's tributary weight `Σ ∫ N_i dΓ` and `h_i` the adjacent edge length)
//! follows that ratio, but the uniform `E*` is also fine. For plotting, the
//! contact pressure at a node is `p_c,i = λ_n,i / w_i` (Pa).
//!
//! # Friction kinematics
//!
//! The slip increment over a step is measured relative to the indenter
//! (which translates and does not rotate): `d = (u - u_old) - (c - c_old)`,
//! `s = d · t` with `t` at the CURRENT position. `t` is not frozen at the
//! previous state: `contact_force` applies `λ_t` along the current `t`, and
//! measuring slip along the same direction keeps the force and the
//! kinematics consistent; the price is the extra term in `∂s/∂u`,
//!
//! ```text
//! ∂s/∂u = t + (∂t/∂x)ᵀ d = t (1 - n·d / r),
//! ```
//!
//! which is included, so the Jacobian is exact and finite-difference
//! checkable. `s > 0` means the substrate point moves along `+t` relative
//! to the indenter; kinetic friction on the substrate then acts along `-t`.
//!
//! # What the caller must respect
//!
//! - `u_old` and `c_old` are the converged state at the START of the time
//!   step (fixed during its Newton iterations), not the previous iterate.
//! - Use the same `c_n` in `normal_ncp` and in `FrictionParams`, so that the
//!   two rows agree on the contact set (they share `a = λ_n - c_n g`).
//! - The Jacobian is not symmetric (the active row `c_n nᵀ` against the
//!   column `-n`, and friction): use LU or GMRES, not CG/Cholesky.
//! - Add `f_sub` for every surface node with its current `λ` (inactive
//!   nodes are driven to `λ = 0` by their own row). With `μ = 0` the `λ_t`
//!   unknowns can be omitted altogether (then pass `λ_t = 0`); if kept,
//!   their row is the identity.
//! - Judge convergence on the full residual, NCP rows included (they are in
//!   N/m like the force rows). Logging the number of active and sticking
//!   nodes per iteration (`NcpRow::active`, `FrictionRow::state`) is the
//!   quickest diagnostic of active-set cycling; cap the iteration count.

/// The indenter's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A cylinder with its axis along z: the circle of plane strain, and
    /// the same circle in every z-slice of a 3D scene. Its normal lies in
    /// the x-y plane.
    Cylinder,
    /// A sphere (3D).
    Sphere,
}

/// Rigid indenter: a cylinder (the circle of plane strain) or a sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indenter {
    /// `R`, m.
    pub radius: f64,
    /// `c = (c_x, c_y, c_z)`, m (a cylinder's c_z is not used: it is a
    /// point of its axis).
    pub centre: [f64; 3],
    pub shape: Shape,
}

/// A point of the plane (z = 0) or of space: the kernels work in space,
/// and a plane point is the z = 0 slice's.
pub trait Point: Copy {
    fn xyz(self) -> [f64; 3];
}

impl Point for [f64; 2] {
    fn xyz(self) -> [f64; 3] {
        [self[0], self[1], 0.0]
    }
}

impl Point for [f64; 3] {
    fn xyz(self) -> [f64; 3] {
        self
    }
}

/// The exact gap at a point and its first and second derivatives with respect
/// to the point's position (equal to those with respect to the node's
/// displacement, since `x = X + u`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapDerivs {
    /// `g = |x - c| - R`, m; negative when the point penetrates the indenter.
    pub g: f64,
    /// `∂g/∂x = n`, dimensionless (n_z = 0 for a cylinder).
    pub dg_dx: [f64; 3],
    /// `∂²g/∂x² = (I - n nᵀ) / |x - c|` (a cylinder's: in the x-y plane
    /// only), 1/m (symmetric).
    pub d2g_dx2: [[f64; 3]; 3],
}

/// Local frame of a point seen from the centre (from the axis, for a
/// cylinder).
#[derive(Debug, Clone, Copy)]
struct Frame {
    /// `|x - c|`, m.
    r: f64,
    n: [f64; 3],
    /// `(-n_y, n_x, 0)`: the tangent in the x-y plane (unit where n_z = 0,
    /// which is everywhere on a cylinder; friction uses it there only).
    t: [f64; 3],
    /// `∂n/∂x = (I - n nᵀ) / r`, 1/m.
    dn_dx: [[f64; 3]; 3],
}

impl Indenter {
    /// The cylinder of plane strain, centre (c_x, c_y).
    pub fn cylinder(radius: f64, centre: [f64; 2]) -> Indenter {
        Indenter { radius, centre: [centre[0], centre[1], 0.0], shape: Shape::Cylinder }
    }

    /// A sphere with centre c.
    pub fn sphere(radius: f64, centre: [f64; 3]) -> Indenter {
        Indenter { radius, centre, shape: Shape::Sphere }
    }

    /// The frame at `x`. If `x` coincides with the centre (only reachable by
    /// a wild Newton iterate penetrating by `R`), the normal falls back to
    /// `(0, -1, 0)` and the curvature terms are dropped so that everything
    /// stays finite: the next iterate is then driven by the exact gap.
    fn frame(&self, x: impl Point) -> Frame {
        let x = x.xyz();
        let c = self.centre;
        let fallback = Frame { r: 0.0, n: [0.0, -1.0, 0.0], t: [1.0, 0.0, 0.0], dn_dx: [[0.0; 3]; 3] };
        match self.shape {
            Shape::Cylinder => {
                let d = [x[0] - c[0], x[1] - c[1]];
                let r = d[0].hypot(d[1]);
                if r.is_nan() || r <= 0.0 {
                    return Frame { r, ..fallback };
                }
                let n = [d[0] / r, d[1] / r, 0.0];
                let t = [-n[1], n[0], 0.0];
                // I - n nᵀ = t tᵀ in the plane; this form is exactly
                // symmetric and exactly singular along n
                let mut dn_dx = [[0.0; 3]; 3];
                for a in 0..2 {
                    for b in 0..2 {
                        dn_dx[a][b] = t[a] * t[b] / r;
                    }
                }
                Frame { r, n, t, dn_dx }
            }
            Shape::Sphere => {
                let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
                let r = d[0].hypot(d[1]).hypot(d[2]);
                if r.is_nan() || r <= 0.0 {
                    return Frame { r, ..fallback };
                }
                let n = [d[0] / r, d[1] / r, d[2] / r];
                let mut dn_dx = [[0.0; 3]; 3];
                for a in 0..3 {
                    for b in 0..3 {
                        dn_dx[a][b] = (if a == b { 1.0 } else { 0.0 } - n[a] * n[b]) / r;
                    }
                }
                Frame { r, n, t: [-n[1], n[0], 0.0], dn_dx }
            }
        }
    }

    /// Exact gap `g = |x - c| - R` (m) of the point `x`: positive outside the
    /// indenter, negative when penetrating. Not linearised: the curvature
    /// enters Newton through `gap_and_derivatives`.
    pub fn gap(&self, x: impl Point) -> f64 {
        self.frame(x).r - self.radius
    }

    /// Unit normal `n = (x - c) / |x - c|`, from the centre (the axis)
    /// towards the point (into the substrate): `(0, -1, 0)` directly below
    /// the centre.
    pub fn normal(&self, x: impl Point) -> [f64; 3] {
        self.frame(x).n
    }

    /// The tangent `t = (-n_y, n_x, 0)` (`n` rotated by +90 degrees about
    /// z): `(+1, 0, 0)` directly below the centre.
    pub fn tangent(&self, x: impl Point) -> [f64; 3] {
        self.frame(x).t
    }

    /// `g`, `∂g/∂x = n` and `∂²g/∂x² = ∂n/∂x = (I - n nᵀ) / |x - c|`.
    pub fn gap_and_derivatives(&self, x: impl Point) -> GapDerivs {
        let f = self.frame(x);
        GapDerivs {
            g: f.r - self.radius,
            dg_dx: f.n,
            d2g_dx2: f.dn_dx,
        }
    }

    /// Angle `θ` (rad) of the point seen from the centre in the x-y plane,
    /// measured from the downward vertical, positive on the `+x` side:
    ///
    /// ```text
    /// θ = atan2(x_x - c_x, c_y - x_y)        θ ∈ (-π, π]
    /// ```
    ///
    /// `θ = 0` directly below the centre, `θ = π/2` level with it on the
    /// `+x` side. The paper's Fig. 4 plots the contact pressure `p_c / G`
    /// against this angle (with `p_c,i = λ_n,i / w_i`, see the module notes).
    pub fn arc_angle(&self, x: impl Point) -> f64 {
        let x = x.xyz();
        (x[0] - self.centre[0]).atan2(self.centre[1] - x[1])
    }
}

/// Augmented normal multiplier `a = λ_n - c_n g` (N/m). Shared by the normal
/// and the friction rows so that both always agree on whether a node is in
/// contact (`a > 0`).
fn augmented_normal(lambda_n: f64, g: f64, c_n: f64) -> f64 {
    lambda_n - c_n * g
}

/// One complementarity row, `C`, with its generalized derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NcpRow {
    /// `C_n`, N/m.
    pub residual: f64,
    /// `∂C_n/∂λ_n`, dimensionless.
    pub d_lambda_n: f64,
    /// `∂C_n/∂λ_t`, dimensionless (always 0 for the normal row; kept so that
    /// the caller can assemble both rows the same way).
    pub d_lambda_t: f64,
    /// `∂C_n/∂u` of the node's displacement dofs (u_z's 0 on a cylinder), Pa.
    pub d_u: [f64; 3],
    /// Whether the node is in contact, `a = λ_n - c_n g > 0`.
    pub active: bool,
}

/// Normal-contact complementarity (min/max-type NCP, semismooth):
///
/// ```text
/// a   = λ_n - c_n g
/// C_n = λ_n - max(0, a)
///     = c_n g     if a > 0  (contact:  ∂C/∂λ_n = 0, ∂C/∂u = c_n n)
///     = λ_n       if a ≤ 0  (open:     ∂C/∂λ_n = 1, ∂C/∂u = 0)
/// ```
///
/// `C_n = 0` iff `g ≥ 0`, `λ_n ≥ 0`, `λ_n g = 0`. `c_n` (Pa, > 0) is the
/// complementarity constant; see the module notes for its scaling
/// (`c_n ≈ E*`). The kink `a = 0` takes the open branch. The gap enters
/// through `gap` (from `Indenter::gap_and_derivatives` at the node's current
/// position), so `∂C/∂u = c_n ∂g/∂x`.
pub fn normal_ncp(lambda_n: f64, gap: &GapDerivs, c_n: f64) -> NcpRow {
    debug_assert!(c_n > 0.0, "c_n must be positive, got {c_n}");
    if augmented_normal(lambda_n, gap.g, c_n) > 0.0 {
        // λ_n - (λ_n - c_n g), written without the cancellation.
        NcpRow {
            residual: c_n * gap.g,
            d_lambda_n: 0.0,
            d_lambda_t: 0.0,
            d_u: [c_n * gap.dg_dx[0], c_n * gap.dg_dx[1], c_n * gap.dg_dx[2]],
            active: true,
        }
    } else {
        NcpRow {
            residual: lambda_n,
            d_lambda_n: 1.0,
            d_lambda_t: 0.0,
            d_u: [0.0; 3],
            active: false,
        }
    }
}

/// The contact force on the substrate at one node and its derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceRow {
    /// `f_sub = λ_n n + λ_t t`, N/m.
    pub f: [f64; 3],
    /// `∂f_i/∂u_j = λ_n (∂n/∂x)_ij + λ_t (J ∂n/∂x)_ij`, Pa; not symmetric
    /// when `λ_t ≠ 0`.
    pub df_du: [[f64; 3]; 3],
    /// `∂f/∂λ_n = n`.
    pub df_dlambda_n: [f64; 3],
    /// `∂f/∂λ_t = t`.
    pub df_dlambda_t: [f64; 3],
}

/// Contact force ON THE SUBSTRATE at a node at current position `x`:
///
/// ```text
/// f_sub = λ_n n(x) + λ_t t(x)
/// ∂f/∂u = (λ_n I + λ_t J) (I - n nᵀ) / |x - c|,   J = the rotation by +90° about z
/// ```
///
/// (a tangential force on a cylinder only: λ_t = 0 on a sphere).
///
/// The force follows the current normal, so the curvature term
/// `λ_n (I - n nᵀ)/r` (a geometric stiffness, of relative size
/// `λ_n / (r K)`) is part of the exact tangent. The caller subtracts `f`
/// from `R_u = f_int - f_ext` and `df_*` from the Jacobian.
pub fn contact_force(indenter: &Indenter, x: impl Point, lambda_n: f64, lambda_t: f64) -> ForceRow {
    let fr = indenter.frame(x);
    let (n, t, h) = (fr.n, fr.t, fr.dn_dx);
    let mut df_du = [[0.0; 3]; 3];
    for j in 0..3 {
        // (J H)_0j = -H_1j, (J H)_1j = H_0j, (J H)_2j = 0
        df_du[0][j] = lambda_n * h[0][j] - lambda_t * h[1][j];
        df_du[1][j] = lambda_n * h[1][j] + lambda_t * h[0][j];
        df_du[2][j] = lambda_n * h[2][j];
    }
    ForceRow {
        f: [
            lambda_n * n[0] + lambda_t * t[0],
            lambda_n * n[1] + lambda_t * t[1],
            lambda_n * n[2] + lambda_t * t[2],
        ],
        df_du,
        df_dlambda_n: n,
        df_dlambda_t: t,
    }
}

/// The tangential slip increment of a node relative to the indenter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipIncrement {
    /// `s = d · t`, m.
    pub s: f64,
    /// `∂s/∂u = t (1 - n·d / r)`, dimensionless.
    pub ds_du: [f64; 3],
}

/// Backward-Euler slip increment relative to the (translating) indenter:
///
/// ```text
/// d = (u - u_old) - (c - c_old),   s = d · t(x),   ∂s/∂u = t (1 - n·d / r)
/// ```
///
/// `du = u - u_old` is the node's displacement increment over the step,
/// `x = X + u` its current position, `c` the current centre (from
/// `circle`) and `c_old` the centre at the start of the step. Both `x` and
/// `du` depend on `u` with unit derivative; `c`, `c_old`, `u_old` are data.
pub fn slip_increment(indenter: &Indenter, x: impl Point, du: impl Point, c_old: impl Point) -> SlipIncrement {
    let fr = indenter.frame(x);
    let (du, c_old, c) = (du.xyz(), c_old.xyz(), indenter.centre);
    let d = [du[0] - (c[0] - c_old[0]), du[1] - (c[1] - c_old[1]), du[2] - (c[2] - c_old[2])];
    // the z terms are exact zeros on a cylinder (t_z = n_z = 0)
    let s = d[0] * fr.t[0] + d[1] * fr.t[1] + d[2] * fr.t[2];
    let factor = if fr.r > 0.0 {
        1.0 - (fr.n[0] * d[0] + fr.n[1] * d[1] + fr.n[2] * d[2]) / fr.r
    } else {
        1.0
    };
    SlipIncrement {
        s,
        ds_du: [fr.t[0] * factor, fr.t[1] * factor, fr.t[2] * factor],
    }
}

/// Parameters of the frictional row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionParams {
    /// Coulomb coefficient `μ ≥ 0`, dimensionless.
    pub mu: f64,
    /// Normal complementarity constant, Pa; must be the same `c_n` as in
    /// `normal_ncp` so that both rows agree on the contact set.
    pub c_n: f64,
    /// Tangential complementarity constant, Pa (scene default `E*/10`).
    pub c_t: f64,
}

/// Which branch of the friction law a node is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionState {
    /// Not in contact (`λ_n - c_n g ≤ 0`): `C_t = λ_t`.
    Open,
    /// In contact, `|λ_t - c_t s| < μ ξ`: `C_t = c_t s` (no relative slip).
    Stick,
    /// In contact, `|λ_t - c_t s| ≥ μ ξ`: `C_t = λ_t - μ ξ σ`,
    /// `σ = sign(λ_t - c_t s)`. Frictionless contact (`μ = 0`) is always
    /// here, with `C_t = λ_t`.
    Slip,
}

/// The tangential complementarity row with its generalized derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionRow {
    /// `C_t`, N/m.
    pub residual: f64,
    /// `∂C_t/∂λ_n`, dimensionless.
    pub d_lambda_n: f64,
    /// `∂C_t/∂λ_t`, dimensionless.
    pub d_lambda_t: f64,
    /// `∂C_t/∂u` of the node's displacement dofs, Pa.
    pub d_u: [f64; 3],
    /// Branch used.
    pub state: FrictionState,
}

/// Coulomb friction complementarity (Alart-Curnier, radial-return form):
///
/// ```text
/// ξ   = max(0, λ_n - c_n g)
/// C_t = λ_t - P_[-μ ξ, μ ξ](λ_t - c_t s)
///
/// Open  (λ_n - c_n g ≤ 0):   C_t = λ_t
///                            ∂C/∂λ_t = 1, ∂C/∂λ_n = 0, ∂C/∂u = 0
/// Stick (|λ_t - c_t s| < μξ): C_t = c_t s
///                            ∂C/∂λ_t = 0, ∂C/∂λ_n = 0, ∂C/∂u = c_t ∂s/∂u
/// Slip  (otherwise):         C_t = λ_t - μ ξ σ,  σ = sign(λ_t - c_t s) = ±1
///                            ∂C/∂λ_t = 1, ∂C/∂λ_n = -μσ, ∂C/∂u = μ σ c_n n
/// ```
///
/// with `s`, `∂s/∂u` from `slip_increment` (tangent at the current state,
/// relative to the indenter). The bound uses the augmented multiplier `ξ`
/// rather than `λ_n`: the two agree at a solution (`g = 0` in contact), and
/// `ξ` makes the tangential row switch off exactly when the normal row does.
/// The Jacobian is exact for the residual as implemented (piecewise); on
/// the slip branch `∂C/∂u` comes from `∂ξ/∂u = -c_n n`.
///
/// Arguments: the node's multipliers `lambda_n`, `lambda_t` (N/m), the
/// indenter at the current time, the node's current position `x = X + u`,
/// its displacement increment `du = u - u_old` over the step, the indenter
/// centre `c_old` at the start of the step, and the parameters. The gap is
/// recomputed from `circle` and `x` (cheap), so it cannot disagree with the
/// position used for the slip. With `μ = 0` the row is `C_t = λ_t` in every
/// state (`∂C/∂λ_t = 1`, all else 0).
pub fn friction_ncp(lambda_n: f64, lambda_t: f64, indenter: &Indenter, x: impl Point, du: impl Point, c_old: impl Point, p: &FrictionParams) -> FrictionRow {
    debug_assert!(p.mu >= 0.0, "mu must be non-negative, got {}", p.mu);
    debug_assert!(p.c_n > 0.0 && p.c_t > 0.0, "c_n, c_t must be positive");
    coulomb_return(lambda_n, lambda_t, indenter, x, du, c_old, p, |_, _, _, slip| {
        let stick = FrictionRow {
            residual: p.c_t * slip.s,
            d_lambda_n: 0.0,
            d_lambda_t: 0.0,
            d_u: [p.c_t * slip.ds_du[0], p.c_t * slip.ds_du[1], p.c_t * slip.ds_du[2]],
            state: FrictionState::Stick,
        };
        (lambda_t - p.c_t * slip.s, stick)
    })
}

/// The return map that `friction_ncp` and `elastic_stick_ncp` share: open
/// off contact (with `normal_ncp`'s test, so the rows switch together),
/// else stick while the trial is inside the cone, `|trial| < μ ξ`, else
/// Coulomb's slip row `C_t = λ_t - μ ξ σ`, `σ = sign(trial)`. The two laws
/// differ only in their trial and stick row: `stick` returns both, given
/// the node's frame, `ξ`, the bound `μ ξ` and the slip increment, and is
/// called only in contact.
#[allow(clippy::too_many_arguments)]
fn coulomb_return(
    lambda_n: f64,
    lambda_t: f64,
    indenter: &Indenter,
    x: impl Point,
    du: impl Point,
    c_old: impl Point,
    p: &FrictionParams,
    stick: impl FnOnce(&Frame, f64, f64, &SlipIncrement) -> (f64, FrictionRow),
) -> FrictionRow {
    let fr = indenter.frame(x);
    let a = augmented_normal(lambda_n, fr.r - indenter.radius, p.c_n);
    if a <= 0.0 || a.is_nan() {
        return FrictionRow {
            residual: lambda_t,
            d_lambda_n: 0.0,
            d_lambda_t: 1.0,
            d_u: [0.0; 3],
            state: FrictionState::Open,
        };
    }
    let bound = p.mu * a;
    let slip = slip_increment(indenter, x, du, c_old);
    let (trial, stick_row) = stick(&fr, a, bound, &slip);
    if trial.abs() < bound {
        stick_row
    } else {
        let sigma = if trial >= 0.0 { 1.0 } else { -1.0 };
        let k = p.mu * sigma * p.c_n;
        FrictionRow {
            residual: lambda_t - bound * sigma,
            d_lambda_n: -p.mu * sigma,
            d_lambda_t: 1.0,
            d_u: [k * fr.n[0], k * fr.n[1], k * fr.n[2]],
            state: FrictionState::Slip,
        }
    }
}

/// The Coulomb row of steady sliding, in the indenter's frame: every
/// point in contact slips, one way, so the tangential multiplier is the
/// full friction force with a known sign,
///
/// ```text
/// Open (λ_n - c_n g ≤ 0):  C_t = λ_t                       (as friction_ncp)
/// Slip (otherwise):        C_t = λ_t - μ ξ σ,  ξ = λ_n - c_n g
///                          ∂C/∂λ_t = 1, ∂C/∂λ_n = -μσ, ∂C/∂u = μ σ c_n n
/// ```
///
/// `sigma` (±1) is the direction of λ_t along the tangent t: opposite to
/// the node's slip relative to the indenter. In the transient law that is
/// σ = sign(λ_t - c_t s) on the slip branch, which for a sliding step is
/// -sign(s); the caller passes the steady value of -sign(s).
pub fn steady_slip_ncp(lambda_n: f64, lambda_t: f64, indenter: &Indenter, x: impl Point, sigma: f64, p: &FrictionParams) -> FrictionRow {
    let fr = indenter.frame(x);
    let a = augmented_normal(lambda_n, fr.r - indenter.radius, p.c_n);
    if a <= 0.0 || a.is_nan() {
        return FrictionRow { residual: lambda_t, d_lambda_n: 0.0, d_lambda_t: 1.0, d_u: [0.0; 3], state: FrictionState::Open };
    }
    let k = p.mu * sigma * p.c_n;
    FrictionRow {
        residual: lambda_t - p.mu * a * sigma,
        d_lambda_n: -p.mu * sigma,
        d_lambda_t: 1.0,
        d_u: [k * fr.n[0], k * fr.n[1], k * fr.n[2]],
        state: FrictionState::Slip,
    }
}

/// ABAQUS's default stick (Theory Manual, "Coulomb friction", elastic
/// stick formulation): instead of no relative motion, a stiff elastic
/// stick that lets the node slip elastically by up to `γ_crit` before it
/// slips for real. The elastic slip `γ` (m, along t, the sense of `s`) is
/// the reversible motion from the position of zero shear; the stick
/// stiffness is `k_s = τ_crit / γ_crit` with `τ_crit = μ ξ`, so it follows
/// the contact force, and `λ_t = -k_s γ`. The slip increment of the step
/// splits into an elastic and a plastic (frictional) part,
///
/// ```text
/// γ     = -λ_t γ_crit / (μ ξ)                  elastic slip at the end of the step
/// s_pl  = s - (γ - γ_old) = s + γ_old + γ_crit λ_t / (μ ξ)
/// C_t   = λ_t - P_[-μ ξ, μ ξ](λ_t - c_t s_pl)  Coulomb on the plastic part
///
/// Open  (λ_n - c_n g ≤ 0):  C_t = λ_t                   (as friction_ncp)
/// Stick (|λ_t - c_t s_pl| < μ ξ):  C_t = c_t s_pl,  i.e. λ_t = -μ ξ (γ_old + s) / γ_crit
///        ∂C/∂λ_t = c_t γ_crit / (μ ξ),  ∂C/∂λ_n = -c_t γ_crit λ_t / (μ ξ²),
///        ∂C/∂u   = c_t ∂s/∂u + c_t γ_crit λ_t c_n n / (μ ξ²)
/// Slip  (otherwise):  C_t = λ_t - μ ξ σ,  σ = sign(λ_t - c_t s_pl)  (friction_ncp's row)
/// ```
///
/// The zero set is the same for any positive constant in the projection;
/// which one is used decides how Newton finds the stick set. With a stick
/// stiffer than the substrate's tangential row (`k_s ≥ c_t`) it is `c_t`,
/// so the stick branch has exact Coulomb's basin (the plain return map
/// `λ_t = -μ ξ P_[-1,1]((γ_old + s)/γ_crit)` is a stick band of width
/// `2 γ_crit` in displacement that semismooth Newton jumps across, from one
/// slip direction to the other, for ever), and `γ_crit = 0` IS
/// `friction_ncp`: the limit `γ_crit → 0` recovers exact Coulomb stick,
/// with a displacement error of order `γ_crit`. With a softer stick
/// (`k_s < c_t`) it is `k_s`, and the row is that return map, whose band is
/// then wide:
///
/// ```text
/// soft stick: C_t = λ_t + k_s (γ_old + s),  trial = -k_s (γ_old + s)
///             ∂C/∂λ_t = 1, ∂C/∂ξ = μ (γ_old + s) / γ_crit, ∂C/∂u = k_s ∂s/∂u - c_n n ∂C/∂ξ
/// ```
///
/// The row is continuous across stick and slip in both cases. Because `k_s` follows the
/// contact force, a sticking node keeps `λ_t / (μ λ_n) = -γ / γ_crit`
/// while λ_n relaxes; only relative motion changes it.
///
/// `gamma_old` is the elastic slip at the start of the step
/// (`elastic_slip_of` recovers it from that state's multipliers); the
/// other arguments are `friction_ncp`'s.
#[allow(clippy::too_many_arguments)]
pub fn elastic_stick_ncp(
    lambda_n: f64,
    lambda_t: f64,
    indenter: &Indenter,
    x: impl Point,
    du: impl Point,
    c_old: impl Point,
    gamma_old: f64,
    gamma_crit: f64,
    p: &FrictionParams,
) -> FrictionRow {
    debug_assert!(gamma_crit >= 0.0, "gamma_crit must not be negative, got {gamma_crit}");
    coulomb_return(lambda_n, lambda_t, indenter, x, du, c_old, p, |fr, a, bound, slip| {
        // k_s = μ ξ / γ_crit, N/m per m; infinite for exact stick. The stick
        // branch needs μ ξ > 0; with μ = 0 the bound is 0 and only the slip
        // branch is reached.
        let k_s = if gamma_crit > 0.0 { bound / gamma_crit } else { f64::INFINITY };
        let compliance = if bound > 0.0 { gamma_crit / bound } else { 0.0 };
        let s_pl = slip.s + gamma_old + compliance * lambda_t;
        let trial;
        let stick_row;
        if p.c_t <= k_s {
            // a stiff stick: exact Coulomb's constant, C = c_t s_pl
            trial = lambda_t - p.c_t * s_pl;
            // ∂(1/k_s)/∂ξ = -compliance / ξ; ∂ξ/∂λ_n = 1, ∂ξ/∂u = -c_n n
            let d_xi = -p.c_t * compliance * lambda_t / a;
            stick_row = (p.c_t * s_pl, d_xi, p.c_t * compliance, slip.ds_du.map(|d| p.c_t * d));
        } else {
            // a soft stick: the constant is k_s itself, C = k_s s_pl =
            // λ_t + k_s (γ_old + s), and the trial is the elastic predictor
            // -k_s (γ_old + s). A constant above k_s would make the trial
            // (1 - c_t/k_s) λ_t - ...: its sign opposite to λ_t's, and Newton
            // flips the slip direction at every iterate (measured: 40
            // iterations without convergence at mu = 0.01, gamma_crit = 10 um).
            trial = -k_s * (slip.s + gamma_old);
            let d_xi = p.mu / gamma_crit * (slip.s + gamma_old);
            stick_row = (lambda_t + k_s * (slip.s + gamma_old), d_xi, 1.0, slip.ds_du.map(|d| k_s * d));
        }
        let (residual, d_xi, d_lambda_t, c_ds) = stick_row;
        let stick = FrictionRow {
            residual,
            d_lambda_n: d_xi,
            d_lambda_t,
            d_u: [c_ds[0] - d_xi * p.c_n * fr.n[0], c_ds[1] - d_xi * p.c_n * fr.n[1], c_ds[2] - d_xi * p.c_n * fr.n[2]],
            state: FrictionState::Stick,
        };
        (trial, stick)
    })
}

/// The elastic slip `γ` (m) of a node at a converged state, from its
/// multipliers: `elastic_stick_ncp` makes `λ_t = -μ ξ γ / γ_crit` with
/// `ξ = λ_n` in contact, so `γ = -γ_crit λ_t / (μ λ_n)`, clamped to
/// `[-γ_crit, γ_crit]` (a slipping node, up to the solver's tolerance).
/// A node out of contact (`λ_n ≤ 0`) has no elastic slip: it starts from
/// zero shear when it touches again. Recovering `γ` from the state that
/// the time step starts from needs no extra history: restarts, step cuts
/// and checkpoints carry it with the solution.
pub fn elastic_slip_of(lambda_n: f64, lambda_t: f64, mu: f64, gamma_crit: f64) -> f64 {
    if lambda_n > 0.0 && mu > 0.0 {
        (-gamma_crit * lambda_t / (mu * lambda_n)).clamp(-gamma_crit, gamma_crit)
    } else {
        0.0
    }
}

/// Total force ON THE INDENTER (N/m): minus the sum of the nodal contact
/// forces on the substrate, `F = -Σ f_sub`. Sum only over the nodes this
/// process owns and reduce across processes afterwards.
pub fn indenter_force<I: IntoIterator<Item = [f64; 3]>>(f_sub: I) -> [f64; 3] {
    let mut f = [0.0; 3];
    for fi in f_sub {
        for a in 0..3 {
            f[a] -= fi[a];
        }
    }
    f
}

/// Normal and shear loads on the indenter, N/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndenterLoad {
    /// `F_n = F_y = -Σ f_sub,y`: positive when the indenter presses down
    /// (the substrate pushes it up).
    pub normal: f64,
    /// `F_s = -F · e_v`: positive when the force on the indenter resists its
    /// sliding motion along the unit vector `e_v`.
    pub shear: f64,
}

/// `F_n` and `F_s` from the force on the indenter `force` (from
/// `indenter_force`) and its direction of sliding `sliding_direction` (any
/// non-unit vector; normalised here, e.g. `(c - c_old)` or `(V, 0)`; the
/// sign of `V` is not assumed). A zero direction (no sliding, e.g. during
/// indentation) gives `F_s = 0`. For the paper's horizontal sliding pass the
/// horizontal direction, so that the indentation component of the motion
/// does not mix into `F_s`.
pub fn indenter_loads(force: [f64; 3], sliding_direction: [f64; 2]) -> IndenterLoad {
    let len = sliding_direction[0].hypot(sliding_direction[1]);
    let shear = if len > 0.0 {
        -(force[0] * sliding_direction[0] + force[1] * sliding_direction[1]) / len
    } else {
        0.0
    };
    IndenterLoad {
        normal: force[1],
        shear,
    }
}

#[cfg(test)]
// Index loops read like the matrix formulas they check.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// |a - b| ≤ rel · max(|a|, |b|, floor), with a message.
    fn assert_close(a: f64, b: f64, rel: f64, floor: f64, what: &str) {
        let scale = a.abs().max(b.abs()).max(floor);
        assert!(
            (a - b).abs() <= rel * scale,
            "{what}: {a:e} vs {b:e} (diff {:e}, allowed {:e})",
            (a - b).abs(),
            rel * scale
        );
    }

    /// Central difference of a scalar function of a scalar.
    fn fd(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    fn shift(x: [f64; 2], j: usize, h: f64) -> [f64; 2] {
        let mut y = x;
        y[j] += h;
        y
    }

    // Gel-like scales: R = 1 mm, stiffness 10 kPa.
    const R: f64 = 1e-3;
    const K: f64 = 1e4;

    /// Points around a circle of radius R centred at (0.2R, 0.9R): below the
    /// centre, on either side and above, inside and outside.
    fn sample_points(circle: &Indenter) -> Vec<[f64; 2]> {
        let c = circle.centre;
        [(0.0, 0.95), (0.4, 1.1), (-1.2, 0.8), (2.5, 1.3), (3.0, 0.6)]
            .iter()
            .map(|&(th, rr)| {
                let rho = rr * R;
                [c[0] + rho * f64::sin(th), c[1] - rho * f64::cos(th)]
            })
            .collect()
    }

    #[test]
    fn gap_normal_and_angle_values() {
        // Hand values: R = 2, c = (1, 3); x = (1, 0.5) is 2.5 below the
        // centre: g = 0.5, n = (0, -1), t = (1, 0), θ = 0.
        let c = Indenter::cylinder(2.0, [1.0, 3.0]);
        let x = [1.0, 0.5];
        assert_close(c.gap(x), 0.5, 1e-15, 1.0, "g below centre");
        assert_eq!(c.normal(x), [0.0, -1.0, 0.0]);
        assert_eq!(c.tangent(x), [1.0, 0.0, 0.0]);
        assert_eq!(c.arc_angle(x), 0.0);
        // 3-4-5 triangle: x - c = (3, -4): r = 5, g = 3, n = (0.6, -0.8).
        let x = [4.0, -1.0];
        assert_close(c.gap(x), 3.0, 1e-15, 1.0, "g 3-4-5");
        let n = c.normal(x);
        assert_close(n[0], 0.6, 1e-15, 1.0, "n_x");
        assert_close(n[1], -0.8, 1e-15, 1.0, "n_y");
        // θ on the +x side is positive, level with the centre it is π/2.
        for th in [0.3, -1.0, 1.5, 2.9] {
            let x = [1.0 + 1.7 * f64::sin(th), 3.0 - 1.7 * f64::cos(th)];
            assert_close(c.arc_angle(x), th, 1e-14, 1.0, "arc angle");
        }
        assert_close(
            c.arc_angle([3.0, 3.0]),
            std::f64::consts::FRAC_PI_2,
            1e-15,
            1.0,
            "pi/2",
        );
    }

    #[test]
    fn gap_derivatives_match_finite_differences() {
        let circle = Indenter::cylinder(R, [0.2 * R, 0.9 * R]);
        let h = 1e-7 * R;
        for x in sample_points(&circle) {
            let gd = circle.gap_and_derivatives(x);
            assert_close(gd.g, circle.gap(x), 1e-15, R, "g consistent");
            assert_eq!(gd.dg_dx, circle.normal(x));
            for j in 0..2 {
                let dg = fd(|e| circle.gap(shift(x, j, e)), 0.0, h);
                assert_close(gd.dg_dx[j], dg, 1e-6, 1.0, "dg/dx");
                for i in 0..2 {
                    let dn = fd(|e| circle.normal(shift(x, j, e))[i], 0.0, h);
                    assert_close(gd.d2g_dx2[i][j], dn, 1e-6, 1.0 / R, "d2g/dx2");
                }
            }
            // Hessian is symmetric and annihilates n (no normal curvature).
            let hn = [
                gd.d2g_dx2[0][0] * gd.dg_dx[0] + gd.d2g_dx2[0][1] * gd.dg_dx[1],
                gd.d2g_dx2[1][0] * gd.dg_dx[0] + gd.d2g_dx2[1][1] * gd.dg_dx[1],
            ];
            assert!(hn[0].abs() < 1e-12 / R && hn[1].abs() < 1e-12 / R);
            assert_eq!(gd.d2g_dx2[0][1], gd.d2g_dx2[1][0]);
        }
    }

    fn shift3(x: [f64; 3], j: usize, h: f64) -> [f64; 3] {
        let mut y = x;
        y[j] += h;
        y
    }

    /// Points around a sphere of radius R centred at (0.2R, 0.9R, -0.3R),
    /// inside and outside, off every coordinate plane of the centre.
    fn sphere_points(sphere: &Indenter) -> Vec<[f64; 3]> {
        let c = sphere.centre;
        [(0.0, 0.0, 0.95), (0.4, 0.7, 1.1), (-1.2, 2.0, 0.8), (2.5, -0.4, 1.3), (0.9, 3.5, 0.6)]
            .iter()
            .map(|&(th, ph, rr): &(f64, f64, f64)| {
                let rho = rr * R;
                [c[0] + rho * th.sin() * ph.cos(), c[1] - rho * th.cos(), c[2] + rho * th.sin() * ph.sin()]
            })
            .collect()
    }

    #[test]
    fn a_sphere_has_its_gap_normal_and_curvature() {
        // hand values: R = 2, c = (1, 3, -1); x - c = (2, -4, 4): r = 6,
        // g = 4, n = (1, -2, 2)/3
        let s = Indenter::sphere(2.0, [1.0, 3.0, -1.0]);
        let x = [3.0, -1.0, 3.0];
        assert_close(s.gap(x), 4.0, 1e-15, 1.0, "g");
        let n = s.normal(x);
        for (a, e) in n.iter().zip([1.0 / 3.0, -2.0 / 3.0, 2.0 / 3.0]) {
            assert_close(*a, e, 1e-15, 1.0, "n");
        }
        // the derivatives against central differences (h = 1e-7 R: the
        // truncation error h^2 |g'''| ~ 1e-14 and the round-off eps R / h ~
        // 1e-9 of 1/R, so 1e-6 bounds both); the Hessian symmetric and
        // annihilating n, and its trace 2/r (the sphere's two curvatures)
        let sphere = Indenter::sphere(R, [0.2 * R, 0.9 * R, -0.3 * R]);
        let h = 1e-7 * R;
        for x in sphere_points(&sphere) {
            let gd = sphere.gap_and_derivatives(x);
            for j in 0..3 {
                let dg = fd(|e| sphere.gap(shift3(x, j, e)), 0.0, h);
                assert_close(gd.dg_dx[j], dg, 1e-6, 1.0, "dg/dx");
                for i in 0..3 {
                    let dn = fd(|e| sphere.normal(shift3(x, j, e))[i], 0.0, h);
                    assert_close(gd.d2g_dx2[i][j], dn, 1e-6, 1.0 / R, "d2g/dx2");
                    assert_eq!(gd.d2g_dx2[i][j], gd.d2g_dx2[j][i]);
                }
            }
            for i in 0..3 {
                let hn: f64 = (0..3).map(|j| gd.d2g_dx2[i][j] * gd.dg_dx[j]).sum();
                assert!(hn.abs() < 1e-12 / R, "H n = {hn}");
            }
            let trace = gd.d2g_dx2[0][0] + gd.d2g_dx2[1][1] + gd.d2g_dx2[2][2];
            assert_close(trace, 2.0 / (gd.g + R), 1e-12, 1.0 / R, "trace");
        }
    }

    #[test]
    fn a_sphere_s_contact_force_and_normal_row_have_their_exact_derivatives() {
        // frictionless (λ_t = 0): f = λ_n n, ∂f/∂u = λ_n (I - n nᵀ)/r, and
        // the active normal row's ∂C/∂u = c_n n, against central
        // differences (bounds as in the gap test, times the force scale)
        let sphere = Indenter::sphere(R, [0.2 * R, 0.9 * R, -0.3 * R]);
        let (h, ln) = (1e-7 * R, 0.7 * K * R);
        for x in sphere_points(&sphere) {
            let fr = contact_force(&sphere, x, ln, 0.0);
            for i in 0..3 {
                assert_eq!(fr.df_dlambda_n[i], sphere.normal(x)[i]);
                for j in 0..3 {
                    let d = fd(|e| contact_force(&sphere, shift3(x, j, e), ln, 0.0).f[i], 0.0, h);
                    assert_close(fr.df_du[i][j], d, 1e-6, ln / R, "df/du");
                }
            }
            // a node 1e-3 R inside the sphere along its normal is active
            let n = sphere.normal(x);
            let inside = [0, 1, 2].map(|a| sphere.centre[a] + 0.999 * R * n[a]);
            let row = normal_ncp(0.0, &sphere.gap_and_derivatives(inside), K);
            assert!(row.active);
            for j in 0..3 {
                let d = fd(|e| normal_ncp(0.0, &sphere.gap_and_derivatives(shift3(inside, j, e)), K).residual, 0.0, h);
                assert_close(row.d_u[j], d, 1e-6, K, "dC/du");
            }
        }
    }

    #[test]
    fn a_cylinder_ignores_z_and_its_normal_stays_in_the_plane() {
        // the 3D cylinder (axis along z) is the plane circle in every slice
        let cyl = Indenter::cylinder(R, [0.2 * R, 0.9 * R]);
        for x in sample_points(&cyl) {
            let plane = cyl.gap_and_derivatives(x);
            let slice = cyl.gap_and_derivatives([x[0], x[1], 0.37 * R]);
            assert_eq!(plane, slice);
            assert_eq!(slice.dg_dx[2], 0.0);
            assert!(slice.d2g_dx2[2].iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn degenerate_point_at_centre_stays_finite() {
        let circle = Indenter::cylinder(R, [0.0, 0.5 * R]);
        let gd = circle.gap_and_derivatives(circle.centre);
        assert_eq!(gd.g, -R);
        assert_eq!(gd.dg_dx, [0.0, -1.0, 0.0]);
        let f = contact_force(&circle, circle.centre, 1.0, 0.5);
        assert!(f.df_du.iter().flatten().all(|v| v.is_finite()));
    }

    #[test]
    fn normal_ncp_four_regimes() {
        let c_n = K;
        let circle = Indenter::cylinder(R, [0.0, R]);
        // Open: g = +1e-5 m, λ = 0 -> C = 0, inactive.
        let open = circle.gap_and_derivatives([0.0, -1e-5]);
        let row = normal_ncp(0.0, &open, c_n);
        assert!(!row.active);
        assert_eq!(row.residual, 0.0);
        assert_eq!((row.d_lambda_n, row.d_u), (1.0, [0.0, 0.0, 0.0]));
        // Penetrating with λ = 0: g = -1e-5 -> active, C = c_n g = -0.1 N/m.
        let pen = circle.gap_and_derivatives([0.0, 1e-5]);
        let row = normal_ncp(0.0, &pen, c_n);
        assert!(row.active);
        assert_close(row.residual, -0.1, 1e-12, 1.0, "penetration residual");
        // In contact: g = 0, λ = 0.3 N/m -> C = 0, active.
        let touch = circle.gap_and_derivatives([0.0, 0.0]);
        assert_eq!(touch.g, 0.0);
        let row = normal_ncp(0.3, &touch, c_n);
        assert!(row.active);
        assert_eq!(row.residual, 0.0);
        // Separated but still carrying force: g = 1e-5, λ = 0.3 > c_n g = 0.1
        // -> active, C = c_n g = 0.1 N/m (Newton closes the gap; if that
        // needs tension, the next iterate releases it).
        let row = normal_ncp(0.3, &open, c_n);
        assert!(row.active);
        assert_close(row.residual, 0.1, 1e-12, 1.0, "separated residual");
        // ... and with λ = 0.05 < c_n g: inactive, C = λ = 0.05 N/m.
        let row = normal_ncp(0.05, &open, c_n);
        assert!(!row.active);
        assert_eq!(row.residual, 0.05);
        // Tension with contact (g = 0, λ < 0): inactive, C = λ ≠ 0.
        let row = normal_ncp(-0.2, &touch, c_n);
        assert!(!row.active);
        assert_eq!(row.residual, -0.2);
        // Kink a = 0 (λ = 0, g = 0): open branch by convention.
        assert!(!normal_ncp(0.0, &touch, c_n).active);
    }

    #[test]
    fn normal_ncp_derivatives_match_finite_differences() {
        let c_n = 3.0 * K;
        let circle = Indenter::cylinder(R, [0.1 * R, 0.95 * R]);
        let x_ref = [0.3 * R, 0.0];
        // (u, λ): active with penetration, active with tension-free force,
        // inactive open, inactive with tensile λ.
        let cases = [
            ([1e-6, -2e-6], 0.0),
            ([-3e-6, 1e-5], 2.0),
            ([0.0, -1e-4], 0.1),
            ([2e-6, 0.0], -1.0),
        ];
        let (hu, hl) = (1e-7 * R, 1e-7);
        for (u, lam) in cases {
            let row_at = |u: [f64; 2], lam: f64| {
                let x = [x_ref[0] + u[0], x_ref[1] + u[1]];
                normal_ncp(lam, &circle.gap_and_derivatives(x), c_n)
            };
            let row = row_at(u, lam);
            let dl = fd(|e| row_at(u, lam + e).residual, 0.0, hl);
            assert_close(row.d_lambda_n, dl, 1e-6, 1.0, "dC_n/dlambda_n");
            for j in 0..2 {
                let du = fd(|e| row_at(shift(u, j, e), lam).residual, 0.0, hu);
                assert_close(row.d_u[j], du, 1e-6, c_n, "dC_n/du");
            }
        }
    }

    #[test]
    fn contact_force_derivatives_match_finite_differences() {
        let circle = Indenter::cylinder(R, [0.2 * R, 0.9 * R]);
        let (hu, hl) = (1e-7 * R, 1e-7);
        for x in sample_points(&circle) {
            for (ln, lt) in [(2.0, 0.0), (1.5, -0.7), (0.0, 0.4)] {
                let fr = contact_force(&circle, x, ln, lt);
                // Value: |f|² = λ_n² + λ_t², f·n = λ_n.
                let n = circle.normal(x);
                assert_close(fr.f[0] * n[0] + fr.f[1] * n[1], ln, 1e-14, 1.0, "f.n");
                assert_close(fr.f[0].hypot(fr.f[1]), ln.hypot(lt), 1e-14, 1.0, "|f|");
                for i in 0..2 {
                    for j in 0..2 {
                        let d = fd(
                            |e| contact_force(&circle, shift(x, j, e), ln, lt).f[i],
                            0.0,
                            hu,
                        );
                        assert_close(fr.df_du[i][j], d, 1e-6, 1.0 / R, "df/du");
                    }
                    let d = fd(|e| contact_force(&circle, x, ln + e, lt).f[i], 0.0, hl);
                    assert_close(fr.df_dlambda_n[i], d, 1e-6, 1.0, "df/dlambda_n");
                    let d = fd(|e| contact_force(&circle, x, ln, lt + e).f[i], 0.0, hl);
                    assert_close(fr.df_dlambda_t[i], d, 1e-6, 1.0, "df/dlambda_t");
                }
            }
        }
    }

    /// A frictional configuration: node X = (0.3R, 0) under a circle that has
    /// moved by (c - c_old) during the step; node displacement u, increment
    /// du = u - u_old.
    struct FrictionCase {
        circle: Indenter,
        c_old: [f64; 2],
        x_ref: [f64; 2],
        u_old: [f64; 2],
        p: FrictionParams,
    }

    impl FrictionCase {
        fn new(mu: f64) -> Self {
            FrictionCase {
                circle: Indenter::cylinder(R, [0.25 * R, 0.96 * R]),
                c_old: [0.3 * R, 0.97 * R],
                x_ref: [0.3 * R, 0.0],
                u_old: [1e-6, -1e-5],
                p: FrictionParams {
                    mu,
                    c_n: 2.0 * K,
                    c_t: 1.5 * K,
                },
            }
        }

        fn row(&self, u: [f64; 2], ln: f64, lt: f64) -> FrictionRow {
            let x = [self.x_ref[0] + u[0], self.x_ref[1] + u[1]];
            let du = [u[0] - self.u_old[0], u[1] - self.u_old[1]];
            friction_ncp(ln, lt, &self.circle, x, du, self.c_old, &self.p)
        }

        fn slip(&self, u: [f64; 2]) -> SlipIncrement {
            let x = [self.x_ref[0] + u[0], self.x_ref[1] + u[1]];
            let du = [u[0] - self.u_old[0], u[1] - self.u_old[1]];
            slip_increment(&self.circle, x, du, self.c_old)
        }

        /// Check every derivative of the row at (u, λ_n, λ_t) by central FD.
        fn check_fd(&self, u: [f64; 2], ln: f64, lt: f64) {
            let (hu, hl) = (1e-7 * R, 1e-7);
            let row = self.row(u, ln, lt);
            let d = fd(|e| self.row(u, ln + e, lt).residual, 0.0, hl);
            assert_close(row.d_lambda_n, d, 1e-6, 1.0, "dC_t/dlambda_n");
            let d = fd(|e| self.row(u, ln, lt + e).residual, 0.0, hl);
            assert_close(row.d_lambda_t, d, 1e-6, 1.0, "dC_t/dlambda_t");
            for j in 0..2 {
                let d = fd(|e| self.row(shift(u, j, e), ln, lt).residual, 0.0, hu);
                assert_close(row.d_u[j], d, 1e-6, self.p.c_n, "dC_t/du");
            }
        }
    }

    #[test]
    fn slip_increment_value_and_derivative() {
        let fc = FrictionCase::new(0.5);
        let u = [-4e-5, -3e-5];
        let sl = fc.slip(u);
        // Value from the definition: d = du - (c - c_old), s = d·t.
        let x = [fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]];
        let t = fc.circle.tangent(x);
        let d = [
            u[0] - fc.u_old[0] - (fc.circle.centre[0] - fc.c_old[0]),
            u[1] - fc.u_old[1] - (fc.circle.centre[1] - fc.c_old[1]),
        ];
        assert_close(sl.s, d[0] * t[0] + d[1] * t[1], 1e-14, R, "s");
        let h = 1e-7 * R;
        for j in 0..2 {
            let dd = fd(|e| fc.slip(shift(u, j, e)).s, 0.0, h);
            assert_close(sl.ds_du[j], dd, 1e-6, 1.0, "ds/du");
            // The rotation of t is resolved by the check: freezing t
            // (ds/du = t) would be off by |n·d|/r relative, far above 1e-6.
            assert!(
                (t[j] - dd).abs() > 1e-3 * dd.abs(),
                "test would not see frozen t"
            );
        }
    }

    #[test]
    fn friction_stick_regime() {
        let fc = FrictionCase::new(0.5);
        // Node moved with the indenter (du = c - c_old) up to a tiny slip and
        // a 5e-6 m normal approach (so n·d/r ≈ 5e-3 and the rotation of t in
        // ∂s/∂u is visible to the FD check), pressed with λ_n = 1 N/m,
        // λ_t = 0.2 N/m < μ λ_n.
        let dc = [
            fc.circle.centre[0] - fc.c_old[0],
            fc.circle.centre[1] - fc.c_old[1],
        ];
        let u = [fc.u_old[0] + dc[0] + 1e-8, fc.u_old[1] + dc[1] - 5e-6];
        let (ln, lt) = (1.0, 0.2);
        let row = fc.row(u, ln, lt);
        assert_eq!(row.state, FrictionState::Stick);
        let s = fc.slip(u).s;
        assert!(s.abs() < 2e-8);
        // Stick residual is exactly c_t s (the projection is the identity).
        assert_close(row.residual, fc.p.c_t * s, 1e-12, 1e-12, "stick residual");
        assert_eq!((row.d_lambda_n, row.d_lambda_t), (0.0, 0.0));
        fc.check_fd(u, ln, lt);
        // Zero slip -> zero residual: a sticking node is a solution for any
        // |λ_t| < μ ξ.
        let u0 = [fc.u_old[0] + dc[0], fc.u_old[1] + dc[1]];
        // (up to the round-off of d = du - (c - c_old): |s| ~ 1e-20 m here)
        let r0 = fc.row(u0, ln, lt);
        assert_eq!(r0.state, FrictionState::Stick);
        assert!(r0.residual.abs() < 1e-14, "stick solution: {}", r0.residual);
    }

    #[test]
    fn friction_slip_regime() {
        let fc = FrictionCase::new(0.5);
        // Node held back while the indenter moved 5e-5 m to the left: large
        // positive slip s ≈ 7e-5 m, trial λ_t - c_t s ≈ -1.15 N/m beyond the
        // bound μ ξ ≈ 0.37 N/m.
        let u = [fc.u_old[0] + 2e-5, fc.u_old[1] - 1e-5];
        let (ln, lt) = (0.4, -0.1);
        let row = fc.row(u, ln, lt);
        assert_eq!(row.state, FrictionState::Slip);
        let x = [fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]];
        let xi = ln - fc.p.c_n * fc.circle.gap(x);
        assert!(xi > 0.0);
        let s = fc.slip(u).s;
        assert!(s > 0.0 && (lt - fc.p.c_t * s).abs() > fc.p.mu * xi);
        // Kinetic friction on the substrate opposes +t slip: λ_t* = -μ ξ.
        assert_close(
            row.residual,
            lt + fc.p.mu * xi,
            1e-12,
            1e-12,
            "slip residual",
        );
        assert_eq!(row.d_lambda_n, -fc.p.mu * -1.0);
        fc.check_fd(u, ln, lt);
        // Opposite slip direction: σ = +1.
        let u = [fc.u_old[0] - 1.2e-4, fc.u_old[1] - 1e-5];
        let row = fc.row(u, ln, 0.0);
        assert_eq!(row.state, FrictionState::Slip);
        assert!(fc.slip(u).s < 0.0);
        assert_eq!(row.d_lambda_n, -fc.p.mu);
        fc.check_fd(u, ln, 0.0);
    }

    #[test]
    fn friction_open_and_frictionless() {
        // Open: the node is far below the circle -> C_t = λ_t, whatever the
        // slip.
        let fc = FrictionCase::new(0.5);
        let u = [3e-5, -2e-4];
        let row = fc.row(u, 0.0, 0.25);
        assert_eq!(row.state, FrictionState::Open);
        assert_eq!(row.residual, 0.25);
        assert_eq!(
            (row.d_lambda_n, row.d_lambda_t, row.d_u),
            (0.0, 1.0, [0.0; 3])
        );
        // Frictionless: μ = 0 in contact, stuck or slipping kinematics alike:
        // C_t = λ_t exactly, ∂C/∂λ_t = 1 and nothing else.
        let fc = FrictionCase::new(0.0);
        let dc = [
            fc.circle.centre[0] - fc.c_old[0],
            fc.circle.centre[1] - fc.c_old[1],
        ];
        for (u, lt) in [
            ([fc.u_old[0] + dc[0], fc.u_old[1] + dc[1]], 0.0),
            ([fc.u_old[0] + 2e-5, fc.u_old[1] - 1e-5], 0.3),
            ([fc.u_old[0] - 2e-5, fc.u_old[1] - 1e-5], -0.3),
        ] {
            let row = fc.row(u, 1.0, lt);
            assert_eq!(row.state, FrictionState::Slip);
            assert_eq!(row.residual, lt);
            assert_eq!((row.d_lambda_t, row.d_u), (1.0, [0.0; 3]));
            assert_eq!(row.d_lambda_n.abs(), 0.0);
        }
    }

    #[test]
    fn indenter_loads_signs() {
        // One node below the centre, λ_n = 3 N/m: the substrate pushes the
        // indenter up with 3 N/m, F_n = +3. Sliding left (V < 0), friction
        // drags the substrate left (λ_t = -1 along t = +x); the indenter
        // feels +1 N/m in x, resisting its motion: F_s = +1.
        let circle = Indenter::cylinder(R, [0.0, R]);
        let f = contact_force(&circle, [0.0, 0.0], 3.0, -1.0);
        let fi = indenter_force([f.f]);
        assert_close(fi[0], 1.0, 1e-15, 1.0, "F_x");
        assert_close(fi[1], 3.0, 1e-15, 1.0, "F_y");
        let l = indenter_loads(fi, [-2.5, 0.0]);
        assert_close(l.normal, 3.0, 1e-15, 1.0, "F_n");
        assert_close(l.shear, 1.0, 1e-15, 1.0, "F_s left");
        // Mirror: sliding right, λ_t = +1 -> F_s = +1 again.
        let f = contact_force(&circle, [0.0, 0.0], 3.0, 1.0);
        let l = indenter_loads(indenter_force([f.f]), [0.1, 0.0]);
        assert_close(l.shear, 1.0, 1e-15, 1.0, "F_s right");
        // No sliding: F_s = 0. Sum over nodes: two symmetric nodes.
        assert_eq!(indenter_loads(fi, [0.0, 0.0]).shear, 0.0);
        let a = contact_force(&circle, [0.3 * R, 0.05 * R], 1.0, 0.0).f;
        let b = contact_force(&circle, [-0.3 * R, 0.05 * R], 1.0, 0.0).f;
        let fi = indenter_force([a, b]);
        assert!(fi[0].abs() < 1e-15 && fi[1] > 0.0);
    }

    // ----- one node on a linear spring, semismooth Newton -----

    /// Dense Gaussian elimination with partial pivoting (test helper).
    fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> [f64; N] {
        for k in 0..N {
            let p = (k..N)
                .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
                .unwrap();
            a.swap(k, p);
            b.swap(k, p);
            assert!(a[k][k] != 0.0, "singular Newton matrix");
            for i in k + 1..N {
                let m = a[i][k] / a[k][k];
                for j in k..N {
                    a[i][j] -= m * a[k][j];
                }
                b[i] -= m * b[k];
            }
        }
        let mut x = [0.0; N];
        for k in (0..N).rev() {
            let s: f64 = (k + 1..N).map(|j| a[k][j] * x[j]).sum();
            x[k] = (b[k] - s) / a[k][k];
        }
        x
    }

    /// A surface node at `x_ref` tied to its reference position by an
    /// isotropic spring `k` (Pa: N/m of force per m of displacement), so
    /// R_u = k u - f_sub. Unknowns z = (u_x, u_y, λ_n, λ_t).
    struct SpringNode {
        x_ref: [f64; 2],
        k: [f64; 2],
        u_old: [f64; 2],
        c_old: [f64; 2],
        p: FrictionParams,
    }

    impl SpringNode {
        fn system(&self, circle: &Indenter, z: [f64; 4]) -> ([f64; 4], [[f64; 4]; 4], FrictionRow) {
            let u = [z[0], z[1]];
            let x = [self.x_ref[0] + u[0], self.x_ref[1] + u[1]];
            let du = [u[0] - self.u_old[0], u[1] - self.u_old[1]];
            let fr = contact_force(circle, x, z[2], z[3]);
            let nr = normal_ncp(z[2], &circle.gap_and_derivatives(x), self.p.c_n);
            let tr = friction_ncp(z[2], z[3], circle, x, du, self.c_old, &self.p);
            let mut r = [0.0; 4];
            let mut j = [[0.0; 4]; 4];
            for i in 0..2 {
                r[i] = self.k[i] * u[i] - fr.f[i];
                for m in 0..2 {
                    j[i][m] = if i == m { self.k[i] } else { 0.0 } - fr.df_du[i][m];
                }
                j[i][2] = -fr.df_dlambda_n[i];
                j[i][3] = -fr.df_dlambda_t[i];
            }
            r[2] = nr.residual;
            r[3] = tr.residual;
            j[2] = [nr.d_u[0], nr.d_u[1], nr.d_lambda_n, nr.d_lambda_t];
            j[3] = [tr.d_u[0], tr.d_u[1], tr.d_lambda_n, tr.d_lambda_t];
            (r, j, tr)
        }

        /// Newton from z0; returns the solution, the iteration count and the
        /// scaled errors |z_k - z*| (∞-norm, u in units of R, λ in k R)
        /// against `exact`, if given.
        fn newton(
            &self,
            circle: &Indenter,
            z0: [f64; 4],
            exact: Option<[f64; 4]>,
        ) -> ([f64; 4], usize, Vec<f64>, FrictionState) {
            let scale = [R, R, K * R, K * R];
            let err = |z: [f64; 4]| {
                exact.map_or(0.0, |e| {
                    (0..4)
                        .map(|i| ((z[i] - e[i]) / scale[i]).abs())
                        .fold(0.0, f64::max)
                })
            };
            let mut z = z0;
            let mut errs = vec![err(z)];
            for it in 0..30 {
                let (r, j, tr) = self.system(circle, z);
                let rn = r.iter().map(|v| (v / (K * R)).abs()).fold(0.0, f64::max);
                if rn < 1e-13 {
                    return (z, it, errs, tr.state);
                }
                let dz = solve(j, r.map(|v| -v));
                for i in 0..4 {
                    z[i] += dz[i];
                }
                errs.push(err(z));
            }
            panic!("semismooth Newton did not converge in 30 iterations");
        }
    }

    fn frictionless_node(x_ref: [f64; 2]) -> SpringNode {
        SpringNode {
            x_ref,
            k: [K, K],
            u_old: [0.0; 2],
            c_old: [0.0, R],
            p: FrictionParams {
                mu: 0.0,
                c_n: K,
                c_t: K,
            },
        }
    }

    /// Asserts local quadratic convergence: once the error is below 1e-2
    /// (scaled), e_{k+1} ≤ C e_k² with C = 10 (the Newton constant here is
    /// about |J⁻¹| |J''| / 2 ~ 1 in these units) until round-off (1e-12).
    fn assert_quadratic(errs: &[f64]) {
        for w in errs.windows(2) {
            if w[0] < 1e-2 && w[1] > 1e-12 {
                assert!(w[1] <= 10.0 * w[0] * w[0], "not quadratic: {errs:?}");
            }
        }
    }

    #[test]
    fn newton_single_node_below_centre() {
        // Circle bottom pushed δ = 1e-5 m (1% of R) below a node at X = 0.
        // Exact: the node sits on the circle, u_y = c_y - R - X_y = -δ, and
        // k u_y = f_sub,y = -λ_n, so λ_n = -k u_y = k δ = 0.1 N/m; u_x = 0.
        let delta = 1e-5;
        let circle = Indenter::cylinder(R, [0.0, R - delta]);
        let node = frictionless_node([0.0, 0.0]);
        let exact = [0.0, -delta, K * delta, 0.0];
        let (z, it, errs, _) = node.newton(&circle, [0.0; 4], Some(exact));
        assert!(it <= 5, "{it} iterations: {errs:?}");
        assert_close(z[1], -delta, 1e-12, R, "u_y");
        assert_close(z[2], K * delta, 1e-12, K * R, "lambda_n");
        assert!(z[0].abs() < 1e-15 * R && z[3] == 0.0);
        assert_quadratic(&errs);
    }

    #[test]
    fn newton_single_node_offset_radial_push_is_one_step() {
        // Node off the axis: X = (0.05 R, 0), circle bottom 0.01 R below the
        // surface. With an isotropic spring k u = λ_n n and the node on the
        // circle, u ∥ n ⇒ n = n(X) and the exact solution is the radial push
        // u* = -g(X) n(X), λ_n* = -k g(X) (g(X) ≈ -8.7e-6 m < 0). From rest
        // (λ_n = 0, so no curvature term) the linearised gap g(X) + n(X)·u is
        // exact along the radius, so ONE Newton step lands on u*.
        let circle = Indenter::cylinder(R, [0.0, 0.99 * R]);
        let x_ref = [0.05 * R, 0.0];
        let g0 = circle.gap(x_ref);
        assert!(g0 < 0.0);
        let n0 = circle.normal(x_ref);
        let exact = [-g0 * n0[0], -g0 * n0[1], -K * g0, 0.0];
        let node = frictionless_node(x_ref);
        let (z, it, errs, _) = node.newton(&circle, [0.0; 4], Some(exact));
        assert_eq!(it, 1, "{errs:?}");
        for i in 0..3 {
            let s = if i < 2 { R } else { K * R };
            assert_close(z[i], exact[i], 1e-12, s, "radial solution");
        }
    }

    /// Reference solution for a node at `x_ref` on an anisotropic spring
    /// (k_x, k_y) pressed frictionlessly: the node is on the circle,
    /// x = c + R n(θ), and diag(k) (x - X) = λ_n n. Solved by bisection on
    /// the cross product in θ ∈ (lo, hi); returns (u, λ_n).
    fn exact_anisotropic(c: &Indenter, x_ref: [f64; 2], k: [f64; 2], lo: f64, hi: f64) -> [f64; 3] {
        let at = |th: f64| {
            let n = [th.sin(), -th.cos()];
            let x = [c.centre[0] + c.radius * n[0], c.centre[1] + c.radius * n[1]];
            let f = [k[0] * (x[0] - x_ref[0]), k[1] * (x[1] - x_ref[1])];
            (x, f, f[0] * n[1] - f[1] * n[0], f[0] * n[0] + f[1] * n[1])
        };
        let (mut lo, mut hi) = (lo, hi);
        assert!(at(lo).2 * at(hi).2 < 0.0, "bracket");
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if at(mid).2 * at(lo).2 > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (x, _, _, ln) = at(0.5 * (lo + hi));
        [x[0] - x_ref[0], x[1] - x_ref[1], ln]
    }

    #[test]
    fn newton_single_node_anisotropic_converges_quadratically() {
        // k_x = 4 k_y: the solution is not the radial push, the node slides
        // along the (frictionless) circle, and the curvature of the exact gap
        // and of the force direction both matter. X = (0.3 R, 0), circle
        // bottom 0.05 R below the surface, centre at x = 0. Reference by
        // bisection (θ ∈ (0.05, 0.6) rad; the undeformed node is at
        // θ ≈ 0.306).
        let circle = Indenter::cylinder(R, [0.0, 0.95 * R]);
        let x_ref = [0.3 * R, 0.0];
        let mut node = frictionless_node(x_ref);
        node.k = [4.0 * K, K];
        let e = exact_anisotropic(&circle, x_ref, node.k, 0.05, 0.6);
        assert!(e[2] > 0.0);
        let exact = [e[0], e[1], e[2], 0.0];
        let (z, it, errs, _) = node.newton(&circle, [0.0; 4], Some(exact));
        assert!(it <= 5, "{it} iterations: {errs:?}");
        for i in 0..3 {
            let s = if i < 2 { R } else { K * R };
            assert_close(z[i], exact[i], 1e-10, s, "anisotropic solution");
        }
        let x = [x_ref[0] + z[0], x_ref[1] + z[1]];
        assert!(circle.gap(x).abs() < 1e-14 * R);
        assert_quadratic(&errs);
        // Genuinely iterative: the first step leaves an error well above
        // round-off, which then collapses quadratically.
        assert!(errs[1] > 1e-6, "{errs:?}");
    }

    #[test]
    fn newton_single_node_out_of_reach_releases() {
        // Circle bottom 1e-4 m above the node: no contact, u = 0, λ = 0.
        let circle = Indenter::cylinder(R, [0.0, R + 1e-4]);
        let node = frictionless_node([0.0, 0.0]);
        let (z, it, _, _) = node.newton(&circle, [0.0; 4], None);
        assert_eq!((z, it), ([0.0; 4], 0));
        // From a stale contact state (λ_n = 5 N/m, u_y = -1e-6 m, as after
        // the indenter was lifted): the first iterate glues the node to the
        // circle with tension, the next releases it; λ_n = 0 exactly.
        let (z, it, errs, _) = node.newton(&circle, [0.0, -1e-6, 5.0, 0.0], Some([0.0; 4]));
        assert!(it <= 5, "{it} iterations: {errs:?}");
        assert_eq!(z[2], 0.0);
        assert!(z[0].abs() < 1e-18 && z[1].abs() < 1e-18, "{z:?}");
    }

    /// Exact slip solution for the spring node at X = 0: x = c + R n(θ) with
    /// k x = λ_n (n - μ σ t)... solved by bisection in θ for the sign
    /// `lambda_t_sign` of λ_t = lambda_t_sign μ λ_n. Returns (u, λ_n, λ_t).
    fn exact_slip(c: [f64; 2], mu: f64, lambda_t_sign: f64) -> [f64; 4] {
        let at = |th: f64| {
            let n = [th.sin(), -th.cos()];
            let t = [-n[1], n[0]];
            let x = [c[0] + R * n[0], c[1] + R * n[1]];
            let dir = [
                n[0] + lambda_t_sign * mu * t[0],
                n[1] + lambda_t_sign * mu * t[1],
            ];
            (x, dir, x[0] * dir[1] - x[1] * dir[0])
        };
        // x ∥ dir is a root of the cross product; bracket on the trailing side.
        let (mut lo, mut hi) = if lambda_t_sign < 0.0 {
            (0.0, 0.5)
        } else {
            (-0.5, 0.0)
        };
        assert!(at(lo).2 * at(hi).2 < 0.0, "bracket");
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if at(mid).2 * at(lo).2 > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (x, dir, _) = at(0.5 * (lo + hi));
        let ln = K * (x[0] * dir[0] + x[1] * dir[1]) / (dir[0] * dir[0] + dir[1] * dir[1]);
        [x[0], x[1], ln, lambda_t_sign * mu * ln]
    }

    /// Indent, then slide a little (stick), then a lot (slip), in direction
    /// `dir` = ±1 along x.
    fn indent_stick_slip(dir: f64) -> [[f64; 4]; 3] {
        let (delta, mu) = (1e-5, 0.5);
        let mut node = SpringNode {
            x_ref: [0.0, 0.0],
            k: [K, K],
            u_old: [0.0; 2],
            c_old: [0.0, R],
            p: FrictionParams { mu, c_n: K, c_t: K },
        };
        let mut out = [[0.0; 4]; 3];
        // 1. Indent by δ: exact u = (0, -δ), λ_n = k δ, λ_t = 0; the
        //    relative motion is purely normal, so the node sticks.
        let mut circle = Indenter::cylinder(R, [0.0, R - delta]);
        let exact = [0.0, -delta, K * delta, 0.0];
        let (z, it, errs, st) = node.newton(&circle, [0.0; 4], Some(exact));
        assert!(it <= 5, "indent: {it} iterations {errs:?}");
        assert_eq!(st, FrictionState::Stick);
        for i in 0..4 {
            let s = if i < 2 { R } else { K * R };
            assert_close(z[i], exact[i], 1e-10, s, "indent");
        }
        out[0] = z;
        // 2. Slide by a = μ δ / 2 < μ δ: stick. The node translates with the
        //    indenter, u = (dir a, -δ), and k u = λ_n (0,-1) + λ_t (1,0):
        //    λ_n = k δ, λ_t = k dir a, |λ_t| = μ λ_n / 2.
        let a = 0.5 * mu * delta;
        node.u_old = [z[0], z[1]];
        node.c_old = [circle.centre[0], circle.centre[1]];
        circle.centre[0] += dir * a;
        let exact = [dir * a, -delta, K * delta, K * dir * a];
        let (z, it, errs, st) = node.newton(&circle, z, Some(exact));
        assert!(it <= 5, "stick: {it} iterations {errs:?}");
        assert_eq!(st, FrictionState::Stick);
        for i in 0..4 {
            let s = if i < 2 { R } else { K * R };
            assert_close(z[i], exact[i], 1e-10, s, "stick");
        }
        out[1] = z;
        // 3. Slide by b = 4 μ δ: slip. Kinetic friction on the substrate
        //    points along the motion, λ_t = dir μ λ_n; the node trails on the
        //    far side (θ of sign -dir). Exact solution by bisection.
        node.u_old = [z[0], z[1]];
        node.c_old = [circle.centre[0], circle.centre[1]];
        circle.centre[0] += dir * 4.0 * mu * delta;
        let exact = exact_slip([circle.centre[0], circle.centre[1]], mu, dir);
        let (z, it, errs, st) = node.newton(&circle, z, Some(exact));
        assert!(it <= 6, "slip: {it} iterations {errs:?}");
        assert_eq!(st, FrictionState::Slip);
        for i in 0..4 {
            let s = if i < 2 { R } else { K * R };
            assert_close(z[i], exact[i], 1e-9, s, "slip");
        }
        let x = [z[0], z[1]];
        assert!(circle.gap(x).abs() < 1e-14 * R);
        assert_close(
            z[3].abs(),
            mu * z[2],
            1e-12,
            K * R,
            "|lambda_t| = mu lambda_n",
        );
        assert!(dir * z[3] > 0.0 && -dir * circle.arc_angle(x) > 0.0);
        // The substrate lags behind the indenter: relative slip against dir.
        let s = slip_increment(
            &circle,
            x,
            [z[0] - node.u_old[0], z[1] - node.u_old[1]],
            node.c_old,
        );
        assert!(-dir * s.s > 0.0);
        assert_quadratic(&errs);
        out[2] = z;
        out
    }

    #[test]
    fn newton_single_node_friction_indent_stick_slip() {
        let left = indent_stick_slip(-1.0);
        let right = indent_stick_slip(1.0);
        // Mirror symmetry: no sliding direction is assumed.
        for (l, r) in left.iter().zip(&right) {
            assert_close(l[0], -r[0], 1e-12, R, "mirror u_x");
            assert_close(l[1], r[1], 1e-12, R, "mirror u_y");
            assert_close(l[2], r[2], 1e-12, K * R, "mirror lambda_n");
            assert_close(l[3], -r[3], 1e-12, K * R, "mirror lambda_t");
        }
    }

    #[test]
    fn steady_slip_row_is_the_transient_slip_branch() {
        // A node held back while the indenter moved (the slip case above):
        // the transient row is on its slip branch with some σ; the steady
        // row given that σ is the same row, value and derivatives, and its
        // derivatives match finite differences.
        let fc = FrictionCase::new(0.5);
        let u = [fc.u_old[0] + 2e-5, fc.u_old[1] - 1e-5];
        let (ln, lt) = (0.4, -0.1);
        let transient = fc.row(u, ln, lt);
        assert_eq!(transient.state, FrictionState::Slip);
        let sigma = -fc.slip(u).s.signum();
        let x = [fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]];
        let steady = steady_slip_ncp(ln, lt, &fc.circle, x, sigma, &fc.p);
        assert_eq!(steady, transient);
        let row = |u: [f64; 2], ln: f64, lt: f64| {
            steady_slip_ncp(ln, lt, &fc.circle, [fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]], sigma, &fc.p)
        };
        let (hu, hl) = (1e-7 * R, 1e-7);
        assert_close(steady.d_lambda_n, fd(|e| row(u, ln + e, lt).residual, 0.0, hl), 1e-6, 1.0, "dC/dlambda_n");
        assert_close(steady.d_lambda_t, fd(|e| row(u, ln, lt + e).residual, 0.0, hl), 1e-6, 1.0, "dC/dlambda_t");
        for j in 0..2 {
            let d = fd(|e| row(shift(u, j, e), ln, lt).residual, 0.0, hu);
            assert_close(steady.d_u[j], d, 1e-6, fc.p.c_n, "dC/du");
        }
        // open: the multiplier is released
        let far = [fc.x_ref[0], fc.x_ref[1] - 0.5 * R];
        let open = steady_slip_ncp(0.0, 0.3, &fc.circle, far, sigma, &fc.p);
        assert_eq!((open.state, open.residual), (FrictionState::Open, 0.3));
    }

    // ----- ABAQUS's elastic stick -----

    /// Every derivative of the elastic-stick row by central differences.
    fn check_elastic_fd(fc: &FrictionCase, u: [f64; 2], ln: f64, lt: f64, g_old: f64, g_crit: f64) -> FrictionRow {
        let row = |u: [f64; 2], ln: f64, lt: f64| {
            let x = [fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]];
            let du = [u[0] - fc.u_old[0], u[1] - fc.u_old[1]];
            elastic_stick_ncp(ln, lt, &fc.circle, x, du, fc.c_old, g_old, g_crit, &fc.p)
        };
        let r = row(u, ln, lt);
        // steps well inside a branch: 1e-9 R against a trial margin of 1e-7 R
        let (hu, hl) = (1e-9 * R, 1e-9);
        assert_close(r.d_lambda_n, fd(|e| row(u, ln + e, lt).residual, 0.0, hl), 1e-6, 1.0, "dC/dlambda_n");
        assert_close(r.d_lambda_t, fd(|e| row(u, ln, lt + e).residual, 0.0, hl), 1e-6, 1.0, "dC/dlambda_t");
        for j in 0..2 {
            let d = fd(|e| row(shift(u, j, e), ln, lt).residual, 0.0, hu);
            assert_close(r.d_u[j], d, 1e-6, fc.p.c_n, "dC/du");
        }
        r
    }

    #[test]
    fn elastic_stick_branches_and_derivatives() {
        let fc = FrictionCase::new(0.5);
        let dc = [fc.circle.centre[0] - fc.c_old[0], fc.circle.centre[1] - fc.c_old[1]];
        let g_crit = 1e-6;
        let xi_at = |u: [f64; 2], ln: f64| ln - fc.p.c_n * fc.circle.gap([fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]]);
        // Stick: moved with the indenter but for a slip of 0.3 µm on top of
        // an elastic slip of -0.2 µm (γ_old + s = 0.1 µm), with a 5 µm
        // normal approach so that the rotation of t shows in ∂s/∂u.
        let u = [fc.u_old[0] + dc[0] + 3e-7, fc.u_old[1] + dc[1] - 5e-6];
        let (ln, g_old) = (1.0, -2e-7);
        let xi = xi_at(u, ln);
        let s = fc.slip(u).s;
        // the solution of the stick row: λ_t = -μ ξ (γ_old + s) / γ_crit
        let lt = -fc.p.mu * xi * (g_old + s) / g_crit;
        assert!(lt.abs() < fc.p.mu * xi && lt.abs() > 0.01 * fc.p.mu * xi, "{lt}");
        let r = check_elastic_fd(&fc, u, ln, lt, g_old, g_crit);
        assert_eq!(r.state, FrictionState::Stick);
        assert!(r.residual.abs() < 1e-12 * fc.p.c_t * R, "stick solution: {}", r.residual);
        // and off the solution, C_t = c_t s_pl
        let r = check_elastic_fd(&fc, u, ln, 0.1, g_old, g_crit);
        assert_eq!(r.state, FrictionState::Stick);
        let s_pl = s + g_old + g_crit * 0.1 / (fc.p.mu * xi);
        assert_close(r.residual, fc.p.c_t * s_pl, 1e-12, 1e-12, "stick residual");
        // A soft stick (γ_crit = 100 µm: k_s = μ ξ / γ_crit ≈ 5e3 Pa below
        // c_t = 1.5e4 Pa): the return map, C_t = λ_t + k_s (γ_old + s).
        let g_soft = 1e-4;
        let lt = -fc.p.mu * xi * (g_old + s) / g_soft;
        let r = check_elastic_fd(&fc, u, ln, lt, g_old, g_soft);
        assert_eq!(r.state, FrictionState::Stick);
        assert!(r.residual.abs() < 1e-12 * fc.p.c_t * R, "soft stick solution: {}", r.residual);
        let r = check_elastic_fd(&fc, u, ln, 0.1, g_old, g_soft);
        assert_eq!((r.state, r.d_lambda_t), (FrictionState::Stick, 1.0));
        assert_close(r.residual, 0.1 + fc.p.mu * xi / g_soft * (g_old + s), 1e-12, 1e-12, "soft stick residual");
        // Slip: a slip of 20 µm either way, far beyond γ_crit (trial
        // |λ_t - c_t s_pl| ≈ 0.45 + 0.3 N/m > μ ξ ≈ 0.5 N/m): friction_ncp's
        // slip row.
        for (g_old, sign) in [(9e-7, 1.0), (-9e-7, -1.0)] {
            let u = [fc.u_old[0] + dc[0] + sign * 2e-5, fc.u_old[1] + dc[1] - 5e-6];
            let lt = -sign * 0.9 * fc.p.mu * xi_at(u, ln);
            let r = check_elastic_fd(&fc, u, ln, lt, g_old, g_crit);
            assert_eq!(r.state, FrictionState::Slip);
            assert_eq!(r.d_lambda_n, fc.p.mu * sign);
            assert_close(r.residual, lt + fc.p.mu * xi_at(u, ln) * sign, 1e-12, 1e-12, "slip residual");
        }
        // γ_crit = 0 is exact Coulomb, row for row.
        for (u, ln, lt) in [(u, 1.0, 0.2), (u, 1.0, -0.45), ([fc.u_old[0] + 2e-5, fc.u_old[1] - 1e-5], 0.4, -0.1)] {
            let x = [fc.x_ref[0] + u[0], fc.x_ref[1] + u[1]];
            let du = [u[0] - fc.u_old[0], u[1] - fc.u_old[1]];
            let exact = friction_ncp(ln, lt, &fc.circle, x, du, fc.c_old, &fc.p);
            assert_eq!(elastic_stick_ncp(ln, lt, &fc.circle, x, du, fc.c_old, 0.0, 0.0, &fc.p), exact);
        }
        // Open: released, whatever the history.
        let far = [fc.u_old[0], fc.u_old[1] - 0.5 * R];
        let xo = [fc.x_ref[0] + far[0], fc.x_ref[1] + far[1]];
        let open = elastic_stick_ncp(0.0, 0.3, &fc.circle, xo, [0.0, -0.5 * R], fc.c_old, 5e-7, g_crit, &fc.p);
        assert_eq!((open.state, open.residual, open.d_lambda_t), (FrictionState::Open, 0.3, 1.0));
    }

    #[test]
    fn elastic_slip_is_recovered_from_the_multipliers() {
        // λ_t = -μ λ_n γ / γ_crit at a solution: the round trip is exact.
        let (mu, g_crit) = (0.2, 3e-6);
        for g in [-3e-6, -1e-6, 0.0, 2.5e-6] {
            let ln = 0.7;
            let lt = -mu * ln * g / g_crit;
            assert_close(elastic_slip_of(ln, lt, mu, g_crit), g, 1e-14, g_crit, "gamma");
        }
        // clamped at the slip bound (a slipping node, up to round-off)
        assert_eq!(elastic_slip_of(1.0, -0.2 * 1.0000001, 0.2, g_crit), g_crit);
        // out of contact: no elastic slip
        assert_eq!(elastic_slip_of(0.0, 0.1, 0.2, g_crit), 0.0);
    }

    /// The spring node of `indent_stick_slip` under elastic stick: Newton on
    /// [u_x, u_y, λ_n, λ_t] with the elastic row; returns the solution.
    fn spring_elastic(circle: &Indenter, z0: [f64; 4], u_old: [f64; 2], c_old: [f64; 2], g_old: f64, g_crit: f64, p: &FrictionParams) -> [f64; 4] {
        let mut z = z0;
        for _ in 0..40 {
            let u = [z[0], z[1]];
            let fr = contact_force(circle, u, z[2], z[3]);
            let nr = normal_ncp(z[2], &circle.gap_and_derivatives(u), p.c_n);
            let tr = elastic_stick_ncp(z[2], z[3], circle, u, [u[0] - u_old[0], u[1] - u_old[1]], c_old, g_old, g_crit, p);
            let mut r = [0.0; 4];
            let mut j = [[0.0; 4]; 4];
            for i in 0..2 {
                r[i] = K * u[i] - fr.f[i];
                for m in 0..2 {
                    j[i][m] = if i == m { K } else { 0.0 } - fr.df_du[i][m];
                }
                j[i][2] = -fr.df_dlambda_n[i];
                j[i][3] = -fr.df_dlambda_t[i];
            }
            r[2] = nr.residual;
            r[3] = tr.residual;
            j[2] = [nr.d_u[0], nr.d_u[1], nr.d_lambda_n, nr.d_lambda_t];
            j[3] = [tr.d_u[0], tr.d_u[1], tr.d_lambda_n, tr.d_lambda_t];
            if r.iter().all(|v| (v / (K * R)).abs() < 1e-14) {
                return z;
            }
            let dz = solve(j, r.map(|v| -v));
            for i in 0..4 {
                z[i] += dz[i];
            }
        }
        panic!("elastic stick: Newton did not converge");
    }

    #[test]
    fn elastic_stick_tends_to_exact_coulomb_as_gamma_crit_vanishes() {
        // Indent δ, then slide a = μ δ / 2 (exact Coulomb: stick, u_x = a,
        // λ_t = k a). With the elastic stick the node lags by
        // e = a - u_x: k u_x = λ_t = μ λ_n e / γ_crit with λ_n ≈ k δ gives
        // e = a γ_crit / (μ δ + γ_crit) → the exact stick at rate γ_crit
        // (e / γ_crit → a / (μ δ) = 1/2). Then slide 4 μ δ more: gross slip,
        // the same |λ_t| = μ λ_n as exact Coulomb.
        let (delta, mu) = (1e-5, 0.5);
        let p = FrictionParams { mu, c_n: K, c_t: K };
        let a = 0.5 * mu * delta;
        for g_crit in [1e-8, 1e-9, 1e-10] {
            let mut circle = Indenter::cylinder(R, [0.0, R - delta]);
            let z = spring_elastic(&circle, [0.0; 4], [0.0; 2], [0.0, R], 0.0, g_crit, &p);
            assert_close(z[2], K * delta, 1e-10, K * R, "indent lambda_n");
            assert!(z[3].abs() < 1e-12 * K * R);
            let (u_old, c_old) = ([z[0], z[1]], [circle.centre[0], circle.centre[1]]);
            let g_old = elastic_slip_of(z[2], z[3], mu, g_crit);
            circle.centre[0] += a;
            let z = spring_elastic(&circle, z, u_old, c_old, g_old, g_crit, &p);
            let e = a - z[0];
            let expect = a * g_crit / (mu * delta + g_crit);
            assert_close(e, expect, 1e-3, g_crit, "lag behind the exact stick");
            // (to the tilt of the normal at the lagging node, λ_n e / R)
            assert_close(z[3], K * z[0], 1e-4, 1e-12, "lambda_t = k u_x");
            let g = elastic_slip_of(z[2], z[3], mu, g_crit);
            assert!(g < 0.0 && g.abs() < g_crit, "sticking: {g:e}");
            let (u_old, c_old) = ([z[0], z[1]], [circle.centre[0], circle.centre[1]]);
            circle.centre[0] += 4.0 * mu * delta;
            let z = spring_elastic(&circle, z, u_old, c_old, g, g_crit, &p);
            assert_close(z[3], mu * z[2], 1e-12, K * R, "gross slip |lambda_t| = mu lambda_n");
            let exact = exact_slip([circle.centre[0], circle.centre[1]], mu, 1.0);
            // the slip solution does not depend on γ_crit once it slips
            for i in 0..4 {
                let s = if i < 2 { R } else { K * R };
                assert_close(z[i], exact[i], 1e-9, s, "slip");
            }
        }
    }
}
