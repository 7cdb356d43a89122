//! The time series on disk: `timeseries.csv` (shortest round-trip numbers),
//! `timeseries.parquet` (typed, Snappy-compressed columns) or `timeseries.mcap` (Foxglove,
//! src/foxglove), with the agents and columns of `[output]`; and reading any of them back
//! into memory (for `skyform plot` and tests).

use crate::foxglove::McapSink;
use anyhow::{bail, Context, Result};
use parquet::basic::Compression;
use parquet::data_type::{BoolType, DoubleType, Int32Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use skyform::planner::apf::Obstacle;
use skyform::scenario::output::{column_name, is_flag, OutputFile, OutputFormat, COLUMNS};
use skyform::sim::{Observer, SimError, StepView};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

/// Rows per Parquet row group (≈ 40 MB of buffered columns at most).
const ROW_GROUP: usize = 131_072;

/// Appends `v` as the shortest text that reads back to the same f64: plain decimal in
/// [1e-3, 1e16), scientific outside (`1e-20`, not twenty zeros).
pub fn push_float(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    let a = v.abs();
    if a == 0.0 || (1e-3..1e16).contains(&a) || !a.is_finite() {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

enum Sink {
    Csv {
        out: BufWriter<fs::File>,
        line: String,
    },
    Parquet(Box<ParquetSink>),
    Mcap {
        sink: Option<Box<McapSink>>,
        values: Vec<f64>,
    },
}

struct ParquetSink {
    writer: Option<SerializedFileWriter<fs::File>>,
    t: Vec<f64>,
    agent: Vec<i32>,
    floats: Vec<Vec<f64>>,
    flags: Vec<Vec<bool>>,
}

/// Records every `every`-th step of the selected agents and columns.
pub struct Recorder {
    sink: Sink,
    every: u64,
    agents: Option<Vec<bool>>,
    cols: Vec<usize>,
    /// The sample's column values followed by its sensing values.
    values: Vec<f64>,
}

/// The time-series file name for a format.
pub fn file_name(format: OutputFormat) -> &'static str {
    match format {
        OutputFormat::Csv => "timeseries.csv",
        OutputFormat::Parquet => "timeseries.parquet",
        OutputFormat::Mcap => "timeseries.mcap",
    }
}

impl Recorder {
    /// Creates `dir/timeseries.{csv,parquet,mcap}` for `output`, one row per agent every
    /// `every` steps (the MCAP file also draws `obstacles`).
    pub fn create(
        dir: &Path,
        every: u64,
        output: &OutputFile,
        obstacles: &[Obstacle],
    ) -> Result<Self> {
        let path = dir.join(file_name(output.format));
        let cols = output.column_indices();
        if output.format == OutputFormat::Mcap {
            let names: Vec<&str> = cols.iter().map(|k| column_name(*k)).collect();
            let sink = McapSink::create(&path, &names, obstacles)?;
            return Ok(Self {
                sink: Sink::Mcap {
                    sink: Some(Box::new(sink)),
                    values: Vec::with_capacity(cols.len()),
                },
                every,
                agents: Self::mask(output),
                cols,
                values: Vec::new(),
            });
        }
        let f =
            fs::File::create(&path).with_context(|| format!("cannot create {}", path.display()))?;
        let agents = Self::mask(output);
        let sink = match output.format {
            OutputFormat::Csv => {
                let mut out = BufWriter::with_capacity(1 << 20, f);
                let mut header = String::from("t,agent");
                for k in &cols {
                    header.push(',');
                    header.push_str(column_name(*k));
                }
                writeln!(out, "{header}")
                    .with_context(|| format!("cannot write {}", path.display()))?;
                Sink::Csv {
                    out,
                    line: String::with_capacity(512),
                }
            }
            OutputFormat::Parquet => {
                let float_cols = cols.iter().filter(|k| !is_flag(**k));
                let mut schema =
                    String::from("message timeseries { REQUIRED DOUBLE t; REQUIRED INT32 agent;");
                for k in float_cols.clone() {
                    schema.push_str(&format!(" REQUIRED DOUBLE {};", column_name(*k)));
                }
                let flag_cols = cols.iter().filter(|k| is_flag(**k));
                for k in flag_cols.clone() {
                    schema.push_str(&format!(" REQUIRED BOOLEAN {};", column_name(*k)));
                }
                schema.push_str(" }");
                let schema = Arc::new(parquet::schema::parser::parse_message_type(&schema)?);
                // dictionaries pay off for the repeated t and agent, not for the signals
                let props = WriterProperties::builder()
                    .set_compression(Compression::SNAPPY)
                    .set_dictionary_enabled(false)
                    .set_column_dictionary_enabled("t".into(), true)
                    .set_column_dictionary_enabled("agent".into(), true)
                    .set_created_by(format!("skyform {}", env!("CARGO_PKG_VERSION")))
                    .build();
                let writer = SerializedFileWriter::new(f, schema, Arc::new(props))?;
                Sink::Parquet(Box::new(ParquetSink {
                    writer: Some(writer),
                    t: Vec::new(),
                    agent: Vec::new(),
                    floats: vec![Vec::new(); float_cols.count()],
                    flags: vec![Vec::new(); flag_cols.count()],
                }))
            }
            OutputFormat::Mcap => unreachable!("returned above"),
        };
        Ok(Self {
            sink,
            every,
            agents,
            cols,
            values: Vec::new(),
        })
    }

    /// Which agents `output.agents` records (None = all).
    fn mask(output: &OutputFile) -> Option<Vec<bool>> {
        output.agents.as_ref().map(|list| {
            let n = list.iter().max().map_or(0, |m| *m as usize + 1);
            let mut mask = vec![false; n];
            for a in list {
                mask[*a as usize] = true;
            }
            mask
        })
    }
}

impl ParquetSink {
    fn flush_group(&mut self) -> parquet::errors::Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let mut rg = w.next_row_group()?;
        let mut k = 0usize;
        while let Some(mut col) = rg.next_column()? {
            match k {
                0 => {
                    col.typed::<DoubleType>().write_batch(&self.t, None, None)?;
                }
                1 => {
                    col.typed::<Int32Type>()
                        .write_batch(&self.agent, None, None)?;
                }
                _ if k - 2 < self.floats.len() => {
                    col.typed::<DoubleType>()
                        .write_batch(&self.floats[k - 2], None, None)?;
                }
                _ => {
                    let j = k - 2 - self.floats.len();
                    col.typed::<BoolType>()
                        .write_batch(&self.flags[j], None, None)?;
                }
            }
            col.close()?;
            k += 1;
        }
        rg.close()?;
        self.t.clear();
        self.agent.clear();
        self.floats.iter_mut().for_each(Vec::clear);
        self.flags.iter_mut().for_each(Vec::clear);
        Ok(())
    }
}

fn io_err(e: impl std::error::Error + Send + Sync + 'static) -> SimError {
    SimError::Observer(Box::new(e))
}

impl Observer for Recorder {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if !step.step.is_multiple_of(self.every) {
            return Ok(());
        }
        let sensing = self.cols.iter().any(|k| *k >= COLUMNS.len());
        for s in step.samples {
            if let Some(mask) = &self.agents {
                if !mask.get(s.agent).copied().unwrap_or(false) {
                    continue;
                }
            }
            skyform::sim::columns::row(s, step.sensed.get(s.agent), sensing, &mut self.values);
            let v = &self.values;
            match &mut self.sink {
                Sink::Csv { out, line } => {
                    use std::fmt::Write as _;
                    line.clear();
                    push_float(line, step.t);
                    let _ = write!(line, ",{}", s.agent);
                    for k in &self.cols {
                        line.push(',');
                        if is_flag(*k) {
                            line.push(if v[*k] != 0.0 { '1' } else { '0' });
                        } else {
                            push_float(line, v[*k]);
                        }
                    }
                    line.push('\n');
                    out.write_all(line.as_bytes()).map_err(io_err)?;
                }
                Sink::Parquet(p) => {
                    p.t.push(step.t);
                    p.agent.push(s.agent as i32);
                    let (mut fi, mut bi) = (0, 0);
                    for k in &self.cols {
                        if is_flag(*k) {
                            p.flags[bi].push(v[*k] != 0.0);
                            bi += 1;
                        } else {
                            p.floats[fi].push(v[*k]);
                            fi += 1;
                        }
                    }
                    if p.t.len() >= ROW_GROUP {
                        p.flush_group().map_err(io_err)?;
                    }
                }
                Sink::Mcap { sink, values } => {
                    values.clear();
                    values.extend(self.cols.iter().map(|k| v[*k]));
                    if let Some(m) = sink.as_mut() {
                        m.frame(step.t, s.agent as u64, values)
                            .map_err(|e| SimError::Observer(e.into()))?;
                    }
                }
            }
        }
        Ok(())
    }

    fn finish(&mut self, _: &skyform::sim::Outcome) -> Result<(), SimError> {
        match &mut self.sink {
            Sink::Csv { out, .. } => out.flush().map_err(io_err),
            Sink::Parquet(p) => {
                p.flush_group().map_err(io_err)?;
                if let Some(w) = p.writer.take() {
                    w.close().map_err(io_err)?;
                }
                Ok(())
            }
            Sink::Mcap { sink, .. } => match sink.take() {
                Some(m) => m
                    .finish()
                    .map(|_| ())
                    .map_err(|e| SimError::Observer(e.into())),
                None => Ok(()),
            },
        }
    }
}

