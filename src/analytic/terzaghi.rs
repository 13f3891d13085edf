//! Terzaghi's one-dimensional consolidation (see the module docs of `analytic` for the sources).

use std::f64::consts::PI;

use super::modes::{sum_modes, Decay};

/// Terzaghi's one-dimensional consolidation of a column of height `L`.
///
/// The top (depth `z = 0`) is drained (`p = 0`) and carries a compressive traction of
/// magnitude `load` from `t = 0+`; the bottom (`z = L`) is fixed and impermeable; the sides
/// are on rollers, so the strain is uniaxial with oedometric modulus
/// `m = lambda + 2 G = 2 G (1 - nu) / (1 - 2 nu)`. With incompressible constituents the
/// undrained pressure equals the load, and the pressure obeys `p_t = c p_zz`, giving
///
/// ```text
/// p(z, t) = load * sum_{n>=0} 4 / ((2n+1) pi) sin((2n+1) pi z / (2L)) f(lambda_n),
/// lambda_n = (2n+1)^2 pi^2 c / (4 L^2).
/// ```
///
/// Equilibrium gives `m eps_zz - p = -load`, i.e. `eps_zz = -(load - p) / m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terzaghi {
    /// Column height `L` (m).
    pub height: f64,
    /// Magnitude of the compressive surface traction (Pa), a positive number.
    pub load: f64,
    /// Oedometric (constrained) modulus `m = lambda + 2 G` (Pa).
    pub oedometric_modulus: f64,
    /// Consolidation coefficient `c = (k / eta) m` (m^2/s).
    pub diffusivity: f64,
}

impl Terzaghi {
    /// Maximum number of modes summed. It only matters for backward-Euler factors, whose
    /// algebraic decay `(lambda_n dt)^(-steps)` may not reach the relative tolerance within
    /// it (typically `steps <= 2`); for `steps = 1` the dropped pressure modes are bounded
    /// by `1e-10 L^2 / (c dt) * load`, and such an evaluation costs about 0.2 ms in an
    /// optimized build (2 ms in a debug build).
    pub const MAX_TERMS: usize = 20_000;

    /// Decay rate of mode `n`.
    fn rate(&self, n: usize) -> f64 {
        let m = (2 * n + 1) as f64;
        m * m * PI * PI * self.diffusivity / (4.0 * self.height * self.height)
    }

    /// Pore pressure (Pa) at `depth` below the drained top, `0 <= depth <= L`.
    ///
    /// In the undrained state the pressure equals `load` everywhere except on the drained
    /// boundary itself, where the value 0 of the boundary condition (and of the series) is
    /// returned.
    pub fn pressure(&self, depth: f64, decay: Decay) -> f64 {
        if decay.is_undrained() {
            return if depth <= 0.0 { 0.0 } else { self.load };
        }
        let k = PI * depth / (2.0 * self.height);
        let [sum] = sum_modes(Self::MAX_TERMS, |n| {
            let m = (2 * n + 1) as f64;
            let envelope = 4.0 / (m * PI) * decay.factor(self.rate(n));
            ([envelope * (m * k).sin()], envelope)
        });
        self.load * sum
    }

    /// Settlement of the loaded top surface (m), positive downward; zero in the undrained
    /// state and `load L / m` when fully drained.
    pub fn settlement(&self, decay: Decay) -> f64 {
        -self.vertical_displacement(0.0, decay)
    }

