//! Line charts written as PNG or SVG files: the figure style shared by
//! every command (`run`, `demo`, and the commands drawing their own data).
//!
//! A [`Chart`] is a title, two axis labels (with units) and a list of
//! [`Series`] of (x, y) points. The text is drawn with the DejaVu Sans font
//! embedded in the binary, so no system font library is needed.
//!
//! Style rules, the same in every figure:
//! * one colour per case across all figures of a command: give the case's
//!   index to [`case_color`];
//! * references black and dashed ([`Series::reference`]);
//! * the legend sits in a strip below the plot, never over the data;
//! * PNG glyphs are placed with their side bearings (plotters 0.3.7 drops
//!   the left side bearing of every glyph, which spread "time" into
//!   "tim e"; [`GlyphBackend`] draws the text itself);
//! * the format follows the file extension: `.svg` gives SVG (text kept as
//!   text), anything else PNG.

use std::path::Path;
use std::sync::{Mutex, OnceLock};

use ab_glyph::{Font, FontRef, ScaleFont};
use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind, text_anchor,
};
use thiserror::Error;

/// Width and height of a single-panel figure \[px\].
pub const SIZE: (u32, u32) = (900, 550);

/// Height of each panel of a stacked figure \[px\].
const PANEL_HEIGHT: u32 = 400;

/// Line colours, in the order series are given (Tableau 10).
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Colour of reference curves.
pub const REFERENCE: RGBColor = RGBColor(0, 0, 0);

/// The colour of case number `index` (0-based) of a command: the same
/// case has the same colour in every figure.
pub fn case_color(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// Image format of the figures (`--figures`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// Portable Network Graphics, 900 px wide.
    #[default]
    Png,
    /// Scalable Vector Graphics, text kept as text.
    Svg,
}

impl Format {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Why a figure could not be drawn.
#[derive(Debug, Error)]
#[error("{path}: cannot draw the figure: {message}")]
pub struct PlotError {
    /// The image file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// How a series' line is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    /// A solid line.
    Solid,
    /// A dashed line (used for references).
    Dashed,
    /// Separate dots, not joined (e.g. the cones of a course).
    Points,
}

/// One curve of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend entry.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, one per abscissa.
    pub y: Vec<f64>,
    /// Solid or dashed.
    pub style: LineStyle,
    /// The colour; `None` takes the next colour of the palette.
    pub color: Option<RGBColor>,
}

impl Series {
    /// A solid curve in the next palette colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
            color: None,
        }
    }

    /// A reference curve: black and dashed.
    pub fn reference(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            style: LineStyle::Dashed,
            color: Some(REFERENCE),
            ..Self::new(label, x, y)
        }
    }

    /// Separate dots (black unless coloured with [`Series::color`]).
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            style: LineStyle::Points,
            color: Some(REFERENCE),
            ..Self::new(label, x, y)
        }
    }

    /// The same curve in colour `color`.
    pub fn color(self, color: RGBColor) -> Self {
        Self {
            color: Some(color),
            ..self
        }
    }
}

/// A line chart: title, axis labels with units, curves.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Caption above the plot.
    pub title: String,
    /// Label of the horizontal axis, with its unit.
    pub x_label: String,
    /// Label of the vertical axis, with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Scale both axes alike (for trajectories).
    pub equal_aspect: bool,
}

impl Chart {
    /// A chart without curves.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_aspect: false,
        }
    }

    /// Adds a curve.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }
}

/// The embedded font's bytes (DejaVu Sans).
const FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font as plotters' `sans-serif` family, once
/// (plotters uses it to measure text and for SVG).
fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded font DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
}

/// The embedded font for [`GlyphBackend`].
fn glyph_font() -> Result<&'static FontRef<'static>, String> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or_else(|| "the embedded font DejaVuSans.ttf is not a valid font".to_string())
}

/// Draws `chart` into `path` ([`SIZE`] pixels); SVG if `path` ends in
/// `.svg`, PNG otherwise.
pub fn draw(path: &Path, chart: &Chart) -> Result<(), PlotError> {
    draw_stacked(path, std::slice::from_ref(chart))
}

/// Draws `charts` one above the other into `path` (SVG if it ends in
/// `.svg`, PNG otherwise), sharing nothing but the image (each panel has
/// its own axes and legend). The image is rendered in memory and written
/// in one go, so a failure names the file and the operating system's
/// reason, never a half-drawn image.
pub fn draw_stacked(path: &Path, charts: &[Chart]) -> Result<(), PlotError> {
    let fail = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    register_font().map_err(fail)?;
    let height = if charts.len() <= 1 {
        SIZE.1
    } else {
        PANEL_HEIGHT * charts.len() as u32
    };
    let size = (SIZE.0, height);
    let svg = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let bytes = if svg {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            paint(&root, charts).map_err(fail)?;
            root.present().map_err(|e| fail(e.to_string()))?;
        }
        text.into_bytes()
    } else {
        let font = glyph_font().map_err(fail)?;
        let mut buffer = PixelBuffer::take(size);
        let drawn = (|| {
            let backend =
                GlyphBackend::new(BitMapBackend::with_buffer(buffer.pixels(), size), font);
            let root = backend.into_drawing_area();
            // `paint` fills the whole image white first, so what an earlier
            // figure left in the pooled buffer is painted over.
            paint(&root, charts)?;
            root.present().map_err(|e| e.to_string())
        })();
        return write_png(path, buffer, size, drawn);
    };
    std::fs::write(path, bytes).map_err(|e| fail(format!("cannot write: {e}")))
}

/// Draws a figure laid out by `paint` into the PNG file `path` (`size`
/// pixels), with the same text rendering as the charts: for figures that
/// are not line charts over linear axes (the Bode diagrams of `model
/// linearize`, with a logarithmic frequency axis).
pub(crate) fn draw_custom_png<F>(path: &Path, size: (u32, u32), paint: F) -> Result<(), PlotError>
where
    F: FnOnce(&DrawingArea<GlyphBackend<'_, BitMapBackend<'_>>, Shift>) -> Result<(), String>,
{
    let fail = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    register_font().map_err(fail)?;
    let font = glyph_font().map_err(fail)?;
    let mut buffer = PixelBuffer::take(size);
    let drawn = (|| {
        let backend = GlyphBackend::new(BitMapBackend::with_buffer(buffer.pixels(), size), font);
        let root = backend.into_drawing_area();
        // The whole image is painted white first (the pooled buffer holds
        // an earlier figure).
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        paint(&root)?;
        root.present().map_err(|e| e.to_string())
    })();
    write_png(path, buffer, size, drawn)
}

