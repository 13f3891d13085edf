//! Mandel's problem: a poroelastic slab squeezed between rigid plates (see the module docs of `analytic` for the sources).

use std::f64::consts::PI;

use super::modes::{sum_modes, Decay};

/// Per-root quantities of Mandel's series, which depend on the Poisson ratio only.
#[derive(Clone, Copy, Debug)]
struct MandelMode {
    alpha: f64,
    sin: f64,
    cos: f64,
    /// `1 / (alpha - sin(alpha) cos(alpha))`.
    inv_denominator: f64,
}

/// Positive roots of Mandel's equation `tan(alpha) = s alpha`, with
/// `s = (1 - nu) / (nu_u - nu) = 2 (1 - nu) / (1 - 2 nu)` for `nu_u = 1/2`, in increasing
/// order.
///
/// Because `s > 1` for every `-1 < nu < 1/2`, `tan(alpha) - s alpha` is negative just
/// right of 0 and tends to `+inf` at `pi/2`, so the first root lies in `(0, pi/2)`. On each
/// further branch `((n - 3/2) pi, (n - 1/2) pi)` of the tangent, `s alpha > 0` can only be
/// met where `tan > 0`, so the `n`-th root (`n >= 2`) lies in `((n - 1) pi, (n - 1/2) pi)`,
/// approaching the upper end like `(n - 1/2) pi - 1 / (s (n - 1/2) pi)`.
///
/// The roots are found by bisection on `g(alpha) = sin(alpha) / alpha - s cos(alpha)`,
/// which has the same roots but no poles. Its signs at the bracket ends are known
/// analytically (`g((n-1) pi) = -s (-1)^(n-1)`, `g((n - 1/2) pi) = (-1)^(n-1) / alpha`,
/// and `g(0+) = 1 - s < 0`), and the bisection runs until the bracket cannot shrink in
/// floating point, so each root is accurate to a few ulps.
///
/// # Panics
///
/// If `poisson_drained` is not in `(-1, 1/2)`.
pub fn mandel_roots(poisson_drained: f64, count: usize) -> Vec<f64> {
    assert!(
        poisson_drained > -1.0 && poisson_drained < 0.5,
        "drained Poisson ratio must lie in (-1, 1/2), got {poisson_drained}"
    );
    let s = 2.0 * (1.0 - poisson_drained) / (1.0 - 2.0 * poisson_drained);
    let g = |alpha: f64| {
        if alpha == 0.0 {
            1.0 - s
        } else {
            alpha.sin() / alpha - s * alpha.cos()
        }
    };
    (0..count)
        .map(|i| {
            // i = n - 1: bracket (i pi, i pi + pi/2), g(lower) has sign -(-1)^i.
            let mut lower = i as f64 * PI;
            let mut upper = lower + 0.5 * PI;
            let lower_positive = i % 2 == 1;
            loop {
                let mid = 0.5 * (lower + upper);
                if mid <= lower || mid >= upper {
                    break 0.5 * (lower + upper);
                }
                if (g(mid) > 0.0) == lower_positive {
                    lower = mid;
                } else {
                    upper = mid;
                }
            }
        })
        .collect()
}

