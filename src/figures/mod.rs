//! Figures: the paper's Fig. 3 (a)–(c) ([`fig3`]) and the plots of one plan
//! ([`plan_plots`]), drawn with plotters as SVG and PNG, each with the CSV of
//! the numbers it plots.
//!
//! Downstream of [`crate::plan::Plan`]: this module draws plans, it never makes one
//! (the sweep that makes them is the `figures` command of the binary). PNG text is
//! rasterised by plotters' `ab_glyph` backend from the bundled DejaVu Sans
//! (`assets/fonts/`, Bitstream Vera licence), so a machine without system
//! fonts or font libraries (fontconfig, freetype) renders it all the same;
//! SVG text is left to the viewer (`font-family="sans-serif"`).

pub mod fig3;
pub mod plan_plots;
pub mod sweep;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::plan::Plan;
use crate::util::write_atomic;

/// The font family every figure uses; `register_fonts` binds it (and the
/// other generic families) to the bundled DejaVu Sans.
pub const FONT: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font with plotters (once per process).
fn register_fonts() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        ["sans-serif", "serif", "monospace"]
            .iter()
            .all(|f| plotters::style::register_font(f, FontStyle::Normal, DEJAVU_SANS).is_ok())
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Internal(
            "the bundled font assets/fonts/DejaVuSans.ttf cannot be read".into(),
        ))
    }
}

/// A drawing failure. Every figure is drawn into memory, so only a font or
/// layout problem (a bug) can cause one.
impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for Error {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        Error::Internal(format!("drawing a figure: {e}"))
    }
}

/// Something that draws itself on any plotters backend (SVG or bitmap).
pub trait Draw {
    /// Pixel size of the figure.
    fn size(&self) -> (u32, u32);
    /// Draws on `root`, which is already filled white.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draws `fig` twice, as `DIR/NAME.svg` and `DIR/NAME.png` (each written
/// atomically), and returns both paths.
pub fn write_svg_png<F: Draw>(fig: &F, dir: &Path, name: &str) -> Result<Vec<PathBuf>> {
    register_fonts()?;
    let (w, h) = fig.size();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    let svg_path = dir.join(format!("{name}.svg"));
    write_atomic(&svg_path, svg.as_bytes())?;

    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    let png_path = dir.join(format!("{name}.png"));
    write_atomic(&png_path, &encode_png(&rgb, w, h)?)?;
    Ok(vec![svg_path, png_path])
}

/// 8-bit RGB pixels → PNG bytes.
fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| Error::Internal(format!("encoding a PNG: {e}"));
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(rgb).map_err(err)?;
    }
    Ok(bytes)
}

/// Writes CSV records (header first) to `path` atomically.
pub fn write_csv(path: &Path, records: &[Vec<String>]) -> Result<()> {
    Ok(write_atomic(path, csv_bytes(records)?.as_slice())?)
}

/// CSV records → bytes (RFC 4180 quoting by the csv crate).
pub fn csv_bytes(records: &[Vec<String>]) -> Result<Vec<u8>> {
    let err = |e: csv::Error| Error::Internal(format!("writing CSV: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in records {
        w.write_record(r).map_err(err)?;
    }
    w.into_inner()
        .map_err(|e| Error::Internal(format!("writing CSV: {e}")))
}

/// One curve of a figure: a plan, or the short reason it is missing.
#[derive(Debug, Clone)]
pub struct Run<'a> {
    /// The legend label (the scheme's name).
    pub label: String,
    /// The plan, or the short reason it is missing (legend and notes).
    pub plan: Result<&'a Plan, String>,
}

/// Colour of the `i`-th scheme (the same in every figure).
pub fn scheme_color(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(214, 39, 40),
        RGBColor(140, 86, 75),
    ];
    PALETTE[i % PALETTE.len()]
}

/// Grey of the "without sensing targets" trajectory.
pub const NO_TARGETS_COLOR: RGBColor = RGBColor(110, 110, 110);
/// Dark red of the notes about missing curves.
const NOTE_COLOR: RGBColor = RGBColor(160, 20, 20);

/// |v\[n\]| of every slot n = 1..N.
pub fn speeds(plan: &Plan) -> Vec<f64> {
    plan.slots
        .iter()
        .map(|s| s.velocity[0].hypot(s.velocity[1]))
        .collect()
}

/// q\[0\], …, q\[N\]: slot n starts at q\[n−1\] = `slots[n-1].position` and ends at
/// q\[n\] = q\[n−1\] + v\[n\]·δt (C8, erratum 7).
pub fn path_points(plan: &Plan) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = plan
        .slots
        .iter()
        .map(|s| (s.position[0], s.position[1]))
        .collect();
    if let Some(last) = plan.slots.last() {
        pts.push((
            last.position[0] + last.velocity[0] * plan.slot_s,
            last.position[1] + last.velocity[1] * plan.slot_s,
        ));
    }
    pts
}

/// Where the plan hovers to sense: q\[n−1\] of each sensing slot n.
pub fn hover_points(plan: &Plan) -> Vec<(f64, f64)> {
    plan.slots
        .iter()
        .filter(|s| s.sensing_target.is_some())
        .map(|s| (s.position[0], s.position[1]))
        .collect()
}

/// A number for a CSV cell or a file name: Rust's shortest round-trip form
/// (`0`, `2.5`, `-4`, `129.85100838400130`).
pub fn num(x: f64) -> String {
    format!("{x}")
}

