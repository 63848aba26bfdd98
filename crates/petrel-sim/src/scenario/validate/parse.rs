//! A file that does not parse: the error placed at its line and column, with the nearest
//! valid name for a misspelt one.

use crate::scenario::FieldError;
use crate::scenario::schema::AgentFile;
use serde::Deserialize;
use std::fmt::Write as _;

/// A TOML or schema error as a field error: the path of the key at the error's position, the
/// message without TOML's source snippet, and a suggestion for a misspelt name.
pub(in crate::scenario) fn parse_error(text: &str, e: &toml::de::Error) -> FieldError {
    let mut offset = e.span().map(|s| s.start);
    let mut path = offset
        .and_then(|o| crate::locate::path_at(text, o))
        .unwrap_or_default();
    let mut message = e.message().trim().to_string();
    // Inside internally tagged tables the reported position is the enclosing table: find the
    // misspelt key itself below it.
    if let Some(name) = crate::locate::unknown_field(&message) {
        let top = path.split(['.', '[']).next().unwrap_or_default();
        if let Some((p, o)) = crate::locate::find_key(text, name, top) {
            path = p;
            offset = Some(o);
        }
    }
    // Inside internally tagged tables a type error is reported at the first element of the
    // array or at the table: find the value it is about.
    if path.is_empty() {
        // Reported at a `[table]` header: that table.
        path = offset.map(|o| table_header(text, o)).unwrap_or_default();
    }
    if crate::locate::unknown_field(&message).is_none() {
        if let Some((p, o)) = crate::locate::refine(text, &path, &message, probe) {
            path = p;
            offset = Some(o);
        }
    }
    if let Some(s) = crate::locate::suggestion(&message) {
        let _ = write!(message, "; did you mean `{s}`?");
    }
    FieldError::new(&path, message).at(text, offset)
}

/// The dotted name of the `[table]` or `[[array]]` header on the line at byte `offset`, or "".
pub(super) fn table_header(text: &str, offset: usize) -> String {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or_default();
    line.trim_start()
        .trim_start_matches('[')
        .split(']')
        .next()
        .filter(|_| line.trim_start().starts_with('['))
        .map(|name| name.trim().to_string())
        .unwrap_or_default()
}

/// The error message deserialising one element of the array `top` gives, if any.
pub(super) fn probe(top: &str, element: &toml::Value) -> Option<String> {
    let message = |e: toml::de::Error| e.message().trim().to_string();
    match top {
        "agents" => AgentFile::deserialize(element.clone()).err().map(message),
        _ => None,
    }
}
