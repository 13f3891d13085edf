//! Hertz contact of a rigid cylinder on an elastic half space (see the module docs of `analytic` for the sources).

use std::f64::consts::PI;

/// Hertz contact of a rigid cylinder of radius `R` pressed with force `F` per unit length
/// onto an elastic half space (plane strain).
///
/// With the contact modulus `E* = E / (1 - nu^2) = 2 G / (1 - nu)` of a rigid indenter,
/// Johnson's `a^2 = 4 F R / (pi E*)` becomes `a^2 = 2 (1 - nu) F R / (pi G)` and the
/// pressure is elliptical, `p(x) = 2 F / (pi a) sqrt(1 - x^2 / a^2)`. Substituting `F`
/// gives the equivalent geometric form `p / G = sqrt(a^2 / R^2 - sin^2 theta) / (1 - nu)`
/// at `x = R sin theta` (eq. 10 of the reference paper), which is exact in that variable;
/// reading `theta` as arc length over `R` instead changes it only at relative order
/// `(a / R)^2`, the order neglected by Hertz theory anyway.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    /// Cylinder radius `R` (m).
    pub radius: f64,
    /// Shear modulus `G` of the half space (Pa).
    pub shear_modulus: f64,
    /// Poisson ratio `nu` of the half space.
    pub poisson: f64,
}

impl Hertz {
    /// Contact half width `a = sqrt(2 (1 - nu) F R / (pi G))` (m) for force `F >= 0` (N/m).
    ///
    /// # Panics
    ///
    /// If `force < 0` (Hertz contact cannot carry tension).
    pub fn half_width(&self, force: f64) -> f64 {
        assert!(
            force >= 0.0,
            "contact force must be non-negative, got {force}"
        );
        (2.0 * (1.0 - self.poisson) * force * self.radius / (PI * self.shear_modulus)).sqrt()
    }

    /// Force per unit length (N/m) that produces contact half width `half_width`.
    pub fn force(&self, half_width: f64) -> f64 {
        PI * self.shear_modulus * half_width * half_width
            / (2.0 * (1.0 - self.poisson) * self.radius)
    }

    /// Contact pressure (Pa, compressive positive) at `x` from the contact centre; zero
    /// outside `|x| < a` and for zero force.
    pub fn pressure(&self, force: f64, x: f64) -> f64 {
        let a = self.half_width(force);
        if a == 0.0 || x.abs() >= a {
            return 0.0;
        }
        let r = x / a;
        // (1 - r)(1 + r) avoids cancellation near the contact edge.
        self.peak_pressure(force) * ((1.0 - r) * (1.0 + r)).sqrt()
    }

    /// Peak pressure `p0 = 2 F / (pi a) = G a / ((1 - nu) R)` (Pa) at the centre.
    pub fn peak_pressure(&self, force: f64) -> f64 {
        let a = self.half_width(force);
        if a == 0.0 {
            return 0.0;
        }
        2.0 * force / (PI * a)
    }

    /// Pressure in the geometric form `G / (1 - nu) sqrt(a^2 / R^2 - sin^2 theta)` at the
    /// polar angle `theta` of the cylinder surface (the point `x = R sin theta`).
    pub fn pressure_at_angle(&self, force: f64, theta: f64) -> f64 {
        let ratio = self.half_width(force) / self.radius;
        let s = theta.sin();
        self.shear_modulus / (1.0 - self.poisson) * ((ratio - s) * (ratio + s)).max(0.0).sqrt()
    }
}

/// Hertz contact of a rigid sphere of radius `R` pressed to a depth `h`
/// into an elastic half space (Johnson 1985, §4.2): with the contact
/// modulus `E* = 2 G / (1 - nu)` of a rigid indenter,
///
/// ```text
/// a = sqrt(R h),   F = (4/3) E* sqrt(R) h^(3/2) = 4 E* a^3 / (3 R),
/// p(r) = (3 F / (2 π a²)) sqrt(1 - r²/a²)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzSphere {
    /// Sphere radius `R` (m).
    pub radius: f64,
    /// Shear modulus `G` of the half space (Pa).
    pub shear_modulus: f64,
    /// Poisson ratio `nu` of the half space.
    pub poisson: f64,
}

impl HertzSphere {
    /// `E* = 2 G / (1 - nu)` (Pa).
    pub fn contact_modulus(&self) -> f64 {
        2.0 * self.shear_modulus / (1.0 - self.poisson)
    }

    /// The force (N) on the whole sphere at depth `h >= 0` (m).
    pub fn force(&self, depth: f64) -> f64 {
        4.0 / 3.0 * self.contact_modulus() * self.radius.sqrt() * depth.powf(1.5)
    }

    /// The contact radius `a = sqrt(R h)` (m) at depth `h`.
    pub fn contact_radius(&self, depth: f64) -> f64 {
        (self.radius * depth).sqrt()
    }

    /// The contact radius (m) under force `F >= 0` (N): `a³ = 3 F R / (4 E*)`.
    pub fn contact_radius_for_force(&self, force: f64) -> f64 {
        (3.0 * force * self.radius / (4.0 * self.contact_modulus())).cbrt()
    }

    /// The exact contact radius (m) at depth `h` of the sphere itself, not
    /// its paraboloid (Segedin 1957; Johnson 1985, §5.3):
    /// `h = (a/2) ln((R + a)/(R - a))`, solved by bisection (the depth
    /// grows with a on [0, R)).
    pub fn exact_contact_radius(&self, depth: f64) -> f64 {
        let r = self.radius;
        let (mut lo, mut hi) = (0.0, r);
        for _ in 0..200 {
            let a = 0.5 * (lo + hi);
            if 0.5 * a * ((r + a) / (r - a)).ln() < depth {
                lo = a;
            } else {
                hi = a;
            }
        }
        0.5 * (lo + hi)
    }