/// Mandel's problem in plane strain with incompressible constituents.
///
/// A specimen `-a <= x <= a`, `-b <= y <= b` is squeezed between two rigid, frictionless,
/// impermeable plates by a force `2F` per unit out-of-plane length (`F` is carried by each
/// half `0 <= x <= a`); the sides `x = +-a` are traction-free and drained. The classical
/// solution assumes `u_x = u_x(x, t)`, `u_y = eps_yy(t) y` and `p = p(x, t)`, so
/// equilibrium with the free sides forces `sigma_xx = 0`, which gives
///
/// ```text
/// eps_xx  = ((1 - 2 nu) p / (2 G) - nu eps_yy) / (1 - nu),
/// sigma_yy = 2 G eps_yy / (1 - nu) - (1 - 2 nu) p / (1 - nu),
/// ```
///
/// with `int_0^a sigma_yy dx = -F` fixing `eps_yy(t)` and the mass balance
/// `d/dt (eps_xx + eps_yy) = (k / eta) p_xx`. Substituting gives the nonlocal problem
/// `p_t - c p_xx = -((1 - 2 nu) / a) d/dt int_0^a p dx`, `p(a) = 0`, `p_x(0) = 0`, whose
/// eigenfunctions `cos(alpha_n x / a) - cos(alpha_n)` with rates `alpha_n^2 c / a^2`
/// require `tan(alpha_n) = 2 (1 - nu) / (1 - 2 nu) alpha_n` (see [`mandel_roots`]). The
/// eigenfunctions are orthogonal in the inner product of the fluid-content operator
/// `B p = p + ((1 - 2 nu) / a) int_0^a p`; projecting the undrained state
/// `B p(0+) = F (1 - nu) / a` reproduces the published coefficients, which with `B = 1`,
/// `nu_u = 1/2` read (`S_n = sin a_n cos a_n / (a_n - sin a_n cos a_n)`, `f_n` the decay
/// factor):
///
/// ```text
/// p      = F/a sum_n sin a_n / (a_n - sin a_n cos a_n) (cos(a_n x/a) - cos a_n) f_n
/// u_x    = [F nu / (2 G a) - F / (2 G a) sum_n S_n f_n] x
///          + F/G sum_n cos a_n / (a_n - sin a_n cos a_n) sin(a_n x/a) f_n
/// u_y    = [-F (1 - nu) / (2 G a) + F / (2 G a) sum_n S_n f_n] y
/// sig_yy = -F/a - (1 - 2 nu) / (1 - nu) F/a sum_n sin a_n / (a_n - sin a_n cos a_n)
///          cos(a_n x/a) f_n + 2 F/a sum_n S_n f_n
/// ```
///
/// The undrained state (`t = 0+`) is uniform: `p = F / (2a)`, `sigma_yy = -F/a`,
/// `u_x = F x / (4 G a)`, `u_y = -F y / (4 G a)`; the drained state is
/// `u_x = F nu x / (2 G a)`, `u_y = -F (1 - nu) y / (2 G a)`, `p = 0`.
#[derive(Clone, Debug)]
pub struct Mandel {
    /// Half width `a` (m); the drained sides are at `x = +-a`.
    pub half_width: f64,
    /// Half height `b` (m); the plates are at `y = +-b`. The solution does not depend on it.
    pub half_height: f64,
    /// Force `F` per unit out-of-plane length (N/m) on the half `0 <= x <= a`.
    pub force: f64,
    /// Drained shear modulus `G` (Pa).
    pub shear_modulus: f64,
    /// Drained Poisson ratio `nu`. The roots depend on it: build a new value with
    /// [`Mandel::new`] instead of changing it (evaluations panic if it was changed).
    pub poisson_drained: f64,
    /// Consolidation coefficient `c = (k / eta) 2 G (1 - nu) / (1 - 2 nu)` (m^2/s).
    pub diffusivity: f64,
    roots: Vec<f64>,
    modes: Vec<MandelMode>,
    root_poisson: f64,
}

impl Mandel {
    /// Number of roots computed by [`Mandel::new`] (400 would do for moderate times; the
    /// cost is paid only where the decay needs the modes). The exact-time series is
    /// converged to double precision for `c t / a^2 >= 1e-6`; after one backward-Euler step
    /// of size `c dt / a^2 = 0.01` the dropped pressure modes are bounded by `1e-6 F / a`
    /// (`~ a^2 / (pi c dt alpha_N^2)`), and an evaluation that needs all modes costs about
    /// 40 us in an optimized build.
    pub const DEFAULT_ROOT_COUNT: usize = 2000;

    /// Mandel problem with [`Mandel::DEFAULT_ROOT_COUNT`] roots.
    ///
    /// # Panics
    ///
    /// If `poisson_drained` is not in `(-1, 1/2)` or `half_width <= 0`.
    pub fn new(
        half_width: f64,
        half_height: f64,
        force: f64,
        shear_modulus: f64,
        poisson_drained: f64,
        diffusivity: f64,
    ) -> Self {
        Self::with_root_count(
            half_width,
            half_height,
            force,
            shear_modulus,
            poisson_drained,
            diffusivity,
            Self::DEFAULT_ROOT_COUNT,
        )
    }

    /// Mandel problem with `root_count` roots, for early times or backward-Euler factors
    /// that need more modes than the default.
    ///
    /// # Panics
    ///
    /// If `poisson_drained` is not in `(-1, 1/2)`, `half_width <= 0` or `root_count == 0`.
    pub fn with_root_count(
        half_width: f64,
        half_height: f64,
        force: f64,
        shear_modulus: f64,
        poisson_drained: f64,
        diffusivity: f64,
        root_count: usize,
    ) -> Self {
        assert!(half_width > 0.0, "half width must be positive");
        assert!(root_count > 0, "at least one root is needed");
        let roots = mandel_roots(poisson_drained, root_count);
        let modes = roots
            .iter()
            .map(|&alpha| {
                let (sin, cos) = alpha.sin_cos();
                MandelMode {
                    alpha,
                    sin,
                    cos,
                    inv_denominator: 1.0 / (alpha - sin * cos),
                }
            })
            .collect();
        Self {
            half_width,
            half_height,
            force,
            shear_modulus,
            poisson_drained,
            diffusivity,
            roots,
            modes,
            root_poisson: poisson_drained,
        }
    }

    /// The roots `alpha_n` of `tan(alpha) = 2 (1 - nu) / (1 - 2 nu) alpha` in use.
    pub fn roots(&self) -> &[f64] {
        &self.roots
    }

