//! What the scene, sweep and study files share: TOML read into raw serde
//! types that keep each value's place in the file ([`toml::Spanned`]), checked
//! by a [`Checker`], and refused with a [`ConfigError`] that names the line,
//! the dotted key, the value and what is allowed, so that a user can fix the
//! file in one go.
//!
//! A syntax or type error (from `toml`/serde) is located the same way: the
//! dotted key it is about is found from the document's own spans
//! ([`parse`]). A whole file refused this way is a [`Refused`] error, which
//! the command line maps to exit code 2.

use std::fmt;
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

/// A validation or parse error with enough context to act on.
#[derive(Debug, Clone)]
pub struct ConfigError {
    /// Dotted key, e.g. `material.shear_modulus` (empty for syntax errors).
    pub key: String,
    pub message: String,
    /// 1-based line in the file, when known.
    pub line: Option<usize>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.key.is_empty(), self.line) {
            (false, Some(l)) => write!(f, "line {l}: `{}`: {}", self.key, self.message),
            (false, None) => write!(f, "`{}`: {}", self.key, self.message),
            (true, Some(l)) => write!(f, "line {l}: {}", self.message),
            (true, None) => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for ConfigError {}

/// Input refused before anything ran: a file that is not valid (or a scene
/// built from it that is not). The command line exits 2 for it, as for a bad
/// scene; find it with `error.downcast_ref::<Refused>()`.
#[derive(Debug, Clone)]
pub struct Refused {
    /// What was refused, e.g. "sweep file configs/sweep_fig3.toml".
    pub what: String,
    pub error: ConfigError,
}

impl Refused {
    pub fn new(what: impl Into<String>, error: ConfigError) -> Refused {
        Refused { what: what.into(), error }
    }
}

/// Read the file at `path` into the raw type `T`; returns its text too (for
/// the lines of later errors) and what to call it in them (`kind` and the
/// path, e.g. "sweep file configs/sweep_fig3.toml").
pub fn read_file<T: serde::de::DeserializeOwned>(path: &std::path::Path, kind: &str) -> Result<(String, T, String), Refused> {
    let what = format!("{kind} {}", path.display());
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => return Err(Refused::new(what, ConfigError { key: String::new(), message: format!("cannot read it: {e}"), line: None })),
    };
    match parse(&text) {
        Ok(raw) => Ok((text, raw, what)),
        Err(e) => Err(Refused::new(what, e)),
    }
}

impl fmt::Display for Refused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid {}: {}", self.what, self.error)
    }
}

impl std::error::Error for Refused {}

/// Read `text` into the raw type `T`; a syntax, type, unknown-key or
/// missing-key error names its line and dotted key.
pub fn parse<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let message = e.message().trim().to_string();
        let line = e.span().map(|s| line_of(text, s.start));
        ConfigError {
            key: e.span().map(|s| key_of_error(text, s, &message)).unwrap_or_default(),
            message,
            line,
        }
    })
}

/// A number as a user would write it: 1e300, not three hundred digits.
pub fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The 1-based line of byte `byte` of `text`.
pub fn line_of(text: &str, byte: usize) -> usize {
    // bytes, not a str slice: a span need not fall on a character boundary
    text.as_bytes()[..byte.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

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

/// Checks raw values against what is allowed, and refuses them with the
/// line of their span in `text`.
pub struct Checker<'a> {
    pub text: &'a str,
}

impl Checker<'_> {
    /// An error at `key`, on the line of `span`.
    pub fn error(&self, key: &str, span: Range<usize>, message: String) -> ConfigError {
        ConfigError { key: key.to_string(), message, line: Some(line_of(self.text, span.start)) }
    }

    pub fn err<T>(&self, key: &str, span: Range<usize>, message: String) -> Result<T, ConfigError> {
        Err(self.error(key, span, message))
    }

    /// A finite number that `ok` accepts; `allowed` says what is accepted.
    pub fn number(&self, key: &str, v: &Spanned<f64>, ok: impl Fn(f64) -> bool, allowed: &str) -> Result<f64, ConfigError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            self.err(key, v.span(), format!("value {} is not allowed: must be {allowed}", show(x)))
        }
    }

    /// An integer that `ok` accepts; `allowed` says what is accepted.
    pub fn integer(&self, key: &str, v: &Spanned<i64>, ok: impl Fn(i64) -> bool, allowed: &str) -> Result<i64, ConfigError> {
        let n = *v.get_ref();
        if ok(n) {
            Ok(n)
        } else {
            self.err(key, v.span(), format!("value {n} is not allowed: must be {allowed}"))
        }
    }

    /// A non-empty list of finite numbers that `ok` accepts.
    pub fn list(&self, key: &str, v: &Spanned<Vec<f64>>, ok: impl Fn(f64) -> bool, allowed: &str) -> Result<Vec<f64>, ConfigError> {
        let xs = v.get_ref();
        if xs.is_empty() {
            return self.err(key, v.span(), format!("an empty list is not allowed: give at least one value {allowed}"));
        }
        if let Some((i, &x)) = xs.iter().enumerate().find(|(_, &x)| !(x.is_finite() && ok(x))) {
            return self.err(key, v.span(), format!("value {} (item {i}) is not allowed: must be {allowed}", show(x)));
        }
        Ok(xs.clone())
    }

    pub fn choice<'s>(&self, key: &str, v: &'s Spanned<String>, allowed: &[&str]) -> Result<&'s str, ConfigError> {
        let s = v.get_ref().as_str();
        if allowed.contains(&s) {
            Ok(s)
        } else {
            self.err(key, v.span(), format!("value \"{s}\" is not allowed: must be one of {}", allowed.join(", ")))
        }
    }

    pub fn interval(&self, key: &str, v: &Spanned<Pair>, unit: &str) -> Result<[f64; 2], ConfigError> {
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

    /// The (time, value) points of a program: at least one, finite, times
    /// >= 0 and not decreasing.
    pub fn points(&self, key: &str, v: &Spanned<Vec<Pair>>) -> Result<Vec<(f64, f64)>, ConfigError> {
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
        Ok(pts.iter().map(|Pair(p)| (p[0], p[1])).collect())
    }

    /// Refuse `v`, which applies only when `condition` holds.
    pub fn only_for<T>(&self, key: &str, v: &Option<Spanned<T>>, applies: bool, condition: &str) -> Result<(), ConfigError> {
        match v {
            Some(v) if !applies => self.err(key, v.span(), format!("is only for {condition}")),
            _ => Ok(()),
        }
    }
}

/// The dotted key a TOML or serde error at `span` is about, so that a type
/// error, an unknown or a missing key is named like a validation error
/// (`time.stage[1].steps`). Found from the document's own spans when it is
/// valid TOML; for a syntax error, from the `key =` on the error's line under
/// the last table header. Empty when there is no key to name (e.g. a stray
/// character outside any table).
fn key_of_error(text: &str, span: Range<usize>, message: &str) -> String {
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
    let (table, key) = key_on_line(text, line_of(text, span.start));
    match (missing, key.is_empty()) {
        (Some(field), _) => join(table, field),
        (None, false) => join(table, &key),
        (None, true) => table,
    }
}

/// For text that is not TOML: the table (`name` or `name[i]`) that line
/// `line_no` is under, and the `key =` on it (empty if none).
fn key_on_line(text: &str, line_no: usize) -> (String, String) {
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
    (table, key)
}

fn contains(span: Option<Range<usize>>, at: usize) -> bool {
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
