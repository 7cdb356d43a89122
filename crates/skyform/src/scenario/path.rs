//! Dotted field paths into a scenario's TOML, with `[i]` for array elements
//! (`disturbance[0].mean[1]`): what `--set` and `[[montecarlo.draws]]` address.

/// One step of a path: a table key or an array index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment<'a> {
    /// A key of a table.
    Key(&'a str),
    /// An element of an array.
    Index(usize),
}

/// Splits `a.b[2].c` into keys and indices.
pub fn segments(path: &str) -> Result<Vec<Segment<'_>>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return Err("is not a dotted key path (an empty key)".into());
        }
        out.push(Segment::Key(key));
        while let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']').ok_or("has an unclosed `[`")?;
            let i = r[..end]
                .parse::<usize>()
                .map_err(|_| format!("has a bad index `[{}]`", &r[..end]))?;
            out.push(Segment::Index(i));
            rest = &r[end + 1..];
        }
        if !rest.is_empty() {
            return Err(format!("has `{rest}` after an index"));
        }
    }
    Ok(out)
}

/// Whether `path` has an array index.
pub fn has_index(path: &str) -> bool {
    path.contains('[')
}

/// The value at `path` in `root`, which must exist.
pub fn lookup<'v>(root: &'v toml::Value, path: &str) -> Result<&'v toml::Value, String> {
    let mut v = root;
    for s in segments(path)? {
        v = match s {
            Segment::Key(k) => v.get(k),
            Segment::Index(i) => v.get(i),
        }
        .ok_or_else(|| missing(v, s))?;
    }
    Ok(v)
}

/// Why step `s` finds nothing in `v`.
fn missing(v: &toml::Value, s: Segment<'_>) -> String {
    match (s, v.as_array()) {
        (Segment::Key(k), _) => format!("names no field of the scenario (no `{k}`)"),
        (Segment::Index(i), Some(a)) => {
            format!("index [{i}] is past the end of an array of {}", a.len())
        }
        (Segment::Index(i), None) => format!("index [{i}] of something that is not an array"),
    }
}

/// The value at `path` in `root`, which must exist, to change it.
pub fn lookup_mut<'v>(
    root: &'v mut toml::Value,
    path: &str,
) -> Result<&'v mut toml::Value, String> {
    let mut v = root;
    for s in segments(path)? {
        v = step(v, s)?;
    }
    Ok(v)
}

fn step<'v>(v: &'v mut toml::Value, s: Segment<'_>) -> Result<&'v mut toml::Value, String> {
    let why = missing(v, s);
    match s {
        Segment::Key(k) => v.get_mut(k),
        Segment::Index(i) => v.get_mut(i),
    }
    .ok_or(why)
}

/// Sets `path` in `root` to `value`: every step up to the last array index must exist;
/// keys after it are created as tables, as a dotted `--set` creates them.
pub fn set(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    let segs = segments(path)?;
    let Some((last, head)) = segs.split_last() else {
        return Err("is not a dotted key path".into());
    };
    let mut v = root;
    for s in head {
        if let (Segment::Key(k), toml::Value::Table(t)) = (*s, &mut *v) {
            if !t.contains_key(k) {
                t.insert(k.to_string(), toml::Value::Table(toml::Table::new()));
            }
        }
        v = step(v, *s)?;
    }
    match (*last, v) {
        (Segment::Key(k), toml::Value::Table(t)) => {
            t.insert(k.to_string(), value);
            Ok(())
        }
        (Segment::Key(k), _) => Err(format!("cannot set `{k}`: its parent is not a table")),
        (Segment::Index(i), v) => {
            *step(v, Segment::Index(i))? = value;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_reach_array_elements_and_refuse_what_is_not_there() {
        let mut r: toml::Value =
            toml::from_str("[[disturbance]]\nmean = [1.0, 2.0, 3.0]\n").unwrap();
        set(&mut r, "disturbance[0].mean[1]", 5.0.into()).unwrap();
        assert_eq!(r["disturbance"][0]["mean"][1].as_float(), Some(5.0));
        set(&mut r, "disturbance[0].sigma", 2.0.into()).unwrap();
        assert_eq!(r["disturbance"][0]["sigma"].as_float(), Some(2.0));
        set(&mut r, "planner.c1", 2.0.into()).unwrap();
        assert_eq!(r["planner"]["c1"].as_float(), Some(2.0));
        let e = set(&mut r, "disturbance[1].mean", 1.0.into()).unwrap_err();
        assert!(e.contains("past the end of an array of 1"), "{e}");
        let e = set(&mut r, "planner.c1[0]", 1.0.into()).unwrap_err();
        assert!(e.contains("not an array"), "{e}");
        for bad in ["a..b", "a[x]", "a[1", "a[1]b"] {
            assert!(segments(bad).is_err(), "{bad}");
        }
        assert_eq!(
            segments("a.b[2][0]").unwrap(),
            [
                Segment::Key("a"),
                Segment::Key("b"),
                Segment::Index(2),
                Segment::Index(0)
            ]
        );
    }
}