/// Byte buffers of finished PNG figures, kept for the next figure: a
/// fresh buffer costs a page fault (and the kernel zeroing the page) for
/// each of its pages on first touch, 2.6-3.9 us each on the two-core
/// machine of docs/performance.md, and every figure pays them again once
/// the allocator returns the freed buffer to the system. At most
/// [`POOL_MAX`] are kept (one per drawing thread of `run`, and spare).
struct BufferPool(Mutex<Vec<Vec<u8>>>);

/// Most buffers kept in a [`BufferPool`].
const POOL_MAX: usize = 4;

/// The pixel buffers (1.5-2.2 MB each: 370-530 pages).
static PIXELS: BufferPool = BufferPool(Mutex::new(Vec::new()));

/// The encoded images' buffers (90-260 KB each for the figures of `run`).
static ENCODED: BufferPool = BufferPool(Mutex::new(Vec::new()));

impl BufferPool {
    /// A pooled buffer: the smallest whose capacity holds `len` bytes, else
    /// the largest (to grow); empty if the pool is.
    fn take(&self, len: usize) -> Vec<u8> {
        self.0
            .lock()
            .ok()
            .and_then(|mut p| {
                let fit = (0..p.len())
                    .filter(|&i| p[i].capacity() >= len)
                    .min_by_key(|&i| p[i].capacity())
                    .or_else(|| (0..p.len()).max_by_key(|&i| p[i].capacity()));
                fit.map(|i| p.swap_remove(i))
            })
            .unwrap_or_default()
    }

    /// Keeps `buffer` for a later figure (dropped if the pool is full).
    fn give_back(&self, buffer: Vec<u8>) {
        if let Ok(mut p) = self.0.lock()
            && p.len() < POOL_MAX
        {
            p.push(buffer);
        }
    }
}

/// A pixel buffer taken from [`PIXELS`] for one figure.
struct PixelBuffer {
    data: Vec<u8>,
    len: usize,
}

impl PixelBuffer {
    /// A buffer of `size` RGB pixels: a pooled one (holding whatever the
    /// last figure left) or a new one.
    fn take(size: (u32, u32)) -> Self {
        let len = size.0 as usize * size.1 as usize * 3;
        let mut data = PIXELS.take(len);
        if data.is_empty() {
            // Zeroed pages straight from the system, mapped on first touch.
            data = vec![0u8; len];
        } else if data.len() < len {
            data.resize(len, 0);
        }
        Self { data, len }
    }

    /// The figure's pixels (exactly its size).
    fn pixels(&mut self) -> &mut [u8] {
        &mut self.data[..self.len]
    }
}

/// Encodes the figure drawn into `buffer` (`size` pixels) unless drawing
/// failed (`drawn`), writes it to `path` in one go, and returns both
/// buffers to their pools.
fn write_png(
    path: &Path,
    mut buffer: PixelBuffer,
    size: (u32, u32),
    drawn: Result<(), String>,
) -> Result<(), PlotError> {
    let fail = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    let out = ENCODED.take(buffer.len / 6 + 1024);
    let encoded = drawn.and_then(|()| encode_png(buffer.pixels(), size, out));
    PIXELS.give_back(buffer.data);
    let bytes = encoded.map_err(fail)?;
    let written = std::fs::write(path, &bytes).map_err(|e| fail(format!("cannot write: {e}")));
    ENCODED.give_back(bytes);
    written
}

/// Encodes an RGB buffer as PNG, every row with the Paeth filter and the
/// fast deflate of `fdeflate` (the `png` crate's `Compression::Fast`). The
/// adaptive filter choice (all five filters tried on every row) costs 37 %
/// more instructions for files 23 % smaller (738 KB instead of 958 KB for
/// the six figures of `bondsim run` on the demo scenario); a fixed `Sub`
/// or `Up` filter makes them 2.7-3.7 times larger, and an indexed palette
/// does not fit the anti-aliased text (more than 256 colours). Up with
/// zlib level 1 (`miniz_oxide`) gives files a third the size for 10 % fewer
/// instructions but 20 % more time (measured, not taken).
///
/// The container is written here, not by the `png` crate, so that the
/// Paeth filter can run with AVX2 where the processor has it ([`paeth_row`]);
/// the bytes are the same as the `png` crate's (the same filtered rows
/// into the same compressor, one IDAT chunk), test
/// `png_encoding_matches_the_png_crate`.
fn encode_png(rgb: &[u8], (w, h): (u32, u32), mut out: Vec<u8>) -> Result<Vec<u8>, String> {
    use std::io::Write;
    let stride = w as usize * 3;
    if w == 0 || h == 0 || rgb.len() != stride * h as usize {
        return Err(format!("cannot encode the PNG: {w} x {h} pixels"));
    }
    let io = |e: std::io::Error| format!("cannot encode the PNG: {e}");
    out.clear();
    out.reserve(rgb.len() / 6 + 1024);
    out.extend_from_slice(b"\x89PNG\r\n\x1a\n");
    let mut header = Vec::with_capacity(13);
    header.extend_from_slice(&w.to_be_bytes());
    header.extend_from_slice(&h.to_be_bytes());
    // 8 bits a sample, RGB, deflate, adaptive filtering, no interlace.
    header.extend_from_slice(&[8, 2, 0, 0, 0]);
    png_chunk(&mut out, b"IHDR", &header);
    let start = out.len();
    out.extend_from_slice(&[0, 0, 0, 0]);
    out.extend_from_slice(b"IDAT");
    let mut z = fdeflate::Compressor::new(out).map_err(io)?;
    let mut line = vec![0u8; stride + 1];
    line[0] = 4; // Paeth
    let zero = vec![0u8; stride];
    for (y, row) in rgb.chunks_exact(stride).enumerate() {
        let prev = if y == 0 {
            &zero[..]
        } else {
            &rgb[(y - 1) * stride..y * stride]
        };
        paeth_row(row, prev, &mut line[1..]);
        z.write_data(&line).map_err(io)?;
    }
    let mut out = z.finish().map_err(io)?;
    let len = u32::try_from(out.len() - start - 8)
        .ok()
        .filter(|&n| n < 1 << 31)
        .ok_or_else(|| "cannot encode the PNG: too large".to_string())?;
    out[start..start + 4].copy_from_slice(&len.to_be_bytes());
    let crc = crc32fast::hash(&out[start + 4..]);
    out.write_all(&crc.to_be_bytes()).map_err(io)?;
    png_chunk(&mut out, b"IEND", &[]);
    Ok(out)
}

