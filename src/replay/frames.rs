//! `timeseries.csv` of a run folder, streamed: every `stride`-th frame of P, A, ξ_d, ξ_r
//! kept as float32, each row checked (line, column, value in the message).

use anyhow::{anyhow, bail, Context, Result};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// The columns the page needs, in the order they are stored per agent.
pub(crate) const COLUMNS: [&str; 12] = [
    "x", "y", "z", "roll", "pitch", "yaw", "xd", "yd", "zd", "xr", "yr", "zr",
];

/// Whether the file ends with a newline (a file cut off mid-line does not).
pub(super) fn ends_with_newline(path: &Path) -> Result<bool> {
    let mut f =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let len = f.metadata()?.len();
    if len == 0 {
        return Ok(false);
    }
    f.seek(SeekFrom::Start(len - 1))?;
    let mut b = [0u8; 1];
    f.read_exact(&mut b)?;
    Ok(b[0] == b'\n')
}

pub(super) struct Frames {
    pub(super) t: Vec<f64>,
    /// P, A, ξ_d, ξ_r: frame-major, 3 per agent.
    pub(super) values: [Vec<f32>; 4],
    pub(super) recorded: usize,
    pub(super) cut_at_non_finite: bool,
}

/// Streams `timeseries.csv`, keeping every `stride`-th frame and the last one.
pub(super) fn read_csv(path: &Path, n: usize, stride: usize, diverged: bool) -> Result<Frames> {
    let name = path.display();
    let mut rdr = csv::ReaderBuilder::new()
        .from_path(path)
        .with_context(|| format!("cannot read {name}"))?;
    let header = rdr
        .headers()
        .with_context(|| format!("{name}: cannot read the header"))?
        .clone();
    let col = |c: &str| {
        header
            .iter()
            .position(|h| h == c)
            .ok_or_else(|| anyhow!("{name}: no column `{c}` (see docs/outputs.md)"))
    };
    let it = col("t")?;
    let ia = col("agent")?;
    let idx: Vec<usize> = COLUMNS.iter().map(|c| col(c)).collect::<Result<_>>()?;

    let mut out = Frames {
        t: Vec::new(),
        values: Default::default(),
        recorded: 0,
        cut_at_non_finite: false,
    };
    let mut scratch = vec![0f32; n * 12];
    let mut frame_t = f64::NAN;
    let mut next_agent = 0usize;
    let mut rec = csv::StringRecord::new();
    let mut line = 1u64;
    let keep = |out: &mut Frames, scratch: &[f32], t: f64| {
        out.t.push(t);
        for (q, v) in out.values.iter_mut().enumerate() {
            for a in scratch.chunks_exact(12) {
                v.extend_from_slice(&a[q * 3..q * 3 + 3]);
            }
        }
    };
    loop {
        match rdr.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => bail!("{name}: {e}"),
        }
        line += 1;
        let num = |i: usize| -> Result<f64> {
            let s = &rec[i];
            s.trim()
                .parse::<f64>()
                .map_err(|_| anyhow!("{name}:{line}: `{}` = `{s}` is not a number", &header[i]))
        };
        let t = num(it)?;
        let agent = num(ia)?;
        if !t.is_finite() {
            bail!("{name}:{line}: `t` = {t} is not finite");
        }
        if agent != agent.trunc() || agent < 0.0 || agent >= n as f64 {
            bail!(
                "{name}:{line}: `agent` = {agent} is out of range; allowed 0..{n} (summary.json has {n} agents)"
            );
        }
        let agent = agent as usize;
        if agent == 0 && next_agent == n {
            // the previous frame is complete
            if (out.recorded - 1).is_multiple_of(stride) {
                keep(&mut out, &scratch, frame_t);
            }
            if t <= frame_t {
                bail!("{name}:{line}: `t` = {t} does not increase (previous frame t = {frame_t})");
            }
            next_agent = 0;
        }
        if agent != next_agent {
            bail!(
                "{name}:{line}: expected agent {next_agent} at t = {frame_t}, found agent {agent}"
            );
        }
        if agent == 0 {
            frame_t = t;
            out.recorded += 1;
        } else if t != frame_t {
            bail!("{name}:{line}: agent {agent} has t = {t}, agent 0 of this frame t = {frame_t}");
        }
        let mut finite = true;
        for (c, &i) in idx.iter().enumerate() {
            let v = num(i)?;
            let f = v as f32;
            if !f.is_finite() {
                if !diverged {
                    bail!(
                        "{name}:{line}: `{}` = {v} is not finite (float32) in a completed run",
                        COLUMNS[c]
                    );
                }
                finite = false;
            }
            scratch[agent * 12 + c] = f;
        }
        if !finite {
            // a diverged run: show it up to the last finite frame
            out.recorded -= 1;
            out.cut_at_non_finite = true;
            next_agent = n;
            frame_t = out.t.last().copied().unwrap_or(f64::NAN);
            break;
        }
        next_agent += 1;
    }
    if out.recorded == 0 {
        bail!("{name} has no data rows");
    }
    if !out.cut_at_non_finite {
        if next_agent != n {
            bail!("{name} is truncated: its last frame (t = {frame_t} s) has {next_agent} of {n} agents");
        }
        // the last frame is always kept
        keep(&mut out, &scratch, frame_t);
    } else if out.t.is_empty() {
        bail!("{name}: the first frame already has non-finite values");
    }
    Ok(out)
}
