//! Finite elements on the reference square [-1, 1]^2 or cube [-1, 1]^3:
//! Lagrange shape functions of order 1 and 2 (tensor products), Gauss
//! quadrature, and the tabulation of both at the quadrature points of an
//! element pair. The dimension is a value of the reference element, not a
//! type: one kernel loops over `dim` components, so 2D and 3D share every
//! line of it (a 2D scene is a z-slice of a 3D one).
//!
//! Local node order is the tensor order: node (a, b[, c]), a along xi, b
//! along eta, c along zeta, has index (c*m + b)*m + a with m = order + 1.
//! Gradients are stored flat, component fastest: `grad[k * dim + d]`.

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

/// The tensor indices (a, b, c) of local node k of an element of `order`
/// in `dim` dimensions (c = 0 in 2D).
pub fn tensor_index(dim: usize, order: usize, k: usize) -> [usize; 3] {
    let m = order + 1;
    let t = [k % m, (k / m) % m, k / (m * m)];
    debug_assert!(dim == 3 || t[2] == 0, "node {k} of a 2D element");
    t
}

/// Number of nodes of a tensor element of `order` in `dim` dimensions.
pub fn node_count(dim: usize, order: usize) -> usize {
    (order + 1).pow(dim as u32)
}

/// Tensor-product shape functions of `order` at the reference point `xi`
/// (its length is the dimension): values and reference gradients
/// (`grad[k * dim + d]`), each for (order+1)^dim nodes.
pub fn shape(order: usize, xi: &[f64], val: &mut [f64], grad: &mut [f64]) {
    let dim = xi.len();
    let f: Vec<([f64; 3], [f64; 3])> = xi.iter().map(|&x| lagrange_1d(order, x)).collect();
    for k in 0..node_count(dim, order) {
        let t = tensor_index(dim, order, k);
        // products in axis order, so that a 2D element evaluates exactly
        // the products it always has (fx * fy)
        let mut v = f[0].0[t[0]];
        for d in 1..dim {
            v *= f[d].0[t[d]];
        }
        val[k] = v;
        for g in 0..dim {
            let mut p = if g == 0 { f[0].1[t[0]] } else { f[0].0[t[0]] };
            for d in 1..dim {
                p *= if d == g { f[d].1[t[d]] } else { f[d].0[t[d]] };
            }
            grad[k * dim + g] = p;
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

/// The tensor Gauss rule with `n` points per direction on [-1, 1]^dim:
/// (point, weight), xi fastest.
pub fn gauss_tensor(dim: usize, n: usize) -> Vec<([f64; 3], f64)> {
    let g = gauss_1d(n);
    let count = n.pow(dim as u32);
    (0..count)
        .map(|q| {
            let t = [q % n, (q / n) % n, q / (n * n)];
            let mut x = [0.0; 3];
            let mut w = g[t[0]].1;
            x[0] = g[t[0]].0;
            for d in 1..dim {
                x[d] = g[t[d]].0;
                w *= g[t[d]].1;
            }
            (x, w)
        })
        .collect()
}

/// Shape functions of an element pair tabulated at its quadrature points.
#[derive(Debug, Clone)]
pub struct ReferenceElement {
    pub pair: ElementPair,
    /// 2 (quadrilaterals, plane strain) or 3 (hexahedra)
    pub dim: usize,
    pub u_order: usize,
    /// displacement nodes per element (4 or 9 in 2D, 8 or 27 in 3D)
    pub n_u: usize,
    /// pressure nodes per element (the corners: 4 or 8)
    pub n_p: usize,
    /// (reference point, weight); coordinates past `dim` are zero
    pub qpoints: Vec<([f64; 3], f64)>,
    /// [q][node] tables, flat: q * n + node
    pub u_val: Vec<f64>,
    pub p_val: Vec<f64>,
    /// [q][node][d], flat: (q * n + node) * dim + d
    pub u_grad: Vec<f64>,
    pub p_grad: Vec<f64>,
}

impl ReferenceElement {
    pub fn new(pair: ElementPair, dim: usize) -> ReferenceElement {
        assert!(dim == 2 || dim == 3, "dimension {dim}");
        let u_order = pair.displacement_order();
        let n_u = node_count(dim, u_order);
        let n_p = node_count(dim, 1);
        // order+1 points per direction integrate the (tri)quadratic
        // products of the stiffness exactly on boxes
        let qpoints = gauss_tensor(dim, u_order + 1);
        let nq = qpoints.len();
        let mut re = ReferenceElement {
            pair,
            dim,
            u_order,
            n_u,
            n_p,
            u_val: vec![0.0; nq * n_u],
            u_grad: vec![0.0; nq * n_u * dim],
            p_val: vec![0.0; nq * n_p],
            p_grad: vec![0.0; nq * n_p * dim],
            qpoints,
        };
        for q in 0..nq {
            let xi = re.qpoints[q].0;
            let xi = &xi[..dim];
            shape(u_order, xi, &mut re.u_val[q * n_u..(q + 1) * n_u], &mut re.u_grad[q * n_u * dim..(q + 1) * n_u * dim]);
            shape(1, xi, &mut re.p_val[q * n_p..(q + 1) * n_p], &mut re.p_grad[q * n_p * dim..(q + 1) * n_p * dim]);
        }
        re
    }

    pub fn n_q_points(&self) -> usize {
        self.qpoints.len()
    }

    /// Reference coordinates of displacement node k (zero past `dim`).
    pub fn u_node_ref(&self, k: usize) -> [f64; 3] {
        let t = tensor_index(self.dim, self.u_order, k);
        let s = 2.0 / self.u_order as f64;
        let mut x = [0.0; 3];
        for d in 0..self.dim {
            x[d] = -1.0 + s * t[d] as f64;
        }
        x
    }

    /// The local displacement node that sits at corner `c` (pressure node
    /// c, tensor order of the corners).
    pub fn corner_node(&self, c: usize) -> usize {
        let t = tensor_index(self.dim, 1, c);
        let (o, m) = (self.u_order, self.u_order + 1);
        (t[2] * o * m + t[1] * o) * m + t[0] * o
    }

    /// Displacement shape functions at reference point `xi` (length dim).
    pub fn u_shape(&self, xi: &[f64], val: &mut [f64], grad: &mut [f64]) {
        shape(self.u_order, &xi[..self.dim], val, grad);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_nodal() {
        for dim in [2, 3] {
            for order in [1, 2] {
                let n = node_count(dim, order);
                let (mut v, mut g) = (vec![0.0; n], vec![0.0; n * dim]);
                shape(order, &[0.3, -0.7, 0.45][..dim], &mut v, &mut g);
                assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-14);
                for d in 0..dim {
                    assert!((0..n).map(|k| g[k * dim + d]).sum::<f64>().abs() < 1e-14);
                }
                let re = ReferenceElement::new(if order == 1 { ElementPair::Q1Q1 } else { ElementPair::Q2Q1 }, dim);
                for k in 0..n {
                    let xi = re.u_node_ref(k);
                    shape(order, &xi[..dim], &mut v, &mut g);
                    for (j, vj) in v.iter().enumerate() {
                        assert!((vj - if j == k { 1.0 } else { 0.0 }).abs() < 1e-14);
                    }
                }
                for c in 0..re.n_p {
                    let x = re.u_node_ref(re.corner_node(c));
                    let t = tensor_index(dim, 1, c);
                    for d in 0..dim {
                        assert_eq!(x[d], if t[d] == 0 { -1.0 } else { 1.0 });
                    }
                }
            }
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        // the derivative of each shape function along each axis, against
        // central differences (exact for these polynomials up to round-off
        // of O(eps / step) = 1e-10)
        let (order, dim) = (2, 3);
        let n = node_count(dim, order);
        let x = [0.2, -0.35, 0.6];
        let (mut v, mut g) = (vec![0.0; n], vec![0.0; n * dim]);
        shape(order, &x, &mut v, &mut g);
        for d in 0..dim {
            let (mut vp, mut vm, mut gg) = (vec![0.0; n], vec![0.0; n], vec![0.0; n * dim]);
            let (mut xp, mut xm) = (x, x);
            xp[d] += 1e-6;
            xm[d] -= 1e-6;
            shape(order, &xp, &mut vp, &mut gg);
            shape(order, &xm, &mut vm, &mut gg);
            for k in 0..n {
                assert!(((vp[k] - vm[k]) / 2e-6 - g[k * dim + d]).abs() < 1e-8);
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
        // the cube: int x^2 y^4 z^2 = (2/3)(2/5)(2/3)
        let s: f64 = gauss_tensor(3, 3).iter().map(|(x, w)| w * x[0].powi(2) * x[1].powi(4) * x[2].powi(2)).sum();
        assert!((s - 8.0 / 45.0).abs() < 1e-15);
    }
}