/// Appends a PNG chunk: length, type, data, CRC of type and data.
fn png_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32fast::hash(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

/// The Paeth predictor of a byte from its left (`a`), upper (`b`) and
/// upper-left (`c`) neighbours, in the form of FPNGE (L. Versari) that
/// works on bytes only and so vectorises: the `png` crate's
/// `filter_paeth_fpnge` (png 0.17.16), the same values as the PNG
/// specification's predictor (test `paeth_predictor_is_the_specification`).
#[inline(always)]
fn paeth_predictor(a: u8, b: u8, c: u8) -> u8 {
    let pa = b.max(c) - c.min(b);
    let pb = a.max(c) - c.min(a);
    let pc = if (a < c) == (c < b) {
        pa.max(pb) - pa.min(pb)
    } else {
        255
    };
    if pa <= pb && pa <= pc {
        a
    } else if pb <= pc {
        b
    } else {
        c
    }
}

/// Paeth-filters one RGB row `cur` under `prev` into `out` (all the same
/// length), in blocks of 32 bytes that the compiler vectorises.
#[inline(always)]
fn paeth_row_generic(cur: &[u8], prev: &[u8], out: &mut [u8]) {
    const BPP: usize = 3;
    const BLOCK: usize = 32;
    let n = cur.len();
    // The first pixel has no left neighbours (a = c = 0): predicted by b.
    for i in 0..BPP.min(n) {
        out[i] = cur[i].wrapping_sub(prev[i]);
    }
    if n <= BPP {
        return;
    }
    let mut o = out[BPP..].chunks_exact_mut(BLOCK);
    let mut x = cur[BPP..].chunks_exact(BLOCK);
    let mut a = cur[..n - BPP].chunks_exact(BLOCK);
    let mut b = prev[BPP..].chunks_exact(BLOCK);
    let mut c = prev[..n - BPP].chunks_exact(BLOCK);
    for ((((o, x), a), b), c) in (&mut o).zip(&mut x).zip(&mut a).zip(&mut b).zip(&mut c) {
        for i in 0..BLOCK {
            o[i] = x[i].wrapping_sub(paeth_predictor(a[i], b[i], c[i]));
        }
    }
    let rest = o
        .into_remainder()
        .iter_mut()
        .zip(x.remainder())
        .zip(a.remainder())
        .zip(b.remainder())
        .zip(c.remainder());
    for ((((o, &x), &a), &b), &c) in rest {
        *o = x.wrapping_sub(paeth_predictor(a, b, c));
    }
}

/// [`paeth_row_generic`] compiled for AVX2 (32 bytes an instruction
/// instead of the baseline's 16).
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn paeth_row_avx2(cur: &[u8], prev: &[u8], out: &mut [u8]) {
    paeth_row_generic(cur, prev, out);
}

/// Paeth-filters one row, with AVX2 where the processor has it: the
/// filter was a third of the encoding's instructions with the baseline
/// x86-64 instruction set (69.7 M -> 48.2 M instructions for the six figures
/// of the demo scenario, 12.5 -> 9.5 ms).
fn paeth_row(cur: &[u8], prev: &[u8], out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected at run time.
        unsafe { paeth_row_avx2(cur, prev, out) };
        return;
    }
    paeth_row_generic(cur, prev, out);
}

fn paint<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    charts: &[Chart],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((charts.len().max(1), 1));
    for (panel, chart) in panels.iter().zip(charts) {
        draw_panel(panel, chart)?;
    }
    Ok(())
}

const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 50;
const Y_LABEL_AREA: u32 = 80;
/// Height of one legend row \[px\].
const LEGEND_ROW: u32 = 24;
/// Length of the line sample in a legend entry \[px\].
const LEGEND_SAMPLE: i32 = 26;
/// Legend label size \[px\].
const LEGEND_FONT: u32 = 15;

/// The colour of each series: its own, or the next palette colour.
fn series_colors(series: &[Series]) -> Vec<RGBColor> {
    let mut next = 0;
    series
        .iter()
        .map(|s| {
            s.color.unwrap_or_else(|| {
                let c = PALETTE[next % PALETTE.len()];
                next += 1;
                c
            })
        })
        .collect()
}

