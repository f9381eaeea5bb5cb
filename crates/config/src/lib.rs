//! Where things are in a TOML file, for every configuration file the stack reads: byte offsets
//! to line numbers, and the line of every key, so both parse errors and errors found after
//! parsing can say `line N` and name the field.
//!
//! Parse errors come from `toml::de::Error`, which carries a byte span; the field is the key
//! written before that span on its line (or the key at the span, for an unknown key). Semantic
//! errors carry a dotted field path (`tasks.navigation.gates[1].red`); [`KeyLines`] maps every
//! path in the file to the line of its key, found by walking `toml::de::DeTable`, which keeps spans.

use std::collections::BTreeMap;
use std::fmt;
use toml::de::{DeTable, DeValue};

/// A TOML file refused while parsing: where, which field, why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseFailure {
    /// 1-based line of the offending text, when the parser gave a span.
    pub line: Option<usize>,
    /// The key at or before the offending text on that line.
    pub field: Option<String>,
    /// The parser's message (without its source snippet).
    pub message: String,
}

impl fmt::Display for ParseFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.line, &self.field) {
            (Some(l), Some(k)) => write!(f, "line {l}, field `{k}`: {}", self.message),
            (Some(l), None) => write!(f, "line {l}: {}", self.message),
            _ => write!(f, "{}", self.message),
        }
    }
}

impl ParseFailure {
    /// Locates `e` in `text`.
    pub fn new(text: &str, e: &toml::de::Error) -> Self {
        let message = e.message().trim().to_owned();
        let Some(span) = e.span() else {
            return Self { line: None, field: None, message };
        };
        let start = floor_char_boundary(text, span.start.min(text.len()));
        Self { line: Some(line_of(text, start)), field: field_at(text, start), message }
    }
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

/// The key a value at `start` belongs to: the key of the last `=` before it (on its line, or
/// above it for an element of an array that spans lines), else the key that starts at `start`
/// (an unknown key's span points at the key itself).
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

/// The line of every key path in a file (`a.b[2].c`); array elements get their own path
/// (`a.b[2]`), the line where the element starts.
#[derive(Debug, Clone, Default)]
pub struct KeyLines(BTreeMap<String, usize>);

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
            if let Some(&l) = self.0.get(p) {
                return Some(l);
            }
            let cut = p.rfind(['.', '['])?;
            p = &p[..cut];
        }
    }
}

fn walk_table(text: &str, prefix: &str, table: &DeTable<'_>, map: &mut BTreeMap<String, usize>) {
    for (k, v) in table.iter() {
        let path = if prefix.is_empty() { k.get_ref().to_string() } else { format!("{prefix}.{}", k.get_ref()) };
        map.insert(path.clone(), line_of(text, k.span().start));
        walk_value(text, &path, v.get_ref(), map);
    }
}

fn walk_value(text: &str, path: &str, v: &DeValue<'_>, map: &mut BTreeMap<String, usize>) {
    match v {
        DeValue::Table(t) => walk_table(text, path, t, map),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{path}[{i}]");
                map.insert(p.clone(), line_of(text, item.span().start));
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
    fn key_lines_and_parse_failures_point_at_the_line() {
        let text = "a = 1\n[b]\nc = [1, 2]\n[[d]]\ne = \"x\"\n[[d]]\ne = \"y\"\n";
        let k = KeyLines::new(text);
        assert_eq!(k.line("a"), Some(1));
        assert_eq!(k.line("b.c"), Some(3));
        assert_eq!(k.line("d[1].e"), Some(7));
        assert_eq!(k.line("d[1].e.nothing[3]"), Some(7));
        assert_eq!(k.line("zzz"), None);
        let e = toml::from_str::<toml::Table>("a = 1\nb = = 2\n").unwrap_err();
        let f = ParseFailure::new("a = 1\nb = = 2\n", &e);
        assert_eq!(f.line, Some(2));
        assert_eq!(field_at("x = { kind = \"a\", colour = \"q\" }", 27), Some("colour".into()));
        assert_eq!(field_at("x = { kolour = \"q\" }", 6), Some("kolour".into()));
        // An array's element, on the key's line or below it: the array's key.
        assert_eq!(field_at("order = [4]", 9), Some("order".into()));
        assert_eq!(field_at("a = 1\norder = [\"x\",\n 4]", 21), Some("order".into()));
    }
}