    /// Vertical displacement (m), positive upward, at `depth` below the top.
    ///
    /// Integrating `eps_zz = -(load - p) / m` upward from the fixed bottom and using
    /// `int_z^L sin((2n+1) pi s / (2L)) ds = 2L / ((2n+1) pi) cos((2n+1) pi z / (2L))`:
    ///
    /// ```text
    /// u(z) = -(load / m) [ (L - z) - L sum_n 8 / ((2n+1)^2 pi^2) cos((2n+1) pi z / (2L)) f ].
    /// ```
    pub fn vertical_displacement(&self, depth: f64, decay: Decay) -> f64 {
        if decay.is_undrained() {
            return 0.0;
        }
        let k = PI * depth / (2.0 * self.height);
        let [sum] = sum_modes(Self::MAX_TERMS, |n| {
            let m = (2 * n + 1) as f64;
            let envelope = 8.0 / (m * m * PI * PI) * decay.factor(self.rate(n));
            ([envelope * (m * k).cos()], envelope)
        });
        -self.load / self.oedometric_modulus * ((self.height - depth) - self.height * sum)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::test_util::assert_close;


    fn terzaghi() -> Terzaghi {
        Terzaghi {
            height: 2.0,
            load: 3.0,
            oedometric_modulus: 5.0,
            diffusivity: 0.7,
        }
    }

    /// Time at which the dimensionless time `c t / L^2` equals `tv`.
    fn terzaghi_time(problem: &Terzaghi, tv: f64) -> f64 {
        tv * problem.height * problem.height / problem.diffusivity
    }

    #[test]
    fn terzaghi_undrained_and_drained_limits() {
        let problem = terzaghi();
        let (l, m, load) = (problem.height, problem.oedometric_modulus, problem.load);
        let undrained = Decay::Exact { t: 0.0 };
        let drained = Decay::Exact { t: f64::INFINITY };
        for depth in [0.3, 1.0, 2.0] {
            // Incompressible constituents: undrained p = load, no deformation.
            assert_close(problem.pressure(depth, undrained), load, 0.0);
            assert_close(problem.vertical_displacement(depth, undrained), 0.0, 0.0);
            // Drained: p = 0 and u = -load (L - z) / m from eps_zz = -load / m.
            assert_close(problem.pressure(depth, drained), 0.0, 1e-300);
            assert_close(
                problem.vertical_displacement(depth, drained),
                -load * (l - depth) / m,
                1e-15,
            );
        }
        assert_close(problem.settlement(drained), load * l / m, 1e-15);
        // Large finite time: the first mode has decayed by exp(-pi^2/4 * 20) ~ 1e-22.
        let late = Decay::Exact {
            t: terzaghi_time(&problem, 20.0),
        };
        assert_close(problem.settlement(late), load * l / m, 1e-15);
    }

    #[test]
    fn terzaghi_early_time_matches_half_space() {
        // For c t / L^2 <= 0.01 the column behaves like a half space up to terms of order
        // erfc(L / sqrt(c t)) ~ 1e-45: degree of consolidation U = 2 sqrt(T / pi) and
        // p = load * erf(z / (2 sqrt(c t))).
        let problem = terzaghi();
        let final_settlement = problem.load * problem.height / problem.oedometric_modulus;
        for tv in [1e-6, 1e-4, 1e-2] {
            let decay = Decay::Exact {
                t: terzaghi_time(&problem, tv),
            };
            let degree = problem.settlement(decay) / final_settlement;
            assert_close(degree, 2.0 * (tv / PI).sqrt(), 1e-13);
        }
        // z / (2 sqrt(c t)) = 1.5 at c t / L^2 = 0.01, z = 0.3 L.
        // erf(1.5) = 0.96610514647531072706697626164594785868141047925763 (mpmath).
        let decay = Decay::Exact {
            t: terzaghi_time(&problem, 0.01),
        };
        let p = problem.pressure(0.3 * problem.height, decay);
        assert_close(p / problem.load, 0.966_105_146_475_310_7, 1e-13);
    }

    #[test]
    fn terzaghi_one_backward_euler_step_closed_form() {
        // One step solves p - c dt p'' = load with p(0) = 0, p'(L) = 0:
        // p = load (1 - cosh((L - z)/l) / cosh(L/l)), l = sqrt(c dt), and integrating
        // eps = -(load - p)/m from the bottom: u = -(load/m) l sinh((L - z)/l) / cosh(L/l).
        let problem = terzaghi();
        let (l, m, load) = (problem.height, problem.oedometric_modulus, problem.load);
        let dt = terzaghi_time(&problem, 0.05);
        let ell = (problem.diffusivity * dt).sqrt();
        let decay = Decay::BackwardEuler { dt, steps: 1 };
        for depth in [0.0, 0.1, 0.5, 1.3, 2.0] {
            let p = load * (1.0 - ((l - depth) / ell).cosh() / (l / ell).cosh());
            // Tolerance: bound on the modes dropped after MAX_TERMS,
            // sum_{M >= 40001, odd} 4/(pi M) * 4 L^2 / (M^2 pi^2 c dt) = 1.6e-9.
            assert_close(problem.pressure(depth, decay), p, 2e-9 * load);
            let u = -load / m * ell * ((l - depth) / ell).sinh() / (l / ell).cosh();
            assert_close(
                problem.vertical_displacement(depth, decay),
                u,
                1e-12 * load * l / m,
            );
        }
    }

    #[test]
    fn terzaghi_mass_balance() {
        // Storage equation d(eps_zz)/dt = (k/eta) p_zz with k/eta = c / m, where
        // eps_zz = du/dy = -du/dz (u positive up, z depth), checked by central differences.
        let problem = terzaghi();
        let mobility = problem.diffusivity / problem.oedometric_modulus;
        let h = 2e-4 * problem.height;
        let strain = |z: f64, decay: Decay| {
            -(problem.vertical_displacement(z + h, decay)
                - problem.vertical_displacement(z - h, decay))
                / (2.0 * h)
        };
        let p_zz = |z: f64, decay: Decay| {
            (problem.pressure(z + h, decay) - 2.0 * problem.pressure(z, decay)
                + problem.pressure(z - h, decay))
                / (h * h)
        };
        for tv in [0.02, 0.2] {
            let t = terzaghi_time(&problem, tv);
            let dt = 1e-4 * t;
            for depth in [0.2, 1.0, 1.7] {
                let rate = (strain(depth, Decay::Exact { t: t + dt })
                    - strain(depth, Decay::Exact { t: t - dt }))
                    / (2.0 * dt);
                let flow = mobility * p_zz(depth, Decay::Exact { t });
                // FD truncation ~ h^2 and dt^2 relative.
                assert_close(rate, flow, 1e-5 * flow.abs().max(1e-2));
            }
        }
        // Backward Euler: (eps_k - eps_{k-1}) / dt = (k/eta) p_zz at step k.
        let dt = terzaghi_time(&problem, 0.05);
        for steps in [2, 5] {
            for depth in [0.2, 1.0, 1.7] {
                let rate = (strain(depth, Decay::BackwardEuler { dt, steps })
                    - strain(
                        depth,
                        Decay::BackwardEuler {
                            dt,
                            steps: steps - 1,
                        },
                    ))
                    / dt;
                let flow = mobility * p_zz(depth, Decay::BackwardEuler { dt, steps });
                assert_close(rate, flow, 1e-5 * flow.abs().max(1e-2));
            }
        }
    }

}
