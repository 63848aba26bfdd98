//! Where a field is in a scenario file: dotted paths ↔ line and column, and the nearest valid
//! name for a misspelt one.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// 1-based line and column of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.chars().count(), |nl| {
        before[nl + 1..].chars().count()
    }) + 1;
    (line, column)
}

/// The byte offset where `path` (e.g. `agents[3].params.m_u`) is written in `text`; when the
/// field itself is absent (a default), where its closest written ancestor is.
pub fn locate(text: &str, path: &str) -> Option<usize> {
    let root = DeTable::parse(text).ok()?;
    let mut best = None;
    let mut table: &DeTable<'_> = root.get_ref();
    for segment in path.split('.') {
        // `key[i][j]`: the key, then an index per nested array.
        let (key, indices) = segment
            .split_once('[')
            .map_or((segment, ""), |(k, rest)| (k, rest));
        let Some((k, v)) = table.iter().find(|(k, _)| k.get_ref() == key) else {
            break;
        };
        best = Some(k.span().start);
        let mut value: &Spanned<DeValue<'_>> = v;
        for index in indices.split('[').map(|i| i.trim_end_matches(']')) {
            if index.is_empty() {
                continue;
            }
            let item = match (value.get_ref(), index.parse::<usize>()) {
                (DeValue::Array(items), Ok(i)) => items.get(i),
                _ => None,
            };
            let Some(item) = item else { return best };
            best = Some(item.span().start);
            value = item;
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ => break,
        }
    }
    best
}

/// The dotted path of the key written at byte `offset` of `text` (the deepest key or array
/// element whose span contains it).
pub fn path_at(text: &str, offset: usize) -> Option<String> {
    // Containers' spans do not always cover their contents (arrays of tables), so every
    // child is searched and the last (deepest) match wins.
    fn walk_value(v: &Spanned<DeValue<'_>>, offset: usize, here: &str, out: &mut Option<String>) {
        match v.get_ref() {
            DeValue::Table(t) => {
                // An inline table's span covers it; a [header] table's may not.
                if v.span().contains(&offset) {
                    *out = Some(here.to_string());
                }
                walk(t, offset, here, out);
            }
            DeValue::Array(items) => {
                // A value that is an array where a number belongs is reported at its '['.
                if v.span().contains(&offset) {
                    *out = Some(here.to_string());
                }
                for (i, item) in items.iter().enumerate() {
                    let at = format!("{here}[{i}]");
                    if item.span().contains(&offset) {
                        *out = Some(at.clone());
                    }
                    walk_value(item, offset, &at, out);
                }
            }
            _ => {
                if v.span().contains(&offset) {
                    *out = Some(here.to_string());
                }
            }
        }
    }
    fn walk(table: &DeTable<'_>, offset: usize, prefix: &str, out: &mut Option<String>) {
        for (k, v) in table {
            let here = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            if k.span().contains(&offset) {
                *out = Some(here.clone());
            }
            walk_value(v, offset, &here, out);
        }
    }
    let root = DeTable::parse(text).ok()?;
    let mut out = None;
    walk(root.get_ref(), offset, "", &mut out);
    out
}

/// The path and offset of the first key named `key` whose path starts with `prefix` — for
/// errors whose position is imprecise (serde buffers internally tagged tables, so an unknown
/// field inside `[[agents]]` is reported at the array, not at the field).
pub fn find_key(text: &str, key: &str, prefix: &str) -> Option<(String, usize)> {
    fn walk_value(
        v: &Spanned<DeValue<'_>>,
        key: &str,
        prefix: &str,
        here: &str,
    ) -> Option<(String, usize)> {
        match v.get_ref() {
            DeValue::Table(t) => walk(t, key, prefix, here),
            DeValue::Array(items) => items
                .iter()
                .enumerate()
                .find_map(|(i, item)| walk_value(item, key, prefix, &format!("{here}[{i}]"))),
            _ => None,
        }
    }
    fn walk(table: &DeTable<'_>, key: &str, prefix: &str, path: &str) -> Option<(String, usize)> {
        table.iter().find_map(|(k, v)| {
            let here = if path.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{path}.{}", k.get_ref())
            };
            if k.get_ref() == key && here.starts_with(prefix) {
                Some((here, k.span().start))
            } else {
                walk_value(v, key, prefix, &here)
            }
        })
    }
    let root = DeTable::parse(text).ok()?;
    walk(root.get_ref(), key, prefix, "")
}