/// Cuts `s` to at most `max` characters, with an ellipsis when cut.
fn shorten(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(max.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

/// Height in pixels of the notes under a figure (0 without notes).
const NOTE_LINE_PX: u32 = 18;
const MAX_NOTE_LINES: usize = 5;

fn notes_height(notes: &[String]) -> u32 {
    if notes.is_empty() {
        0
    } else {
        (notes.len().min(MAX_NOTE_LINES + 1) as u32) * NOTE_LINE_PX + 10
    }
}

/// Splits off the bottom of `root` for `notes` (why curves or points are
/// missing), writes them there and returns the area above for the chart.
fn with_notes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    notes: &[String],
) -> Result<DrawingArea<DB, Shift>> {
    if notes.is_empty() {
        return Ok(root.clone());
    }
    let (_, h) = root.dim_in_pixel();
    let (body, foot) = root.split_vertically(h.saturating_sub(notes_height(notes)));
    let style = TextStyle::from((FONT, 14)).color(&NOTE_COLOR);
    let mut lines: Vec<String> = notes
        .iter()
        .take(MAX_NOTE_LINES)
        .map(|n| shorten(n, 130))
        .collect();
    if notes.len() > MAX_NOTE_LINES {
        lines.push(format!(
            "… and {} more (see the notes on stderr)",
            notes.len() - MAX_NOTE_LINES
        ));
    }
    for (i, line) in lines.iter().enumerate() {
        foot.draw_text(line, &style, (12, 4 + i as i32 * NOTE_LINE_PX as i32))?;
    }
    Ok(body)
}

/// One series of a [`StepPanel`]: a value per slot, or why it is missing.
pub struct StepSeries {
    /// The legend label.
    pub label: String,
    /// The line colour.
    pub color: RGBColor,
    /// One value per slot n = 1..N, or why the series is missing.
    pub values: Result<Vec<f64>, String>,
}

/// A chart of per-slot values against time: slot n is drawn flat over
/// \[(n−1)δt, nδt\]. Used for Fig. 3(b) and the plan plots.
pub struct StepPanel {
    /// The caption.
    pub title: String,
    /// The y axis label.
    pub y_desc: String,
    /// The slot length δt, s.
    pub dt: f64,
    /// The series drawn.
    pub series: Vec<StepSeries>,
    /// A dashed reference level and its legend label.
    pub reference: Option<(f64, String)>,
    /// Highlighted slots (1-based) with their legend label: a marker on
    /// each of them in every series.
    pub marked: Option<(Vec<usize>, String)>,
    /// The y axis starts at 0 (else it spans the finite values; a value
    /// that is not finite, e.g. 0 W in dBm, sits on the bottom axis).
    pub from_zero: bool,
}

impl StepPanel {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        let n_max = self
            .series
            .iter()
            .filter_map(|s| s.values.as_ref().ok().map(Vec::len))
            .max()
            .unwrap_or(0);
        let t_max = (n_max as f64 * self.dt).max(self.dt);
        let (lo, hi) = self
            .series
            .iter()
            .filter_map(|s| s.values.as_ref().ok())
            .flatten()
            .copied()
            .chain(self.reference.iter().map(|r| r.0))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let (y0, y1) = if !lo.is_finite() {
            (0.0, 1.0)
        } else if self.from_zero {
            // Headroom above the data for the legend (upper right).
            (0.0, if hi > 0.0 { hi * 1.45 } else { 1.0 })
        } else {
            let span = (hi - lo).max(1.0);
            (lo - 0.1 * span, hi + 0.45 * span)
        };
        let clamp = |y: f64| if y.is_finite() { y } else { y0 };
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, y0..y1)?;
        draw_mesh(&mut chart, "time (s)", &self.y_desc)?;
        for s in &self.series {
            let color = s.color;
            match &s.values {
                Ok(v) => {
                    let pts = v.iter().enumerate().flat_map(|(i, &y)| {
                        [
                            (i as f64 * self.dt, clamp(y)),
                            ((i + 1) as f64 * self.dt, clamp(y)),
                        ]
                    });
                    chart
                        .draw_series(LineSeries::new(pts, color.stroke_width(2)))?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    if let Some((slots, _)) = &self.marked {
                        let marks = slots.iter().filter_map(|&n| {
                            let y = clamp(*v.get(n.checked_sub(1)?)?);
                            Some(Circle::new(
                                ((n as f64 - 0.5) * self.dt, y),
                                5,
                                color.filled(),
                            ))
                        });
                        chart.draw_series(marks)?;
                    }
                }
                Err(why) => {
                    legend_only(&mut chart, &format!("{}: missing ({why})", s.label), color)?
                }
            }
        }
        if let Some((slots, label)) = &self.marked {
            if !slots.is_empty() {
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                    .label(label.as_str())
                    .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
            }
        }
        if let Some((level, label)) = &self.reference {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, *level), (t_max, *level)],
                    8,
                    6,
                    BLACK.stroke_width(1),
                ))?
                .label(label.as_str())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// Every chart here: f64 × f64 data coordinates.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A tick label: `50`, `2.5`, `0.03` (no `50.0`, no float noise).
fn tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{:.0}", v.round())
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').to_string()
    }
}

/// Axes, tick labels and a grid of the major ticks only.
fn draw_mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    x_desc: &str,
    y_desc: &str,
) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .bold_line_style(RGBColor(215, 215, 215))
        .max_light_lines(0)
        .draw()?;
    Ok(())
}

/// The legend box at `pos`.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pos: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()?;
    Ok(())
}

/// A legend entry for a curve that is not drawn (a cross in its colour).
fn legend_only<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    label: &str,
    color: RGBColor,
) -> Result<()> {
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(label)
        .legend(move |(x, y)| Cross::new((x + 10, y), 5, color.stroke_width(2)));
    Ok(())
}
