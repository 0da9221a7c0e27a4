//! Mutations of a TOML table (by key path) and of raw bytes, each with a description that
//! reproduces it.

use proptest::sample::Index;
use toml::{Table, Value};

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// A path from the root table, e.g. `path.segment[1].radius`.
pub type KeyPath = Vec<Step>;

/// `path.segment[1].radius`.
pub fn path_text(path: &[Step]) -> String {
    let mut out = String::new();
    for step in path {
        match step {
            Step::Key(k) if out.is_empty() => out += k,
            Step::Key(k) => out += &format!(".{k}"),
            Step::Index(i) => out += &format!("[{i}]"),
        }
    }
    out
}

/// The last key of a path (`radius` for `path.segment[1].radius`, `nodes` for `sensors.nodes[0]`).
pub fn key_name(path: &[Step]) -> String {
    path.iter()
        .rev()
        .find_map(|s| match s {
            Step::Key(k) => Some(k.clone()),
            Step::Index(_) => None,
        })
        .unwrap_or_default()
}

/// Parse a path written as `a.b[1].c`.
pub fn parse_path(text: &str) -> KeyPath {
    let mut path = Vec::new();
    for part in text.split('.') {
        let (key, indices) = part.split_once('[').map_or((part, ""), |(k, rest)| (k, rest));
        path.push(Step::Key(key.to_string()));
        for index in indices.split('[').filter(|s| !s.is_empty()) {
            path.push(Step::Index(index.trim_end_matches(']').parse().expect("index in a path")));
        }
    }
    path
}

