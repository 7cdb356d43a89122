//! Legends drawn in their own area (beside or below the plot, so they hide no data).

use plotters::coord::Shift;
use plotters::prelude::*;

/// Units from one legend line to the next (19-unit text).
const LINE: i32 = 23;

/// How one legend entry's sample is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sample {
    /// A solid line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A line with the curves' marker of series `k` (circle, triangle, cross).
    Marker(usize),
}

/// One legend entry.
pub(crate) struct Entry {
    pub(crate) name: String,
    pub(crate) color: RGBColor,
    pub(crate) sample: Sample,
}

/// Draws `entries` top down from `top` (units), wrapping names at `chars` characters;
/// `k` is the backend's pixels per layout unit. Returns the units used.
pub(crate) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    top: i32,
    chars: usize,
    k: u32,
) -> Result<i32, DrawingAreaErrorKind<DB::ErrorType>> {
    let z = |v: i32| v * k as i32;
    let font = ("sans-serif", z(19)).into_font();
    let mut y = top;
    for e in entries {
        let c = e.color;
        let line = |a: i32, b: i32| {
            PathElement::new(vec![(z(a), z(y)), (z(b), z(y))], c.stroke_width(k * 2))
        };
        match e.sample {
            Sample::Dashed => {
                area.draw(&line(8, 16))?;
                area.draw(&line(22, 30))?;
            }
            Sample::Solid => area.draw(&line(8, 30))?,
            Sample::Marker(m) => {
                area.draw(&line(8, 36))?;
                let p = (z(22), z(y));
                match m % 3 {
                    0 => area.draw(&Circle::new(p, z(5), c.filled()))?,
                    1 => area.draw(&TriangleMarker::new(p, z(6), c.filled()))?,
                    _ => area.draw(&Cross::new(p, z(5), c.stroke_width(k * 2)))?,
                }
            }
        }
        let x = if matches!(e.sample, Sample::Marker(_)) {
            42
        } else {
            36
        };
        for l in wrap(&e.name, chars) {
            area.draw(&Text::new(l, (z(x), z(y - 10)), font.clone()))?;
            y += LINE;
        }
        y += 8;
    }
    Ok(y - top)
}

/// Splits `s` at spaces into lines of at most about `n` characters.
pub(crate) fn wrap(s: &str, n: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for w in s.split(' ') {
        if !line.is_empty() && line.chars().count() + w.chars().count() > n {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(w);
    }
    lines.push(line);
    lines
}

/// Units a legend of `entries` takes top to bottom (the same arithmetic as [`draw`]).
pub(crate) fn height(entries: &[Entry], chars: usize) -> i32 {
    entries
        .iter()
        .map(|e| LINE * wrap(&e.name, chars).len() as i32 + 8)
        .sum()
}
