//! Maps a field path (`controller.position.eta1`, `obstacles[2].radius`) to the line and
//! column where the file writes it, using the TOML parser's spans.

use super::FieldError;
use toml::de::{DeTable, DeValue};

enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn steps(path: &str) -> Vec<Step<'_>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            out.push(Step::Key(key));
        }
        for idx in rest.split('[') {
            if let Ok(i) = idx.trim_end_matches(']').parse() {
                out.push(Step::Index(i));
            }
        }
    }
    out
}

/// Whether `table` (a variant's own table) writes `path` or a prefix of it.
pub(super) fn has_path(table: &toml::Table, path: &str) -> bool {
    let mut v: Option<&toml::Value> = None;
    for (k, s) in steps(path).iter().enumerate() {
        let next = match (v, s) {
            (None, Step::Key(key)) if k == 0 => table.get(*key),
            (Some(toml::Value::Table(t)), Step::Key(key)) => t.get(*key),
            (Some(toml::Value::Array(a)), Step::Index(i)) => a.get(*i),
            _ => None,
        };
        match next {
            Some(n) => v = Some(n),
            None => return k > 0,
        }
    }
    v.is_some()
}

/// Byte span of the deepest existing element along `path`.
fn span_of(root: &DeTable<'_>, path: &[Step<'_>]) -> Option<std::ops::Range<usize>> {
    let mut best = None;
    let mut cur: Option<&DeValue<'_>> = None;
    for (k, s) in path.iter().enumerate() {
        let found = match (cur, s) {
            (None, Step::Key(key)) if k == 0 => {
                root.iter().find(|(n, _)| n.get_ref().as_ref() == *key)
            }
            (Some(DeValue::Table(t)), Step::Key(key)) => {
                t.iter().find(|(n, _)| n.get_ref().as_ref() == *key)
            }
            (Some(DeValue::Array(a)), Step::Index(i)) => {
                let item = a.get(*i)?;
                best = Some(item.span());
                cur = Some(item.get_ref());
                continue;
            }
            _ => None,
        };
        let (name, value) = found?;
        best = Some(if matches!(value.get_ref(), DeValue::Table(_)) {
            name.span()
        } else {
            value.span()
        });
        cur = Some(value.get_ref());
    }
    best
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Fills in line and column of every error whose field is written in the file.
pub(super) fn attach_positions(text: &str, errors: &mut [FieldError]) {
    let Ok(doc) = DeTable::parse(text) else {
        return;
    };
    for e in errors.iter_mut().filter(|e| e.set_by.is_none()) {
        let path = match e.in_variant {
            Some(k) => format!("variants[{k}].{}", e.path),
            None => e.path.clone(),
        };
        if let Some(span) = span_of(doc.get_ref(), &steps(&path)) {
            let (l, c) = line_col(text, span.start);
            e.line = Some(l);
            e.column = Some(c);
        }
    }
}

impl super::ScenarioError {
    /// The error as the command line prints it after "invalid scenario": one line per
    /// problem, prefixed by `source` (the file name) and, when the file writes the field,
    /// its line and column; a problem caused by an override is blamed on the override,
    /// introduced by `setter` (the CLI says "command line").
    pub fn report(&self, source: &str, setter: &str) -> String {
        match self {
            super::ScenarioError::Syntax(m) => format!("{source}: {m}"),
            super::ScenarioError::Invalid(list) => list
                .iter()
                .map(|fe| {
                    let mut fe = fe.clone();
                    if let Some(set) = fe.set_by.take() {
                        format!("{setter} `{set}`: {fe}")
                    } else if let (Some(l), Some(c)) = (fe.line.take(), fe.column) {
                        format!("{source}:{l}:{c}: {fe}")
                    } else {
                        format!("{source}: {fe}")
                    }
                })
                .collect::<Vec<_>>()
                .join("\n"),
        }
    }
}
