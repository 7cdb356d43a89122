//! Figures (plotters): stacked time-series panels (`panels`), the 3-D formation view
//! (`three_d`) and metric curves (`curves`), each written as PNG and SVG with the embedded
//! DejaVu font at a journal size: 170 mm (two columns) or 85 mm (one column) wide at
//! 300 dpi, no text smaller than 7 pt. Captions are not drawn into the images: each
//! figure's caption is listed in `figures.md` beside it (and in a paper's report.md).

pub(crate) mod curves;
pub mod labels;
pub(crate) mod legend;
mod panels;
mod three_d;
mod wireframe;

pub use curves::{save_curves, CurveSeries, Curves};
pub use panels::save;
pub use three_d::{save_3d, Path3};

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// One line of a panel.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Dashed (a reference line such as hover thrust) instead of solid.
    pub dashed: bool,
}

/// One panel (sub-plot) of a figure.
pub struct Panel {
    /// Panel caption.
    pub caption: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Draw |y| on a logarithmic axis (where a small steady error is the claim).
    pub log: bool,
}

/// A figure of vertically stacked panels sharing the x axis.
pub struct Figure {
    /// Caption (listed in `figures.md`, not drawn).
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// The panels.
    pub panels: Vec<Panel>,
}

/// The y tick labels each drawn panel got (for checks: never all the same).
pub type TickReport = Vec<(String, Vec<String>)>;

/// Colours of the compared controllers / agents.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Whether every panel of `fig` is identically zero (nothing to draw at all).
pub fn all_zero(fig: &Figure) -> bool {
    fig.panels.iter().all(panels::identically_zero)
}

/// Registers the embedded DejaVu font once; a failure is an error of every figure (the
/// text would be missing), never ignored.
pub fn fonts() -> Result<()> {
    static RESULT: OnceLock<Result<(), String>> = OnceLock::new();
    RESULT
        .get_or_init(|| {
            register("sans-serif", dejavu::sans::regular()).map_err(|e| format!("{e:#}"))
        })
        .clone()
        .map_err(|m| anyhow!("cannot draw figures: {m}"))
}

/// Registers `bytes` as the font `family`.
fn register(family: &'static str, bytes: &'static [u8]) -> Result<()> {
    plotters::style::register_font(family, FontStyle::Normal, bytes)
        .map_err(|_| anyhow!("the font for `{family}` could not be registered (not a font file)"))
}

/// An axis range over the finite values, padded 5 %; a constant signal gets a range of
/// ±5 % of its value (±1 around 0), so its ticks are never all the same label.
pub fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-9 || span == 0.0 {
        let pad = if scale > 0.0 { scale * 0.05 } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    let pad = span * 0.05;
    (lo - pad, hi + pad)
}

/// A tick label for `v` on an axis from `lo` to `hi` with about `n` ticks: enough
/// decimals that neighbouring ticks differ, no "-0", scientific for tiny or huge values.
pub fn tick_label(v: f64, lo: f64, hi: f64, n: usize) -> String {
    let step = ((hi - lo) / n.max(1) as f64).abs();
    let scale = lo.abs().max(hi.abs());
    let s = if scale >= 1e5 || (scale < 1e-3 && scale > 0.0) {
        let mag = scale.log10().floor();
        let digits = ((mag - step.log10().floor()).max(0.0) as usize).min(6);
        format!("{v:.digits$e}")
    } else {
        let decimals = if step > 0.0 {
            (-(step.log10().floor()) as i32).clamp(0, 9) as usize
        } else {
            2
        };
        format!("{v:.decimals$}")
    };
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| matches!(c, '0' | '.' | 'e')) => rest.to_string(),
        _ => s,
    }
}

/// A journal figure width.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// One column: 85 mm.
    Single,
    /// Two columns: 170 mm.
    Double,
}

/// Print resolution of the PNGs (dots per inch).
pub const DPI: f64 = 300.0;
/// Layout units per mm: the figures are laid out in units of 1/300 in × [`PNG_SCALE`]
/// (1004 units across 170 mm), drawn at [`PNG_SCALE`] px per unit in the PNG.
pub const UNITS_PER_MM: f64 = DPI / 25.4 / PNG_SCALE as f64;
/// PNG pixels per layout unit.
pub const PNG_SCALE: u32 = 2;
/// SVG coordinates per layout unit (finer than whole pixels).
pub const SVG_SCALE: u32 = 4;
/// Text drawn into an image uses no combining marks (the rasteriser draws `f̂` as `fˆ`):
/// checked by the tests of every figure kind.
pub fn drawable(text: &str) -> bool {
    !text.chars().any(|c| ('\u{0300}'..='\u{036f}').contains(&c))
}

impl Width {
    /// Millimetres across.
    pub fn mm(self) -> f64 {
        match self {
            Width::Single => 85.0,
            Width::Double => 170.0,
        }
    }

    /// Layout units across (1004 for 170 mm, 502 for 85 mm).
    pub fn units(self) -> u32 {
        (self.mm() * UNITS_PER_MM).round() as u32
    }
}

