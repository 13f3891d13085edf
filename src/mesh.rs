//! Structured, graded quadrilateral meshes of a rectangle.
//!
//! The element edges along each axis are uniform (size `h_min`) inside the
//! fine box and grow geometrically (ratio `growth`) towards the domain's
//! sides; the last growing elements are scaled so that the sides are met
//! exactly. Elements are therefore axis-aligned rectangles, which the finite
//! element kernels use (constant diagonal Jacobian per element).
//!
//! Numbering: element (i, j) has index `i * ny + j` (i along x). Nodes lie on
//! a grid of `(order*nx + 1) x (order*ny + 1)` points (order 2 adds the edge
//! midpoints and centres of Q2), node (I, J) has index `I * NJ + J`.
//!
//! The specification types ([`MeshSpec`], [`ElementPair`], [`Side`]) are
//! defined here and re-exported by the scene, which validates them: the
//! scene depends on the mesh (it counts the elements a file asks for), and
//! the mesh depends on nothing else of the crate.

use serde::{Deserialize, Serialize};

/// The finite element pair: displacement and pressure spaces.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ElementPair {
    /// Taylor-Hood: biquadratic displacement, bilinear pressure (inf-sup stable).
    Q2Q1,
    /// Equal order bilinear (ABAQUS CPE4P); not inf-sup stable.
    Q1Q1,
}

impl ElementPair {
    /// Polynomial order of the displacement field.
    pub fn displacement_order(self) -> usize {
        match self {
            ElementPair::Q2Q1 => 2,
            ElementPair::Q1Q1 => 1,
        }
    }
}

/// The `[mesh]` section of a scene, validated (`crate::scene`); run.json
/// holds it, and `run --guess` reads it back to rebuild another run's mesh.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MeshSpec {
    /// [x_min, x_max], m
    pub x: [f64; 2],
    /// [y_min, y_max], m
    pub y: [f64; 2],
    pub elements: ElementPair,
    /// The uniform fine box [x0, x1] x [y0, y1], m.
    pub fine_x: [f64; 2],
    pub fine_y: [f64; 2],
    /// Element size in the fine box, m.
    pub h_min: f64,
    /// Geometric growth ratio of element sizes away from the fine box.
    pub growth: f64,
    /// The height of the top row of elements, m, when the fine box reaches
    /// the top surface and the rows grow from there to `h_min` (a surface
    /// layer: the drainage layer of fast sliding is D/V thin).
    pub surface_h: Option<f64>,
    /// Bands [x0, x1] inside the fine box with columns of `refine_h` (and
    /// columns that grow from them by `growth`, at least 1.2, to h_min):
    /// the contact's edges, whose last nodes in contact otherwise jump from
    /// mesh to mesh. Sorted, with room for the growing columns beside each
    /// (`band_ramp_length`; the scene checks both).
    pub refine_x: Vec<[f64; 2]>,
    pub refine_h: Option<f64>,
    /// A steady scene places the bands itself: after a first solve, bands
    /// of `refine_h` columns around each computed edge of the contact, and
    /// again until the edges stay inside them (`driver::edge_bands`).
    /// `refine_x` is then empty in the scene, and the bands of the mesh
    /// solved on.
    #[serde(default)]
    pub refine_edges: bool,
}

/// The four sides, in the order used everywhere: left, right, bottom, top.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
    Bottom,
    Top,
}

impl Side {
    pub const ALL: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Bottom => "bottom",
            Side::Top => "top",
        }
    }
    /// Component (0 = x, 1 = y) of the displacement normal to this side.
    pub fn normal_component(self) -> usize {
        match self {
            Side::Left | Side::Right => 0,
            Side::Bottom | Side::Top => 1,
        }
    }
}

/// Edge coordinates along one axis: uniform in [fine_lo, fine_hi], graded outside.
pub fn graded_axis(lo: f64, hi: f64, fine_lo: f64, fine_hi: f64, h: f64, growth: f64) -> Vec<f64> {
    let n_fine = ((fine_hi - fine_lo) / h - 1e-9).ceil().max(1.0) as usize;
    let hf = (fine_hi - fine_lo) / n_fine as f64;
    let right = grow(hi - fine_hi, hf, growth);
    let left = grow(fine_lo - lo, hf, growth);
    let mut x = Vec::with_capacity(left.len() + n_fine + right.len() + 1);
    // left side: sizes listed from the fine box outward
    let mut pos = fine_lo;
    let mut lefts = vec![fine_lo];
    for s in &left {
        pos -= s;
        lefts.push(pos);
    }
    if let Some(last) = lefts.last_mut() {
        if !left.is_empty() {
            *last = lo;
        }
    }
    lefts.reverse();
    x.extend(lefts);
    for k in 1..=n_fine {
        x.push(if k == n_fine { fine_hi } else { fine_lo + hf * k as f64 });
    }
    let mut pos = fine_hi;
    for (k, s) in right.iter().enumerate() {
        pos += s;
        x.push(if k + 1 == right.len() { hi } else { pos });
    }
    x
}