    /// Undrained pore pressure `p0 = F B (1 + nu_u) / (3 a) = F / (2a)`.
    pub fn initial_pressure(&self) -> f64 {
        self.force / (2.0 * self.half_width)
    }

    fn checked_modes(&self) -> &[MandelMode] {
        assert!(
            self.poisson_drained == self.root_poisson,
            "poisson_drained changed after the roots were computed; build a new Mandel"
        );
        &self.modes
    }

    fn rate(&self, alpha: f64) -> f64 {
        alpha * alpha * self.diffusivity / (self.half_width * self.half_width)
    }

    /// Pore pressure (Pa) at `-a <= x <= a`. In the undrained state it is `F / (2a)`
    /// inside and 0 on the drained sides `|x| = a`, as the series gives.
    pub fn pressure(&self, x: f64, decay: Decay) -> f64 {
        let a = self.half_width;
        if decay.is_undrained() {
            return if x.abs() >= a {
                0.0
            } else {
                self.initial_pressure()
            };
        }
        let modes = self.checked_modes();
        let [sum] = sum_modes(modes.len(), |n| {
            let m = modes[n];
            let coefficient = m.sin * m.inv_denominator * decay.factor(self.rate(m.alpha));
            (
                [coefficient * ((m.alpha * x / a).cos() - m.cos)],
                coefficient.abs(),
            )
        });
        self.force / a * sum
    }

    /// Uniform vertical strain `eps_yy = u_y / y` (compressive, so negative):
    /// `-F (1 - nu) / (2 G a) + F / (2 G a) sum_n S_n f_n`, and `-F / (4 G a)` undrained.
    pub fn vertical_strain(&self, decay: Decay) -> f64 {
        let scale = self.force / (2.0 * self.shear_modulus * self.half_width);
        if decay.is_undrained() {
            return -0.5 * scale;
        }
        let modes = self.checked_modes();
        let [sum] = sum_modes(modes.len(), |n| {
            let m = modes[n];
            let term = m.sin * m.cos * m.inv_denominator * decay.factor(self.rate(m.alpha));
            ([term], term.abs())
        });
        scale * (-(1.0 - self.poisson_drained) + sum)
    }

    /// Horizontal displacement (m) at `x`; `F x / (4 G a)` in the undrained state.
    pub fn displacement_x(&self, x: f64, decay: Decay) -> f64 {
        let (a, g) = (self.half_width, self.shear_modulus);
        if decay.is_undrained() {
            return self.force * x / (4.0 * g * a);
        }
        let modes = self.checked_modes();
        let [linear, sine] = sum_modes(modes.len(), |n| {
            let m = modes[n];
            let factor = decay.factor(self.rate(m.alpha));
            let linear = m.sin * m.cos * m.inv_denominator * factor;
            let sine = m.cos * m.inv_denominator * factor;
            (
                [linear, sine * (m.alpha * x / a).sin()],
                linear.abs() + sine.abs(),
            )
        });
        let f = self.force;
        (f * self.poisson_drained / (2.0 * g * a) - f / (2.0 * g * a) * linear) * x + f / g * sine
    }

    /// Vertical displacement (m) at height `y` (`u_y = 0` at `y = 0` by symmetry).
    pub fn displacement_y(&self, y: f64, decay: Decay) -> f64 {
        self.vertical_strain(decay) * y
    }