/// The value a serde type error complains about, from its message: `invalid type: string
/// "q", expected f64` names the string `q`, `invalid length 3, expected …` an array of three.
#[derive(Debug, Clone, PartialEq)]
enum Culprit {
    Str(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    Array(Option<usize>),
    Table,
}

impl Culprit {
    fn of(message: &str) -> Option<Self> {
        let quoted = |s: &str, open: char, close: char| {
            let s = s.strip_prefix(open)?;
            s.find(close).map(|end| s[..end].to_string())
        };
        if let Some(rest) = message.strip_prefix("invalid length ") {
            let n = rest
                .split(|c: char| !c.is_ascii_digit())
                .next()?
                .parse()
                .ok();
            return Some(Self::Array(n));
        }
        if let Some(rest) = message.strip_prefix("unknown variant ") {
            return quoted(rest, '`', '`').map(Self::Str);
        }
        let what = message
            .strip_prefix("invalid type: ")
            .or_else(|| message.strip_prefix("invalid value: "))?;
        if let Some(rest) = what.strip_prefix("string ") {
            // serde writes the string with Rust's Debug escaping.
            return quoted(rest, '"', '"').map(Self::Str);
        }
        if let Some(rest) = what.strip_prefix("integer ") {
            return quoted(rest, '`', '`')?.parse().ok().map(Self::Int);
        }
        if let Some(rest) = what.strip_prefix("floating point ") {
            return quoted(rest, '`', '`')?.parse().ok().map(Self::Float);
        }
        if let Some(rest) = what.strip_prefix("boolean ") {
            return quoted(rest, '`', '`')?.parse().ok().map(Self::Bool);
        }
        if what.starts_with("sequence") {
            return Some(Self::Array(None));
        }
        what.starts_with("map").then_some(Self::Table)
    }

