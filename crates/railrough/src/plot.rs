//! Figures: line plots and heatmaps, written as SVG or PNG by the file name's extension.
//!
//! Text is drawn with the DejaVu Sans font embedded in the binary (the `dejavu` crate,
//! registered with plotters' `ab_glyph` backend), so PNG output needs no system fonts and
//! looks the same on every machine. SVG files name the `sans-serif` family and leave the
//! rendering to the viewer.

use crate::error::{anyhow, bail, Context as _, Error};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

/// Size of every figure, pixels (PNG) or SVG user units.
const SIZE: (u32, u32) = (1000, 640);

/// Colour-blind-safe palette (Okabe & Ito 2008), picked by [`Series::colour`] modulo its
/// length.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(dead_code)] // Dashed and markers are for the commands that compare spectra.
pub enum LineStyle {
    /// A continuous line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A filled circle at each point, no line.
    Markers,
}

/// One named curve of a line plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry; an empty name leaves the series out of the legend.
    pub name: String,
    /// (x, y) points in data units; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: LineStyle,
    /// Index into the palette (taken modulo its length).
    pub colour: usize,
}

/// A labelled vertical line at `x` (data units), e.g. a resonance frequency.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Position, x data units.
    pub x: f64,
    /// Text drawn beside the line.
    pub label: String,
}

/// A line plot: axes labels (with units), series, optional vertical markers.
#[derive(Debug, Clone)]
pub struct PlotSpec {
    /// Title above the plot.
    pub title: String,
    /// X axis label, with its unit.
    pub x_label: String,
    /// Y axis label, with its unit.
    pub y_label: String,
    /// Logarithmic x axis (all x must then be positive).
    pub log_x: bool,
    /// The curves.
    pub series: Vec<Series>,
    /// Vertical lines.
    pub markers: Vec<Marker>,
}

/// A heatmap on a grid of cells: columns along x (for example sections along the track),
/// rows of categories along y (for example one-third-octave bands), colour = value.
#[derive(Debug, Clone)]
#[allow(dead_code)] // Used by the roughness map.
pub struct HeatmapSpec {
    /// Title above the plot.
    pub title: String,
    /// X axis label, with its unit (for example "position along track (m)").
    pub x_label: String,
    /// Y axis label (for example "wavelength band (m)").
    pub y_label: String,
    /// Colour bar label, with its unit (for example "level (dB re 1 um)").
    pub value_label: String,
    /// Column edges in x data units, increasing; one more than the number of columns.
    pub x_edges: Vec<f64>,
    /// Row labels, bottom row first.
    pub y_labels: Vec<String>,
    /// values[row][column]; NaN marks a missing cell (drawn in the grey of its kind).
    pub values: Vec<Vec<f64>>,
    /// Colour range (low, high) in value units; `None` uses the finite minimum and maximum
    /// (with `diverging`, the largest magnitude on both sides of 0).
    pub range: Option<(f64, f64)>,
    /// A diverging colour scale centred on 0 (blue below, white at 0, red above), for
    /// values that are differences from a limit; otherwise viridis.
    pub diverging: bool,
    /// Why a missing cell is missing: `missing_kind[row][column]` indexes
    /// `missing_kinds` (read only where the value is NaN; empty: every missing cell is of
    /// the first kind).
    pub missing_kind: Vec<Vec<usize>>,
    /// Legend of the missing cells: (label, grey level 0-255) per kind, drawn below the
    /// colour bar, outside the plot area; empty: one unlabelled light grey.
    pub missing_kinds: Vec<(String, u8)>,
}

/// Output format chosen from the file name.
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format, Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => bail!(
            "{}: unsupported figure format; the file name must end in .svg or .png",
            path.display()
        ),
    }
}

/// Registers the embedded font once; plotters looks fonts up by family name.
fn register_fonts() -> Result<(), Error> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
            && plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold())
                .is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("the embedded DejaVu font could not be loaded")
    }
}

/// Runs `draw` on an SVG or PNG drawing area for `path`, then writes the file: drawn to a
/// temporary file in the same folder and renamed over `path` when complete, so that an
/// interrupted run never leaves a truncated or empty figure under the final name.
fn render(
    path: &Path,
    size: (u32, u32),
    draw_svg: impl FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), Error>,
    draw_png: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), Error>,
) -> Result<(), Error> {
    register_fonts()?;
    let what = || format!("cannot write the figure {}", path.display());
    let format = format_of(path)?;
    let tmp = crate::output::temp_path_for(path)?;
    match format {
        Format::Svg => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            draw_svg(root.clone()).with_context(what)?;
            root.present()
                .map_err(|e| anyhow!("{e}"))
                .with_context(what)?;
        }
        Format::Png => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            draw_png(root.clone()).with_context(what)?;
            root.present()
                .map_err(|e| anyhow!("{e}"))
                .with_context(what)?;
        }
    }
    crate::output::persist_temp(tmp, path)
}

/// Writes a line plot to `path` (.svg or .png).
///
/// A plot whose x axis is a wavelength (its label names one, as every spectrum figure's
/// "Wavelength (m)" does) is drawn by [`wavelength_plot`], so that every spectrum runs the
/// same way whichever function its caller chose.
///
/// # Errors
/// An unsupported extension, a series with no finite point, non-positive x on a log axis,
/// or a file that cannot be written.
pub fn line_plot(path: &Path, spec: &PlotSpec) -> Result<(), Error> {
    if is_wavelength_axis(&spec.x_label) {
        return wavelength_plot(path, spec);
    }
    let (x_range, y_range) = data_ranges(spec)?;
    let layout = Layout::of(spec)?;
    render(
        path,
        layout.size,
        |root| draw_line_plot(root, spec, &layout, x_range, y_range).map(drop),
        |root| draw_line_plot(root, spec, &layout, x_range, y_range).map(drop),
    )
}

