//! A `timeseries.mcap` read back into a [`Table`] (for `skyform plot` and tests): the
//! `skyform.Signals` messages hold every recorded column.

use super::SIGNALS_SCHEMA;
use crate::record::Table;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Reads the signals of an MCAP file skyform wrote, rows in file order (time, then agent).
pub fn read_mcap(path: &Path) -> Result<Table> {
    let name = path.display();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {name}"))?;
    let mut names: Option<Vec<String>> = None;
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).with_context(|| format!("{name}: not MCAP"))? {
        let m = m.with_context(|| format!("{name}: a damaged record"))?;
        if m.channel.schema.as_ref().map(|s| s.name.as_str()) != Some(SIGNALS_SCHEMA) {
            continue;
        }
        let cols = m
            .channel
            .metadata
            .get("columns")
            .with_context(|| format!("{name}: channel {} has no columns", m.channel.topic))?;
        let cols: Vec<String> = cols.split(',').map(String::from).collect();
        let names = names.get_or_insert_with(|| {
            columns = vec![Vec::new(); cols.len() + 2];
            cols.clone()
        });
        if *names != cols {
            bail!("{name}: channel {} records other columns", m.channel.topic);
        }
        let v: serde_json::Value = serde_json::from_slice(&m.data)
            .with_context(|| format!("{name}: message {} is not JSON", m.sequence))?;
        let get = |k: &str| match &v[k] {
            serde_json::Value::Null => Ok(f64::NAN),
            x => x
                .as_f64()
                .with_context(|| format!("{name}: {}: `{k}` is not a number", m.channel.topic)),
        };
        columns[0].push(get("t")?);
        columns[1].push(get("agent")?);
        for (k, c) in cols.iter().enumerate() {
            columns[k + 2].push(get(c)?);
        }
    }
    let Some(names) = names else {
        bail!("{name} has no {SIGNALS_SCHEMA} messages");
    };
    let mut all = vec!["t".to_string(), "agent".to_string()];
    all.extend(names);
    Ok(Table {
        names: all,
        columns,
    })
}