/// Lays the legend entries of `widths` (text widths \[px\]) out in rows of
/// at most `avail` px: the (row, x offset) of each entry.
fn legend_layout(widths: &[u32], avail: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::with_capacity(widths.len());
    let (mut row, mut x) = (0, 0);
    for &w in widths {
        let entry = LEGEND_SAMPLE as u32 + 8 + w + 28;
        if x > 0 && x + entry > avail {
            row += 1;
            x = 0;
        }
        out.push((row, x));
        x += entry;
    }
    out
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let area = area
        .titled(&chart.title, ("sans-serif", 22).into_font())
        .map_err(e)?;
    let colors = series_colors(&chart.series);
    let (w, h) = area.dim_in_pixel();

    // The legend strip below the plot (only when there is more than one
    // curve to tell apart).
    let legend_font = TextStyle::from(("sans-serif", LEGEND_FONT).into_font());
    let widths: Vec<u32> = chart
        .series
        .iter()
        .map(|s| {
            area.estimate_text_size(&s.label, &legend_font)
                .map_or(0, |d| d.0)
        })
        .collect();
    let left = MARGIN + Y_LABEL_AREA;
    let layout = legend_layout(&widths, w.saturating_sub(left + 3 * MARGIN));
    let rows = if chart.series.len() > 1 {
        layout.last().map_or(0, |l| l.0 + 1)
    } else {
        0
    };
    let legend_h = if rows > 0 { rows * LEGEND_ROW + 6 } else { 0 };
    let (plot_area, legend_area) = area.split_vertically(h.saturating_sub(legend_h));

    let (_, ph) = plot_area.dim_in_pixel();
    let plot_px = (
        f64::from(w.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1)),
        f64::from(ph.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1)),
    );
    let (mut xr, mut yr) = ranges(&chart.series);
    if chart.equal_aspect {
        (xr, yr) = equalise(xr, yr, plot_px);
    }
    let mut ctx = ChartBuilder::on(&plot_area)
        .margin(MARGIN)
        .margin_right(3 * MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(e)?;
    let (x_decimals, y_decimals) = (decimals(xr), decimals(yr));
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style(("sans-serif", 17))
        .label_style(("sans-serif", 14))
        .x_label_formatter(&|v| tick_label(*v, x_decimals))
        .y_label_formatter(&|v| tick_label(*v, y_decimals))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(244, 244, 244))
        .draw()
        .map_err(e)?;
    for (s, &color) in chart.series.iter().zip(&colors) {
        let style = color.stroke_width(2);
        // Successive points on the same pixel are dropped (nothing to draw).
        let mut points: Vec<(f64, f64)> = Vec::with_capacity(s.x.len());
        let mut pixels: Vec<BackendCoord> = Vec::with_capacity(s.x.len());
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() {
                let px = ctx.backend_coord(&(x, y));
                if pixels.last() != Some(&px) {
                    points.push((x, y));
                    pixels.push(px);
                }
            }
        }
        if s.style == LineStyle::Solid {
            let keep = column_extremes(&pixels);
            points = keep.into_iter().map(|i| points[i]).collect();
        }
        match s.style {
            // One path per segment: plotters joins the segments of a wide
            // path with unbounded miters, which shoot stray lines across
            // the figure on noisy data (plotters issue #549).
            LineStyle::Solid => {
                ctx.plotting_area()
                    .draw(&Segments {
                        points: &points,
                        style,
                    })
                    .map_err(e)?;
            }
            LineStyle::Dashed => {
                ctx.draw_series(DashedLineSeries::new(points, 10, 6, style))
                    .map_err(e)?;
            }
            LineStyle::Points => {
                ctx.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(e)?;
            }
        }
    }
    if rows > 0 {
        for ((s, &color), &(row, x)) in chart.series.iter().zip(&colors).zip(&layout) {
            let x0 = (left + x) as i32;
            let y = (row * LEGEND_ROW + LEGEND_ROW / 2) as i32;
            let sample = if s.style == LineStyle::Dashed {
                vec![
                    vec![(x0, y), (x0 + 10, y)],
                    vec![(x0 + 16, y), (x0 + LEGEND_SAMPLE, y)],
                ]
            } else {
                vec![vec![(x0, y), (x0 + LEGEND_SAMPLE, y)]]
            };
            if s.style == LineStyle::Points {
                legend_area
                    .draw(&Circle::new((x0 + LEGEND_SAMPLE / 2, y), 3, color.filled()))
                    .map_err(e)?;
            } else {
                for seg in sample {
                    legend_area
                        .draw(&PathElement::new(seg, color.stroke_width(2)))
                        .map_err(e)?;
                }
            }
            let font = legend_font
                .clone()
                .pos(text_anchor::Pos::new(
                    text_anchor::HPos::Left,
                    text_anchor::VPos::Center,
                ))
                .color(&BLACK);
            legend_area
                .draw(&Text::new(
                    s.label.as_str(),
                    (x0 + LEGEND_SAMPLE + 8, y),
                    font,
                ))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// A drawing backend that draws text itself, glyph by glyph at its exact
/// advance and side bearing, and passes everything else to `inner`.
///
/// plotters 0.3.7 (`style/font/ab_glyph.rs`) places each glyph's bitmap at
/// the pen position without the glyph's left side bearing, so letters
/// with a small bearing (m, n) are followed by a visible gap. The vertical
/// placement and the text box (used for anchoring) are plotters' own, so
/// labels stay where plotters lays them out.
pub struct GlyphBackend<'f, B: DrawingBackend> {
    inner: B,
    font: &'f FontRef<'static>,
    /// Reused buffers of [`fill_polygon_into`].
    scratch: FillScratch,
}

impl<'f, B: DrawingBackend> GlyphBackend<'f, B> {
    /// Wraps `inner`, drawing text with `font`.
    fn new(inner: B, font: &'f FontRef<'static>) -> Self {
        Self {
            inner,
            font,
            scratch: FillScratch::default(),
        }
    }

    /// The pixels of `text` at `size` px: (x, y, coverage), with x from the
    /// pen's start and y from the top of plotters' text box.
    fn glyph_pixels(&self, text: &str, size: f32) -> Vec<(i32, i32, f32)> {
        let font = self.font.as_scaled(size);
        let mut out = Vec::new();
        let mut pen = 0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                pen += font.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(size, ab_glyph::point(pen, 0.0));
            if let Some(outline) = font.outline_glyph(glyph) {
                let r = outline.px_bounds();
                let (x0, y0) = (r.min.x as i32, (size / 2.0 + r.min.y) as i32);
                outline.draw(|x, y, cov| out.push((x0 + x as i32, y0 + y as i32, cov)));
            }
            pen += font.h_advance(id);
        }
        out
    }
}

impl<B: DrawingBackend> DrawingBackend for GlyphBackend<'_, B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    /// Wide lines as plotters draws them (the path widened into a polygon
    /// by `polygonize`, filled by `fill_polygon`), with the same pixels but
    /// without plotters' allocations: see [`fill_polygon_into`].
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.color().alpha == 0.0 || style.stroke_width() <= 1 {
            return self.inner.draw_path(path, style);
        }
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.path.clear();
        scratch.path.extend(path);
        polygonize_into(&scratch.path, style.stroke_width(), &mut scratch.polygon);
        let polygon = std::mem::take(&mut scratch.polygon);
        let done = fill_polygon_into(&mut self.inner, &polygon, &style.color(), &mut scratch);
        scratch.polygon = polygon;
        self.scratch = scratch;
        done
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.polygon.clear();
        scratch.polygon.extend(vert);
        let polygon = std::mem::take(&mut scratch.polygon);
        let done = fill_polygon_into(&mut self.inner, &polygon, style, &mut scratch);
        scratch.polygon = polygon;
        self.scratch = scratch;
        done
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        // Anchoring as plotters' default `draw_text`.
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            text_anchor::HPos::Left => 0,
            text_anchor::HPos::Right => -width,
            text_anchor::HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            text_anchor::VPos::Top => 0,
            text_anchor::VPos::Center => -height / 2,
            text_anchor::VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        for (x, y, cov) in self.glyph_pixels(text, style.size() as f32) {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let c = BackendColor {
                    alpha: color.alpha * f64::from(cov.clamp(0.0, 1.0)),
                    rgb: color.rgb,
                };
                self.inner.draw_pixel((x, y), c)?;
            }
        }
        Ok(())
    }
}