/// Whether an x axis label names a wavelength (case-insensitive).
fn is_wavelength_axis(x_label: &str) -> bool {
    x_label.to_lowercase().contains("wavelength")
}

/// Writes the numbers of a line plot as a CSV table to `path` (atomically): a header
/// `series,X_COLUMN,Y_COLUMN` (the column names carry their units, e.g. `wavelength_m`,
/// `level_db`), then one row per finite point of every named series, in drawing order
/// (unnamed series repeat a named one as markers and are left out), then one row per
/// vertical marker (`marker: LABEL`, its x, no y). Numbers are written in Rust's shortest
/// round-trip form, so they read back as exactly the values plotted.
///
/// # Errors
/// A file that cannot be written.
pub fn write_line_csv(
    path: &Path,
    spec: &PlotSpec,
    x_column: &str,
    y_column: &str,
) -> Result<(), Error> {
    crate::output::write_file(path, "figure table", |w| {
        writeln!(w, "series,{x_column},{y_column}")?;
        for s in spec.series.iter().filter(|s| !s.name.is_empty()) {
            let name = crate::table::csv_text(&s.name);
            for (x, y) in s
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
            {
                writeln!(w, "{name},{x},{y}")?;
            }
        }
        for m in spec.markers.iter().filter(|m| m.x.is_finite()) {
            let name = crate::table::csv_text(&format!("marker: {}", m.label));
            writeln!(w, "{name},{},", m.x)?;
        }
        Ok(())
    })
}

/// Writes a heatmap with a colour bar to `path` (.svg or .png).
///
/// # Errors
/// Inconsistent dimensions, no finite value, an empty colour range, an unsupported
/// extension, or a file that cannot be written.
#[allow(dead_code)] // Used by the roughness map.
pub fn heatmap(path: &Path, spec: &HeatmapSpec) -> Result<(), Error> {
    let nx = spec.x_edges.len().saturating_sub(1);
    let ny = spec.y_labels.len();
    if nx == 0 || ny == 0 {
        bail!("heatmap needs at least one column and one row");
    }
    if spec.x_edges.iter().any(|x| !x.is_finite()) || spec.x_edges.windows(2).any(|w| w[1] <= w[0])
    {
        bail!("heatmap column edges must be finite and increasing");
    }
    if spec.values.len() != ny || spec.values.iter().any(|r| r.len() != nx) {
        bail!("heatmap values must have {ny} rows of {nx} columns");
    }
    let range = match spec.range {
        Some(r) => r,
        None => {
            let finite = spec.values.iter().flatten().filter(|v| v.is_finite());
            let lo = finite.clone().copied().fold(f64::INFINITY, f64::min);
            let hi = finite.copied().fold(f64::NEG_INFINITY, f64::max);
            if !lo.is_finite() {
                bail!("heatmap has no finite value to draw");
            }
            if spec.diverging {
                let m = lo.abs().max(hi.abs()).max(1.0);
                (-m, m)
            } else if hi > lo {
                (lo, hi)
            } else {
                (lo - 1.0, hi + 1.0)
            }
        }
    };
    if !(range.0.is_finite() && range.1.is_finite() && range.1 > range.0) {
        bail!(
            "heatmap colour range {} to {} must be finite and increasing",
            range.0,
            range.1
        );
    }
    render(
        path,
        SIZE,
        |root| draw_heatmap(root, spec, range),
        |root| draw_heatmap(root, spec, range),
    )
}

type Range2 = ((f64, f64), (f64, f64));

/// Axis ranges covering all finite points (and markers), with a 5 % margin in y.
fn data_ranges(spec: &PlotSpec) -> Result<Range2, Error> {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &spec.series {
        let mut any = false;
        for &(px, py) in &s.points {
            if !(px.is_finite() && py.is_finite()) {
                continue;
            }
            if spec.log_x && px <= 0.0 {
                bail!(
                    "series '{}' has x = {px} on a logarithmic axis; x must be positive",
                    s.name
                );
            }
            any = true;
            x = (x.0.min(px), x.1.max(px));
            y = (y.0.min(py), y.1.max(py));
        }
        if !any {
            bail!("series '{}' has no finite point to plot", s.name);
        }
    }
    if spec.series.is_empty() {
        bail!("a plot needs at least one series");
    }
    if x.1 <= x.0 {
        x = if spec.log_x {
            (x.0 / 2.0, x.0 * 2.0)
        } else {
            (x.0 - 1.0, x.0 + 1.0)
        };
    }
    let pad = if y.1 > y.0 { 0.05 * (y.1 - y.0) } else { 1.0 };
    Ok((x, (y.0 - pad, y.1 + pad)))
}