    fn matches(&self, v: &DeValue<'_>) -> bool {
        match (self, v) {
            (Self::Str(s), DeValue::String(x)) => x.as_ref() == s,
            (Self::Int(i), DeValue::Integer(x)) => {
                i64::from_str_radix(&x.as_str().replace('_', ""), x.radix()).ok() == Some(*i)
            }
            (Self::Float(f), DeValue::Float(x)) => {
                x.as_str().replace('_', "").parse::<f64>().ok() == Some(*f)
            }
            (Self::Bool(b), DeValue::Boolean(x)) => b == x,
            (Self::Array(n), DeValue::Array(items)) => n.is_none_or(|n| items.len() == n),
            (Self::Table, DeValue::Table(_)) => true,
            _ => false,
        }
    }
}

/// The exact path and offset of the value a type error is about, for errors that serde
/// reports at an enclosing table: it buffers internally tagged tables (`[[agents]]`,
/// `[leader]`), so `position = [4.0, "q"]` in the fourth agent is reported at the first.
///
/// `coarse` is the path the error was reported at; the search covers its top-level key.
/// When that key holds an array, `probe(element)` says (by the error message it gives, if
/// any) which element really fails. Within the failing element, the first value that fits
/// the message (`string "q"`, `integer `5``, an array of the length complained about) is
/// the answer; a "missing field" error is the element itself.
pub fn refine(
    text: &str,
    coarse: &str,
    message: &str,
    probe: impl Fn(&str, &toml::Value) -> Option<String>,
) -> Option<(String, usize)> {
    fn search(v: &Spanned<DeValue<'_>>, culprit: &Culprit, here: &str) -> Option<(String, usize)> {
        if culprit.matches(v.get_ref()) {
            return Some((here.to_string(), v.span().start));
        }
        match v.get_ref() {
            DeValue::Table(t) => t.iter().find_map(|(k, v)| {
                let at = if here.is_empty() {
                    k.get_ref().to_string()
                } else {
                    format!("{here}.{}", k.get_ref())
                };
                search(v, culprit, &at)
            }),
            DeValue::Array(items) => items
                .iter()
                .enumerate()
                .find_map(|(i, item)| search(item, culprit, &format!("{here}[{i}]"))),
            _ => None,
        }
    }
    let top = coarse.split(['.', '[']).next().filter(|t| !t.is_empty())?;
    let root = DeTable::parse(text).ok()?;
    let (key, value) = root.get_ref().iter().find(|(k, _)| k.get_ref() == top)?;
    let (path, key_at, element) = match value.get_ref() {
        // The reported index may be wrong: ask each element.
        DeValue::Array(items)
            if items
                .iter()
                .all(|i| matches!(i.get_ref(), DeValue::Table(_))) =>
        {
            let plain: toml::Table = toml::from_str(text).ok()?;
            let elements = plain.get(top)?.as_array()?;
            let i = elements
                .iter()
                .position(|e| probe(top, e).is_some_and(|m| m == message))?;
            let item = items.get(i)?;
            (format!("{top}[{i}]"), item.span().start, item)
        }
        _ => {
            // Down the dotted path to the table the error was reported at.
            let (mut at, mut key_at, mut v) = (top.to_string(), key.span().start, value);
            for segment in coarse.split('.').skip(1) {
                let DeValue::Table(t) = v.get_ref() else {
                    return None;
                };
                let (k, next) = t.iter().find(|(k, _)| k.get_ref() == segment)?;
                at = format!("{at}.{segment}");
                key_at = k.span().start;
                v = next;
            }
            if !matches!(v.get_ref(), DeValue::Table(_)) {
                return None;
            }
            (at, key_at, v)
        }
    };
    if message.starts_with("missing field") {
        return Some((path, key_at));
    }
    let culprit = Culprit::of(message)?;
    match element.get_ref() {
        DeValue::Table(t) => t
            .iter()
            .find_map(|(k, v)| search(v, &culprit, &format!("{path}.{}", k.get_ref()))),
        _ => search(element, &culprit, &path),
    }
}

/// The name in serde's "unknown field `x`, …" message.
pub fn unknown_field(message: &str) -> Option<&str> {
    message
        .split_once("unknown field `")?
        .1
        .split_once('`')
        .map(|(name, _)| name)
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant"), the
/// candidate nearest to `x` by edit distance, when it is close enough to be a typo.
pub fn suggestion(message: &str) -> Option<String> {
    let unknown = ["unknown field `", "unknown variant `"]
        .iter()
        .find_map(|p| message.split_once(p))?
        .1;
    let (name, rest) = unknown.split_once('`')?;
    let candidates: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
    // A name that begins another (`heading` → `heading_deg`), or is part of one, is meant as
    // that one more often than a name a few edits away.
    if let Some(best) = candidates
        .iter()
        .filter(|c| c.starts_with(name) || (name.len() >= 3 && c.contains(name)))
        .min_by_key(|c| (!c.starts_with(name), c.len()))
    {
        return Some((*best).to_string());
    }
    let (best, distance) = candidates
        .iter()
        .map(|c| (*c, edit_distance(name, c)))
        .min_by_key(|&(c, d)| (d, c.len()))?;
    (distance <= name.len().max(3) / 2 + 1).then(|| best.to_string())
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[simulation]\nduration = 80.0\n\n[[agents]]\nname = \"a\"\n\n[[agents]]\nname = \"b\"\nparams = { m_u = -1.0 }\n";

    #[test]
    fn paths_and_positions() {
        let at = |p: &str| locate(TEXT, p).map(|o| line_column(TEXT, o));
        assert_eq!(at("simulation.duration"), Some((2, 1)));
        assert_eq!(at("agents[1].params.m_u"), Some((9, 12)));
        // Absent field: its agent's table.
        assert_eq!(
            at("agents[0].gain").map(|p| p.0),
            Some(4),
            "the agent's [[agents]] header"
        );
        assert_eq!(
            find_key(TEXT, "m_u", "agents").map(|(p, _)| p).as_deref(),
            Some("agents[1].params.m_u")
        );
        assert_eq!(
            unknown_field("unknown field `colour`, expected `name`"),
            Some("colour")
        );
        let offset = TEXT.find("m_u").unwrap();
        assert_eq!(
            path_at(TEXT, offset).as_deref(),
            Some("agents[1].params.m_u")
        );
    }

    #[test]
    fn suggestions() {
        let m = "unknown field `substep`, expected one of `duration`, `control_rate`, `substeps`, `seed`";
        assert_eq!(suggestion(m).as_deref(), Some("substeps"));
        assert_eq!(
            suggestion("unknown variant `imporved`, expected one of `improved`, `classic`, `none`")
                .as_deref(),
            Some("improved")
        );
        assert_eq!(suggestion("unknown field `zzzzzzzz`, expected `a`"), None);
        // A prefix wins over a shorter name a few edits away.
        let m = "unknown field `heading`, expected one of `kind`, `name`, `position`, `heading_deg`, `gain`";
        assert_eq!(suggestion(m).as_deref(), Some("heading_deg"));
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