    /// The exact force (N) at depth `h` of the sphere itself:
    /// `F = (E*/2) [(a² + R²) ln((R + a)/(R - a)) - 2 a R]` with
    /// `exact_contact_radius`. Hertz's `force` is its a << R limit.
    pub fn exact_force(&self, depth: f64) -> f64 {
        let (r, a) = (self.radius, self.exact_contact_radius(depth));
        0.5 * self.contact_modulus() * ((a * a + r * r) * ((r + a) / (r - a)).ln() - 2.0 * a * r)
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_sphere_s_force_and_contact_radius_agree() {
        // F(h) and a(F) are the same law: a(F(h)) = sqrt(R h), and the
        // mean pressure F/(π a²) is 2/3 of the peak 3F/(2πa²)
        let s = HertzSphere { radius: 0.03, shear_modulus: 27.9e3, poisson: 0.28 };
        for h in [1e-4, 1e-3, 3e-3] {
            let a = s.contact_radius_for_force(s.force(h));
            assert!((a - s.contact_radius(h)).abs() < 1e-14 * a);
        }
        assert!((s.contact_modulus() - 77500.0).abs() < 1e-9);
    }

    #[test]
    fn the_exact_sphere_tends_to_hertz_for_a_shallow_indentation() {
        // the exact law's expansion: h = a²/R (1 + a²/(3R²) + ...) and
        // F = F_Hertz (1 - O(a²/R²)); at h/R = 1e-6 the corrections are
        // 1e-6 relative, at h/R = 1/30 the force is 0.33 % below Hertz
        // (VERIFICATION.md, "A sphere on a block")
        let s = HertzSphere { radius: 0.03, shear_modulus: 27.9e3, poisson: 0.28 };
        let h = 3e-8;
        assert!((s.exact_contact_radius(h) / s.contact_radius(h) - 1.0).abs() < 1e-5);
        assert!((s.exact_force(h) / s.force(h) - 1.0).abs() < 1e-5);
        let ratio = s.exact_force(1e-3) / s.force(1e-3);
        assert!(ratio < 1.0 && ratio > 0.99, "{ratio}");
    }
    use super::*;
    use crate::analytic::test_util::{assert_close, simpson};


    fn hertz() -> Hertz {
        Hertz {
            radius: 0.5,
            shear_modulus: 2e6,
            poisson: 0.3,
        }
    }

    #[test]
    fn hertz_half_width_and_force() {
        let contact = hertz();
        let force = 150.0;
        // Johnson (1985), ch. 4, pp. 99-104: a^2 = 4 F R / (pi E*), E* = E / (1 - nu^2)
        // for a rigid cylinder, E = 2 G (1 + nu).
        let e = 2.0 * contact.shear_modulus * (1.0 + contact.poisson);
        let e_star = e / (1.0 - contact.poisson * contact.poisson);
        let a = (4.0 * force * contact.radius / (PI * e_star)).sqrt();
        assert_close(contact.half_width(force), a, 1e-15 * a);
        assert_close(contact.force(a), force, 1e-12 * force);
        // p0 = 2F/(pi a) = (F E* / (pi R))^(1/2) (Johnson 1985, ibid.).
        let p0 = (force * e_star / (PI * contact.radius)).sqrt();
        assert_close(contact.peak_pressure(force), p0, 1e-12 * p0);
        assert_close(contact.pressure(force, 0.0), p0, 1e-12 * p0);
        assert_eq!(contact.pressure(force, 1.001 * a), 0.0);
        assert_eq!(contact.pressure(0.0, 0.0), 0.0);
    }

    #[test]
    fn hertz_pressure_integrates_to_force() {
        // int p dx = F, with x = a sin(phi) to remove the square-root edge singularity.
        let contact = hertz();
        for force in [1.0, 150.0, 1e4] {
            let a = contact.half_width(force);
            let integral = simpson(
                |phi| contact.pressure(force, a * phi.sin()) * a * phi.cos(),
                -0.5 * PI,
                0.5 * PI,
                400,
            );
            assert_close(integral, force, 1e-12 * force);
        }
    }

    #[test]
    fn hertz_polar_form() {
        let contact = hertz();
        let r = contact.radius;
        for force in [10.0, 1e4] {
            let a = contact.half_width(force);
            let p0 = contact.peak_pressure(force);
            // Eq. (10) at x = R sin(theta) is the elliptical pressure exactly, because
            // G a / ((1 - nu) R) = 2 F / (pi a) when a^2 = 2 (1 - nu) F R / (pi G).
            let theta_edge = (a / r).asin();
            for rho in [0.0, 0.3, 0.7, 0.999, 1.2] {
                let theta = rho * theta_edge;
                assert_close(
                    contact.pressure_at_angle(force, theta),
                    contact.pressure(force, r * theta.sin()),
                    1e-12 * p0,
                );
            }
        }
        // Reading theta as arc length, x = R theta, differs at order (a/R)^2: at
        // x = a/2 the relative difference is rho^4 (a/R)^2 / (6 (1 - rho^2)) = (a/R)^2/72.
        let force = contact.force(1e-2 * r);
        let a = contact.half_width(force);
        let theta = 0.5 * a / r;
        let arc = contact.pressure(force, r * theta);
        let polar = contact.pressure_at_angle(force, theta);
        assert_close(
            (polar - arc) / arc / (a / r).powi(2),
            1.0 / 72.0,
            1e-3 / 72.0,
        );
    }
}
