//! Output: the atomic output directory and its manifest, JSON files, progress on stderr,
//! and the Ctrl-C flag.

mod atomic_dir;
mod interrupt;
mod manifest;
mod progress;

pub use atomic_dir::AtomicDir;
pub use interrupt::{install_interrupt_handler, interrupt_code, interrupted, Interrupt};
pub use manifest::add_to_manifest;
pub(crate) use progress::progress_mode;
pub use progress::{set_progress_mode, sweep_progress, Progress, ProgressMode};

use anyhow::{Context, Result};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `value` as pretty JSON with a trailing newline, streamed (a 100 000-agent
/// summary is hundreds of MB and is never held as one string).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let f = fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = BufWriter::with_capacity(1 << 20, f);
    serde_json::to_writer_pretty(&mut out, value)
        .with_context(|| format!("cannot write {}", path.display()))?;
    writeln!(out)
        .and_then(|_| out.flush())
        .with_context(|| format!("cannot write {}", path.display()))
}
