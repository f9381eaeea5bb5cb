//! Every configuration file the stack reads goes through here, so each is refused the same way:
//! with its file, its line, the dotted field and the reason,
//! `data/lidar.toml: line 12, field `voxel_m`: 7 is outside 0.01..=5`.
//!
//! # How a config is written
//!
//! ```ignore
//! #[derive(serde::Deserialize, Default)]
//! #[serde(default, deny_unknown_fields)]
//! pub struct LidarConfig {
//!     /// Voxel edge, m (range [`Self::VOXEL_M`]; default 0.2).
//!     pub voxel_m: f32,
//! }
//!
//! impl LidarConfig {
//!     /// Range of [`Self::voxel_m`].
//!     pub const VOXEL_M: Range = Range::new(0.01, 5.0);
//! }
//!
//! impl Config for LidarConfig {
//!     const NAME: &'static str = "lidar config";
//!     fn check(&self, c: &mut Checks) {
//!         c.range("voxel_m", self.voxel_m, Self::VOXEL_M);
//!     }
//! }
//! ```
//!
//! The [`Config`] trait then gives `from_toml_str`, `from_file` and `validate`. A range is a
//! [`Range`] constant: the check uses it and the field's doc comment names it, so the number is
//! written once. A bound that depends on another field is the constant narrowed at the check
//! ([`Range::at_least`]), and the doc says so. Configs whose check needs more than the file (a
//! course is checked against the catalogue and the boat) call [`parse`] and
//! [`ConfigError::in_text`] themselves.
//!
//! # The rule on keys
//!
//! - **Unknown keys are refused**, in every file: every struct is `deny_unknown_fields`, so a
//!   misspelt key is an error at its line, never a value silently ignored.
//! - **A key may be left out exactly when its field has a default**, and the default is
//!   written down: the parameter files (lidar, dock, acoustic, helm, sensors, mission) are read
//!   over their embedded file, which equals `Default` (each crate's test holds them equal), so
//!   every table is `#[serde(default)]` and a file holds only what it changes; the description
//!   files (calib, vehicle, catalogue, course) describe a real thing that has no default, so
//!   their keys are required, save where the field's doc says what leaving it out means (no
//!   mooring, no faults, a zero offset). A group that is only meaningful whole is described too:
//!   an entry of a list (a dock's box), a PID's gains, a mission's `order`.
//!
//! Where a refusal is: parse errors carry a byte span, which [`KeyLines`] turns into a line and
//! the dotted path of the key there; a check names its field, and [`KeyLines`] finds that
//! field's line (or its closest ancestor's, for a value left at its default).

use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range as Span;
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// What went wrong with a config, beyond where.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The file could not be read.
    Read,
    /// Not TOML, an unknown or missing key, a value of the wrong type.
    Parse,
    /// A value out of its range, or values that do not fit together.
    Invalid,
}

/// A refused configuration: the file, the line and field when known, and why.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {}{reason}", place(*.line, .field.as_deref()))]
pub struct ConfigError {
    /// The file's path; for text without one, its embedded name or the config's name.
    pub file: String,
    /// 1-based line of the offending key or value.
    pub line: Option<usize>,
    /// Dotted field path, e.g. `tasks.navigation.gates[1].red`.
    pub field: Option<String>,
    /// Which stage refused it.
    pub kind: Kind,
    /// Why, in words.
    pub reason: String,
    /// The read error, for [`Kind::Read`].
    #[source]
    pub source: Option<std::io::Error>,
}

fn place(line: Option<usize>, field: Option<&str>) -> String {
    match (line, field) {
        (Some(l), Some(f)) => format!("line {l}, field `{f}`: "),
        (Some(l), None) => format!("line {l}: "),
        (None, Some(f)) => format!("field `{f}`: "),
        (None, None) => String::new(),
    }
}

