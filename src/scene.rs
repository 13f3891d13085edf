//! The scene: what a TOML file describes (material, mesh, boundaries, loading
//! program, time steps, output, solver options), parsed and validated into
//! plain values in SI units.
//!
//! Parsing happens in two layers: `raw` mirrors the file (unknown keys refused,
//! numbers kept with their position in the file), and `Scene` holds only
//! validated values. Every rejection names the key, the value, what is
//! allowed, and the line, so that a user can fix the file in one go.

use serde::{Deserialize, Serialize};
use std::fmt;
use toml::Spanned;

/// A validation or parse error with enough context to act on.
#[derive(Debug, Clone)]
pub struct SceneError {
    /// Dotted key, e.g. `material.shear_modulus` (empty for syntax errors).
    pub key: String,
    pub message: String,
    /// 1-based line in the scene file, when known.
    pub line: Option<usize>,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.key.is_empty(), self.line) {
            (false, Some(l)) => write!(f, "line {l}: `{}`: {}", self.key, self.message),
            (false, None) => write!(f, "`{}`: {}", self.key, self.message),
            (true, Some(l)) => write!(f, "line {l}: {}", self.message),
            (true, None) => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for SceneError {}

/// A piecewise-linear function of time given by (time, value) points;
/// constant beyond the first and last points.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Program {
    pub points: Vec<(f64, f64)>,
}

impl Program {
    pub fn constant(v: f64) -> Program {
        Program {
            points: vec![(0.0, v)],
        }
    }

    pub fn value(&self, t: f64) -> f64 {
        let p = &self.points;
        if t <= p[0].0 {
            return p[0].1;
        }
        for w in p.windows(2) {
            let ((t0, v0), (t1, v1)) = (w[0], w[1]);
            if t <= t1 {
                if t1 == t0 {
                    return v1;
                }
                return v0 + (v1 - v0) * (t - t0) / (t1 - t0);
            }
        }
        p[p.len() - 1].1
    }

    /// The times at which the program has a kink (step schedules should hit them).
    pub fn breakpoints(&self) -> impl Iterator<Item = f64> + '_ {
        self.points.iter().map(|p| p.0)
    }
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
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

#[derive(Debug, Clone, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Material {
    /// Linear elastic solid: no pressure unknowns.
    Elastic {
        /// G, Pa
        shear_modulus: f64,
        /// nu
        poisson_ratio: f64,
    },
    /// Linear Biot poroelasticity with incompressible constituents (paper eq. 1-3).
    Poroelastic {
        /// G, Pa
        shear_modulus: f64,
        /// drained nu
        poisson_ratio: f64,
        /// intrinsic permeability k, m^2
        permeability: f64,
        /// fluid viscosity eta, Pa s
        fluid_viscosity: f64,
    },
}

impl Material {
    pub fn shear_modulus(&self) -> f64 {
        match *self {
            Material::Elastic { shear_modulus, .. } | Material::Poroelastic { shear_modulus, .. } => {
                shear_modulus
            }
        }
    }
    pub fn poisson_ratio(&self) -> f64 {
        match *self {
            Material::Elastic { poisson_ratio, .. } | Material::Poroelastic { poisson_ratio, .. } => {
                poisson_ratio
            }
        }
    }
    /// Lame's first parameter of the (drained) skeleton, Pa.
    pub fn lame_lambda(&self) -> f64 {
        let (g, nu) = (self.shear_modulus(), self.poisson_ratio());
        2.0 * g * nu / (1.0 - 2.0 * nu)
    }
    /// Darcy mobility k/eta, m^2/(Pa s); zero for the elastic model.
    pub fn mobility(&self) -> f64 {
        match *self {
            Material::Elastic { .. } => 0.0,
            Material::Poroelastic {
                permeability,
                fluid_viscosity,
                ..
            } => permeability / fluid_viscosity,
        }
    }
    /// Consolidation coefficient D = (k/eta) 2G(1-nu)/(1-2nu), m^2/s (paper eq. 6).
    pub fn diffusivity(&self) -> f64 {
        let (g, nu) = (self.shear_modulus(), self.poisson_ratio());
        self.mobility() * 2.0 * g * (1.0 - nu) / (1.0 - 2.0 * nu)
    }
    pub fn has_pressure(&self) -> bool {
        matches!(self, Material::Poroelastic { .. })
    }
}

#[derive(Debug, Clone, Serialize)]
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
}

#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SolidBc {
    /// u = 0
    Fixed,
    /// zero normal displacement, free tangential
    Roller,
    /// zero traction
    Free,
    /// prescribed traction (Pa), programs of time
    Traction { x: Program, y: Program },
    /// A rigid plate: the normal displacement of the whole side is one shared
    /// unknown, loaded by a total normal force (N/m, along +y for top/bottom,
    /// +x for left/right); tangential displacement free.
    Plate { force: Program },
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FluidBc {
    /// p = 0
    Drained,
    /// zero normal flux
    Impermeable,
}