/// The horizontal edges: `graded_axis`, with the fine box's columns
/// refined in the bands of `refine_x`: uniform at refine_h inside a band,
/// growing from its sides by the growth (at least 1.2) to h_min.
pub fn horizontal_axis(spec: &MeshSpec) -> Vec<f64> {
    let xe = graded_axis(spec.x[0], spec.x[1], spec.fine_x[0], spec.fine_x[1], spec.h_min, spec.growth);
    let Some(hr) = spec.refine_h.filter(|_| !spec.refine_x.is_empty()) else { return xe };
    let (lo, hi, h) = (spec.fine_x[0], spec.fine_x[1], spec.h_min);
    let g = spec.growth.max(1.2);
    // the fine box as alternating gaps and bands: (start, end, size at the
    // start, size at the end) for a gap, graded; a band is uniform
    let mut edges: Vec<f64> = xe.iter().copied().filter(|&x| x < lo - 1e-12 * h).collect();
    let mut at = lo;
    let mut left_size = h;
    for band in &spec.refine_x {
        edges.extend(graded_gap(at, band[0], left_size, hr, h, g));
        edges.extend(uniform(band[0], band[1], hr));
        at = band[1];
        left_size = hr;
    }
    edges.extend(graded_gap(at, hi, left_size, h, h, g));
    edges.push(hi);
    edges.extend(xe.iter().copied().filter(|&x| x > hi + 1e-12 * h));
    edges
}