impl ConfigError {
    /// `field` of `file` refused for `reason`, its line not yet known (see [`Self::in_text`]).
    pub fn invalid(file: &str, field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            file: file.to_owned(),
            line: None,
            field: Some(field.into()),
            kind: Kind::Invalid,
            reason: reason.into(),
            source: None,
        }
    }

    /// The error as found in `text`, the contents of `file`: the file named, and the line of
    /// the field (or of its closest ancestor) filled in.
    pub fn in_text(mut self, file: &str, text: &str) -> Self {
        file.clone_into(&mut self.file);
        if self.line.is_none() {
            self.line = self.field.as_deref().and_then(|f| KeyLines::new(text).line(f));
        }
        self
    }

    /// A TOML error of `text`, the contents of `file`, located.
    fn parse(file: &str, text: &str, e: &toml::de::Error) -> Self {
        let reason = e.message().trim().to_owned();
        let (line, field) = match e.span() {
            Some(span) => {
                let start = floor_char_boundary(text, span.start.min(text.len()));
                let (keys, line) = (KeyLines::new(text), line_of(text, start));
                let path = match keys.is_empty() {
                    true => field_at(text, start),
                    false => keys.path_at(start, line).map(str::to_owned),
                };
                (Some(line), path)
            }
            None => (None, None),
        };
        Self { file: file.to_owned(), line, field, kind: Kind::Parse, reason, source: None }
    }
}

/// The allowed values of a number: `lo..=hi`, or everything above 0 ([`Range::POSITIVE`]).
/// NaN and infinities are never allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    lo: f64,
    hi: f64,
    lo_open: bool,
}

impl Range {
    /// Finite and > 0.
    pub const POSITIVE: Range = Range::above(0.0);
    /// Finite and >= 0.
    pub const NON_NEGATIVE: Range = Range { lo: 0.0, hi: f64::INFINITY, lo_open: false };
    /// 0..=1, a share or a probability.
    pub const SHARE: Range = Range::new(0.0, 1.0);

    /// `lo..=hi`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi, lo_open: false }
    }

    /// Finite and > `lo`.
    pub const fn above(lo: f64) -> Self {
        Self { lo, hi: f64::INFINITY, lo_open: true }
    }

    /// `±limit`.
    pub const fn within(limit: f64) -> Self {
        Self::new(-limit, limit)
    }

    /// The range with its lower bound raised to `lo`, for a field bounded by another
    /// (`range_max_m` at least `range_min_m`).
    pub fn at_least(self, lo: f64) -> Self {
        if lo > self.lo || (lo == self.lo && self.lo_open) { Self { lo, lo_open: false, ..self } } else { self }
    }

    /// The range with its upper bound lowered to `hi`.
    pub fn at_most(self, hi: f64) -> Self {
        Self { hi: self.hi.min(hi), ..self }
    }

    /// Whether `v` is allowed.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (if self.lo_open { v > self.lo } else { v >= self.lo }) && v <= self.hi
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.hi.is_finite(), self.lo_open) {
            (true, _) => write!(f, "{}..={}", self.lo, self.hi),
            (false, true) => write!(f, "> {}", self.lo),
            (false, false) => write!(f, ">= {}", self.lo),
        }
    }
}

/// A number a [`Range`] can check, shown as written (`7`, not `7.0`; an `f32` without the
/// digits of its widening).
pub trait Value: Copy + fmt::Display {
    /// Whether `self` is in `r`.
    fn within(self, r: &Range) -> bool;
}

macro_rules! exact_values {
    ($($t:ty),*) => {$(
        impl Value for $t {
            fn within(self, r: &Range) -> bool {
                r.contains(self as f64)
            }
        }
    )*};
}
exact_values!(u8, u16, u32, u64, usize, i32, i64);

impl Value for f64 {
    fn within(self, r: &Range) -> bool {
        r.contains(self)
    }
}

impl Value for f32 {
    /// Compared in `f32`, so `0.01` in a file is not refused by a bound of `0.01`.
    fn within(self, r: &Range) -> bool {
        let narrow = |b: f64| if b.is_finite() { b as f32 as f64 } else { b };
        Range { lo: narrow(r.lo), hi: narrow(r.hi), ..*r }.contains(self as f64)
    }
}

/// Collects the first refusal of a config's [`Config::check`].
#[derive(Debug, Default)]
pub struct Checks {
    prefix: String,
    first: Option<(String, String)>,
}

impl Checks {
    /// Refuses `field` unless `v` is in `r`.
    pub fn range(&mut self, field: &str, v: impl Value, r: Range) {
        if !v.within(&r) {
            let reason = if r.hi.is_finite() { format!("{v} is outside {r}") } else { format!("{v} is not {r}") };
            self.refuse(field, reason);
        }
    }

