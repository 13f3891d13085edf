//! Whole curves as study outputs: a figure that draws F_s against u_s is
//! only as accurate as its worst point, so a curve's error is its largest
//! deviation from the reference curve, relative to the reference's largest
//! magnitude (issue 21's measure for Figs. 3c, 6 and 11a). The curves of a
//! ladder are compared on the finest curve's abscissae, where every curve
//! is defined; a coarser curve is read there by linear interpolation, which
//! is how its figure draws it.

/// A curve y(x) with strictly increasing x.
pub type Curve = Vec<(f64, f64)>;

/// The (x, y) pairs as a curve strictly increasing in x: a repeated
/// abscissa keeps its last value, the step that ends there (all the steps
/// before the sliding starts sit at u_s = 0: the curve starts where the
/// indentation ended).
pub fn increasing(points: &[(f64, f64)]) -> Curve {
    let mut c: Curve = Vec::new();
    for &(x, y) in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
        match c.last_mut() {
            Some(last) if x <= last.0 => {
                if x == last.0 {
                    last.1 = y;
                }
            }
            _ => c.push((x, y)),
        }
    }
    c
}

/// y at `x` by linear interpolation; None outside the curve's range.
pub fn at(c: &[(f64, f64)], x: f64) -> Option<f64> {
    let k = c.partition_point(|p| p.0 < x);
    if k == c.len() {
        return None;
    }
    if c[k].0 == x {
        return Some(c[k].1);
    }
    if k == 0 {
        return None;
    }
    let ((x0, y0), (x1, y1)) = (c[k - 1], c[k]);
    Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0))
}

/// The abscissae of `finest` inside the range every curve covers.
pub fn common_grid(finest: &[(f64, f64)], all: &[&Curve]) -> Vec<f64> {
    let lo = all.iter().filter_map(|c| c.first()).map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let hi = all.iter().filter_map(|c| c.last()).map(|p| p.0).fold(f64::INFINITY, f64::min);
    finest.iter().map(|p| p.0).filter(|&x| x >= lo && x <= hi).collect()
}

/// The largest |c - reference| over the reference's points, relative to
/// the reference's largest |y|; NaN when `c` does not cover them.
pub fn max_deviation(c: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    let scale = reference.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for &(x, y) in reference {
        match at(c, x) {
            Some(v) => worst = worst.max((v - y).abs()),
            None => return f64::NAN,
        }
    }
    worst / scale
}

/// Richardson extrapolation of three curves at sizes h[0] < h[1] < h[2],
/// point by point on `grid`, with one order for the whole curve: the order
/// the largest differences between neighbours show (the scalar rule of
/// `study::richardson` applied to |f1 - f0|_max and |f2 - f1|_max). None
/// when those do not shrink as a power of h (then the finest curve is the
/// reference); otherwise the curve and its order.
pub fn richardson(h: [f64; 3], curves: [&Curve; 3], grid: &[f64]) -> Option<(Curve, f64)> {
    let vals: Vec<[f64; 3]> = grid.iter().map(|&x| Some([at(curves[0], x)?, at(curves[1], x)?, at(curves[2], x)?])).collect::<Option<_>>()?;
    let norm = |a: usize, b: usize| vals.iter().map(|v| (v[a] - v[b]).abs()).fold(0.0, f64::max);
    let (d10, d21) = (norm(1, 0), norm(2, 1));
    // the scalar rule on a monotone sequence with these differences
    let (_, p) = super::richardson(h, [0.0, d10, d10 + d21])?;
    if !p.is_finite() {
        return Some((grid.iter().zip(&vals).map(|(&x, v)| (x, v[0])).collect(), p));
    }
    let w = h[0].powf(p) / (h[1].powf(p) - h[0].powf(p));
    Some((grid.iter().zip(&vals).map(|(&x, v)| (x, v[0] + (v[0] - v[1]) * w)).collect(), p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampled(f: impl Fn(f64) -> f64, dx: f64, n: usize) -> Curve {
        (1..=n).map(|i| (i as f64 * dx, f(i as f64 * dx))).collect()
    }

    #[test]
    fn interpolation_reproduces_a_line_and_refuses_outside() {
        let c = sampled(|x| 3.0 * x + 1.0, 0.5, 10);
        assert!((at(&c, 1.3).unwrap() - 4.9).abs() < 1e-12);
        assert!(at(&c, 0.2).is_none() && at(&c, 5.1).is_none());
    }

    #[test]
    fn increasing_keeps_the_last_of_repeated_abscissae() {
        let c = increasing(&[(0.0, 9.0), (0.0, 8.0), (1.0, 1.0), (1.0, 2.0), (2.0, 3.0)]);
        assert_eq!(c, vec![(0.0, 8.0), (1.0, 2.0), (2.0, 3.0)]);
    }

    #[test]
    fn curve_richardson_recovers_the_limit_of_a_second_order_family() {
        // y_h(x) = sin x + h^2 x: the limit sin x, order 2
        let fam = |h: f64| sampled(move |x| x.sin() + h * h * x, 0.01, 300);
        let (c0, c1, c2) = (fam(0.1), fam(0.2), fam(0.4));
        let grid = common_grid(&c0, &[&c0, &c1, &c2]);
        let (r, p) = richardson([0.1, 0.2, 0.4], [&c0, &c1, &c2], &grid).unwrap();
        assert!((p - 2.0).abs() < 1e-6, "order {p}");
        let exact = sampled(f64::sin, 0.01, 300);
        assert!(max_deviation(&r, &exact) < 1e-9);
        // the coarse curve's error: h^2 x at x = 3, over the samples' max |sin x|
        let scale = exact.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        assert!((max_deviation(&c2, &exact) - 0.16 * 3.0 / scale).abs() < 1e-12);
    }
}