/// Reused buffers of [`polygonize_into`] and [`fill_polygon_into`].
#[derive(Debug, Default)]
struct FillScratch {
    path: Vec<BackendCoord>,
    polygon: Vec<BackendCoord>,
    edges: Vec<(BackendCoord, BackendCoord)>,
    active: Vec<SweepEdge>,
    /// (slave position, master position) of the active edges, sorted.
    order: Vec<(f64, i32)>,
}

/// plotters-backend 0.3.7's `get_dir_vector`, verbatim: the unit tangent
/// of `from -> to` and its normal (turned one way or the other by `flag`).
fn dir_vector(from: BackendCoord, to: BackendCoord, flag: bool) -> ((f64, f64), (f64, f64)) {
    let v = (i64::from(to.0 - from.0), i64::from(to.1 - from.1));
    let l = ((v.0 * v.0 + v.1 * v.1) as f64).sqrt();
    let v = (v.0 as f64 / l, v.1 as f64 / l);
    if flag {
        (v, (v.1, -v.0))
    } else {
        (v, (-v.1, v.0))
    }
}

/// The polygon of a path drawn `width` px wide: plotters-backend 0.3.7's
/// `rasterizer::polygonize`, into `out`. A single segment (what the series
/// of [`draw_panel`] draw, one stroke per segment) is computed here without
/// allocating; its four corners are the ends shifted by half the width
/// along the normal, with plotters' arithmetic; longer paths go to
/// plotters.
fn polygonize_into(path: &[BackendCoord], width: u32, out: &mut Vec<BackendCoord>) {
    out.clear();
    match *path {
        [a, b] => {
            if a == b {
                return;
            }
            let half = |p: BackendCoord, n: (f64, f64)| {
                (
                    (f64::from(p.0) + n.0 * f64::from(width) / 2.0).round() as i32,
                    (f64::from(p.1) + n.1 * f64::from(width) / 2.0).round() as i32,
                )
            };
            out.push(half(a, dir_vector(a, b, false).1));
            out.push(half(b, dir_vector(b, a, true).1));
            out.push(half(b, dir_vector(b, a, false).1));
            out.push(half(a, dir_vector(a, b, true).1));
        }
        _ => out.extend(plotters_backend::rasterizer::polygonize(path, width)),
    }
}

/// An edge of the polygon being filled, as plotters' sweep keeps it.
#[derive(Debug, Clone, Copy)]
struct SweepEdge {
    epoch: u32,
    total_epoch: u32,
    slave_begin: i32,
    slave_end: i32,
}

impl SweepEdge {
    /// The edge from `from` to `to`, swept along the first coordinate;
    /// `None` if it is perpendicular to the sweep.
    fn new(mut from: BackendCoord, mut to: BackendCoord) -> Option<Self> {
        if from.0 == to.0 {
            return None;
        }
        if from.0 > to.0 {
            std::mem::swap(&mut from, &mut to);
        }
        Some(Self {
            epoch: 0,
            total_epoch: (to.0 - from.0) as u32,
            slave_begin: from.1,
            slave_end: to.1,
        })
    }

    fn master(&self) -> i32 {
        (self.total_epoch - self.epoch) as i32
    }

    fn slave(&self) -> f64 {
        f64::from(self.slave_begin)
            + (i64::from(self.slave_end - self.slave_begin) * i64::from(self.epoch)) as f64
                / f64::from(self.total_epoch)
    }
}

/// Fills `vertices` in `color` on `back` exactly as plotters-backend
/// 0.3.7's `rasterizer::fill_polygon` does (the same sweep, the same calls
/// to `draw_line` and `draw_pixel` in the same order, so the same pixels;
/// test `own_wide_lines_have_plotters_pixels`), but with its buffers reused:
/// plotters allocates the vertex list, the edge list and a new active-edge
/// list on every sweep line and sorts the edges by a position it
/// recomputes (a division) on every comparison, which made the series'
/// lines (thousands of two-point strokes a figure) a third of the figures'
/// instructions.
fn fill_polygon_into<B: DrawingBackend, S: plotters_backend::BackendStyle>(
    back: &mut B,
    vertices: &[BackendCoord],
    style: &S,
    s: &mut FillScratch,
) -> Result<(), DrawingErrorKind<B::ErrorType>> {
    let color = style.color();
    let Some(&(x0, y0)) = vertices.first() else {
        return Ok(());
    };
    let (mut x_span, mut y_span) = ((x0, x0), (y0, y0));
    for &(x, y) in vertices {
        x_span = (x_span.0.min(x), x_span.1.max(x));
        y_span = (y_span.0.min(y), y_span.1.max(y));
    }
    // All points on one vertical or horizontal line.
    if x_span.0 == x_span.1 || y_span.0 == y_span.1 {
        // With the caller's style (its width), as plotters does.
        return back.draw_line((x_span.0, y_span.0), (x_span.1, y_span.1), style);
    }
    let horizontal = x_span.1 - x_span.0 > y_span.1 - y_span.0;
    // Sweep coordinate first.
    let swept = |p: BackendCoord| if horizontal { p } else { (p.1, p.0) };
    s.edges.clear();
    s.edges
        .extend(vertices.windows(2).map(|w| (swept(w[0]), swept(w[1]))));
    s.edges
        .push((swept(vertices[vertices.len() - 1]), swept(vertices[0])));
    // plotters sorts by the smaller sweep coordinate (a stable sort), then
    // orders each edge's ends along the sweep.
    s.edges.sort_by_key(|(a, b)| a.0.min(b.0));
    for e in &mut s.edges {
        if e.0.0 > e.1.0 {
            std::mem::swap(&mut e.0, &mut e.1);
        }
    }
    let (low, high) = if horizontal { x_span } else { y_span };
    let mut next = 0;
    s.active.clear();
    for line in low..=high {
        s.active.retain_mut(|e| {
            let keep = e.master() > 0;
            if keep {
                e.epoch += 1;
            }
            keep
        });
        while let Some(&(a, b)) = s.edges.get(next) {
            if a.0 > line {
                break;
            }
            if let Some(e) = SweepEdge::new(a, b) {
                s.active.push(e);
            }
            next += 1;
        }
        // A stable insertion sort by slave position: the order of plotters'
        // (stable) `sort` of the same edges.
        s.order.clear();
        for e in &s.active {
            let item = (e.slave(), e.master());
            let mut at = s.order.len();
            while at > 0 && s.order[at - 1].0 > item.0 {
                at -= 1;
            }
            s.order.insert(at, item);
        }
        let mut first: Option<(f64, i32)> = None;
        let mut second: Option<(f64, i32)> = None;
        for &edge in &s.order {
            if first.is_none() {
                first = Some(edge);
            } else if second.is_none() {
                second = Some(edge);
            }
            let (Some(a), Some(b)) = (first, second) else {
                continue;
            };
            if a.1 == 0 && b.1 != 0 {
                first = Some(b);
                second = None;
                continue;
            }
            if a.1 != 0 && b.1 == 0 {
                first = Some(a);
                second = None;
                continue;
            }
            let (from, to) = (a.0, b.0);
            if a.1 == 0 && b.1 == 0 && to - from > 1.0 {
                first = None;
                second = None;
                continue;
            }
            if horizontal {
                back.draw_line(
                    (line, from.ceil() as i32),
                    (line, to.floor() as i32),
                    &color,
                )?;
                back.draw_pixel((line, from.floor() as i32), color.mix(from.ceil() - from))?;
                back.draw_pixel((line, to.ceil() as i32), color.mix(to - to.floor()))?;
            } else {
                back.draw_line(
                    (from.ceil() as i32, line),
                    (to.floor() as i32, line),
                    &color,
                )?;
                back.draw_pixel((from.floor() as i32, line), color.mix(from.ceil() - from))?;
                // plotters' own (negative, so nothing is drawn) coverage.
                back.draw_pixel((to.ceil() as i32, line), color.mix(to.floor() - to))?;
            }
            first = None;
            second = None;
        }
    }
    Ok(())
}