    /// Total vertical stress `sigma_yy` (Pa, tension positive) at `x`; `-F / a` inside
    /// in the undrained state (`-F / (2 a (1 - nu))` on the drained sides, where `p = 0`).
    pub fn stress_yy(&self, x: f64, decay: Decay) -> f64 {
        let (a, nu) = (self.half_width, self.poisson_drained);
        if decay.is_undrained() {
            // sigma_xx = 0 and Hooke's law, with the undrained strain and pressure.
            return 2.0 * self.shear_modulus * self.vertical_strain(decay) / (1.0 - nu)
                - (1.0 - 2.0 * nu) / (1.0 - nu) * self.pressure(x, decay);
        }
        let modes = self.checked_modes();
        let weight = (1.0 - 2.0 * nu) / (1.0 - nu);
        let [cosine, uniform] = sum_modes(modes.len(), |n| {
            let m = modes[n];
            let factor = decay.factor(self.rate(m.alpha));
            let cosine = m.sin * m.inv_denominator * factor;
            let uniform = m.sin * m.cos * m.inv_denominator * factor;
            (
                [cosine * (m.alpha * x / a).cos(), uniform],
                weight * cosine.abs() + 2.0 * uniform.abs(),
            )
        });
        self.force / a * (-1.0 - weight * cosine + 2.0 * uniform)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::test_util::{assert_close, simpson};


    /// Non-unit parameters so that a misplaced `a`, `F`, `G` or `c` shows up. Dimensionless
    /// results depend on `nu = 0.2` and `tau = c t / a^2` only.
    fn mandel() -> Mandel {
        Mandel::new(2.0, 0.6, 3.0, 5.0, 0.2, 0.7)
    }

    /// Time at which `c t / a^2 = tau`.
    fn mandel_time(problem: &Mandel, tau: f64) -> f64 {
        tau * problem.half_width * problem.half_width / problem.diffusivity
    }

    /// erf by its Taylor series, accurate to rounding for |z| <= 0.5.
    fn erf_small(z: f64) -> f64 {
        assert!(z.abs() <= 0.5);
        let mut term = z; // (-1)^n z^(2n+1) / n!
        let mut sum = 0.0;
        for n in 0..30 {
            sum += term / (2 * n + 1) as f64;
            term *= -z * z / (n + 1) as f64;
        }
        2.0 / PI.sqrt() * sum
    }

    /// Slope `s = (1 - nu) / (nu_u - nu)` of Mandel's equation for `nu_u = 1/2`.
    fn mandel_slope(nu: f64) -> f64 {
        (1.0 - nu) / (0.5 - nu)
    }

    #[test]
    fn mandel_roots_bracketing() {
        // First five roots of tan(x) = s x, mpmath findroot at 30 digits.
        let reference = [
            (
                0.2,
                [
                    1.287_342_153_890_056_5,
                    4.631_599_661_823_944,
                    7.805_978_437_400_664,
                    10.961_376_593_495_558,
                    14.110_597_424_487_525,
                ],
            ),
            (
                0.28,
                [
                    1.347_868_843_848_560_3,
                    4.646_726_347_399_89,
                    7.814_902_452_215_815,
                    10.967_721_964_110_161,
                    14.115_523_546_778_649,
                ],
            ),
        ];
        for (nu, expected) in reference {
            let roots = mandel_roots(nu, 5);
            for (root, value) in roots.iter().zip(expected) {
                assert_close(*root, value, 4.0 * f64::EPSILON * value);
            }
        }
        for nu in [-0.9, -0.3, 0.0, 0.2, 0.28, 0.45, 0.499] {
            let s = mandel_slope(nu);
            let count = 3000;
            let roots = mandel_roots(nu, count);
            assert_eq!(roots.len(), count);
            for (i, &alpha) in roots.iter().enumerate() {
                // Root n = i + 1 lies in (i pi, i pi + pi/2), strictly.
                let lower = i as f64 * PI;
                assert!(
                    alpha > lower && alpha < lower + 0.5 * PI,
                    "nu {nu} root {i}"
                );
                // Residual of sin - s alpha cos, converted to a root error through the
                // derivative ~ s alpha sin: a few ulps of alpha.
                let h = alpha.sin() - s * alpha * alpha.cos();
                let slope = (1.0 - s) * alpha.cos() + s * alpha * alpha.sin();
                assert_close(h / slope, 0.0, 8.0 * f64::EPSILON * alpha);
            }
            // No root is skipped: sign changes of sin - s alpha cos on a fine grid over
            // (0, 30 pi] occur exactly once between consecutive computed roots. There are
            // 30 roots below 30 pi (one per interval (i pi, i pi + pi/2), i < 30).
            let h = |alpha: f64| alpha.sin() - s * alpha * alpha.cos();
            let grid = 60_000;
            let step = 30.0 * PI / grid as f64;
            let mut changes = Vec::new();
            for j in 1..grid {
                let (x0, x1) = (j as f64 * step, (j + 1) as f64 * step);
                if (h(x0) > 0.0) != (h(x1) > 0.0) {
                    changes.push((x0, x1));
                }
            }
            assert_eq!(changes.len(), 30, "nu {nu}");
            for ((x0, x1), &alpha) in changes.iter().zip(&roots) {
                assert!(
                    *x0 <= alpha && alpha <= *x1,
                    "nu {nu}: {alpha} not in [{x0}, {x1}]"
                );
            }
        }
    }

    #[test]
    fn mandel_undrained_limit() {
        let problem = mandel();
        let (a, b, f, g) = (
            problem.half_width,
            problem.half_height,
            problem.force,
            problem.shear_modulus,
        );
        let nu = problem.poisson_drained;
        let s = mandel_slope(nu);
        let roots = problem.roots().len() as f64;
        // Undrained plane strain with nu_u = 1/2: sigma_xx = 0, sigma_yy = -F/a,
        // p = -(sigma_xx + sigma_yy + sigma_zz)/3 with sigma_zz = nu_u (sigma_xx + sigma_yy)
        // gives p = F/(2a); strains from the drained formulas with nu -> nu_u.
        let undrained = Decay::Exact { t: 0.0 };
        for x in [0.0, 0.3 * a, 0.99 * a] {
            assert_close(problem.pressure(x, undrained), f / (2.0 * a), 1e-15);
            assert_close(problem.stress_yy(x, undrained), -f / a, 1e-15);
            assert_close(
                problem.displacement_x(x, undrained),
                f * 0.5 * x / (2.0 * g * a),
                1e-15,
            );
        }
        assert_close(
            problem.displacement_y(b, undrained),
            -f * (1.0 - 0.5) * b / (2.0 * g * a),
            1e-15,
        );
        assert_close(problem.initial_pressure(), f / (2.0 * a), 0.0);
        // The series themselves reach the undrained state: at c t / a^2 = 1e-14 every
        // factor is 1 within 4e-8, and the absolutely convergent strain series leave a tail
        // sum_{n > N} S_n ~ 1 / (s pi^2 N) (S_n ~ 1/(s alpha_n^2)), which is added back.
        let tiny = Decay::Exact {
            t: mandel_time(&problem, 1e-14),
        };
        let tail = 1.0 / (s * PI * PI * roots);
        let scale = f / (2.0 * g * a);
        assert_close(
            problem.vertical_strain(tiny) + scale * tail,
            -f / (4.0 * g * a),
            1e-9 * scale,
        );
        // u_x: sum_n cos a_n/(a_n - sin a_n cos a_n) sin(a_n x/a) = (1 - 2 nu) x/(2a), whose
        // tail (terms ~ 1/(s alpha_n^2)) is bounded by the same 1/(s pi^2 N).
        for x in [0.3 * a, 0.7 * a, a] {
            assert_close(
                problem.displacement_x(x, tiny),
                f * x / (4.0 * g * a),
                3.0 * tail * f / g,
            );
        }
    }

    #[test]
    fn mandel_early_time_pressure() {
        // At early times the interior pressure p_i(t) is uniform and the drainage boundary
        // layer at x = a is that of a half space with boundary value p_i(t). Force balance
        // then gives the Volterra equation delta = k (2 sqrt(tau/pi) + D[delta]),
        // k = (1 - 2 nu) / (2 (1 - nu)), D the half-space drained volume, whose solution is
        // p_i / p0 = exp(k^2 tau) (1 + erf(k sqrt(tau))) (Mittag-Leffler E_{1/2}), exact up
        // to terms ~ erfc(1/(2 sqrt(tau))) from the far side. This is the start of the
        // Mandel-Cryer effect: the centre pressure rises like 2k sqrt(tau/pi).
        let problem = mandel();
        let nu = problem.poisson_drained;
        let k = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
        let p0 = problem.initial_pressure();
        // Positions keep the local boundary layer erfc((1 - x/a) / (2 sqrt(tau))) below
        // 1e-40; the tolerance covers rounding plus the far-side terms, erfc(5) = 1.5e-12
        // at tau = 0.01.
        for (tau, positions, tol) in [
            (1e-5, &[0.0, 0.5, 0.8][..], 1e-14),
            (1e-4, &[0.0, 0.5, 0.8][..], 1e-14),
            (1e-3, &[0.0, 0.5][..], 1e-14),
            (1e-2, &[0.0][..], 1e-11),
        ] {
            let decay = Decay::Exact {
                t: mandel_time(&problem, tau),
            };
            let expected = (k * k * tau).exp() * (1.0 + erf_small(k * tau.sqrt()));
            for xi in positions {
                let ratio = problem.pressure(xi * problem.half_width, decay) / p0;
                assert_close(ratio, expected, tol);
            }
        }
    }

    #[test]
    fn mandel_drained_limit() {
        // Drained uniaxial plane strain: sigma_yy = -F/a, eps_yy = -F (1 - nu)/(2 G a),
        // eps_xx = F nu / (2 G a), p = 0.
        let problem = mandel();
        let (a, b, f, g, nu) = (
            problem.half_width,
            problem.half_height,
            problem.force,
            problem.shear_modulus,
            problem.poisson_drained,
        );
        // tau = 30: the slowest mode has decayed by exp(-1.287^2 * 30) = 3e-22.
        for decay in [
            Decay::Exact { t: f64::INFINITY },
            Decay::Exact {
                t: mandel_time(&problem, 30.0),
            },
            Decay::BackwardEuler {
                dt: mandel_time(&problem, 1.0),
                steps: 100,
            },
        ] {
            for x in [0.0, 0.4 * a, a] {
                assert_close(problem.pressure(x, decay), 0.0, 1e-15 * f / a);
                assert_close(problem.stress_yy(x, decay), -f / a, 1e-15 * f / a);
                assert_close(
                    problem.displacement_x(x, decay),
                    f * nu * x / (2.0 * g * a),
                    1e-15,
                );
            }
            assert_close(
                problem.displacement_y(b, decay),
                -f * (1.0 - nu) * b / (2.0 * g * a),
                1e-15,
            );
        }
    }

    /// Independent finite-difference solution of the reduced Mandel problem (see
    /// [`Mandel`]): second-order differences on `cells` cells of `[0, a]` for
    /// `d/dt (p + 2 G eps_yy) = c p_xx`, `p(a) = 0`, `p_x(0) = 0`, trapezoidal force
    /// balance `int_0^a sigma_yy = -F`, backward Euler from the unloaded state
    /// `p = eps_yy = 0`. Returns `(p(0), eps_yy)` after each requested step count.
    fn mandel_finite_differences(
        problem: &Mandel,
        cells: usize,
        dt: f64,
        outputs: &[usize],
    ) -> Vec<(f64, f64)> {
        let (a, f, g, nu) = (
            problem.half_width,
            problem.force,
            problem.shear_modulus,
            problem.poisson_drained,
        );
        let h = a / cells as f64;
        let r = problem.diffusivity * dt / (h * h);
        let n = cells; // unknowns p_0 .. p_{n-1}; p_n = 0
        let weights: Vec<f64> = (0..n).map(|i| if i == 0 { 0.5 * h } else { h }).collect();
        // Thomas algorithm for rows -r p_{i-1} + (1 + 2r) p_i - r p_{i+1} (row 0: -2r p_1).
        let solve = |rhs: &[f64]| {
            let mut upper = vec![0.0; n];
            let mut y = vec![0.0; n];
            for i in 0..n {
                let lower = if i == 0 { 0.0 } else { -r };
                let sup = if i == 0 { -2.0 * r } else { -r };
                let denom = 1.0 + 2.0 * r - lower * if i == 0 { 0.0 } else { upper[i - 1] };
                upper[i] = sup / denom;
                let prev = if i == 0 { 0.0 } else { y[i - 1] };
                y[i] = (rhs[i] - lower * prev) / denom;
            }
            for i in (0..n - 1).rev() {
                y[i] -= upper[i] * y[i + 1];
            }
            y
        };
        let dot = |u: &[f64]| -> f64 { u.iter().zip(&weights).map(|(u, w)| u * w).sum() };
        let coupling = solve(&vec![2.0 * g; n]);
        let w = (1.0 - 2.0 * nu) / (1.0 - nu);
        let (mut p, mut e) = (vec![0.0; n], 0.0);
        let mut result = Vec::new();
        let last = *outputs.iter().max().unwrap();
        for step in 1..=last {
            let rhs: Vec<f64> = p.iter().map(|p| p + 2.0 * g * e).collect();
            let free = solve(&rhs);
            e = (-f + w * dot(&free)) / (2.0 * g * a / (1.0 - nu) + w * dot(&coupling));
            p = free.iter().zip(&coupling).map(|(y, z)| y - e * z).collect();
            if outputs.contains(&step) {
                result.push((p[0], e));
            }
        }
        result
    }

    #[test]
    fn mandel_matches_finite_differences() {
        let problem = mandel();
        let p0 = problem.initial_pressure();
        let strain_scale = problem.force / (problem.shear_modulus * problem.half_width);
        // Exact time: backward Euler at dtau = 2e-4 and 1e-4, Richardson-extrapolated.
        let taus = [0.01, 0.05, 0.1, 0.5];
        let steps = |dtau: f64| -> Vec<usize> {
            taus.iter().map(|t| (t / dtau).round() as usize).collect()
        };
        let coarse =
            mandel_finite_differences(&problem, 200, mandel_time(&problem, 2e-4), &steps(2e-4));
        let fine =
            mandel_finite_differences(&problem, 200, mandel_time(&problem, 1e-4), &steps(1e-4));
        for (i, tau) in taus.iter().enumerate() {
            let decay = Decay::Exact {
                t: mandel_time(&problem, *tau),
            };
            let p_fd = 2.0 * fine[i].0 - coarse[i].0;
            let e_fd = 2.0 * fine[i].1 - coarse[i].1;
            // Tolerance: O(h^2) spatial and O(dt^2) extrapolated time error of the FD.
            assert_close(problem.pressure(0.0, decay) / p0, p_fd / p0, 2e-5);
            assert_close(
                problem.vertical_strain(decay) / strain_scale,
                e_fd / strain_scale,
                2e-5,
            );
        }
        // Time-discrete solution: three backward-Euler steps of dtau = 0.05 from the
        // unloaded state agree with the modal factors (1 + lambda_n dt)^-k up to the FD
        // spatial error only (the justification on `Decay`).
        let dt = mandel_time(&problem, 0.05);
        let fd = mandel_finite_differences(&problem, 400, dt, &[1, 3]);
        for (i, k) in [1, 3].into_iter().enumerate() {
            let decay = Decay::BackwardEuler { dt, steps: k };
            assert_close(problem.pressure(0.0, decay) / p0, fd[i].0 / p0, 1e-5);
            assert_close(
                problem.vertical_strain(decay) / strain_scale,
                fd[i].1 / strain_scale,
                1e-5,
            );
        }
    }

    #[test]
    fn mandel_cryer_effect() {
        // The centre pressure exceeds its undrained value before it decays. Reference
        // values p(0, tau)/p0 for nu = 0.2: an independent mpmath evaluation of the series
        // at 30 digits with 3000 roots. A finite-difference solution (400 cells,
        // Richardson-extrapolated backward Euler) gives 1.043763, 1.098883, 1.095413,
        // 0.592785, within 2e-6 (see also `mandel_matches_finite_differences`).
        let problem = mandel();
        let p0 = problem.initial_pressure();
        let centre = |tau: f64| {
            problem.pressure(
                0.0,
                Decay::Exact {
                    t: mandel_time(&problem, tau),
                },
            ) / p0
        };
        for (tau, expected) in [
            (0.01, 1.043_761_149_899_36),
            (0.05, 1.098_883_291_408_94),
            (0.1, 1.095_413_742_307_13),
            (0.5, 0.592_785_382_957_388),
        ] {
            assert_close(centre(tau), expected, 1e-12);
        }
        // Golden-section search for the peak on [0.02, 0.3]. mpmath (root of d/dtau of
        // the 30-digit series): tau = 0.0716444850511157, p/p0 = 1.10689661151735700.
        let (mut lo, mut hi) = (0.02, 0.3);
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let (m1, m2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
            if centre(m1) > centre(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        let peak_tau = 0.5 * (lo + hi);
        // The maximum is flat: rounding of 1e-16 in p moves its location by ~ 1e-8.
        assert_close(peak_tau, 0.071_644_485_051_115_7, 1e-6);
        assert_close(centre(peak_tau), 1.106_896_611_517_357, 1e-12);
    }

    #[test]
    fn mandel_force_balance() {
        // The plates transmit the load: int_0^a sigma_yy dx = -F at every time.
        let problem = mandel();
        let (a, f) = (problem.half_width, problem.force);
        for decay in [
            Decay::Exact {
                t: mandel_time(&problem, 0.01),
            },
            Decay::Exact {
                t: mandel_time(&problem, 0.1),
            },
            Decay::Exact {
                t: mandel_time(&problem, 1.0),
            },
            Decay::BackwardEuler {
                dt: mandel_time(&problem, 0.02),
                steps: 1,
            },
            Decay::BackwardEuler {
                dt: mandel_time(&problem, 0.02),
                steps: 4,
            },
        ] {
            let integral = simpson(|x| problem.stress_yy(x, decay), 0.0, a, 2000);
            // Simpson error ~ (h / boundary-layer width)^4 with width >= 0.1 a.
            assert_close(integral, -f, 1e-9 * f);
        }
    }

    #[test]
    fn mandel_constitutive_consistency() {
        // sigma_xx = m du_x/dx + lambda eps_yy - p must vanish (free sides, uniform in x),
        // and sigma_yy = lambda du_x/dx + m eps_yy - p, with m = lambda + 2G: both tie the
        // displacement and stress series to the pressure series.
        let problem = mandel();
        let (a, g, nu) = (
            problem.half_width,
            problem.shear_modulus,
            problem.poisson_drained,
        );
        let lambda = 2.0 * g * nu / (1.0 - 2.0 * nu);
        let m = lambda + 2.0 * g;
        let h = 1e-4 * a;
        for decay in [
            Decay::Exact {
                t: mandel_time(&problem, 0.02),
            },
            Decay::Exact {
                t: mandel_time(&problem, 0.3),
            },
            Decay::BackwardEuler {
                dt: mandel_time(&problem, 0.05),
                steps: 2,
            },
        ] {
            let e_yy = problem.vertical_strain(decay);
            for xi in [0.1, 0.5, 0.9] {
                let x = xi * a;
                let e_xx = (problem.displacement_x(x + h, decay)
                    - problem.displacement_x(x - h, decay))
                    / (2.0 * h);
                let p = problem.pressure(x, decay);
                // Central difference error h^2 u_xxx / 6 relative to F/a ~ 1e-8.
                let scale = problem.force / a;
                assert_close(m * e_xx + lambda * e_yy - p, 0.0, 1e-7 * scale);
                assert_close(
                    problem.stress_yy(x, decay),
                    lambda * e_xx + m * e_yy - p,
                    1e-7 * scale,
                );
            }
        }
    }

    #[test]
    fn mandel_mass_balance() {
        // d/dt (du_x/dx + du_y/dy) = (k/eta) p_xx with k/eta = c (1 - 2 nu)/(2 G (1 - nu)),
        // by central differences; and its backward-Euler counterpart.
        let problem = mandel();
        let (a, g, nu) = (
            problem.half_width,
            problem.shear_modulus,
            problem.poisson_drained,
        );
        let mobility = problem.diffusivity * (1.0 - 2.0 * nu) / (2.0 * g * (1.0 - nu));
        let h = 2e-4 * a;
        let volumetric = |x: f64, decay: Decay| {
            (problem.displacement_x(x + h, decay) - problem.displacement_x(x - h, decay))
                / (2.0 * h)
                + problem.displacement_y(problem.half_height, decay) / problem.half_height
        };
        let p_xx = |x: f64, decay: Decay| {
            (problem.pressure(x + h, decay) - 2.0 * problem.pressure(x, decay)
                + problem.pressure(x - h, decay))
                / (h * h)
        };
        let scale = mobility * problem.force / a.powi(3);
        for tau in [0.05, 0.2] {
            let t = mandel_time(&problem, tau);
            let dt = 1e-4 * t;
            for xi in [0.2, 0.5, 0.8] {
                let x = xi * a;
                let rate = (volumetric(x, Decay::Exact { t: t + dt })
                    - volumetric(x, Decay::Exact { t: t - dt }))
                    / (2.0 * dt);
                let flow = mobility * p_xx(x, Decay::Exact { t });
                assert_close(rate, flow, 1e-6 * scale);
            }
        }
        let dt = mandel_time(&problem, 0.05);
        for steps in [2, 5] {
            for xi in [0.2, 0.5, 0.8] {
                let x = xi * a;
                let rate = (volumetric(x, Decay::BackwardEuler { dt, steps })
                    - volumetric(
                        x,
                        Decay::BackwardEuler {
                            dt,
                            steps: steps - 1,
                        },
                    ))
                    / dt;
                let flow = mobility * p_xx(x, Decay::BackwardEuler { dt, steps });
                assert_close(rate, flow, 1e-6 * scale);
            }
        }
    }

    #[test]
    fn mandel_one_backward_euler_step_closed_form() {
        // One step from the unloaded state solves B p - c dt p'' = B p(0+) = F (1 - nu)/a
        // with B p = p + ((1 - 2 nu)/a) int_0^a p: p = C (1 - cosh(x/l)/cosh(a/l)),
        // l = sqrt(c dt), C [1 + (1 - 2 nu)(1 - (l/a) tanh(a/l))] = F (1 - nu)/a, and
        // 2 G eps_yy = ((1 - 2 nu)/a) C (a - l tanh(a/l)) - F (1 - nu)/a.
        let problem = mandel();
        let (a, f, g, nu) = (
            problem.half_width,
            problem.force,
            problem.shear_modulus,
            problem.poisson_drained,
        );
        for tau in [0.01, 0.1, 1.0] {
            let dt = mandel_time(&problem, tau);
            let ell = (problem.diffusivity * dt).sqrt();
            let tanh = (a / ell).tanh();
            let c = f * (1.0 - nu) / a / (1.0 + (1.0 - 2.0 * nu) * (1.0 - ell / a * tanh));
            let decay = Decay::BackwardEuler { dt, steps: 1 };
            for xi in [0.0, 0.5, 0.9, 1.0] {
                let x = xi * a;
                let expected = c * (1.0 - (x / ell).cosh() / (a / ell).cosh());
                // Bound on the modes dropped after 2000 roots:
                // sum_{n > N} 2 |A_n| / (1 + alpha_n^2 tau) ~ 1 / (pi tau alpha_N^2) F/a.
                assert_close(problem.pressure(x, decay), expected, 1e-6 * f / a);
            }
            let strain =
                ((1.0 - 2.0 * nu) / a * c * (a - ell * tanh) - f * (1.0 - nu) / a) / (2.0 * g);
            assert_close(problem.vertical_strain(decay), strain, 1e-9 * f / (g * a));
        }
    }

    #[test]
    fn mandel_backward_euler_converges_to_exact() {
        // k steps of dt = t/k approach the exact solution with first-order error:
        // (1 + r t/k)^-k = exp(-r t) (1 + r^2 t^2 / (2k) + O(1/k^2)).
        let problem = mandel();
        let t = mandel_time(&problem, 0.1);
        let exact = problem.pressure(0.3 * problem.half_width, Decay::Exact { t });
        let error = |k: usize| {
            problem.pressure(
                0.3 * problem.half_width,
                Decay::BackwardEuler {
                    dt: t / k as f64,
                    steps: k,
                },
            ) - exact
        };
        let (e1, e2, e3) = (error(200), error(400), error(800));
        assert_close(e1 / e2, 2.0, 0.02);
        assert_close(e2 / e3, 2.0, 0.01);
    }

    #[test]
    #[should_panic(expected = "poisson_drained changed")]
    fn mandel_rejects_stale_roots() {
        // The roots belong to nu = 0.2; silently using them for nu = 0.3 would be wrong.
        let mut problem = mandel();
        problem.poisson_drained = 0.3;
        problem.pressure(0.0, Decay::Exact { t: 1.0 });
    }

}