/// Tick label: integers without a decimal point, other values with up to 4 significant
/// digits and no trailing zeros (so a log axis reads 10, 100, 1000, 0.1).
fn tick_label(v: &f64) -> String {
    let v = *v;
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if (v - v.round()).abs() < 1e-9 * v.abs().max(1.0) && v.abs() < 1e7 {
        return format!("{}", v.round());
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn font(size: u32) -> FontDesc<'static> {
    ("sans-serif", size).into_font()
}

fn colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// A pixel rectangle, `x0 <= x < x1`, `y0 <= y < y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

#[cfg(test)]
impl Rect {
    fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    fn contains(&self, o: &Rect) -> bool {
        self.x0 <= o.x0 && o.x1 <= self.x1 && self.y0 <= o.y0 && o.y1 <= self.y1
    }
}

/// Legend text size, px.
const LEGEND_FONT_PX: u32 = 16;
/// Height of one legend row, px.
const LEGEND_ROW_PX: i32 = 24;
/// Padding inside the legend box, px.
const LEGEND_PAD_PX: i32 = 10;
/// Width of the line or marker sample in front of a legend entry, px, and the gap after it.
const LEGEND_SAMPLE_PX: i32 = 28;
const LEGEND_SAMPLE_GAP_PX: i32 = 8;
/// Top of the legend box, px: level with the top of the plotting area (the caption and the
/// chart margin above it).
const LEGEND_TOP_PX: i32 = 60;
/// Space right of the legend box, px.
const LEGEND_RIGHT_MARGIN_PX: i32 = 20;

/// A legend entry: the series' name, style and palette index.
type LegendEntry = (String, LineStyle, usize);

/// Where a line plot's parts go: the chart (axes, plotting area, labels) keeps the left
/// [`SIZE`] of the canvas, and the legend, when any series is named, is a box to the right
/// of it, outside the plotting area, so that no legend ever covers a curve; the canvas is
/// widened (and made taller when the legend needs it) to hold it.
#[derive(Debug, Clone)]
struct Layout {
    /// Canvas size, px.
    size: (u32, u32),
    /// Width of the chart's part of the canvas, px (its height is the canvas height).
    chart_width: u32,
    /// The legend box and its entries (name, style, palette index), in series order.
    legend: Option<(Rect, Vec<LegendEntry>)>,
}

impl Layout {
    fn of(spec: &PlotSpec) -> Result<Layout, Error> {
        register_fonts()?;
        let entries: Vec<LegendEntry> = spec
            .series
            .iter()
            .filter(|s| !s.name.is_empty())
            .map(|s| (s.name.clone(), s.style, s.colour))
            .collect();
        if entries.is_empty() {
            return Ok(Layout {
                size: SIZE,
                chart_width: SIZE.0,
                legend: None,
            });
        }
        let text_px = entries
            .iter()
            .map(|(name, _, _)| legend_text_width(name))
            .max()
            .unwrap_or(0);
        let box_w = 2 * LEGEND_PAD_PX + LEGEND_SAMPLE_PX + LEGEND_SAMPLE_GAP_PX + text_px;
        let box_h = 2 * LEGEND_PAD_PX + LEGEND_ROW_PX * entries.len() as i32;
        let x0 = SIZE.0 as i32;
        let rect = Rect {
            x0,
            y0: LEGEND_TOP_PX,
            x1: x0 + box_w,
            y1: LEGEND_TOP_PX + box_h,
        };
        let size = (
            (rect.x1 + LEGEND_RIGHT_MARGIN_PX) as u32,
            SIZE.1.max((rect.y1 + LEGEND_RIGHT_MARGIN_PX) as u32),
        );
        Ok(Layout {
            size,
            chart_width: SIZE.0,
            legend: Some((rect, entries)),
        })
    }
}

/// Width of a legend entry's text, px: as the embedded font sets it plus 10 %, for an SVG
/// viewer whose sans-serif font runs wider (a generous 0.6 em per character if the font
/// cannot measure it).
fn legend_text_width(text: &str) -> i32 {
    font(LEGEND_FONT_PX)
        .box_size(text)
        .map(|(w, _)| (1.1 * w as f64).ceil() as i32)
        .unwrap_or_else(|_| (text.chars().count() as f64 * 0.6 * LEGEND_FONT_PX as f64) as i32)
}

/// The pixel rectangle of a chart's plotting area (inside the axes).
fn plotting_rect<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
    chart: &ChartContext<'_, DB, CT>,
) -> Rect {
    let (x, y) = chart.plotting_area().get_pixel_range();
    Rect {
        x0: x.start,
        y0: y.start,
        x1: x.end,
        y1: y.end,
    }
}