/// Draws one figure twice, as `DIR/STEM.png` at [`PNG_SCALE`] px per layout unit and as
/// `DIR/STEM.svg` at [`SVG_SCALE`] with its displayed size set in mm ([`size_svg`]):
/// `png_and_svg!(dir, stem, (w, h), |area, scale| draw(area, …, scale))` evaluates the
/// drawing expression once per backend with `area` the whole drawing area and `scale` its
/// scale, `?` on each result.
macro_rules! png_and_svg {
    ($dir:expr, $stem:expr, ($w:expr, $h:expr), |$area:ident, $scale:ident| $draw:expr) => {{
        use plotters::prelude::IntoDrawingArea as _;
        let (w, h): (u32, u32) = ($w, $h);
        let png = $dir.join(format!("{}.png", $stem));
        {
            let $scale = $crate::plot::PNG_SCALE;
            let $area = plotters::prelude::BitMapBackend::new(&png, (w * $scale, h * $scale))
                .into_drawing_area();
            $draw?;
        }
        let svg = $dir.join(format!("{}.svg", $stem));
        {
            let $scale = $crate::plot::SVG_SCALE;
            let $area = plotters::prelude::SVGBackend::new(&svg, (w * $scale, h * $scale))
                .into_drawing_area();
            $draw?;
        }
        $crate::plot::size_svg(&svg, w, h)?;
    }};
}
pub(crate) use png_and_svg;

/// Sets the SVG's displayed size in mm (its drawing keeps [`SVG_SCALE`] per unit).
pub(crate) fn size_svg(path: &Path, w: u32, h: u32) -> Result<()> {
    let text = std::fs::read_to_string(path)?;
    let (sw, sh) = (w * SVG_SCALE, h * SVG_SCALE);
    let old = format!("width=\"{sw}\" height=\"{sh}\" viewBox=\"0 0 {sw} {sh}\"");
    let mm = |u: u32| format!("{:.1}", f64::from(u) / UNITS_PER_MM);
    let new = format!(
        "width=\"{}mm\" height=\"{}mm\" viewBox=\"0 0 {sw} {sh}\"",
        mm(w),
        mm(h)
    );
    if !text.contains(&old) {
        return Err(anyhow!("{}: unexpected SVG header", path.display()));
    }
    std::fs::write(path, text.replacen(&old, &new, 1))?;
    Ok(())
}

/// Adds `stem`'s caption to `dir/figures.md` (created with a heading by the first figure).
pub fn caption(dir: &Path, stem: &str, text: &str) -> Result<()> {
    use std::io::Write as _;
    let path = dir.join("figures.md");
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?;
    if new {
        writeln!(
            f,
            "# Figures\n\nEach figure as PNG (300 dpi) and SVG; its caption:\n"
        )?;
    }
    writeln!(f, "- `{stem}`: {text}")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The smallest text size asked of plotters (layout units): it draws an em of size / 1.24
    /// (plotters-svg), 19 / 1.24 = 15.3 units = 2.59 mm = 7.4 pt.
    const MIN_TEXT: u32 = 19;

    /// Text sizes in points of `units` layout units.
    fn points(units: f64) -> f64 {
        units / UNITS_PER_MM / 25.4 * 72.0
    }

    #[test]
    fn journal_widths_are_85_and_170_mm_at_300_dpi_and_the_smallest_text_is_7_pt() {
        assert_eq!(Width::Double.units() * PNG_SCALE, 2008); // 170 mm × 300 / 25.4
        assert_eq!(Width::Single.units() * PNG_SCALE, 1004);
        let em = f64::from(MIN_TEXT) / 1.24;
        assert!(points(em) >= 7.0, "{}", points(em));
    }

    #[test]
    fn a_font_that_cannot_be_registered_is_an_error() {
        let e = register("skyform-test", b"not a font").expect_err("garbage is not a font");
        assert!(
            format!("{e:#}").contains("could not be registered"),
            "{e:#}"
        );
        assert!(fonts().is_ok(), "the embedded DejaVu font registers");
    }

    #[test]
    fn tick_labels_differ_and_never_read_minus_zero() {
        for (lo, hi) in [
            (-1e-4, 1e-4),
            (0.0, 0.02),
            (1.5, 1.5001),
            (-3.0, 250.0),
            (1e6, 2e6),
        ] {
            let labels: Vec<String> = (0..=8)
                .map(|k| tick_label(lo + (hi - lo) * k as f64 / 8.0, lo, hi, 8))
                .collect();
            let mut unique = labels.clone();
            unique.dedup();
            assert_eq!(unique.len(), labels.len(), "{lo}..{hi}: {labels:?}");
            assert!(labels
                .iter()
                .all(|l| !l.starts_with("-0") || l.len() > 2 && l != "-0.0"));
        }
        assert_eq!(tick_label(-0.0, -1.0, 1.0, 8), "0.0");
        assert_eq!(tick_label(-1e-17, -1.0, 1.0, 8), "0.0");
        let (lo, hi) = range([0.0, 0.0].into_iter());
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = range([3.0, 3.0].into_iter());
        assert!(hi - lo > 0.1);
    }
}
