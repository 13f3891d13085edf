//! Finite elements on the reference square [-1, 1]^2: Lagrange shape
//! functions of order 1 and 2 (tensor products), Gauss quadrature, and the
//! tabulation of both at the quadrature points of an element pair.
//!
//! Local node order is the tensor order: node (a, b), a along xi, b along
//! eta, has index b*(order+1) + a.

use crate::scene::ElementPair;

/// Values and derivatives of the 1D Lagrange polynomials on nodes
/// -1, 1 (order 1) or -1, 0, 1 (order 2).
pub fn lagrange_1d(order: usize, x: f64) -> ([f64; 3], [f64; 3]) {
    match order {
        1 => ([0.5 * (1.0 - x), 0.5 * (1.0 + x), 0.0], [-0.5, 0.5, 0.0]),
        2 => (
            [0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)],
            [x - 0.5, -2.0 * x, x + 0.5],
        ),
        _ => panic!("order {order} is not supported"),
    }
}

/// Second derivatives of the 1D Lagrange polynomials (constant: 0 for
/// order 1, (1, -2, 1) for order 2).
pub fn lagrange_1d_second(order: usize) -> [f64; 3] {
    match order {
        1 => [0.0; 3],
        2 => [1.0, -2.0, 1.0],
        _ => panic!("order {order} is not supported"),
    }
}

/// Tensor-product shape functions of `order` at (xi, eta): values and
/// reference derivatives, each of length (order+1)^2.
pub fn shape_2d(order: usize, xi: f64, eta: f64, val: &mut [f64], dxi: &mut [f64], deta: &mut [f64]) {
    let (fx, dfx) = lagrange_1d(order, xi);
    let (fy, dfy) = lagrange_1d(order, eta);
    let m = order + 1;
    for b in 0..m {
        for a in 0..m {
            let k = b * m + a;
            val[k] = fx[a] * fy[b];
            dxi[k] = dfx[a] * fy[b];
            deta[k] = fx[a] * dfy[b];
        }
    }
}

/// Gauss-Legendre points and weights on [-1, 1].
pub fn gauss_1d(n: usize) -> Vec<(f64, f64)> {
    match n {
        1 => vec![(0.0, 2.0)],
        2 => {
            let g = 1.0 / 3f64.sqrt();
            vec![(-g, 1.0), (g, 1.0)]
        }
        3 => {
            let g = (0.6f64).sqrt();
            vec![(-g, 5.0 / 9.0), (0.0, 8.0 / 9.0), (g, 5.0 / 9.0)]
        }
        _ => panic!("{n}-point Gauss rule is not tabulated"),
    }
}

/// Shape functions of an element pair tabulated at its quadrature points.
#[derive(Debug, Clone)]
pub struct ReferenceElement {
    pub pair: ElementPair,
    pub u_order: usize,
    /// displacement nodes per element (4 or 9)
    pub n_u: usize,
    /// pressure nodes per element (the 4 corners)
    pub n_p: usize,
    /// (xi, eta, weight)
    pub qpoints: Vec<(f64, f64, f64)>,
    /// [q][node] tables, flat: q * n + node
    pub u_val: Vec<f64>,
    pub u_dxi: Vec<f64>,
    pub u_deta: Vec<f64>,
    pub p_val: Vec<f64>,
    pub p_dxi: Vec<f64>,
    pub p_deta: Vec<f64>,
}

impl ReferenceElement {
    pub fn new(pair: ElementPair) -> ReferenceElement {
        let u_order = pair.displacement_order();
        let n_u = (u_order + 1) * (u_order + 1);
        let n_p = 4;
        // order+1 points per direction integrate the (bi)quadratic products
        // of the stiffness exactly on rectangles.
        let g = gauss_1d(u_order + 1);
        let mut qpoints = Vec::new();
        for &(eta, we) in &g {
            for &(xi, wx) in &g {
                qpoints.push((xi, eta, wx * we));
            }
        }
        let nq = qpoints.len();
        let mut re = ReferenceElement {
            pair,
            u_order,
            n_u,
            n_p,
            u_val: vec![0.0; nq * n_u],
            u_dxi: vec![0.0; nq * n_u],
            u_deta: vec![0.0; nq * n_u],
            p_val: vec![0.0; nq * n_p],
            p_dxi: vec![0.0; nq * n_p],
            p_deta: vec![0.0; nq * n_p],
            qpoints,
        };
        for q in 0..nq {
            let (xi, eta, _) = re.qpoints[q];
            let r = q * n_u..(q + 1) * n_u;
            let (mut v, mut dx, mut dy) = (vec![0.0; n_u], vec![0.0; n_u], vec![0.0; n_u]);
            shape_2d(u_order, xi, eta, &mut v, &mut dx, &mut dy);
            re.u_val[r.clone()].copy_from_slice(&v);
            re.u_dxi[r.clone()].copy_from_slice(&dx);
            re.u_deta[r].copy_from_slice(&dy);
            let r = q * n_p..(q + 1) * n_p;
            let (mut v, mut dx, mut dy) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            shape_2d(1, xi, eta, &mut v, &mut dx, &mut dy);
            re.p_val[r.clone()].copy_from_slice(&v);
            re.p_dxi[r.clone()].copy_from_slice(&dx);
            re.p_deta[r].copy_from_slice(&dy);
        }
        re
    }

    pub fn n_q_points(&self) -> usize {
        self.qpoints.len()
    }

    /// Reference coordinates of displacement node k.
    pub fn u_node_ref(&self, k: usize) -> (f64, f64) {
        let m = self.u_order + 1;
        let (a, b) = (k % m, k / m);
        let s = 2.0 / self.u_order as f64;
        (-1.0 + s * a as f64, -1.0 + s * b as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_nodal() {
        for order in [1, 2] {
            let m = order + 1;
            let n = m * m;
            let (mut v, mut dx, mut dy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            shape_2d(order, 0.3, -0.7, &mut v, &mut dx, &mut dy);
            assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!(dx.iter().sum::<f64>().abs() < 1e-14);
            assert!(dy.iter().sum::<f64>().abs() < 1e-14);
            let re = ReferenceElement::new(if order == 1 { ElementPair::Q1Q1 } else { ElementPair::Q2Q1 });
            for k in 0..n {
                let (xi, eta) = re.u_node_ref(k);
                shape_2d(order, xi, eta, &mut v, &mut dx, &mut dy);
                for (j, vj) in v.iter().enumerate() {
                    assert!((vj - if j == k { 1.0 } else { 0.0 }).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn gauss_rules_integrate_polynomials_exactly() {
        // n points integrate degree 2n-1 exactly: int_{-1}^{1} x^4 = 2/5
        let s: f64 = gauss_1d(3).iter().map(|(x, w)| w * x.powi(4)).sum();
        assert!((s - 0.4).abs() < 1e-15);
        let s: f64 = gauss_1d(2).iter().map(|(x, w)| w * x.powi(2)).sum();
        assert!((s - 2.0 / 3.0).abs() < 1e-15);
    }
}