#[derive(Debug, Clone, Serialize)]
pub struct SideBc {
    pub solid: SolidBc,
    /// None for an elastic material.
    pub fluid: Option<FluidBc>,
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

#[derive(Debug, Clone, Serialize)]
pub struct Boundaries {
    pub left: SideBc,
    pub right: SideBc,
    pub bottom: SideBc,
    pub top: SideBc,
}

impl Boundaries {
    pub fn side(&self, s: Side) -> &SideBc {
        match s {
            Side::Left => &self.left,
            Side::Right => &self.right,
            Side::Bottom => &self.bottom,
            Side::Top => &self.top,
        }
    }
    /// The side carrying a rigid plate, if any (at most one is allowed).
    pub fn plate(&self) -> Option<(Side, &Program)> {
        Side::ALL.iter().find_map(|&s| match &self.side(s).solid {
            SolidBc::Plate { force } => Some((s, force)),
            _ => None,
        })
    }
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Spacing {
    Uniform,
    Geometric,
    /// TSAdapt chooses the steps from a local error estimate.
    Adaptive,
}

#[derive(Debug, Clone, Serialize)]
pub struct Stage {
    /// End time of the stage, s.
    pub until: f64,
    pub steps: usize,
    pub spacing: Spacing,
    /// First step of a geometric or adaptive stage, s.
    pub first_step: Option<f64>,
    /// Relative local-error tolerance of an adaptive stage.
    pub tolerance: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Probe {
    pub name: String,
    pub x: f64,
    pub y: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct OutputSpec {
    /// Write fields every this many steps (0: only the last step).
    pub every: usize,
    pub probes: Vec<Probe>,
}

/// The rigid circular indenter acting on the top surface.
#[derive(Debug, Clone, Serialize)]
pub struct IndenterSpec {
    /// R, m
    pub radius: f64,
    /// Indentation depth u_n(t), m (positive into the substrate): the
    /// centre is R - u_n above the undeformed surface.
    pub depth: Program,
    /// Sliding distance u_s(t), m, along `direction`.
    pub shear: Program,
    /// Sliding direction: -1 (to the left, as in the paper) or +1.
    pub direction: f64,
    /// Initial horizontal position of the centre, m.
    pub x0: f64,
    /// x-range of the surface nodes that carry contact unknowns, m.
    pub window: [f64; 2],
    /// Complementarity constant c_n of the normal NCP (and c_t of the
    /// tangential one), Pa.
    pub complementarity: f64,
    /// Coulomb friction coefficient mu (0: frictionless, no tangential
    /// unknowns).
    pub friction: f64,
    /// Complementarity constant c_t of the Coulomb NCP, Pa.
    pub complementarity_tangential: f64,
    /// Steady-state detection during sliding: F_s is steady when its means
    /// over the last two sliding distances of this length (m) agree to
    /// `steady_tolerance`; None: no detection.
    pub steady_distance: Option<f64>,
    pub steady_tolerance: f64,
    /// End the run when the steady state is reached.
    pub stop_at_steady: bool,
}

impl IndenterSpec {
    /// Centre at time t, for a surface at height `top`.
    pub fn centre(&self, t: f64, top: f64) -> [f64; 2] {
        [self.x0 + self.direction * self.shear.value(t), top + self.radius - self.depth.value(t)]
    }
}

/// An analytic problem whose solution the run is compared with.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    Terzaghi,
    Mandel,
}

#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    pub title: String,
    pub material: Material,
    pub mesh: MeshSpec,
    pub boundary: Boundaries,
    pub stages: Vec<Stage>,
    pub output: OutputSpec,
    /// PETSc options from the scene (name with '-', value), applied unless
    /// the command line, PETSC_OPTIONS or an options file set them.
    pub solver_options: Vec<(String, String)>,
    /// Compare with this analytic solution at every step (history columns
    /// `l2_error_*`).
    pub verification: Option<ReferenceKind>,
    /// The indenter, if the scene has one (frictionless or Coulomb contact).
    pub indenter: Option<IndenterSpec>,
    /// Steady sliding solved in the indenter's frame (no time stages).
    pub steady: Option<SteadySpec>,
}

/// Steady sliding in the indenter's frame: one nonlinear solve, no time.
#[derive(Debug, Clone, Serialize)]
pub struct SteadySpec {
    /// V_s, m/s (> 0); the direction is the indenter's.
    pub velocity: f64,
}

impl Scene {
    /// Read and validate a scene file.
    pub fn from_file(path: &std::path::Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            key: String::new(),
            message: format!("cannot read scene file {}: {e}", path.display()),
            line: None,
        })?;
        Scene::from_str(&text)
    }

    /// Parse and validate scene text.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<Scene, SceneError> {
        let raw: raw::Scene = toml::from_str(text).map_err(|e| {
            let message = e.message().trim().to_string();
            let line = e.span().map(|s| line_of(text, s.start));
            SceneError {
                key: e.span().map(|s| key_of_error(text, s, &message)).unwrap_or_default(),
                message,
                line,
            }
        })?;
        raw.validate(text)
    }

    /// The times of the steps of stage `i` (excluding its start), or None
    /// for an adaptive stage, whose steps TSAdapt chooses during the run.
    pub fn stage_times(&self, i: usize) -> Option<Vec<f64>> {
        let stage = &self.stages[i];
        let t0 = if i == 0 { 0.0 } else { self.stages[i - 1].until };
        let span = stage.until - t0;
        let mut times = Vec::with_capacity(stage.steps);
        match stage.spacing {
            Spacing::Adaptive => return None,
            Spacing::Uniform => {
                for k in 1..=stage.steps {
                    times.push(if k == stage.steps { stage.until } else { t0 + span * k as f64 / stage.steps as f64 });
                }
            }
            Spacing::Geometric => {
                let first = stage.first_step.unwrap_or(span / stage.steps as f64);
                let ratio = geometric_ratio(span, first, stage.steps);
                let mut t = t0;
                let mut dt = first;
                for k in 1..=stage.steps {
                    t = if k == stage.steps { stage.until } else { t + dt };
                    times.push(t);
                    dt *= ratio;
                }
            }
        }
        Some(times)
    }

    /// The time of every step of the scheduled (non-adaptive) stages.
    pub fn step_times(&self) -> Vec<f64> {
        (0..self.stages.len()).filter_map(|i| self.stage_times(i)).flatten().collect()
    }

    pub fn end_time(&self) -> f64 {
        self.stages.last().map(|s| s.until).unwrap_or(0.0)
    }
}