/// A solid polyline drawn as one two-point stroke per segment, as one
/// element (plotters joins the segments of one wide path with unbounded
/// miters, which shoot stray lines across the figure on noisy data,
/// plotters issue #549; one `PathElement` per segment did the same strokes
/// with an element, a vector and a coordinate pass each).
struct Segments<'a> {
    points: &'a [(f64, f64)],
    style: ShapeStyle,
}

impl<'b> PointCollection<'b, (f64, f64)> for &'b Segments<'_> {
    type Point = &'b (f64, f64);
    type IntoIter = &'b [(f64, f64)];
    fn point_iter(self) -> Self::IntoIter {
        self.points
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Segments<'_> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some(mut last) = points.next() else {
            return Ok(());
        };
        for p in points {
            backend.draw_path([last, p], &self.style)?;
            last = p;
        }
        Ok(())
    }
}

/// Decimals that tell the ticks of `range` apart (about ten ticks).
/// The points a solid line needs, as indices into `pixels` (the points'
/// image coordinates, in drawing order): of every run of successive points
/// in one pixel column, the first, the lowest, the highest and the last,
/// in their order. The line through them covers the same pixels of that
/// column (every point dropped lies between the lowest and the highest)
/// and joins the neighbouring columns at the same points, so the figure
/// keeps every peak and every crossing while drawing at most four points a
/// column: a 10 s trace at 1 ms has 10 001 points for about 800 columns.
fn column_extremes(pixels: &[BackendCoord]) -> Vec<usize> {
    let mut keep = Vec::with_capacity(pixels.len().min(4 * 2048));
    let mut i = 0;
    while i < pixels.len() {
        let column = pixels[i].0;
        let (mut lo, mut hi, mut j) = (i, i, i);
        while j + 1 < pixels.len() && pixels[j + 1].0 == column {
            j += 1;
            if pixels[j].1 < pixels[lo].1 {
                lo = j;
            }
            if pixels[j].1 > pixels[hi].1 {
                hi = j;
            }
        }
        let mut run = [i, lo, hi, j];
        run.sort_unstable();
        for k in run {
            if keep.last() != Some(&k) {
                keep.push(k);
            }
        }
        i = j + 1;
    }
    keep
}

fn decimals((lo, hi): (f64, f64)) -> usize {
    let step = (hi - lo) / 10.0;
    if step.is_finite() && step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        1
    }
}

/// A tick value with `decimals` decimals, never "-0".
fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Ranges of x and y over every finite point, padded by 5 % in y; a flat
/// or empty range is widened so the axis still has ticks.
fn ranges(series: &[Series]) -> ((f64, f64), (f64, f64)) {
    let span = |vals: &mut dyn Iterator<Item = f64>| {
        vals.filter(|v| v.is_finite())
            .fold(None, |acc: Option<(f64, f64)>, v| {
                Some(acc.map_or((v, v), |(a, b)| (a.min(v), b.max(v))))
            })
            .unwrap_or((0.0, 1.0))
    };
    let widen = |(lo, hi): (f64, f64), pad: f64| {
        let d = hi - lo;
        if d <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
            let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            (lo - half, hi + half)
        } else {
            (lo - pad * d, hi + pad * d)
        }
    };
    let xs = span(&mut series.iter().flat_map(|s| s.x.iter().copied()));
    let ys = span(&mut series.iter().flat_map(|s| s.y.iter().copied()));
    (widen(xs, 0.0), widen(ys, 0.05))
}