/// Draws the legend box of `layout` (if any) on the canvas `root`.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
) -> Result<(), Error> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    let Some((r, entries)) = &layout.legend else {
        return Ok(());
    };
    root.draw(&Rectangle::new(
        [(r.x0, r.y0), (r.x1, r.y1)],
        WHITE.filled(),
    ))
    .map_err(err)?;
    root.draw(&Rectangle::new(
        [(r.x0, r.y0), (r.x1, r.y1)],
        RGBColor(160, 160, 160).stroke_width(1),
    ))
    .map_err(err)?;
    let text = font(LEGEND_FONT_PX)
        .into_text_style(root)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (name, style, index)) in entries.iter().enumerate() {
        let y = r.y0 + LEGEND_PAD_PX + LEGEND_ROW_PX * i as i32 + LEGEND_ROW_PX / 2;
        let x = r.x0 + LEGEND_PAD_PX;
        let c = colour(*index);
        let line = c.stroke_width(2);
        match style {
            LineStyle::Solid => root
                .draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_SAMPLE_PX, y)],
                    line,
                ))
                .map_err(err)?,
            LineStyle::Dashed => {
                for (a, b) in [(0, 8), (12, 20), (24, LEGEND_SAMPLE_PX)] {
                    root.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], line))
                        .map_err(err)?;
                }
            }
            LineStyle::Markers => root
                .draw(&Circle::new((x + LEGEND_SAMPLE_PX / 2, y), 3, c.filled()))
                .map_err(err)?,
        }
        root.draw(&Text::new(
            name.clone(),
            (x + LEGEND_SAMPLE_PX + LEGEND_SAMPLE_GAP_PX, y),
            text.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Draws a line plot on `root` laid out as `layout`; returns the plotting area's pixels.
fn draw_line_plot<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    spec: &PlotSpec,
    layout: &Layout,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Rect, Error> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(err)?;
    let (area, _) = root.split_horizontally(layout.chart_width);
    let mut builder = ChartBuilder::on(&area);
    builder
        .caption(&spec.title, font(26))
        .margin(20)
        .x_label_area_size(56)
        .y_label_area_size(80);
    let plotted = if spec.log_x {
        let chart = builder
            .build_cartesian_2d((x.0..x.1).log_scale(), y.0..y.1)
            .map_err(err)?;
        finish_line_plot(chart, spec, y)?
    } else {
        let chart = builder
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(err)?;
        finish_line_plot(chart, spec, y)?
    };
    draw_legend(&root, layout)?;
    Ok(plotted)
}

/// Draws a line plot's series and its vertical markers (dashed, labelled at the top;
/// markers at non-finite positions are left out).
fn draw_overlays<'a, DB, X>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    spec: &PlotSpec,
    y: (f64, f64),
) -> Result<(), Error>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    draw_series(chart, &spec.series)?;

    let marker_colour = RGBColor(120, 120, 120);
    for m in &spec.markers {
        if !m.x.is_finite() {
            continue;
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, y.0), (m.x, y.1)],
                6,
                4,
                marker_colour.stroke_width(1),
            ))
            .map_err(err)?;
        // Label just inside the top of the plot, to the right of the line (pixel offset).
        let label = EmptyElement::at((m.x, y.1))
            + Text::new(
                m.label.clone(),
                (6, 8),
                font(16).color(&RGBColor(60, 60, 60)),
            );
        chart.draw_series(std::iter::once(label)).map_err(err)?;
    }
    Ok(())
}

/// Draws every series of a line plot (solid, dashed or markers, finite points only).
fn draw_series<'a, DB, X>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    series: &[Series],
) -> Result<(), Error>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    for s in series {
        let c = colour(s.colour);
        let pts = s
            .points
            .iter()
            .copied()
            .filter(|(a, b)| a.is_finite() && b.is_finite());
        let stroke = c.stroke_width(2);
        match s.style {
            LineStyle::Solid => {
                chart
                    .draw_series(LineSeries::new(pts, stroke))
                    .map_err(err)?;
            }
            LineStyle::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, stroke))
                    .map_err(err)?;
            }
            LineStyle::Markers => {
                chart
                    .draw_series(pts.map(|p| Circle::new(p, 3, c.filled())))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

fn finish_line_plot<'a, DB, X>(
    mut chart: ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    spec: &PlotSpec,
    y: (f64, f64),
) -> Result<Rect, Error>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    chart
        .configure_mesh()
        .x_desc(&spec.x_label)
        .y_desc(&spec.y_label)
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .label_style(font(16))
        .axis_desc_style(font(19))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(err)?;

    draw_overlays(&mut chart, spec, y)?;
    Ok(plotting_rect(&chart))
}