/// The ratio r with first*(1 + r + ... + r^(n-1)) = span (r >= 1 assumed
/// when first*n <= span, else r < 1), by bisection on a monotone function.
pub fn geometric_ratio(span: f64, first: f64, n: usize) -> f64 {
    if n <= 1 {
        return 1.0;
    }
    let total = |r: f64| -> f64 {
        if (r - 1.0).abs() < 1e-14 {
            first * n as f64
        } else {
            first * (r.powi(n as i32) - 1.0) / (r - 1.0)
        }
    };
    let (mut lo, mut hi) = if total(1.0) <= span {
        (1.0, 2.0)
    } else {
        (1e-6, 1.0)
    };
    while total(hi) < span {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if total(mid) < span {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A number as a user would write it: 1e300, not three hundred digits.
fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn line_of(text: &str, byte: usize) -> usize {
    // bytes, not a str slice: a span need not fall on a character boundary
    text.as_bytes()[..byte.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

/// The dotted key a TOML or serde error at `span` is about, so that a type
/// error, an unknown or a missing key is named like a validation error
/// (`time.stage[1].steps`). Found from the document's own spans when it is
/// valid TOML; for a syntax error, from the `key =` on the error's line under
/// the last table header. Empty when there is no key to name (e.g. a stray
/// character outside any table).
fn key_of_error(text: &str, span: std::ops::Range<usize>, message: &str) -> String {
    // serde names a missing field but places the error on its table
    let missing = message.strip_prefix("missing field `").and_then(|m| m.split('`').next());
    let join = |table: String, field: &str| if table.is_empty() { field.to_string() } else { format!("{table}.{field}") };
    if let Ok(doc) = toml_edit::ImDocument::parse(text) {
        let mut best = String::new();
        // an empty span is the document itself (a missing top-level key)
        if !span.is_empty() || span.start > 0 {
            walk_table(doc.as_table(), span.start, "", &mut best);
        }
        return match missing {
            Some(field) => join(best, field),
            None => best,
        };
    }
    let line_no = line_of(text, span.start);
    let mut table = String::new();
    let mut key = String::new();
    // [[name]] headers seen so far, for the index of an array of tables
    let mut arrays: Vec<(String, usize)> = Vec::new();
    for (i, line) in text.lines().enumerate().take(line_no) {
        let l = line.split('#').next().unwrap_or("").trim();
        if l.starts_with('[') {
            let name = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            table = if l.starts_with("[[") {
                let n = match arrays.iter_mut().find(|(a, _)| *a == name) {
                    Some((_, n)) => {
                        *n += 1;
                        *n
                    }
                    None => {
                        arrays.push((name.clone(), 0));
                        0
                    }
                };
                format!("{name}[{n}]")
            } else {
                name
            };
            key.clear();
        } else if i + 1 == line_no {
            if let Some((k, _)) = l.split_once('=') {
                let k = k.trim();
                if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.') {
                    key = k.to_string();
                }
            }
        }
    }
    match (missing, key.is_empty()) {
        (Some(field), _) => join(table, field),
        (None, false) => join(table, &key),
        (None, true) => table,
    }
}

fn contains(span: Option<std::ops::Range<usize>>, at: usize) -> bool {
    span.is_some_and(|s| s.start <= at && at < s.end.max(s.start + 1))
}

/// Deepest key of `table` (at `path`) whose key or value spans byte `at`.
fn walk_table(table: &toml_edit::Table, at: usize, path: &str, best: &mut String) {
    for (k, item) in table.iter() {
        let p = if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
        if contains(table.key(k).and_then(|k| k.span()), at) {
            *best = p.clone();
        }
        match item {
            toml_edit::Item::Value(v) => walk_value(v, at, &p, best),
            toml_edit::Item::Table(t) => {
                if contains(t.span(), at) {
                    *best = p.clone();
                }
                walk_table(t, at, &p, best);
            }
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    let pi = format!("{p}[{i}]");
                    if contains(t.span(), at) {
                        *best = pi.clone();
                    }
                    walk_table(t, at, &pi, best);
                }
            }
            toml_edit::Item::None => {}
        }
    }
}

fn walk_value(v: &toml_edit::Value, at: usize, path: &str, best: &mut String) {
    if !contains(v.span(), at) {
        return;
    }
    *best = path.to_string();
    match v {
        toml_edit::Value::InlineTable(t) => {
            for (k, item) in t.iter() {
                let p = format!("{path}.{k}");
                if contains(t.key(k).and_then(|k| k.span()), at) {
                    *best = p.clone();
                }
                walk_value(item, at, &p, best);
            }
        }
        toml_edit::Value::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                walk_value(item, at, &format!("{path}[{i}]"), best);
            }
        }
        _ => {}
    }
}

/// The file's layer: field names are the TOML keys.
mod raw {
    use super::*;

    type N = Spanned<f64>;

    /// Exactly two numbers, `[a, b]`: an interval or a (time, value) point.
    /// (A plain `[f64; 2]` would silently drop a third number.)
    #[derive(Clone, Copy, Debug)]
    pub struct Pair(pub [f64; 2]);