    /// Refuses `field` for `reason` (only the first refusal is kept).
    pub fn refuse(&mut self, field: &str, reason: impl Into<String>) {
        if self.first.is_none() {
            let path = match (self.prefix.is_empty(), field.is_empty()) {
                (true, _) => field.to_owned(),
                (false, true) => self.prefix.clone(),
                (false, false) => format!("{}.{field}", self.prefix),
            };
            self.first = Some((path, reason.into()));
        }
    }

    /// Runs `f` with fields named under `table` (`cull` makes `range_min_m` `cull.range_min_m`).
    pub fn under(&mut self, table: &str, f: impl FnOnce(&mut Checks)) {
        let outer = self.prefix.clone();
        self.prefix = if outer.is_empty() { table.to_owned() } else { format!("{outer}.{table}") };
        f(self);
        self.prefix = outer;
    }

    /// A part's own check, whose error reads `field.path: reason` (the sensor models', the
    /// calibration's mounts): the path before the first `: ` is the field.
    pub fn message(&mut self, r: Result<(), String>) {
        if let Err(m) = r {
            match m.split_once(": ") {
                Some((field, reason)) if !field.contains(' ') => self.refuse(field, reason),
                _ => self.refuse("", m),
            }
        }
    }

    /// Whether nothing was refused yet.
    pub fn passed(&self) -> bool {
        self.first.is_none()
    }

    /// The first refusal, as an error of `file`.
    pub fn finish(self, file: &str) -> Result<(), ConfigError> {
        match self.first {
            None => Ok(()),
            Some((field, reason)) if field.is_empty() => {
                Err(ConfigError { field: None, ..ConfigError::invalid(file, "", reason) })
            }
            Some((field, reason)) => Err(ConfigError::invalid(file, field, reason)),
        }
    }
}

/// A configuration file's type: parsed by serde, then checked.
pub trait Config: DeserializeOwned {
    /// What text without a path is called in errors, e.g. `lidar config`.
    const NAME: &'static str;

    /// Refuses, through `c`, every value out of its range.
    fn check(&self, c: &mut Checks);

    /// Checks values built in code rather than read.
    fn validate(&self) -> Result<(), ConfigError> {
        checked(Self::NAME, |c| self.check(c))
    }

    /// Parses and checks `text`, called [`Self::NAME`] in errors.
    fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml_named(Self::NAME, text)
    }

    /// Parses and checks `text`, called `file` in errors (an embedded file's path).
    fn from_toml_named(file: &str, text: &str) -> Result<Self, ConfigError> {
        let value: Self = parse(file, text)?;
        let mut c = Checks::default();
        value.check(&mut c);
        c.finish(file).map_err(|e| e.in_text(file, text))?;
        Ok(value)
    }

    /// Reads, parses and checks a file.
    fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = read(path)?;
        Self::from_toml_named(&path.display().to_string(), &text)
    }
}

/// Runs a check on values built in code (a part of a config, say), refusals named `file`.
pub fn checked(file: &str, check: impl FnOnce(&mut Checks)) -> Result<(), ConfigError> {
    let mut c = Checks::default();
    check(&mut c);
    c.finish(file)
}

/// Parses `text`, called `file` in errors, without checking it.
pub fn parse<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::parse(file, text, &e))
}

/// For a config's tests: `text`'s refusal, when it is refused at `line` naming `field`.
pub fn refusal<T: Config>(text: &str, line: usize, field: &str) -> Result<ConfigError, String> {
    match T::from_toml_str(text) {
        Ok(_) => Err(format!("{text:?} was accepted")),
        Err(e) if e.line == Some(line) && e.field.as_deref() == Some(field) => Ok(e),
        Err(e) => Err(format!("{text:?}: wanted line {line}, field `{field}`; got {e}")),
    }
}

/// The text of the file at `path`.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.display().to_string(),
        line: None,
        field: None,
        kind: Kind::Read,
        reason: format!("cannot read: {e}"),
        source: Some(e),
    })
}