/// The left edges of uniform cells of at most `size` filling [a, b].
fn uniform(a: f64, b: f64, size: f64) -> Vec<f64> {
    let n = ((b - a) / size - 1e-9).ceil().max(1.0) as usize;
    (0..n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
}

/// The cells growing by `g` from `s0` until they reach `h` (`s0` first).
fn ramp(s0: f64, h: f64, g: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let mut s = s0;
    while s < h * (1.0 - 1e-12) {
        v.push(s);
        s *= g;
    }
    v
}

/// The length the columns of a band need to grow from `refine_h` back to
/// `h_min` beside it (the growth at least 1.2, as in `horizontal_axis`):
/// the least gap between a band and the fine box's side, and half the
/// least gap between two bands.
pub fn band_ramp_length(refine_h: f64, h_min: f64, growth: f64) -> f64 {
    ramp(refine_h, h_min, growth.max(1.2)).iter().sum()
}

/// The left edges of cells filling [a, b]: sizes grow by g from `sa` at a
/// and from `sb` at b to at most `h` in between, scaled to fit (the scene
/// keeps b - a at least the two ramps' length).
fn graded_gap(a: f64, b: f64, sa: f64, sb: f64, h: f64, g: f64) -> Vec<f64> {
    if b - a <= 1e-12 * h {
        return Vec::new();
    }
    let (left, right) = (ramp(sa, h, g), ramp(sb, h, g));
    let graded: f64 = left.iter().chain(&right).sum();
    let mut sizes = left.clone();
    let rest = b - a - graded;
    // cells of at most h between the ramps; a rest under h/2 stretches the
    // ramps instead of making one small cell between two large ones
    let n = (rest / h - 1e-9).ceil().max(0.0) as usize;
    if n > 1 || (n == 1 && rest >= 0.5 * h) {
        sizes.extend(std::iter::repeat(rest / n as f64).take(n));
    }
    sizes.extend(right.iter().rev());
    let scale = (b - a) / sizes.iter().sum::<f64>();
    let mut x = a;
    sizes
        .iter()
        .map(|s| {
            let left_edge = x;
            x += s * scale;
            left_edge
        })
        .collect()
}

/// Sizes h*r, h*r^2, ... covering `length`, scaled to fit it exactly.
/// The vertical edges: `graded_axis`, with the surface layer of `surface_h`
/// in the fine box's top: rows of surface_h, surface_h g, surface_h g², ...
/// (g = the growth, at least 1.2) up to h_min, then h_min down to the
/// fine box's bottom (spaced evenly to fit).
pub fn vertical_axis(spec: &MeshSpec) -> Vec<f64> {
    let ye = graded_axis(spec.y[0], spec.y[1], spec.fine_y[0], spec.fine_y[1], spec.h_min, spec.growth);
    let Some(hs) = spec.surface_h.filter(|&hs| hs < spec.h_min) else { return ye };
    let (lo, top, h) = (spec.fine_y[0], spec.y[1], spec.h_min);
    let g = spec.growth.max(1.2);
    let mut layer = vec![top];
    let mut size = hs;
    while size < h && *layer.last().unwrap() - size > lo + h {
        layer.push(layer.last().unwrap() - size);
        size *= g;
    }
    let bottom_of_layer = *layer.last().unwrap();
    let n = ((bottom_of_layer - lo) / h - 1e-9).ceil().max(1.0) as usize;
    let hf = (bottom_of_layer - lo) / n as f64;
    let mut edges: Vec<f64> = ye.into_iter().filter(|&y| y < lo - 1e-12 * h).collect();
    edges.extend((0..n).map(|k| lo + hf * k as f64));
    edges.extend(layer.into_iter().rev());
    edges
}

fn grow(length: f64, h: f64, r: f64) -> Vec<f64> {
    if length <= 1e-12 * h {
        return Vec::new();
    }
    let mut sizes = Vec::new();
    let mut total = 0.0;
    let mut s = h;
    while total < length * (1.0 - 1e-12) {
        s *= r;
        sizes.push(s);
        total += s;
        if sizes.len() > 1_000_000 {
            break;
        }
    }
    // Drop the last element if the overshoot is more than half its size, so
    // that scaling shrinks (rather than stretches) the sizes only a little.
    if sizes.len() > 1 && total - length > 0.5 * sizes[sizes.len() - 1] {
        total -= sizes.pop().unwrap();
    }
    let scale = length / total;
    sizes.iter().map(|s| s * scale).collect()
}

/// The average length of the elements between the edges `xe` that lie
/// wholly in `[lo, hi]`, m (None if none does): along the top surface and
/// the contact window, ABAQUS's "average length of the contact elements",
/// the reference of its default elastic slip.
pub fn mean_element_length(xe: &[f64], [lo, hi]: [f64; 2]) -> Option<f64> {
    let lengths: Vec<f64> = xe.windows(2).filter(|w| w[0] >= lo && w[1] <= hi).map(|w| w[1] - w[0]).collect();
    (!lengths.is_empty()).then(|| lengths.iter().sum::<f64>() / lengths.len() as f64)
}

/// The number of elements a mesh specification gives (for validation).
pub fn cell_count(spec: &MeshSpec) -> usize {
    let nx = horizontal_axis(spec).len() - 1;
    let ny = vertical_axis(spec).len() - 1;
    nx * ny
}

#[derive(Debug, Clone)]
pub struct Mesh {
    /// Element edge coordinates along x (nx + 1) and y (ny + 1).
    pub xe: Vec<f64>,
    pub ye: Vec<f64>,
    pub nx: usize,
    pub ny: usize,
    /// Displacement interpolation order (1 or 2): node grid spacing.
    pub order: usize,
    /// Node grid coordinates along x (order*nx + 1) and y.
    pub xn: Vec<f64>,
    pub yn: Vec<f64>,
}

impl Mesh {
    pub fn new(spec: &MeshSpec) -> Mesh {
        let xe = horizontal_axis(spec);
        let ye = vertical_axis(spec);
        let order = spec.elements.displacement_order();
        let refine = |e: &[f64]| -> Vec<f64> {
            let mut n = Vec::with_capacity(order * (e.len() - 1) + 1);
            for w in e.windows(2) {
                for k in 0..order {
                    n.push(w[0] + (w[1] - w[0]) * k as f64 / order as f64);
                }
            }
            n.push(*e.last().unwrap());
            n
        };
        let xn = refine(&xe);
        let yn = refine(&ye);
        Mesh {
            nx: xe.len() - 1,
            ny: ye.len() - 1,
            xe,
            ye,
            order,
            xn,
            yn,
        }
    }

    pub fn n_elements(&self) -> usize {
        self.nx * self.ny
    }

    /// Node grid dimensions (NI, NJ).
    pub fn node_grid(&self) -> (usize, usize) {
        (self.xn.len(), self.yn.len())
    }

    pub fn n_nodes(&self) -> usize {
        self.xn.len() * self.yn.len()
    }

    pub fn node_index(&self, i: usize, j: usize) -> usize {
        i * self.yn.len() + j
    }

    pub fn node_ij(&self, n: usize) -> (usize, usize) {
        (n / self.yn.len(), n % self.yn.len())
    }

    pub fn node_coords(&self, n: usize) -> [f64; 2] {
        let (i, j) = self.node_ij(n);
        [self.xn[i], self.yn[j]]
    }

    pub fn element_ij(&self, e: usize) -> (usize, usize) {
        (e / self.ny, e % self.ny)
    }

    /// Lower-left corner and size (hx, hy) of element e.
    pub fn element_box(&self, e: usize) -> ([f64; 2], [f64; 2]) {
        let (i, j) = self.element_ij(e);
        (
            [self.xe[i], self.ye[j]],
            [self.xe[i + 1] - self.xe[i], self.ye[j + 1] - self.ye[j]],
        )
    }

    /// The element's displacement nodes in tensor order: local index
    /// b*(order+1) + a for the node at offset (a, b) from the lower-left corner.
    pub fn element_nodes(&self, e: usize, out: &mut Vec<usize>) {
        let (i, j) = self.element_ij(e);
        out.clear();
        let o = self.order;
        for b in 0..=o {
            for a in 0..=o {
                out.push(self.node_index(o * i + a, o * j + b));
            }
        }
    }

    /// The element's corner nodes (pressure nodes), tensor order (0,0),(1,0),(0,1),(1,1).
    pub fn element_corners(&self, e: usize) -> [usize; 4] {
        let (i, j) = self.element_ij(e);
        let o = self.order;
        [
            self.node_index(o * i, o * j),
            self.node_index(o * (i + 1), o * j),
            self.node_index(o * i, o * (j + 1)),
            self.node_index(o * (i + 1), o * (j + 1)),
        ]
    }

    /// True if node n is a corner of some element (carries pressure in Q2/Q1).
    pub fn is_vertex(&self, n: usize) -> bool {
        let (i, j) = self.node_ij(n);
        i % self.order == 0 && j % self.order == 0
    }

    /// The sides node n lies on.
    pub fn node_sides(&self, n: usize) -> impl Iterator<Item = Side> {
        let (i, j) = self.node_ij(n);
        let (ni, nj) = self.node_grid();
        let on = [i == 0, i == ni - 1, j == 0, j == nj - 1];
        Side::ALL.into_iter().zip(on).filter(|(_, b)| *b).map(|(s, _)| s)
    }

    /// Elements with an edge on a side.
    pub fn side_elements(&self, side: Side) -> Vec<usize> {
        match side {
            Side::Left => (0..self.ny).collect(),
            Side::Right => (0..self.ny).map(|j| (self.nx - 1) * self.ny + j).collect(),
            Side::Bottom => (0..self.nx).map(|i| i * self.ny).collect(),
            Side::Top => (0..self.nx).map(|i| i * self.ny + self.ny - 1).collect(),
        }
    }

    /// Smallest element index touching node n (decides the node's owner rank).
    pub fn first_element_of_node(&self, n: usize) -> usize {
        let (i, j) = self.node_ij(n);
        let o = self.order;
        let ei = if i == 0 { 0 } else { (i.div_ceil(o) - 1).min(self.nx - 1) };
        let ej = if j == 0 { 0 } else { (j.div_ceil(o) - 1).min(self.ny - 1) };
        ei * self.ny + ej
    }

    /// The element containing point (x, y) (the lower one on shared edges).
    pub fn locate(&self, x: f64, y: f64) -> Option<usize> {
        let find = |e: &[f64], v: f64| -> Option<usize> {
            if v < e[0] || v > e[e.len() - 1] {
                return None;
            }
            let k = e.partition_point(|&c| c < v);
            Some(k.saturating_sub(1).min(e.len() - 2))
        };
        Some(find(&self.xe, x)? * self.ny + find(&self.ye, y)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_axis_is_uniform() {
        let x = graded_axis(0.0, 1.0, 0.0, 1.0, 0.25, 1.0);
        assert_eq!(x, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    }

    #[test]
    fn graded_axis_meets_the_sides_and_grows() {
        let x = graded_axis(-50.0, 50.0, -1.0, 1.0, 0.1, 1.2);
        assert_eq!(x[0], -50.0);
        assert_eq!(*x.last().unwrap(), 50.0);
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(h.iter().all(|&s| s > 0.0));
        // the fine box is uniform at h_min
        let fine: Vec<f64> = h.iter().copied().filter(|&s| (s - 0.1).abs() < 1e-9).collect();
        assert_eq!(fine.len(), 20);
        // outward neighbours grow by at most the ratio (scaled by at most ~ the ratio)
        for w in h.windows(2) {
            let r = w[1].max(w[0]) / w[1].min(w[0]);
            assert!(r < 1.2 * 1.2 + 1e-9, "ratio {r}");
        }
    }

    #[test]
    fn surface_layer_grows_from_the_top_to_the_fine_size() {
        let spec = MeshSpec {
            x: [0.0, 1.0],
            y: [-1.0, 0.0],
            elements: ElementPair::Q2Q1,
            fine_x: [0.0, 1.0],
            fine_y: [-0.1, 0.0],
            h_min: 0.01,
            growth: 1.3,
            surface_h: Some(0.01 / 16.0),
            refine_x: Vec::new(),
            refine_h: None,
            refine_edges: false,
        };
        let y = vertical_axis(&spec);
        let h: Vec<f64> = y.windows(2).map(|w| w[1] - w[0]).collect();
        assert_eq!(*y.last().unwrap(), 0.0);
        assert!((h.last().unwrap() - 0.01 / 16.0).abs() < 1e-15, "top row {}", h.last().unwrap());
        // rows grow by 1.3 downwards to at most h_min, and the fine box
        // still ends at -0.1 with rows no larger than h_min
        let top_rows: Vec<f64> = h.iter().rev().take(11).copied().collect();
        for w in top_rows.windows(2) {
            assert!((w[1] / w[0] - 1.3).abs() < 1e-12, "{w:?}");
        }
        assert!(y.iter().any(|&v| (v + 0.1).abs() < 1e-12));
        assert!(h.iter().zip(&y).filter(|(_, &yy)| yy >= -0.1 - 1e-12).all(|(&hh, _)| hh <= 0.01 + 1e-12));
        assert!(y.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn refined_bands_have_their_size_and_grow_to_the_fine_size() {
        let spec = MeshSpec {
            x: [-1.0, 1.0],
            y: [-1.0, 0.0],
            elements: ElementPair::Q2Q1,
            fine_x: [-0.1, 0.1],
            fine_y: [-0.1, 0.0],
            h_min: 0.01,
            growth: 1.3,
            surface_h: None,
            refine_x: vec![[-0.05, -0.04], [0.03, 0.035]],
            refine_h: Some(0.001),
            refine_edges: false,
        };
        let x = horizontal_axis(&spec);
        assert!(x.windows(2).all(|w| w[1] > w[0]), "increasing");
        assert_eq!((x[0], *x.last().unwrap()), (-1.0, 1.0));
        for p in [-0.1, -0.05, -0.04, 0.03, 0.035, 0.1] {
            assert!(x.iter().any(|&v| (v - p).abs() < 1e-14), "an edge at {p}");
        }
        let size_at = |p: f64| x.windows(2).find(|w| w[0] <= p && p < w[1]).map(|w| w[1] - w[0]).unwrap();
        assert!((size_at(-0.045) - 0.001).abs() < 1e-12 && (size_at(0.032) - 0.001).abs() < 1e-12);
        assert!(size_at(0.0) <= 0.01 + 1e-12 && size_at(0.0) > 0.005, "h_min between the bands");
        // neighbours differ by at most the growth (scaled to fit: 10 % slack)
        for w in x.windows(3).filter(|w| w[0] >= -0.1 && w[2] <= 0.1) {
            let r = (w[2] - w[1]).max(w[1] - w[0]) / (w[2] - w[1]).min(w[1] - w[0]);
            assert!(r < 1.3 * 1.1, "ratio {r} at {}", w[1]);
        }
        assert_eq!(cell_count(&spec), (x.len() - 1) * (vertical_axis(&spec).len() - 1));
    }

    #[test]
    fn node_owner_element_is_adjacent() {
        let spec = MeshSpec {
            x: [0.0, 1.0],
            y: [0.0, 1.0],
            elements: ElementPair::Q2Q1,
            fine_x: [0.0, 1.0],
            fine_y: [0.0, 1.0],
            h_min: 0.25,
            growth: 1.0,
            surface_h: None,
            refine_x: Vec::new(),
            refine_h: None,
            refine_edges: false,
        };
        let m = Mesh::new(&spec);
        let mut nodes = Vec::new();
        for n in 0..m.n_nodes() {
            let e = m.first_element_of_node(n);
            m.element_nodes(e, &mut nodes);
            assert!(nodes.contains(&n), "node {n} not in its first element {e}");
            // no smaller element contains it
            for e2 in 0..e {
                m.element_nodes(e2, &mut nodes);
                assert!(!nodes.contains(&n));
            }
        }
    }
}