    impl<'de> Deserialize<'de> for Pair {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Pair, D::Error> {
            let v = Vec::<f64>::deserialize(d)?;
            match v[..] {
                [a, b] => Ok(Pair([a, b])),
                _ => Err(serde::de::Error::invalid_length(v.len(), &"two numbers [a, b]")),
            }
        }
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Scene {
        pub title: Option<String>,
        pub material: Material,
        pub mesh: Mesh,
        pub boundary: Boundary,
        pub time: Option<Time>,
        pub output: Option<Output>,
        pub solver: Option<Solver>,
        pub verification: Option<Verification>,
        pub indenter: Option<Indenter>,
        pub steady: Option<Steady>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Steady {
        pub velocity: N,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Indenter {
        pub radius: N,
        pub depth: Spanned<Vec<Pair>>,
        pub shear: Option<Spanned<Vec<Pair>>>,
        pub direction: Option<Spanned<String>>,
        pub x0: Option<N>,
        pub window: Option<Spanned<Pair>>,
        pub complementarity: Option<N>,
        pub friction: Option<N>,
        pub complementarity_tangential: Option<N>,
        pub steady_distance: Option<N>,
        pub steady_tolerance: Option<N>,
        pub stop_at_steady: Option<bool>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Verification {
        pub reference: Spanned<String>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Material {
        pub model: Spanned<String>,
        pub shear_modulus: N,
        pub poisson_ratio: N,
        pub permeability: Option<N>,
        pub fluid_viscosity: Option<N>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Mesh {
        pub x: Spanned<Pair>,
        pub y: Spanned<Pair>,
        pub elements: Option<Spanned<String>>,
        pub h_min: N,
        pub fine_x: Option<Spanned<Pair>>,
        pub fine_y: Option<Spanned<Pair>>,
        pub growth: Option<N>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Boundary {
        pub left: Side,
        pub right: Side,
        pub bottom: Side,
        pub top: Side,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Side {
        pub solid: Spanned<String>,
        pub fluid: Option<Spanned<String>>,
        pub traction_x: Option<Spanned<Vec<Pair>>>,
        pub traction_y: Option<Spanned<Vec<Pair>>>,
        pub plate_force: Option<Spanned<Vec<Pair>>>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Time {
        pub stage: Vec<Stage>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Stage {
        pub until: N,
        pub steps: Option<Spanned<i64>>,
        pub spacing: Option<Spanned<String>>,
        pub first_step: Option<N>,
        pub tolerance: Option<N>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Output {
        pub every: Option<Spanned<i64>>,
        pub probes: Option<Vec<Probe>>,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Probe {
        pub name: Spanned<String>,
        pub x: N,
        pub y: N,
    }

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Solver {
        pub options: Option<Spanned<String>>,
    }

    struct Ctx<'a> {
        text: &'a str,
    }

    impl Ctx<'_> {
        fn err<T>(&self, key: &str, span: std::ops::Range<usize>, message: String) -> Result<T, SceneError> {
            Err(SceneError {
                key: key.to_string(),
                message,
                line: Some(line_of(self.text, span.start)),
            })
        }

        /// A finite number that `ok` accepts; `allowed` says what is accepted.
        fn number(&self, key: &str, v: &N, ok: impl Fn(f64) -> bool, allowed: &str) -> Result<f64, SceneError> {
            let x = *v.get_ref();
            if x.is_finite() && ok(x) {
                Ok(x)
            } else {
                self.err(key, v.span(), format!("value {} is not allowed: must be {allowed}", show(x)))
            }
        }

        fn choice<'s>(&self, key: &str, v: &'s Spanned<String>, allowed: &[&str]) -> Result<&'s str, SceneError> {
            let s = v.get_ref().as_str();
            if allowed.contains(&s) {
                Ok(s)
            } else {
                self.err(
                    key,
                    v.span(),
                    format!("value \"{s}\" is not allowed: must be one of {}", allowed.join(", ")),
                )
            }
        }

        fn interval(&self, key: &str, v: &Spanned<Pair>, unit: &str) -> Result<[f64; 2], SceneError> {
            let [a, b] = v.get_ref().0;
            if !(a.is_finite() && b.is_finite()) || a >= b {
                return self.err(
                    key,
                    v.span(),
                    format!("[{}, {}] is not an interval: must be [min, max] with min < max ({unit})", show(a), show(b)),
                );
            }
            Ok([a, b])
        }

        fn program(&self, key: &str, v: &Spanned<Vec<Pair>>) -> Result<super::Program, SceneError> {
            let pts = v.get_ref();
            if pts.is_empty() {
                return self.err(key, v.span(), "an empty program: give [[time, value], ...] with at least one point".into());
            }
            for (i, Pair(p)) in pts.iter().enumerate() {
                if !(p[0].is_finite() && p[1].is_finite()) || p[0] < 0.0 {
                    return self.err(key, v.span(), format!("point {i} = [{}, {}]: times must be finite and >= 0, values finite", show(p[0]), show(p[1])));
                }
                if i > 0 && p[0] < pts[i - 1].0[0] {
                    return self.err(key, v.span(), format!("point {i}: times must not decrease ({} after {})", show(p[0]), show(pts[i - 1].0[0])));
                }
            }
            Ok(super::Program {
                points: pts.iter().map(|Pair(p)| (p[0], p[1])).collect(),
            })
        }
    }

    impl Scene {
        pub fn validate(self, text: &str) -> Result<super::Scene, SceneError> {
            let c = Ctx { text };
            let m = &self.material;
            let model = c.choice("material.model", &m.model, &["elastic", "poroelastic"])?;
            let g = c.number("material.shear_modulus", &m.shear_modulus, |x| x > 0.0, "> 0 (Pa)")?;
            let nu = c.number(
                "material.poisson_ratio",
                &m.poisson_ratio,
                |x| x > -1.0 && x < 0.5,
                "in (-1, 0.5) (the drained Poisson ratio; use model = \"poroelastic\" with permeability = 0 for the incompressible limit)",
            )?;
            let material = if model == "elastic" {
                for (k, v) in [("permeability", &m.permeability), ("fluid_viscosity", &m.fluid_viscosity)] {
                    if let Some(v) = v {
                        return c.err(&format!("material.{k}"), v.span(), "is only for model = \"poroelastic\"".into());
                    }
                }
                super::Material::Elastic { shear_modulus: g, poisson_ratio: nu }
            } else {
                let missing = |k: &str| SceneError {
                    key: format!("material.{k}"),
                    message: "is required for model = \"poroelastic\"".into(),
                    line: Some(line_of(text, m.model.span().start)),
                };
                let k = m.permeability.as_ref().ok_or_else(|| missing("permeability"))?;
                let eta = m.fluid_viscosity.as_ref().ok_or_else(|| missing("fluid_viscosity"))?;
                super::Material::Poroelastic {
                    shear_modulus: g,
                    poisson_ratio: nu,
                    permeability: c.number("material.permeability", k, |x| x >= 0.0, ">= 0 (m^2; 0 gives the undrained limit)")?,
                    fluid_viscosity: c.number("material.fluid_viscosity", eta, |x| x > 0.0, "> 0 (Pa s)")?,
                }
            };

            let mesh = self.mesh.validate(&c)?;
            let poro = material.has_pressure();
            let b = &self.boundary;
            let boundary = super::Boundaries {
                left: b.left.validate(&c, "boundary.left", poro)?,
                right: b.right.validate(&c, "boundary.right", poro)?,
                bottom: b.bottom.validate(&c, "boundary.bottom", poro)?,
                top: b.top.validate(&c, "boundary.top", poro)?,
            };
            let plates = [&b.left, &b.right, &b.bottom, &b.top]
                .iter()
                .filter(|s| s.solid.get_ref() == "plate")
                .count();
            if plates > 1 {
                return c.err("boundary", b.top.solid.span(), format!("{plates} sides are plates: at most one side may be a rigid plate"));
            }
            let constrained = super::Side::ALL.iter().any(|&s| {
                matches!(boundary.side(s).solid, super::SolidBc::Fixed)
            });
            let rollers = [super::Side::Left, super::Side::Right]
                .iter()
                .any(|&s| matches!(boundary.side(s).solid, super::SolidBc::Roller | super::SolidBc::Fixed))
                && [super::Side::Bottom, super::Side::Top]
                    .iter()
                    .any(|&s| matches!(boundary.side(s).solid, super::SolidBc::Roller | super::SolidBc::Fixed));
            if !constrained && !rollers {
                return c.err(
                    "boundary",
                    b.bottom.solid.span(),
                    "the solid can move as a rigid body: fix one side, or put rollers on one vertical and one horizontal side".into(),
                );
            }

            let steady = match (&self.steady, &self.time) {
                (Some(st), Some(_)) => {
                    return c.err("time", st.velocity.span(),
                        "is not for a steady scene ([steady]): it is solved in the indenter's frame, where the fields do not change in time; remove [[time.stage]], or remove [steady] for a transient run".into());
                }
                (Some(st), None) => Some(super::SteadySpec {
                    velocity: c.number("steady.velocity", &st.velocity, |v| v > 0.0, "> 0 (m/s; the direction is indenter.direction)")?,
                }),
                (None, None) => return Err(SceneError { key: "time.stage".into(), message: "at least one [[time.stage]] is required (or a [steady] section for steady sliding)".into(), line: None }),
                (None, Some(_)) => None,
            };
            let no_stages = Vec::new();
            let time_stages = self.time.as_ref().map(|t| &t.stage).unwrap_or(&no_stages);
            if steady.is_none() && time_stages.is_empty() {
                return Err(SceneError { key: "time.stage".into(), message: "at least one [[time.stage]] is required".into(), line: None });
            }
            let mut stages = Vec::new();
            let mut t_prev = 0.0;
            for (i, s) in time_stages.iter().enumerate() {
                let key = |k: &str| format!("time.stage[{i}].{k}");
                let until = c.number(&key("until"), &s.until, |x| x > t_prev, &format!("> {t_prev} s (the end of the previous stage)"))?;
                let spacing = match &s.spacing {
                    None => super::Spacing::Uniform,
                    Some(v) => match c.choice(&key("spacing"), v, &["uniform", "geometric", "adaptive"])? {
                        "uniform" => super::Spacing::Uniform,
                        "geometric" => super::Spacing::Geometric,
                        _ => super::Spacing::Adaptive,
                    },
                };
                let adaptive = spacing == super::Spacing::Adaptive;
                // for an adaptive stage, `steps` is the most it may take
                let steps = match &s.steps {
                    Some(v) => *v.get_ref(),
                    None if adaptive => 100_000,
                    None => return c.err(&key("steps"), s.until.span(), "is required for a uniform or geometric stage".into()),
                };
                if !(1..=10_000_000).contains(&steps) {
                    let span = s.steps.as_ref().map(|v| v.span()).unwrap_or(s.until.span());
                    return c.err(&key("steps"), span, format!("value {steps} is not allowed: must be in 1..=10000000"));
                }
                let tolerance = match &s.tolerance {
                    None if adaptive => Some(1e-3),
                    None => None,
                    Some(v) if !adaptive => return c.err(&key("tolerance"), v.span(), "is only for spacing = \"adaptive\"".into()),
                    Some(v) => Some(c.number(&key("tolerance"), v, |x| x > 0.0 && x < 1.0, "in (0, 1) (relative local error per step)")?),
                };
                if adaptive && s.first_step.is_none() {
                    return c.err(&key("first_step"), s.until.span(), "is required for spacing = \"adaptive\" (the first step, s)".into());
                }
                let span = until - t_prev;
                let first_step = match &s.first_step {
                    None => None,
                    Some(v) => {
                        if spacing == super::Spacing::Uniform {
                            return c.err(&key("first_step"), v.span(), "is only for spacing = \"geometric\" or \"adaptive\"".into());
                        }
                        Some(c.number(&key("first_step"), v, |x| x > 0.0 && x <= span, &format!("in (0, {span}] s (the stage's length)"))?)
                    }
                };
                stages.push(super::Stage { until, steps: steps as usize, spacing, first_step, tolerance });
                t_prev = until;
            }

            let mut output = super::OutputSpec { every: 1, probes: Vec::new() };
            if let Some(o) = &self.output {
                if let Some(e) = &o.every {
                    let v = *e.get_ref();
                    if v < 0 {
                        return c.err("output.every", e.span(), format!("value {v} is not allowed: must be >= 0 (0 writes only the last step)"));
                    }
                    output.every = v as usize;
                }
                for (i, p) in o.probes.iter().flatten().enumerate() {
                    let name = p.name.get_ref().clone();
                    if name.is_empty() || !name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_') {
                        return c.err(&format!("output.probes[{i}].name"), p.name.span(), format!("\"{name}\" is not allowed: use letters, digits and '_'"));
                    }
                    let x = c.number(&format!("output.probes[{i}].x"), &p.x, |x| x >= mesh.x[0] && x <= mesh.x[1], &format!("in [{}, {}] (inside the mesh)", mesh.x[0], mesh.x[1]))?;
                    let y = c.number(&format!("output.probes[{i}].y"), &p.y, |y| y >= mesh.y[0] && y <= mesh.y[1], &format!("in [{}, {}] (inside the mesh)", mesh.y[0], mesh.y[1]))?;
                    output.probes.push(super::Probe { name, x, y });
                }
            }

            let mut solver_options = Vec::new();
            if let Some(opts) = self.solver.as_ref().and_then(|s| s.options.as_ref()) {
                solver_options = parse_options(opts.get_ref()).map_err(|m| SceneError {
                    key: "solver.options".into(),
                    message: m,
                    line: Some(line_of(text, opts.span().start)),
                })?;
            }

            let verification = match &self.verification {
                None => None,
                Some(v) => Some(match c.choice("verification.reference", &v.reference, &["terzaghi", "mandel"])? {
                    "terzaghi" => super::ReferenceKind::Terzaghi,
                    _ => super::ReferenceKind::Mandel,
                }),
            };
            if verification.is_some() && !material.has_pressure() {
                let span = self.verification.as_ref().unwrap().reference.span();
                return c.err("verification.reference", span, "needs model = \"poroelastic\"".into());
            }

            let indenter = match &self.indenter {
                None => None,
                Some(ind) => {
                    let radius = c.number("indenter.radius", &ind.radius, |r| r > 0.0, "> 0 (m)")?;
                    let depth = c.program("indenter.depth", &ind.depth)?;
                    let shear = match &ind.shear {
                        None => super::Program::constant(0.0),
                        Some(v) => c.program("indenter.shear", v)?,
                    };
                    let direction = match &ind.direction {
                        None => -1.0,
                        Some(v) => if c.choice("indenter.direction", v, &["left", "right"])? == "left" { -1.0 } else { 1.0 },
                    };
                    let x0 = match &ind.x0 {
                        None => 0.0,
                        Some(v) => c.number("indenter.x0", v, |x| x >= mesh.x[0] && x <= mesh.x[1], &format!("in [{}, {}] (inside the mesh)", mesh.x[0], mesh.x[1]))?,
                    };
                    let max_depth = depth.points.iter().map(|p| p.1).fold(0.0, f64::max);
                    if max_depth >= radius {
                        return c.err("indenter.depth", ind.depth.span(), format!("reaches {max_depth} m: must stay below the radius {radius} m"));
                    }
                    let (smin, smax) = shear.points.iter().fold((0.0f64, 0.0f64), |(a, b), p| (a.min(direction * p.1), b.max(direction * p.1)));
                    // the chord half-width at the deepest indentation, with room
                    let reach = 1.5 * (2.0 * radius * max_depth).sqrt() + 2.0 * mesh.h_min;
                    let window = match &ind.window {
                        None => [x0 + smin - reach, x0 + smax + reach],
                        Some(v) => c.interval("indenter.window", v, "m")?,
                    };
                    if window[0] < mesh.x[0] || window[1] > mesh.x[1] {
                        let span = ind.window.as_ref().map(|w| w.span()).unwrap_or(ind.radius.span());
                        return c.err("indenter.window", span, format!("[{}, {}] is not inside the mesh [{}, {}]: widen mesh.x or narrow the window", show(window[0]), show(window[1]), mesh.x[0], mesh.x[1]));
                    }
                    if boundary.top.solid != super::SolidBc::Free {
                        return c.err("boundary.top.solid", b.top.solid.span(), "must be \"free\" under an indenter (the contact forces act there)".into());
                    }
                    let e_star = 2.0 * material.shear_modulus() / (1.0 - material.poisson_ratio());
                    let complementarity = match &ind.complementarity {
                        None => e_star,
                        Some(v) => c.number("indenter.complementarity", v, |x| x > 0.0, "> 0 (Pa; default 2G/(1-nu))")?,
                    };
                    let friction = match &ind.friction {
                        None => 0.0,
                        Some(v) => c.number("indenter.friction", v, |m| m >= 0.0, ">= 0 (the Coulomb coefficient; 0 is frictionless)")?,
                    };
                    // measured (VERIFICATION.md): c_t = E*/10 settles stick/slip
                    // without cuts where c_t = E* cycles
                    let complementarity_tangential = match &ind.complementarity_tangential {
                        None => 0.1 * e_star,
                        Some(v) => c.number("indenter.complementarity_tangential", v, |x| x > 0.0, "> 0 (Pa; default 0.2G/(1-nu))")?,
                    };
                    let steady_distance = match &ind.steady_distance {
                        None => None,
                        Some(v) => Some(c.number("indenter.steady_distance", v, |d| d > 0.0, "> 0 (m of sliding)")?),
                    };
                    let steady_tolerance = match &ind.steady_tolerance {
                        None => 0.02,
                        Some(v) => c.number("indenter.steady_tolerance", v, |x| x > 0.0 && x < 1.0, "in (0, 1)")?,
                    };
                    let stop_at_steady = ind.stop_at_steady.unwrap_or(false);
                    if stop_at_steady && steady_distance.is_none() {
                        return c.err("indenter.stop_at_steady", ind.radius.span(), "needs indenter.steady_distance".into());
                    }
                    Some(super::IndenterSpec {
                        radius,
                        depth,
                        shear,
                        direction,
                        x0,
                        window,
                        complementarity,
                        friction,
                        complementarity_tangential,
                        steady_distance,
                        steady_tolerance,
                        stop_at_steady,
                    })
                }
            };

            if let Some(st) = &self.steady {
                let span = st.velocity.span();
                match &self.indenter {
                    None => return c.err("steady", span, "needs an [indenter]: steady sliding is the indenter's".into()),
                    Some(ind) => {
                        if let Some(sh) = &ind.shear {
                            return c.err("indenter.shear", sh.span(), "is not for a steady scene: the indenter slides at steady.velocity for ever, and the fields are solved in its frame (remove shear, or [steady] for a transient run)".into());
                        }
                    }
                }
            }

            Ok(super::Scene {
                steady,
                indenter,
                verification,
                title: self.title.unwrap_or_default(),
                material,
                mesh,
                boundary,
                stages,
                output,
                solver_options,
            })
        }
    }

    impl Mesh {
        fn validate(&self, c: &Ctx) -> Result<super::MeshSpec, SceneError> {
            let x = c.interval("mesh.x", &self.x, "m")?;
            let y = c.interval("mesh.y", &self.y, "m")?;
            let elements = match &self.elements {
                None => super::ElementPair::Q2Q1,
                Some(v) => match c.choice("mesh.elements", v, &["Q2Q1", "Q1Q1"])? {
                    "Q2Q1" => super::ElementPair::Q2Q1,
                    _ => super::ElementPair::Q1Q1,
                },
            };
            let fine_x = match &self.fine_x {
                None => x,
                Some(v) => c.interval("mesh.fine_x", v, "m")?,
            };
            let fine_y = match &self.fine_y {
                None => y,
                Some(v) => c.interval("mesh.fine_y", v, "m")?,
            };
            for (key, f, d, v) in [("mesh.fine_x", fine_x, x, &self.fine_x), ("mesh.fine_y", fine_y, y, &self.fine_y)] {
                if f[0] < d[0] || f[1] > d[1] {
                    let span = v.as_ref().map(|s| s.span()).unwrap_or(0..0);
                    return c.err(key, span, format!("[{}, {}] is not inside the domain [{}, {}]", show(f[0]), show(f[1]), show(d[0]), show(d[1])));
                }
            }
            let fine = (fine_x[1] - fine_x[0]).min(fine_y[1] - fine_y[0]);
            let h_min = c.number("mesh.h_min", &self.h_min, |h| h > 0.0 && h <= fine, &format!("in (0, {fine}] m (at most the fine box's smaller side)"))?;
            // Count the fine box's elements before building any axis: a tiny
            // h_min in a long box would otherwise allocate the axis first.
            let fine_cells = ((fine_x[1] - fine_x[0]) / h_min).ceil() * ((fine_y[1] - fine_y[0]) / h_min).ceil();
            if fine_cells.is_nan() || fine_cells > 20e6 {
                return c.err("mesh.h_min", self.h_min.span(), format!("value {h_min} gives {fine_cells:.3e} elements in the fine box alone: at most 20000000 are allowed"));
            }
            let growth = match &self.growth {
                None => 1.0,
                Some(v) => c.number("mesh.growth", v, |r| (1.0..=2.0).contains(&r), "in [1, 2]")?,
            };
            let spec = super::MeshSpec { x, y, elements, fine_x, fine_y, h_min, growth };
            let cells = crate::mesh::cell_count(&spec);
            if cells > 20_000_000 {
                return c.err("mesh.h_min", self.h_min.span(), format!("gives {cells} elements: at most 20000000 are allowed"));
            }
            Ok(spec)
        }
    }

    impl Side {
        fn validate(&self, c: &Ctx, key: &str, poro: bool) -> Result<super::SideBc, SceneError> {
            let kind = c.choice(&format!("{key}.solid"), &self.solid, &["fixed", "roller", "free", "traction", "plate"])?;
            let only = |k: &str, v: &Option<Spanned<Vec<Pair>>>, for_kind: &str| -> Result<(), SceneError> {
                match v {
                    Some(v) if kind != for_kind => c.err(&format!("{key}.{k}"), v.span(), format!("is only for solid = \"{for_kind}\"")),
                    _ => Ok(()),
                }
            };
            only("traction_x", &self.traction_x, "traction")?;
            only("traction_y", &self.traction_y, "traction")?;
            only("plate_force", &self.plate_force, "plate")?;
            let solid = match kind {
                "fixed" => super::SolidBc::Fixed,
                "roller" => super::SolidBc::Roller,
                "free" => super::SolidBc::Free,
                "traction" => {
                    if self.traction_x.is_none() && self.traction_y.is_none() {
                        return c.err(&format!("{key}.solid"), self.solid.span(), "solid = \"traction\" needs traction_x and/or traction_y = [[time, Pa], ...]".into());
                    }
                    let prog = |k: &str, v: &Option<Spanned<Vec<Pair>>>| match v {
                        None => Ok(super::Program::constant(0.0)),
                        Some(v) => c.program(&format!("{key}.{k}"), v),
                    };
                    super::SolidBc::Traction { x: prog("traction_x", &self.traction_x)?, y: prog("traction_y", &self.traction_y)? }
                }
                _ => match &self.plate_force {
                    None => return c.err(&format!("{key}.solid"), self.solid.span(), "solid = \"plate\" needs plate_force = [[time, N/m], ...]".into()),
                    Some(v) => super::SolidBc::Plate { force: c.program(&format!("{key}.plate_force"), v)? },
                },
            };
            let fluid = match (&self.fluid, poro) {
                (None, false) => None,
                (Some(v), false) => return c.err(&format!("{key}.fluid"), v.span(), "is only for model = \"poroelastic\" (an elastic substrate has no pore pressure)".into()),
                (None, true) => {
                    return c.err(&format!("{key}.fluid"), self.solid.span(), "is required for a poroelastic material: \"drained\" (p = 0) or \"impermeable\"".into())
                }
                (Some(v), true) => Some(match c.choice(&format!("{key}.fluid"), v, &["drained", "impermeable"])? {
                    "drained" => super::FluidBc::Drained,
                    _ => super::FluidBc::Impermeable,
                }),
            };
            Ok(super::SideBc { solid, fluid })
        }
    }

    /// Split "-a 1 -b -c x" into (name, value) pairs; a name followed by
    /// another name (or nothing) is a flag.
    pub fn parse_options(s: &str) -> Result<Vec<(String, String)>, String> {
        let words: Vec<&str> = s.split_whitespace().collect();
        let mut out = Vec::new();
        let mut i = 0;
        while i < words.len() {
            let w = words[i];
            if !w.starts_with('-') || w.len() < 2 || w.parse::<f64>().is_ok() {
                return Err(format!("\"{w}\" is not an option name: options look like \"-pc_type lu -ksp_rtol 1e-8\""));
            }
            let value = match words.get(i + 1) {
                Some(v) if !v.starts_with('-') || v.parse::<f64>().is_ok() => {
                    i += 1;
                    v.to_string()
                }
                _ => String::new(),
            };
            out.push((w.to_string(), value));
            i += 1;
        }
        Ok(out)
    }
}

pub use raw::parse_options;

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
title = "test"
[material]
model = "poroelastic"
shear_modulus = 1.0e4
poisson_ratio = 0.2
permeability = 1e-9
fluid_viscosity = 1e-3
[mesh]
x = [0.0, 1.0]
y = [0.0, 1.0]
h_min = 0.1
[boundary.left]
solid = "roller"
fluid = "impermeable"
[boundary.right]
solid = "free"
fluid = "drained"
[boundary.bottom]
solid = "roller"
fluid = "impermeable"
[boundary.top]
solid = "plate"
fluid = "impermeable"
plate_force = [[0.0, -1.0]]
[[time.stage]]
until = 1.0
steps = 4
"#;

    #[test]
    fn good_scene_parses_with_derived_values() {
        let s = Scene::from_str(GOOD).unwrap();
        // D = (k/eta) 2G(1-nu)/(1-2nu) = 1e-6 * 2e4 * 0.8 / 0.6
        let d = 1e-6 * 2.0e4 * 0.8 / 0.6;
        assert!((s.material.diffusivity() - d).abs() < 1e-15 * d);
        assert_eq!(s.step_times(), vec![0.25, 0.5, 0.75, 1.0]);
        assert!(s.boundary.plate().is_some());
    }

    fn error_of(text: &str) -> SceneError {
        Scene::from_str(text).expect_err("the scene should be rejected")
    }

    #[test]
    fn rejects_nonphysical_values_naming_key_and_line() {
        let e = error_of(&GOOD.replace("shear_modulus = 1.0e4", "shear_modulus = -3.0"));
        assert_eq!(e.key, "material.shear_modulus");
        assert_eq!(e.line, Some(5));
        assert!(e.message.contains("> 0"), "{e}");
        let e = error_of(&GOOD.replace("poisson_ratio = 0.2", "poisson_ratio = 0.5"));
        assert_eq!(e.key, "material.poisson_ratio");
        assert!(e.message.contains("(-1, 0.5)"));
        let e = error_of(&GOOD.replace("permeability = 1e-9", "permeability = -1e-9"));
        assert_eq!(e.key, "material.permeability");
        let e = error_of(&GOOD.replace("x = [0.0, 1.0]", "x = [1.0, 0.0]"));
        assert_eq!(e.key, "mesh.x");
        let e = error_of(&GOOD.replace("h_min = 0.1", "h_min = 0.0"));
        assert_eq!(e.key, "mesh.h_min");
        let e = error_of(&GOOD.replace("steps = 4", "steps = 0"));
        assert_eq!(e.key, "time.stage[0].steps");
    }

    #[test]
    fn rejects_unknown_keys_and_wrong_types_with_line() {
        let e = error_of(&GOOD.replace("poisson_ratio = 0.2", "poisson_ratio = 0.2\nyoungs_modulus = 3.0"));
        assert!(e.message.contains("unknown field `youngs_modulus`"), "{e}");
        assert_eq!(e.line, Some(7));
        let e = error_of(&GOOD.replace("steps = 4", "steps = \"four\""));
        assert!(e.message.contains("invalid type"), "{e}");
        let e = error_of(&GOOD.replace("solid = \"free\"", "solid = \"glued\""));
        assert_eq!(e.key, "boundary.right.solid");
        assert!(e.message.contains("fixed, roller, free, traction, plate"));
    }

    #[test]
    fn type_errors_and_missing_keys_name_the_dotted_key() {
        let e = error_of(&GOOD.replace("steps = 4", "steps = \"four\""));
        assert_eq!(e.key, "time.stage[0].steps", "{e}");
        let e = error_of(&GOOD.replace("h_min = 0.1\n", ""));
        assert_eq!(e.key, "mesh.h_min", "{e}");
        let e = error_of(&GOOD.replace("until = 1.0\n", ""));
        assert_eq!(e.key, "time.stage[0].until", "{e}");
        let e = error_of(&GOOD.replace("poisson_ratio = 0.2", "poisson_ratio = 0.2\nyoung = 1"));
        assert_eq!(e.key, "material.young", "{e}");
        let e = error_of(&GOOD.replace("title = \"test\"\n", "title = \"test\"\nsolver = 3\n"));
        assert_eq!(e.key, "solver", "{e}");
        // a syntax error: the key on the error's line, under its table
        let e = error_of(&GOOD.replace("h_min = 0.1", "h_min = 0.1.2"));
        assert_eq!(e.key, "mesh.h_min", "{e}");
        assert_eq!(e.line, Some(12));
    }

    #[test]
    fn a_third_number_in_a_pair_is_refused() {
        let e = error_of(&GOOD.replace("x = [0.0, 1.0]", "x = [0.0, 1.0, 2.0]"));
        assert_eq!(e.key, "mesh.x", "{e}");
        assert!(e.message.contains("two numbers"), "{e}");
        let e = error_of(&GOOD.replace("plate_force = [[0.0, -1.0]]", "plate_force = [[0.0, -1.0, 5.0]]"));
        assert_eq!(e.key, "boundary.top.plate_force", "{e}");
    }

    #[test]
    fn a_fine_box_too_fine_to_build_is_refused_before_it_is_built() {
        // 1e12 elements along x: counted, not allocated
        let text = GOOD.replace("x = [0.0, 1.0]", "x = [0.0, 1.0e6]").replace("h_min = 0.1", "h_min = 1.0e-6");
        let e = error_of(&text);
        assert_eq!(e.key, "mesh.h_min", "{e}");
        assert!(e.message.contains("at most 20000000"), "{e}");
    }

    #[test]
    fn rejects_missing_keys() {
        let e = error_of(&GOOD.replace("fluid_viscosity = 1e-3\n", ""));
        assert_eq!(e.key, "material.fluid_viscosity");
        let e = error_of(&GOOD.replace("fluid = \"drained\"\n", ""));
        assert_eq!(e.key, "boundary.right.fluid");
        let e = error_of(&GOOD.replace("h_min = 0.1\n", ""));
        assert!(e.message.contains("missing field `h_min`"), "{e}");
    }

    #[test]
    fn elastic_scene_refuses_fluid_keys() {
        let text = GOOD
            .replace("model = \"poroelastic\"", "model = \"elastic\"")
            .replace("permeability = 1e-9\n", "")
            .replace("fluid_viscosity = 1e-3\n", "");
        let e = error_of(&text);
        assert!(e.key.ends_with(".fluid"), "{e}");
    }

    #[test]
    fn geometric_steps_reach_the_end() {
        let text = GOOD.replace("steps = 4", "steps = 30\nspacing = \"geometric\"\nfirst_step = 1e-5");
        let s = Scene::from_str(&text).unwrap();
        let t = s.step_times();
        assert_eq!(t.len(), 30);
        assert!((t[0] - 1e-5).abs() < 1e-18);
        assert_eq!(*t.last().unwrap(), 1.0);
        // constant ratio between consecutive steps
        let r1 = (t[2] - t[1]) / (t[1] - t[0]);
        let r2 = (t[20] - t[19]) / (t[19] - t[18]);
        assert!((r1 - r2).abs() < 1e-9 * r1);
    }

    #[test]
    fn options_string_is_split_into_pairs() {
        let o = parse_options("-pc_type lu -ksp_monitor -snes_rtol 1e-9 -x -1").unwrap();
        assert_eq!(
            o,
            vec![
                ("-pc_type".into(), "lu".into()),
                ("-ksp_monitor".into(), "".into()),
                ("-snes_rtol".into(), "1e-9".into()),
                ("-x".into(), "-1".into())
            ]
        );
        assert!(parse_options("pc_type lu").is_err());
    }

    #[test]
    fn program_interpolates_and_holds() {
        let p = Program {
            points: vec![(0.0, 0.0), (1.0, 2.0), (3.0, 2.0)],
        };
        assert_eq!(p.value(0.5), 1.0);
        assert_eq!(p.value(2.0), 2.0);
        assert_eq!(p.value(10.0), 2.0);
    }
}