/// 1-based line of byte `offset`.
pub fn line_of(text: &str, offset: usize) -> usize {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    text[..offset].bytes().filter(|&b| b == b'\n').count() + 1
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn is_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// The key a value at `start` belongs to, read off the text: for an error [`KeyLines`] cannot
/// place (text that is not TOML). The key of the last `=` before it, else the key at `start`.
fn field_at(text: &str, start: usize) -> Option<String> {
    let here: String = text[start..].chars().take_while(|&c| is_key_char(c)).collect();
    let is_key = !here.is_empty() && text[start + here.len()..].trim_start().starts_with('=');
    let key: String = match text[..start].rfind('=') {
        Some(eq) if !is_key => {
            let b = text[..eq].trim_end();
            let k: Vec<char> = b.chars().rev().take_while(|&c| is_key_char(c)).collect();
            k.into_iter().rev().collect()
        }
        _ => here,
    };
    (!key.is_empty()).then_some(key)
}

/// Where one key path is in the text.
#[derive(Debug, Clone)]
struct Place {
    line: usize,
    key: Span<usize>,
    value: Span<usize>,
}

/// Every key path in a file (`a.b[2].c`) with its line and spans; array elements get their own
/// path (`a.b[2]`), at the element.
#[derive(Debug, Clone, Default)]
pub struct KeyLines(BTreeMap<String, Place>);

impl KeyLines {
    /// Walks `text`; an unparsable text gives an empty map (the typed parse reports the error).
    pub fn new(text: &str) -> Self {
        let mut map = BTreeMap::new();
        if let Ok(root) = DeTable::parse(text) {
            walk_table(text, "", root.get_ref(), &mut map);
        }
        Self(map)
    }

    /// Line of `path`, or of its closest ancestor that is in the file.
    pub fn line(&self, path: &str) -> Option<usize> {
        let mut p = path;
        loop {
            if let Some(place) = self.0.get(p) {
                return Some(place.line);
            }
            let cut = p.rfind(['.', '['])?;
            p = &p[..cut];
        }
    }

    /// Whether the text had no keys (or was not TOML).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The path whose key is at byte `offset` (an unknown key), else the innermost one whose
    /// value holds it (a bad value), else the deepest one on `line`, the offset's (a table's
    /// header, for a table missing a key).
    pub fn path_at(&self, offset: usize, line: usize) -> Option<&str> {
        let holds = |s: &Span<usize>| s.start <= offset && offset < s.end.max(s.start + 1);
        let deepest = |keep: &dyn Fn(&Place) -> bool| {
            self.0.iter().filter(|(_, pl)| keep(pl)).max_by_key(|(p, _)| p.len()).map(|(p, _)| p.as_str())
        };
        let inner = self.0.iter().filter(|(_, pl)| holds(&pl.value)).min_by_key(|(_, pl)| pl.value.len());
        deepest(&|pl| holds(&pl.key)).or(inner.map(|(p, _)| p.as_str())).or_else(|| deepest(&|pl| pl.line == line))
    }
}

fn walk_table(text: &str, prefix: &str, table: &DeTable<'_>, map: &mut BTreeMap<String, Place>) {
    for (k, v) in table.iter() {
        let path = if prefix.is_empty() { k.get_ref().to_string() } else { format!("{prefix}.{}", k.get_ref()) };
        map.insert(path.clone(), Place { line: line_of(text, k.span().start), key: k.span(), value: v.span() });
        walk_value(text, &path, v.get_ref(), map);
    }
}

fn walk_value(text: &str, path: &str, v: &DeValue<'_>, map: &mut BTreeMap<String, Place>) {
    match v {
        DeValue::Table(t) => walk_table(text, path, t, map),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{path}[{i}]");
                let span = item.span();
                map.insert(p.clone(), Place { line: line_of(text, span.start), key: span.clone(), value: span });
                walk_value(text, &p, item.get_ref(), map);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_lines_point_at_the_line_and_the_path() {
        let text = "a = 1\n[b]\nc = [1, 2]\n[[d]]\ne = \"x\"\n[[d]]\ne = \"y\"\n";
        let k = KeyLines::new(text);
        assert_eq!(k.line("a"), Some(1));
        assert_eq!(k.line("b.c"), Some(3));
        assert_eq!(k.line("d[1].e"), Some(7));
        assert_eq!(k.line("d[1].e.nothing[3]"), Some(7));
        assert_eq!(k.line("zzz"), None);
        assert_eq!(k.path_at(text.find("c =").unwrap(), 3), Some("b.c"));
        assert_eq!(k.path_at(text.find("\"y\"").unwrap(), 7), Some("d[1].e"));
        assert_eq!(field_at("x = { kind = \"a\", colour = \"q\" }", 27), Some("colour".into()));
        assert_eq!(field_at("order = [4]", 9), Some("order".into()));
        assert_eq!(field_at("a = 1\norder = [\"x\",\n 4]", 21), Some("order".into()));
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        v: f32,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Demo {
        n: u32,
        inner: Inner,
    }

    impl Config for Demo {
        const NAME: &'static str = "demo";
        fn check(&self, c: &mut Checks) {
            c.range("n", self.n, Range::new(1.0, 5.0));
            c.under("inner", |c| c.range("v", self.inner.v, Range::new(0.01, 5.0).at_least(f64::from(self.n) / 10.0)));
        }
    }

    #[test]
    fn refusals_name_the_file_line_and_field() {
        let e = Demo::from_toml_named("data/demo.toml", "n = 7\n[inner]\nv = 1.0\n").unwrap_err();
        assert_eq!(e.to_string(), "data/demo.toml: line 1, field `n`: 7 is outside 1..=5");
        assert_eq!((e.kind, e.line, e.field.as_deref()), (Kind::Invalid, Some(1), Some("n")));
        let e = Demo::from_toml_str("n = 3\n\n[inner]\nv = 0.2\n").unwrap_err();
        assert_eq!(e.to_string(), "demo: line 4, field `inner.v`: 0.2 is outside 0.3..=5");
        // An f32 at its bound is in range.
        assert!(Demo::from_toml_str("n = 1\n[inner]\nv = 0.1\n").is_ok());
        let e = Demo::from_toml_str("n = 1\n[inner]\nv = 1.0\nw = 2\n").unwrap_err();
        assert_eq!((e.kind, e.line, e.field.as_deref()), (Kind::Parse, Some(4), Some("inner.w")), "{e}");
        let e = Demo::from_toml_str("n = 1\n[inner]\nv = \"x\"\n").unwrap_err();
        assert_eq!((e.line, e.field.as_deref()), (Some(3), Some("inner.v")), "{e}");
        let e = Demo::from_toml_str("n = 1\n[inner]\n").unwrap_err();
        assert!(e.reason.contains("`v`") && e.line == Some(2) && e.field.as_deref() == Some("inner"), "{e}");
        let e = Demo::from_toml_str("n = = 1\n").unwrap_err();
        assert_eq!((e.kind, e.line), (Kind::Parse, Some(1)), "{e}");
        let e = Demo::from_file(Path::new("/nonexistent/demo.toml")).unwrap_err();
        assert!(e.kind == Kind::Read && e.to_string().starts_with("/nonexistent/demo.toml: cannot read"), "{e}");
        let e = Demo { n: 0, inner: Inner { v: 1.0 } }.validate().unwrap_err();
        assert_eq!(e.to_string(), "demo: field `n`: 0 is outside 1..=5");
    }

    #[test]
    fn ranges_show_and_hold_their_bounds() {
        assert_eq!(Range::new(0.01, 5.0).to_string(), "0.01..=5");
        assert_eq!(Range::POSITIVE.to_string(), "> 0");
        assert!(!Range::POSITIVE.contains(0.0) && Range::NON_NEGATIVE.contains(0.0));
        assert!(!Range::NON_NEGATIVE.contains(f64::INFINITY) && !Range::SHARE.contains(f64::NAN));
        assert_eq!(Range::POSITIVE.at_least(0.0), Range::NON_NEGATIVE);
        assert_eq!(Range::new(0.0, 300.0).at_least(3.0).to_string(), "3..=300");
        assert_eq!(Range::within(20.0).at_most(5.0).to_string(), "-20..=5");
        let mut c = Checks::default();
        c.message(Err("lidar.rate_hz: 0 is outside 1..=50".into()));
        c.range("later", 1.0, Range::POSITIVE.at_least(2.0));
        let e = c.finish("sensors").unwrap_err();
        assert_eq!((e.field.as_deref(), e.reason.as_str()), (Some("lidar.rate_hz"), "0 is outside 1..=50"));
    }
}