/// Every path in `table` (tables, arrays, their entries and leaves), depth first.
pub fn all_paths(table: &Table) -> Vec<KeyPath> {
    fn walk(value: &Value, path: &mut KeyPath, out: &mut Vec<KeyPath>) {
        out.push(path.clone());
        match value {
            Value::Table(t) => {
                for (k, v) in t {
                    path.push(Step::Key(k.clone()));
                    walk(v, path, out);
                    path.pop();
                }
            }
            Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    path.push(Step::Index(i));
                    walk(v, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for (k, v) in table {
        walk(v, &mut vec![Step::Key(k.clone())], &mut out);
    }
    out
}

/// The value at `path`.
pub fn get<'a>(table: &'a Table, path: &[Step]) -> Option<&'a Value> {
    let (Step::Key(first), rest) = path.split_first()? else { return None };
    let mut value = table.get(first)?;
    for step in rest {
        value = match (step, value) {
            (Step::Key(k), Value::Table(t)) => t.get(k)?,
            (Step::Index(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(value)
}

fn get_mut<'a>(table: &'a mut Table, path: &[Step]) -> Option<&'a mut Value> {
    let (Step::Key(first), rest) = path.split_first()? else { return None };
    let mut value = table.get_mut(first)?;
    for step in rest {
        value = match (step, value) {
            (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(value)
}

/// A change of one key.
#[derive(Clone, Debug)]
pub enum Edit {
    /// Remove the key, table or array entry.
    Delete(KeyPath),
    /// Set (or add) the key to a value.
    Set(KeyPath, Value),
}

impl Edit {
    pub fn set(path: &str, value: impl Into<Value>) -> Edit {
        Edit::Set(parse_path(path), value.into())
    }

    pub fn path(&self) -> &KeyPath {
        match self {
            Edit::Delete(p) | Edit::Set(p, _) => p,
        }
    }

    /// Apply to `table`; whether the path's parent existed.
    pub fn apply(&self, table: &mut Table) -> bool {
        let path = self.path();
        let Some((last, parent)) = path.split_last() else { return false };
        let parent: Option<&mut Value> = if parent.is_empty() { None } else { get_mut(table, parent) };
        match (parent, last, self) {
            (None, Step::Key(k), Edit::Delete(_)) if path.len() == 1 => table.remove(k).is_some(),
            (None, Step::Key(k), Edit::Set(_, v)) if path.len() == 1 => {
                table.insert(k.clone(), v.clone());
                true
            }
            (Some(Value::Table(t)), Step::Key(k), Edit::Delete(_)) => t.remove(k).is_some(),
            (Some(Value::Table(t)), Step::Key(k), Edit::Set(_, v)) => {
                t.insert(k.clone(), v.clone());
                true
            }
            (Some(Value::Array(a)), Step::Index(i), Edit::Delete(_)) if *i < a.len() => {
                a.remove(*i);
                true
            }
            (Some(Value::Array(a)), Step::Index(i), Edit::Set(_, v)) => {
                if *i < a.len() {
                    a[*i] = v.clone();
                } else {
                    a.push(v.clone());
                }
                true
            }
            _ => false,
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Edit::Delete(p) => format!("delete {}", path_text(p)),
            Edit::Set(p, v) => format!("{} = {}", path_text(p), value_text(v)),
        }
    }
}

/// A value as TOML text on one line (tables inline).
pub fn value_text(value: &Value) -> String {
    match value {
        Value::Table(t) => {
            let items: Vec<_> = t.iter().map(|(k, v)| format!("{k} = {}", value_text(v))).collect();
            format!("{{{}}}", items.join(", "))
        }
        Value::Array(a) => format!("[{}]", a.iter().map(value_text).collect::<Vec<_>>().join(", ")),
        Value::Float(x) => format!("{x:e}"),
        other => other.to_string(),
    }
}

/// `table` with `edits` applied, as TOML text (`None` if it cannot be written).
pub fn mutated_text(table: &Table, edits: &[Edit]) -> Option<String> {
    let mut table = table.clone();
    for edit in edits {
        edit.apply(&mut table);
    }
    toml::to_string(&table).ok()
}

/// One byte-level change; positions are [`Index`]es into the current bytes.
#[derive(Clone, Debug)]
pub enum ByteEdit {
    Flip { at: Index, bit: u8 },
    Insert { at: Index, byte: u8 },
    Delete { at: Index, len: usize },
    Truncate { at: Index },
    Append(Vec<u8>),
    NonUtf8 { at: Index },
}

impl ByteEdit {
    /// Apply to `bytes`, saying what was done at which offset.
    pub fn apply(&self, bytes: &mut Vec<u8>) -> String {
        let at =
            |i: &Index, extra: usize| if bytes.is_empty() && extra == 0 { 0 } else { i.index(bytes.len() + extra) };
        match self {
            ByteEdit::Flip { at: i, bit } if !bytes.is_empty() => {
                let k = at(i, 0);
                let old = bytes[k];
                bytes[k] ^= 1 << (bit % 8);
                format!("flip bit {} at {k} ({old:#04x} -> {:#04x})", bit % 8, bytes[k])
            }
            ByteEdit::Flip { .. } => "flip in empty".to_string(),
            ByteEdit::Insert { at: i, byte } => {
                let k = at(i, 1);
                bytes.insert(k, *byte);
                format!("insert {byte:#04x} at {k}")
            }
            ByteEdit::Delete { at: i, len } if !bytes.is_empty() => {
                let k = at(i, 0);
                let end = (k + len).min(bytes.len());
                bytes.drain(k..end);
                format!("delete {k}..{end}")
            }
            ByteEdit::Delete { .. } => "delete in empty".to_string(),
            ByteEdit::Truncate { at: i } => {
                let k = at(i, 1);
                bytes.truncate(k);
                format!("truncate at {k}")
            }
            ByteEdit::Append(garbage) => {
                bytes.extend_from_slice(garbage);
                format!("append {:?}", String::from_utf8_lossy(garbage))
            }
            ByteEdit::NonUtf8 { at: i } => {
                let k = at(i, 1);
                bytes.splice(k..k, [0xff, 0xfe, 0xc3, 0x28]);
                format!("insert ff fe c3 28 at {k}")
            }
        }
    }
}

/// The first line that differs between `old` and `new`, as `line N: `old` -> `new``.
pub fn first_changed_line(old: &[u8], new: &[u8]) -> String {
    let (old, new) = (String::from_utf8_lossy(old), String::from_utf8_lossy(new));
    let (a, b): (Vec<_>, Vec<_>) = (old.lines().collect(), new.lines().collect());
    for i in 0..a.len().max(b.len()) {
        let (x, y) = (a.get(i).copied().unwrap_or("(none)"), b.get(i).copied().unwrap_or("(none)"));
        if x != y {
            return format!("line {}: `{}` -> `{}`", i + 1, super::shorten(x, 60), super::shorten(y, 60));
        }
    }
    "no line changed".to_string()
}