/// A time series read back: column names and one `Vec<f64>` per column (`t`, `agent`,
/// then the recorded columns; flags as 0/1).
pub struct Table {
    /// Column names in file order.
    pub names: Vec<String>,
    /// Column values.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// The column `name`, if recorded.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }
}

/// Reads `dir/timeseries.csv`, `.parquet` or `.mcap`, whichever exists (in that order).
pub fn read_dir(dir: &Path) -> Result<Table> {
    let csv = dir.join(file_name(OutputFormat::Csv));
    let pq = dir.join(file_name(OutputFormat::Parquet));
    let mcap = dir.join(file_name(OutputFormat::Mcap));
    if csv.exists() {
        read_csv(&csv)
    } else if pq.exists() {
        read_parquet(&pq)
    } else if mcap.exists() {
        crate::foxglove::read_mcap(&mcap)
    } else {
        bail!(
            "{} has no timeseries.csv, timeseries.parquet or timeseries.mcap",
            dir.display()
        )
    }
}

/// Reads a `timeseries.csv`.
pub fn read_csv(path: &Path) -> Result<Table> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let names: Vec<String> = r.headers()?.iter().map(String::from).collect();
    let mut columns = vec![Vec::new(); names.len()];
    for (line, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        for (k, f) in rec.iter().enumerate().take(names.len()) {
            let v: f64 = f.parse().with_context(|| {
                format!(
                    "{}: row {}, column {}: `{f}` is not a number",
                    path.display(),
                    line + 2,
                    names[k]
                )
            })?;
            columns[k].push(v);
        }
    }
    Ok(Table { names, columns })
}

/// Reads a `timeseries.parquet` (with the parquet crate's record reader).
pub fn read_parquet(path: &Path) -> Result<Table> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let f = fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let reader = SerializedFileReader::new(f)?;
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let mut columns = vec![Vec::new(); names.len()];
    for row in reader.get_row_iter(None)? {
        let row = row?;
        for (k, (_, field)) in row.get_column_iter().enumerate() {
            let v = match field {
                Field::Double(v) => *v,
                Field::Int(v) => f64::from(*v),
                Field::Bool(b) => f64::from(u8::from(*b)),
                other => bail!("{}: unexpected value {other:?}", path.display()),
            };
            columns[k].push(v);
        }
    }
    Ok(Table { names, columns })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_the_shortest_text_that_reads_back_exactly() {
        let cases: [(f64, &str); 7] = [
            (0.1, "0.1"),
            (1.0 / 3.0, "0.3333333333333333"),
            (1e-20, "1e-20"),
            (-2.5e-7, "-2.5e-7"),
            (12345.678, "12345.678"),
            (0.0, "0"),
            (1e300, "1e300"),
        ];
        for (v, want) in cases {
            let mut s = String::new();
            push_float(&mut s, v);
            assert_eq!(s, want);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }
}