/// Widens the narrower range so one metre (or whatever the unit) is as long
/// on both axes of a plot `px` pixels wide and high.
fn equalise(xr: (f64, f64), yr: (f64, f64), px: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
    let scale = (dx / px.0).max(dy / px.1);
    let grow = |(lo, hi): (f64, f64), want: f64| {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * want, mid + 0.5 * want)
    };
    (grow(xr, scale * px.0), grow(yr, scale * px.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_and_empty_ranges_are_widened() {
        let s = Series::new("a", vec![0.0, 1.0], vec![0.0, 0.0]);
        let (xr, yr) = ranges(&[s]);
        assert_eq!(xr, (0.0, 1.0));
        assert_eq!(yr, (-1.0, 1.0));
        let (_, yr) = ranges(&[Series::new("b", vec![0.0], vec![12.5])]);
        assert!(yr.0 < 12.5 && yr.1 > 12.5);
        let (xr, _) = ranges(&[]);
        assert!(xr.1 > xr.0);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(decimals((0.0, 10.0)), 0);
        assert_eq!(decimals((-0.01, 0.19)), 2);
        assert_eq!(decimals((8.0, 12.5)), 1);
        assert_eq!(tick_label(-0.0001, 2), "0.00");
        assert_eq!(tick_label(-0.25, 2), "-0.25");
        assert_eq!(tick_label(3.0, 0), "3");
    }

    #[test]
    fn equal_aspect_gives_equal_scales() {
        let (xr, yr) = equalise((0.0, 100.0), (0.0, 10.0), (800.0, 400.0));
        let sx = (xr.1 - xr.0) / 800.0;
        let sy = (yr.1 - yr.0) / 400.0;
        assert!((sx - sy).abs() < 1e-12);
        assert!(xr.0 <= 0.0 && xr.1 >= 100.0 && yr.0 <= 0.0 && yr.1 >= 10.0);
    }

    #[test]
    fn legend_entries_wrap_into_rows() {
        let l = legend_layout(&[100, 100, 100], 800);
        assert_eq!(l.iter().map(|e| e.0).collect::<Vec<_>>(), [0, 0, 0]);
        assert_eq!(l[1].1, LEGEND_SAMPLE as u32 + 8 + 100 + 28);
        let l = legend_layout(&[500, 500], 800);
        assert_eq!(l, [(0, 0), (1, 0)]);
    }

    /// Columns of the image that hold ink, as runs of inked columns.
    fn ink_runs(text: &str) -> Vec<(i32, i32)> {
        let font = glyph_font().unwrap();
        let mut buf = vec![0u8; 3];
        let b = GlyphBackend::new(BitMapBackend::with_buffer(&mut buf, (1, 1)), font);
        let mut cols: Vec<i32> = b
            .glyph_pixels(text, 17.0)
            .into_iter()
            .filter(|p| p.2 > 0.3)
            .map(|p| p.0)
            .collect();
        cols.sort_unstable();
        cols.dedup();
        let mut runs: Vec<(i32, i32)> = Vec::new();
        for c in cols {
            match runs.last_mut() {
                Some(r) if c <= r.1 + 1 => r.1 = c,
                _ => runs.push((c, c)),
            }
        }
        runs
    }

    #[test]
    fn letters_are_evenly_spaced() {
        // "time" in plotters 0.3.7 had a gap of about 4 px after the m
        // (drawn as "tim e"); with side bearings every gap between these
        // letters is at most 2 px at 17 px.
        for word in ["time", "command", "hand"] {
            let runs = ink_runs(word);
            let gaps: Vec<i32> = runs.windows(2).map(|w| w[1].0 - w[0].1 - 1).collect();
            assert!(gaps.iter().all(|&g| g <= 2), "{word}: gaps {gaps:?}");
        }
    }

    #[test]
    fn png_and_svg_files_are_written() {
        let dir = std::env::temp_dir().join(format!("bondsim-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let chart = Chart::new("t", "time t [s]", "y [m]")
            .with(Series::new("a", vec![0.0, 1.0], vec![0.0, 1.0]))
            .with(Series::reference("b", vec![0.0, 1.0], vec![1.0, 0.0]));
        draw(&dir.join("a.png"), &chart).unwrap();
        draw(&dir.join("a.svg"), &chart).unwrap();
        let png = std::fs::read(dir.join("a.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(dir.join("a.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("time t [s]"));
        // A folder where the file should be: a plain message, no Debug text.
        let e = draw(&dir, &chart).unwrap_err().to_string();
        assert!(e.contains("cannot write") && !e.contains("Os {"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn column_extremes_keep_peaks_ends_and_order() {
        // A noisy column (x = 3) between two single points, then a column
        // visited twice (the path comes back to x = 5).
        let px = [
            (1, 10),
            (3, 7),
            (3, 2),
            (3, 9),
            (3, 15),
            (3, 4),
            (3, 8),
            (4, 6),
            (5, 1),
            (5, 3),
            (6, 3),
            (5, 0),
        ];
        let keep = column_extremes(&px);
        assert_eq!(keep, [0, 1, 2, 4, 6, 7, 8, 9, 10, 11]);
        // Every dropped point lies within its column's kept extent.
        for (i, p) in px.iter().enumerate() {
            let col: Vec<i32> = keep
                .iter()
                .filter(|&&k| px[k].0 == p.0)
                .map(|&k| px[k].1)
                .collect();
            let (lo, hi) = (*col.iter().min().unwrap(), *col.iter().max().unwrap());
            assert!((lo..=hi).contains(&p.1), "point {i}");
        }
        assert!(column_extremes(&[]).is_empty());
        assert_eq!(column_extremes(&[(2, 2)]), [0]);
        // 10 001 points over 800 columns: at most 4 a column.
        let many: Vec<BackendCoord> = (0..10_001)
            .map(|i: i32| (i * 800 / 10_001, (i * 7919) % 300))
            .collect();
        assert!(column_extremes(&many).len() <= 4 * 800);
    }

    /// A deterministic pseudo-random integer in `0..n`.
    fn lcg(state: &mut u64, n: i32) -> i32 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 33) % n as u64) as i32
    }

    #[test]
    fn own_wide_lines_have_plotters_pixels() {
        // Random strokes (mostly single segments, as the series draw them;
        // some longer paths), partly outside the image, 1-5 px wide, opaque
        // and translucent: every pixel as plotters' own `draw_path` and
        // `fill_polygon` draw them.
        let size = (64u32, 48u32);
        let font = glyph_font().unwrap();
        let mut state = 9u64;
        let mut inked = 0;
        for case in 0..4000 {
            let len = if case % 4 == 0 {
                2 + lcg(&mut state, 5)
            } else {
                2
            };
            let mut path: Vec<BackendCoord> = (0..len)
                .map(|_| (lcg(&mut state, 80) - 8, lcg(&mut state, 64) - 8))
                .collect();
            if case % 7 == 0 {
                // Short strokes, one or two pixels long.
                path[1] = (
                    path[0].0 + lcg(&mut state, 3) - 1,
                    path[0].1 + lcg(&mut state, 3) - 1,
                );
            }
            let width = 1 + lcg(&mut state, 5) as u32;
            let rgb = (
                lcg(&mut state, 256),
                lcg(&mut state, 256),
                lcg(&mut state, 256),
            );
            let alpha = if case % 5 == 0 { 0.6 } else { 1.0 };
            let color = RGBAColor(rgb.0 as u8, rgb.1 as u8, rgb.2 as u8, alpha);
            let style = ShapeStyle {
                color,
                filled: false,
                stroke_width: width,
            };
            let mut want = vec![255u8; (size.0 * size.1 * 3) as usize];
            let mut got = want.clone();
            BitMapBackend::with_buffer(&mut want, size)
                .draw_path(path.iter().copied(), &style)
                .unwrap();
            GlyphBackend::new(BitMapBackend::with_buffer(&mut got, size), font)
                .draw_path(path.iter().copied(), &style)
                .unwrap();
            assert!(want == got, "case {case}: path {path:?}, width {width}");
            inked += usize::from(want.iter().any(|&v| v != 255));

            // The same vertices as a polygon.
            let mut want = vec![255u8; (size.0 * size.1 * 3) as usize];
            let mut got = want.clone();
            BitMapBackend::with_buffer(&mut want, size)
                .fill_polygon(path.iter().copied(), &style)
                .unwrap();
            GlyphBackend::new(BitMapBackend::with_buffer(&mut got, size), font)
                .fill_polygon(path.iter().copied(), &style)
                .unwrap();
            assert!(want == got, "case {case}: polygon {path:?}");
        }
        assert!(inked > 3000, "only {inked} of 4000 strokes drew anything");
    }

    #[test]
    fn single_segment_polygon_is_plotters_polygon() {
        let mut state = 5u64;
        for _ in 0..20_000 {
            let a = (lcg(&mut state, 2000) - 1000, lcg(&mut state, 2000) - 1000);
            let b = (
                a.0 + lcg(&mut state, 21) - 10,
                a.1 + lcg(&mut state, 21) - 10,
            );
            let width = 1 + lcg(&mut state, 6) as u32;
            let mut got = Vec::new();
            polygonize_into(&[a, b], width, &mut got);
            assert_eq!(
                got,
                plotters_backend::rasterizer::polygonize(&[a, b], width)
            );
        }
    }

    #[test]
    fn pooled_buffers_are_painted_over() {
        // A figure drawn into pixel and output buffers that held another
        // figure is the same as one drawn into fresh buffers.
        let dir = std::env::temp_dir().join(format!("bondsim-pool-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let small = Chart::new("small", "x [m]", "y [m]").with(Series::new(
            "a",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 1.0, 0.5],
        ));
        let busy = Chart::new("busy", "x [m]", "y [m]").with(Series::new(
            "b",
            (0..500).map(f64::from).collect(),
            (0..500).map(|i| f64::from(i % 17)).collect(),
        ));
        draw(&dir.join("first.png"), &small).unwrap();
        for _ in 0..POOL_MAX {
            draw_stacked(&dir.join("busy.png"), &[busy.clone(), busy.clone()]).unwrap();
        }
        draw(&dir.join("again.png"), &small).unwrap();
        let first = std::fs::read(dir.join("first.png")).unwrap();
        assert_eq!(first, std::fs::read(dir.join("again.png")).unwrap());
        assert_ne!(first, std::fs::read(dir.join("busy.png")).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn paeth_predictor_is_the_specification() {
        for a in 0..=255u8 {
            for b in (0..=255u8).step_by(3) {
                for c in (0..=255u8).step_by(5) {
                    let p = i16::from(a) + i16::from(b) - i16::from(c);
                    let (pa, pb, pc) = (
                        (p - i16::from(a)).abs(),
                        (p - i16::from(b)).abs(),
                        (p - i16::from(c)).abs(),
                    );
                    let want = if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        b
                    } else {
                        c
                    };
                    assert_eq!(paeth_predictor(a, b, c), want, "{a} {b} {c}");
                }
            }
        }
        // The dispatched row filter (AVX2 here if available) and the
        // baseline one agree, at lengths around the 32-byte blocks.
        let mut state = 11u64;
        for n in [3usize, 6, 33, 35, 36, 99, 2700] {
            let cur: Vec<u8> = (0..n).map(|_| lcg(&mut state, 256) as u8).collect();
            let prev: Vec<u8> = (0..n).map(|_| lcg(&mut state, 256) as u8).collect();
            let (mut fast, mut plain) = (vec![0u8; n], vec![0u8; n]);
            paeth_row(&cur, &prev, &mut fast);
            paeth_row_generic(&cur, &prev, &mut plain);
            assert_eq!(fast, plain, "{n}");
        }
    }

    #[test]
    fn png_encoding_matches_the_png_crate() {
        // Random pixels (every filter case), flat areas and thin lines, in
        // sizes whose rows are not a multiple of the 32-byte blocks.
        let mut state = 3u64;
        for &(w, h) in &[(1u32, 1u32), (2, 3), (37, 11), (300, 40), (900, 64)] {
            let n = (w * h * 3) as usize;
            let mut rgb: Vec<u8> = (0..n).map(|_| lcg(&mut state, 256) as u8).collect();
            // Mostly white, as a figure (the png crate stores data that
            // does not compress uncompressed).
            for (i, v) in rgb.iter_mut().enumerate() {
                if (i / 7) % 13 != 0 {
                    *v = 255;
                }
            }
            let mut want = Vec::new();
            {
                use image::ImageEncoder;
                use image::codecs::png::{CompressionType, FilterType, PngEncoder};
                PngEncoder::new_with_quality(&mut want, CompressionType::Fast, FilterType::Paeth)
                    .write_image(&rgb, w, h, image::ColorType::Rgb8)
                    .unwrap();
            }
            let got = encode_png(&rgb, (w, h), Vec::new()).unwrap();
            // The png crate stores small images uncompressed.
            if w * h >= 10_000 {
                assert!(got == want, "{w} x {h}");
            }
            let back = image::load_from_memory(&got).unwrap().to_rgb8();
            assert_eq!(back.into_raw(), rgb);
        }
        assert!(encode_png(&[0; 5], (1, 2), Vec::new()).is_err());
    }

    #[test]
    fn case_colours_are_stable() {
        assert_eq!(case_color(1), case_color(1 + PALETTE.len()));
        assert_ne!(case_color(0), case_color(1));
    }
}