fn draw_heatmap<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    spec: &HeatmapSpec,
    range: (f64, f64),
) -> Result<(), Error> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(SIZE.0 - 150);
    let nx = spec.x_edges.len() - 1;
    let ny = spec.y_labels.len();
    let x0 = spec.x_edges[0];
    let x1 = spec.x_edges[nx];

    let mut chart = ChartBuilder::on(&main)
        .caption(&spec.title, font(26))
        .margin(20)
        .x_label_area_size(56)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, 0.0..ny as f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&spec.x_label)
        .y_desc(&spec.y_label)
        .x_label_formatter(&tick_label)
        .y_labels(0)
        .label_style(font(15))
        .axis_desc_style(font(19))
        .draw()
        .map_err(err)?;
    // Row labels at the row centres, drawn by hand: the mesh's tick positions are "nice"
    // numbers, not row centres. Every k-th row is labelled so that at most 40 labels show.
    let step = ny.div_ceil(40);
    let label_style = font(15)
        .into_text_style(&main)
        .pos(Pos::new(HPos::Right, VPos::Center));
    for (iy, label) in spec.y_labels.iter().enumerate().step_by(step) {
        let (px, py) = chart.backend_coord(&(x0, iy as f64 + 0.5));
        main.draw(&Text::new(label.clone(), (px - 8, py), label_style.clone()))
            .map_err(err)?;
    }

    let greys: Vec<RGBColor> = if spec.missing_kinds.is_empty() {
        vec![RGBColor(225, 225, 225)]
    } else {
        spec.missing_kinds
            .iter()
            .map(|(_, g)| RGBColor(*g, *g, *g))
            .collect()
    };
    let kind = |ix: usize, iy: usize| {
        spec.missing_kind
            .get(iy)
            .and_then(|r| r.get(ix))
            .copied()
            .unwrap_or(0)
            .min(greys.len() - 1)
    };
    let fill = |v: f64| {
        if spec.diverging {
            diverging_colour(v, range)
        } else {
            level_colour(v, range)
        }
    };
    let cells = (0..ny).flat_map(|iy| (0..nx).map(move |ix| (ix, iy)));
    chart
        .draw_series(cells.map(|(ix, iy)| {
            let v = spec.values[iy][ix];
            let style = if v.is_finite() {
                fill(v).filled()
            } else {
                greys[kind(ix, iy)].filled()
            };
            Rectangle::new(
                [
                    (spec.x_edges[ix], iy as f64),
                    (spec.x_edges[ix + 1], iy as f64 + 1.0),
                ],
                style,
            )
        }))
        .map_err(err)?;

    // Colour bar: a column of thin rectangles with its own value axis.
    // The legend of missing cells sits below the colour bar, outside the plot area.
    let legend_rows = spec.missing_kinds.len() as u32;
    let mut bar_chart = ChartBuilder::on(&bar)
        .margin_top(50)
        .margin_bottom(76 + 22 * legend_rows)
        .margin_right(10)
        .y_label_area_size(0)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, range.0..range.1)
        .map_err(err)?;
    bar_chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&spec.value_label)
        .y_label_formatter(&tick_label)
        .label_style(font(15))
        .axis_desc_style(font(17))
        .draw()
        .map_err(err)?;
    let steps = 200;
    let dv = (range.1 - range.0) / steps as f64;
    bar_chart
        .draw_series((0..steps).map(|i| {
            let v = range.0 + (i as f64 + 0.5) * dv;
            Rectangle::new(
                [
                    (0.0, range.0 + i as f64 * dv),
                    (1.0, range.0 + (i + 1) as f64 * dv),
                ],
                fill(v).filled(),
            )
        }))
        .map_err(err)?;
    let (_, bar_h) = bar.dim_in_pixel();
    let text = font(13).into_text_style(&bar);
    for (i, ((label, _), grey)) in spec.missing_kinds.iter().zip(&greys).enumerate() {
        let y = bar_h as i32 - 76 - 22 * (legend_rows as i32 - i as i32) + 30;
        bar.draw(&Rectangle::new([(4, y), (18, y + 14)], grey.filled()))
            .map_err(err)?;
        bar.draw(&Rectangle::new(
            [(4, y), (18, y + 14)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        bar.draw(&Text::new(label.clone(), (22, y), text.clone()))
            .map_err(err)?;
    }
    Ok(())
}

/// Anchors of a blue-white-red diverging scale at h = 0, 0.1, ..., 1: dark blue far below
/// 0, white at 0 (h = 0.5), dark red far above; symmetric in lightness so that -3 dB and
/// +3 dB are equally strong.
const DIVERGING: [(u8, u8, u8); 11] = [
    (5, 48, 97),
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
    (103, 0, 31),
];

/// Diverging colour of `v` within `range` (centred on its middle), clamped at the ends.
fn diverging_colour(v: f64, range: (f64, f64)) -> RGBColor {
    interpolate(&DIVERGING, (v - range.0) / (range.1 - range.0))
}

/// The colour at `h` in [0, 1] (clamped) of evenly spaced `anchors`, linear between them.
fn interpolate(anchors: &[(u8, u8, u8)], h: f64) -> RGBColor {
    let h = h.clamp(0.0, 1.0);
    let t = h * (anchors.len() - 1) as f64;
    let i = (t.floor() as usize).min(anchors.len() - 2);
    let u = t - i as f64;
    let (a, b) = (anchors[i], anchors[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + u * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Anchors of matplotlib's viridis colour map at h = 0, 1/8, ..., 1 (perceptually uniform
/// and readable in grey and by colour-blind readers); plotters' own maps are behind a
/// feature this workspace does not enable.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (72, 40, 120),
    (62, 73, 137),
    (49, 104, 142),
    (38, 130, 142),
    (31, 158, 137),
    (53, 183, 121),
    (110, 206, 88),
    (253, 231, 37),
];

/// Viridis colour of `v` within `range`, clamped at the ends, linear between anchors.
fn level_colour(v: f64, range: (f64, f64)) -> RGBColor {
    interpolate(&VIRIDIS, (v - range.0) / (range.1 - range.0))
}

/// Writes a line plot of a spectrum against wavelength to `path` (.svg or .png): every x is
/// a wavelength in metres, drawn on a logarithmic axis that decreases to the right, with
/// grid lines and labels at 1, 2 and 5 times powers of ten metres. `spec.log_x` is
/// ignored; markers are wavelengths too.
///
/// Long wavelengths are on the left because that is how EN 15610 and ISO 3095 draw
/// roughness spectra and the limit curve (band levels from the longest band down to the
/// shortest, i.e. in order of increasing wavenumber and frequency at a given speed), and
/// how measured roughness is usually compared against them. Every figure with a wavelength
/// axis is drawn here ([`line_plot`] hands such plots over), so they all run the same way.
///
/// # Errors
/// As [`line_plot`], and a wavelength that is not positive.
pub fn wavelength_plot(path: &Path, spec: &PlotSpec) -> Result<(), Error> {
    // Plot u = -lg(wavelength) on a linear axis: increasing u is decreasing wavelength.
    let to_u = |w: f64| -w.log10();
    let mut u_spec = spec.clone();
    u_spec.log_x = false;
    for s in &mut u_spec.series {
        for p in &mut s.points {
            if p.0.is_finite() && p.1.is_finite() && p.0 <= 0.0 {
                bail!(
                    "series '{}' has wavelength {} m; wavelengths must be positive",
                    s.name,
                    p.0
                );
            }
            p.0 = to_u(p.0);
        }
    }
    u_spec.markers.retain(|m| m.x.is_finite() && m.x > 0.0);
    for m in &mut u_spec.markers {
        m.x = to_u(m.x);
    }
    let (x_range, y_range) = wavelength_axis_ranges(&u_spec)?;
    let layout = Layout::of(&u_spec)?;
    render(
        path,
        layout.size,
        |root| draw_wavelength_plot(root, &u_spec, &layout, x_range, y_range).map(drop),
        |root| draw_wavelength_plot(root, &u_spec, &layout, x_range, y_range).map(drop),
    )
}

/// The axis ranges of a wavelength plot whose x are already u = -lg(wavelength): the data
/// ranges with a little room on both sides in u, so the end points are not on the frame.
fn wavelength_axis_ranges(u_spec: &PlotSpec) -> Result<Range2, Error> {
    let (x_range, y_range) = data_ranges(u_spec)?;
    let pad = 0.03 * (x_range.1 - x_range.0);
    Ok(((x_range.0 - pad, x_range.1 + pad), y_range))
}

/// Wavelengths (m) of the grid lines inside u = -lg(wavelength) in `u_range`: 1, 2 and 5
/// times powers of ten, each with whether it is a power of ten.
fn wavelength_ticks(u_range: (f64, f64)) -> Vec<(f64, bool)> {
    let longest = 10f64.powf(-u_range.0);
    let shortest = 10f64.powf(-u_range.1);
    let mut ticks = Vec::new();
    let first = shortest.log10().floor() as i32;
    let last = longest.log10().ceil() as i32;
    for d in first..=last {
        for (m, decade) in [(1.0, true), (2.0, false), (5.0, false)] {
            let w = m * 10f64.powi(d);
            if w >= shortest * (1.0 - 1e-9) && w <= longest * (1.0 + 1e-9) {
                ticks.push((w, decade));
            }
        }
    }
    ticks.sort_by(|a, b| b.0.total_cmp(&a.0));
    ticks
}

/// Draws a wavelength plot (x already u = -lg(wavelength)) on `root` laid out as `layout`;
/// returns the plotting area's pixels.
fn draw_wavelength_plot<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    spec: &PlotSpec,
    layout: &Layout,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Rect, Error> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(err)?;
    let (area, _) = root.split_horizontally(layout.chart_width);
    let mut chart = ChartBuilder::on(&area)
        .caption(&spec.title, font(26))
        .margin(20)
        .x_label_area_size(56)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    // The x labels are drawn by hand at the wavelength ticks: the mesh's own ticks would be
    // round values of lg(wavelength), not round wavelengths.
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .x_desc(&spec.x_label)
        .y_desc(&spec.y_label)
        .y_label_formatter(&tick_label)
        .label_style(font(16))
        .axis_desc_style(font(19))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(err)?;
    let label_style = font(16)
        .into_text_style(&root)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (w, decade) in wavelength_ticks(x) {
        let u = -w.log10();
        let grid = if decade {
            RGBColor(200, 200, 200)
        } else {
            RGBColor(230, 230, 230)
        };
        chart
            .draw_series(LineSeries::new([(u, y.0), (u, y.1)], grid.stroke_width(1)))
            .map_err(err)?;
        let (px, py) = chart.backend_coord(&(u, y.0));
        root.draw(&PathElement::new(
            vec![(px, py), (px, py + 5)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            tick_label(&w),
            (px, py + 8),
            label_style.clone(),
        ))
        .map_err(err)?;
    }

    draw_overlays(&mut chart, spec, y)?;
    let plotted = plotting_rect(&chart);
    draw_legend(&root, layout)?;
    Ok(plotted)
}

#[cfg(test)]
mod wavelength_plot_tests {
    use super::*;

    #[test]
    fn wavelength_ticks_are_round_and_long_first() {
        // 1 m to 4 mm: u from 0 to 2.4.
        let t = wavelength_ticks((0.0, -(0.004f64).log10()));
        let w: Vec<f64> = t.iter().map(|x| x.0).collect();
        let want = [1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005];
        assert_eq!(w.len(), want.len(), "{w:?}");
        for (a, b) in w.iter().zip(want) {
            // Powers of ten times 1, 2, 5 in f64: 1e-12 relative is rounding.
            assert!((a / b - 1.0).abs() < 1e-12, "{w:?}");
        }
        assert!(t[0].1 && !t[1].1);
    }

    #[test]
    fn wavelength_plot_writes_svg_and_png_and_rejects_zero() {
        let spec = tests::spectrum_spec();
        let dir = std::env::temp_dir();
        let svg = dir.join(format!("railrough-wl-{}.svg", std::process::id()));
        wavelength_plot(&svg, &spec).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("Wavelength (m)"), "{text}");
        // Tick labels at round wavelengths, long ones first (left to right); 0.2, 0.05 and
        // 0.02 are labelled too.
        let labels: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| ["1", "0.5", "0.1", "0.01"].contains(l))
            .collect();
        assert_eq!(labels, ["1", "0.5", "0.1", "0.01"], "{text}");
        let png = svg.with_extension("png");
        wavelength_plot(&png, &spec).unwrap();
        assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
        let mut bad = spec.clone();
        bad.series[0].points.push((0.0, 1.0));
        assert!(wavelength_plot(&svg, &bad).is_err());
        let _ = std::fs::remove_file(svg);
        let _ = std::fs::remove_file(png);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A three-point roughness spectrum over a logarithmic wavelength axis.
    pub(super) fn spectrum_spec() -> PlotSpec {
        PlotSpec {
            title: "spectrum".into(),
            x_label: "Wavelength (m)".into(),
            y_label: "Roughness level (dB re 1 \u{b5}m)".into(),
            log_x: true,
            series: vec![Series {
                name: "level".into(),
                points: vec![(1.0, 10.0), (0.1, 0.0), (0.01, -8.0)],
                style: LineStyle::Solid,
                colour: 0,
            }],
            markers: vec![],
        }
    }

    fn temp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("railrough-plot-{}-{name}", std::process::id()))
    }

    fn spec() -> PlotSpec {
        PlotSpec {
            title: "test".into(),
            x_label: "f (Hz)".into(),
            y_label: "level (dB)".into(),
            log_x: true,
            series: vec![Series {
                name: "a".into(),
                points: (1..100).map(|i| (i as f64, (i as f64).ln())).collect(),
                style: LineStyle::Solid,
                colour: 0,
            }],
            markers: vec![Marker {
                x: 10.0,
                label: "m".into(),
            }],
        }
    }

    #[test]
    fn writes_svg_and_png_with_text() {
        let svg = temp("a.svg");
        line_plot(&svg, &spec()).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.contains("f (Hz)"));
        let png = temp("a.png");
        line_plot(&png, &spec()).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let _ = std::fs::remove_file(svg);
        let _ = std::fs::remove_file(png);
    }

    #[test]
    fn rejects_bad_inputs() {
        assert!(line_plot(&temp("a.jpg"), &spec()).is_err());
        let mut s = spec();
        s.series[0].points = vec![(0.0, 1.0)];
        assert!(line_plot(&temp("b.svg"), &s).is_err());
        let h = HeatmapSpec {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            value_label: String::new(),
            x_edges: vec![0.0, 1.0],
            y_labels: vec!["a".into()],
            values: vec![vec![1.0, 2.0]],
            range: None,
            diverging: false,
            missing_kind: Vec::new(),
            missing_kinds: Vec::new(),
        };
        assert!(heatmap(&temp("c.svg"), &h).is_err());
    }

    /// Draws `spec` into a pixel buffer as the file writers do (a wavelength plot when
    /// `wavelength`); returns the layout and the plotting area's pixels.
    fn drawn(spec: &PlotSpec, wavelength: bool) -> (Layout, Rect) {
        let mut spec = spec.clone();
        let (x, y) = if wavelength {
            for s in &mut spec.series {
                for p in &mut s.points {
                    p.0 = -p.0.log10();
                }
            }
            spec.markers.clear();
            spec.log_x = false;
            wavelength_axis_ranges(&spec).unwrap()
        } else {
            data_ranges(&spec).unwrap()
        };
        let layout = Layout::of(&spec).unwrap();
        let mut buf = vec![0u8; (layout.size.0 * layout.size.1 * 3) as usize];
        let root = BitMapBackend::with_buffer(&mut buf, layout.size).into_drawing_area();
        let plotted = if wavelength {
            draw_wavelength_plot(root, &spec, &layout, x, y).unwrap()
        } else {
            draw_line_plot(root, &spec, &layout, x, y).unwrap()
        };
        (layout, plotted)
    }

    #[test]
    fn legends_sit_outside_the_plotting_area() {
        let curve = |name: &str, colour: usize, style: LineStyle| Series {
            name: name.into(),
            // Data filling the whole plotting area, corners included: any legend box inside
            // it would cover some.
            points: (0..=200)
                .map(|i| {
                    let x = 10f64.powf(-2.0 + 2.0 * i as f64 / 200.0);
                    (x, (i % 7) as f64 + colour as f64)
                })
                .collect(),
            style,
            colour,
        };
        let mut spec = spec();
        spec.series = vec![
            curve("a short one", 0, LineStyle::Solid),
            curve(
                "fitted: k'f = 76.5 MN/m\u{b2}, c'f = 37.7 kN s/m\u{b2} (a long legend entry)",
                1,
                LineStyle::Dashed,
            ),
            curve("", 2, LineStyle::Markers),
            curve("markers", 3, LineStyle::Markers),
        ];
        for wavelength in [false, true] {
            let (layout, plotted) = drawn(&spec, wavelength);
            let (legend, entries) = layout.legend.clone().expect("named series have a legend");
            // Three named series, the unnamed one left out.
            assert_eq!(entries.len(), 3);
            assert!(!legend.intersects(&plotted), "{legend:?} on {plotted:?}");
            assert!(plotted.x1 <= legend.x0, "the legend is right of the plot");
            let canvas = Rect {
                x0: 0,
                y0: 0,
                x1: layout.size.0 as i32,
                y1: layout.size.1 as i32,
            };
            assert!(canvas.contains(&legend), "{legend:?} in {canvas:?}");
            // Every entry's text fits inside the box.
            for (name, _, _) in &entries {
                let right = legend.x0
                    + LEGEND_PAD_PX
                    + LEGEND_SAMPLE_PX
                    + LEGEND_SAMPLE_GAP_PX
                    + legend_text_width(name);
                assert!(right <= legend.x1, "{name}: {right} > {}", legend.x1);
            }
            // The plotting area keeps the size it has without a legend.
            let mut unnamed = spec.clone();
            for s in &mut unnamed.series {
                s.name.clear();
            }
            let (plain, plain_area) = drawn(&unnamed, wavelength);
            assert!(plain.legend.is_none());
            assert_eq!(plain.size, SIZE);
            assert_eq!(plain_area, plotted);
        }
        // Many entries: the canvas grows downwards to hold them.
        let mut many = spec.clone();
        many.series = (0..40)
            .map(|i| curve(&format!("series {i}"), i, LineStyle::Solid))
            .collect();
        let (layout, plotted) = drawn(&many, false);
        let (legend, _) = layout.legend.unwrap();
        assert!(legend.y1 <= layout.size.1 as i32 && !legend.intersects(&plotted));
    }

    #[test]
    fn wavelength_axes_run_long_to_short_in_every_plot() {
        // Through line_plot with a log axis, as reproduce's figures and any other caller
        // would draw a spectrum: the tick labels still run from long to short wavelengths,
        // left to right, as wavelength_plot draws them.
        let spec = spectrum_spec();
        let svg = temp("direction.svg");
        line_plot(&svg, &spec).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        // The (x, y) of every text element reading `label`; the x axis's tick label is the
        // lowest one on the canvas (largest y), below the plotting area.
        let x_of = |label: &str| -> f64 {
            let attr = |attrs: &str, name: &str| -> f64 {
                let at = attrs.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
                attrs[at..].split('"').next().unwrap().parse().unwrap()
            };
            text.split("<text")
                .skip(1)
                .filter_map(|t| {
                    let (attrs, rest) = t.split_once('>')?;
                    let content = rest.split("</text>").next()?.trim();
                    (content == label).then(|| (attr(attrs, "x"), attr(attrs, "y")))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or_else(|| panic!("no tick {label}: {text}"))
                .0
        };
        assert!(
            x_of("1") < x_of("0.1") && x_of("0.1") < x_of("0.01"),
            "{text}"
        );
        let _ = std::fs::remove_file(svg);
        assert!(is_wavelength_axis("Band wavelength (m)") && !is_wavelength_axis("f (Hz)"));
    }

    #[test]
    fn line_tables_hold_the_plotted_numbers() {
        let mut s = spec();
        s.series.push(Series {
            name: "with, comma".into(),
            points: vec![(2.0, 0.1), (3.0, f64::NAN)],
            style: LineStyle::Dashed,
            colour: 1,
        });
        s.series.push(Series {
            name: String::new(),
            points: vec![(5.0, 5.0)],
            style: LineStyle::Markers,
            colour: 1,
        });
        let csv = temp("table.csv");
        write_line_csv(&csv, &s, "frequency_hz", "level_db").unwrap();
        let text = std::fs::read_to_string(&csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "series,frequency_hz,level_db");
        // 99 points of "a", one finite point of the second series, the marker; the
        // unnamed series is left out.
        assert_eq!(lines.len(), 1 + 99 + 1 + 1, "{text}");
        assert_eq!(lines[1], format!("a,1,{}", 0f64));
        let (x, y) = (57.0f64, 57f64.ln());
        assert!(lines.contains(&format!("a,{x},{y}").as_str()), "{text}");
        assert_eq!(lines[100], "\"with, comma\",2,0.1");
        assert_eq!(lines[101], "marker: m,10,");
        let _ = std::fs::remove_file(csv);
    }

    #[test]
    fn tick_labels_are_compact() {
        let cases = [
            (10.0, "10"),
            (1000.0, "1000"),
            (0.1, "0.1"),
            (62.5, "62.5"),
            (-3.0, "-3"),
        ];
        for (v, want) in cases {
            assert_eq!(tick_label(&v), want);
        }
        assert_eq!(tick_label(&(1.0 / 3.0)), "0.3333");
    }

    #[test]
    fn colour_map_ends_and_clamps() {
        assert_eq!(level_colour(0.0, (0.0, 1.0)), RGBColor(68, 1, 84));
        assert_eq!(level_colour(1.0, (0.0, 1.0)), RGBColor(253, 231, 37));
        assert_eq!(
            level_colour(-5.0, (0.0, 1.0)),
            level_colour(0.0, (0.0, 1.0))
        );
        assert_eq!(level_colour(0.5, (0.0, 1.0)), RGBColor(38, 130, 142));
    }

    #[test]
    fn diverging_scale_is_white_at_zero_and_symmetric() {
        let r = (-10.0, 10.0);
        assert_eq!(diverging_colour(0.0, r), RGBColor(247, 247, 247));
        // -1 dB is bluish and +1 dB reddish: the two sides of the limit do not look alike.
        let (below, above) = (diverging_colour(-1.0, r), diverging_colour(1.0, r));
        assert!(
            below.2 > below.0 && above.0 > above.2,
            "{below:?} {above:?}"
        );
        // Clipped beyond the range.
        assert_eq!(diverging_colour(25.0, r), RGBColor(103, 0, 31));
        assert_eq!(diverging_colour(-25.0, r), RGBColor(5, 48, 97));
    }

    #[test]
    fn heatmap_writes_png() {
        let nx = 12;
        let labels: Vec<String> = ["1", "0.8", "0.63", "0.5"].map(String::from).to_vec();
        let values = (0..labels.len())
            .map(|iy| {
                (0..nx)
                    .map(|ix| {
                        if ix == 3 {
                            f64::NAN
                        } else {
                            (ix + 3 * iy) as f64
                        }
                    })
                    .collect()
            })
            .collect();
        let h = HeatmapSpec {
            title: "map".into(),
            x_label: "position (m)".into(),
            y_label: "wavelength (m)".into(),
            value_label: "level (dB re 1 um)".into(),
            x_edges: (0..=nx).map(|i| 10.0 * i as f64).collect(),
            y_labels: labels,
            values,
            range: Some((-10.0, 10.0)),
            diverging: true,
            missing_kind: Vec::new(),
            missing_kinds: vec![("not resolved".into(), 160)],
        };
        let png = temp("map.png");
        heatmap(&png, &h).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        let _ = std::fs::remove_file(png);
    }
}
