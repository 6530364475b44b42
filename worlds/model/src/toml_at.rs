//! Where a key of a TOML file is, so that an error found after parsing (a number out of range,
//! a name that does not resolve) can name its line and column like a syntax error does.

use toml::de::{DeTable, DeValue};

/// One step of a path into a TOML document: a key of a table, or an element of an array.
#[derive(Clone, Copy, Debug)]
pub enum Key<'a> {
    /// A key of a table.
    Name(&'a str),
    /// An element of an array (of tables).
    Index(usize),
}

/// The line and column (from 1) where the value at `path` starts in `text`, or where the
/// deepest part of the path that exists starts (a missing key is reported at its table). `None`
/// if the text does not parse or the path's first step is missing.
pub fn locate(text: &str, path: &[Key<'_>]) -> Option<(usize, usize)> {
    let root = DeTable::parse(text).ok()?;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut array: Option<&[toml::Spanned<DeValue<'_>>]> = None;
    let mut found = None;
    for key in path {
        let value = match (*key, table, array) {
            (Key::Name(name), Some(t), _) => t.get(name),
            (Key::Index(i), _, Some(a)) => a.get(i),
            _ => None,
        };
        let Some(value) = value else { break };
        found = Some(value.span());
        (table, array) = match value.get_ref() {
            DeValue::Table(t) => (Some(t), None),
            DeValue::Array(a) => (None, Some(&a[..])),
            _ => (None, None),
        };
    }
    let before = text.get(..found?.start)?;
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    Some((line, column))
}

/// `message` prefixed with where `path` is in `text` (`line 3, column 5: ...`), if it is found.
pub fn at(text: &str, path: &[Key<'_>], message: impl std::fmt::Display) -> String {
    match locate(text, path) {
        Some((line, column)) => format!("line {line}, column {column}: {message}"),
        None => message.to_string(),
    }
}
