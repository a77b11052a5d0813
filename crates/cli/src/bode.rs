//! Bode diagrams: gain (dB) and phase (degrees) against frequency on a
//! logarithmic axis, as one PNG with two panels.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{GlyphBackend, PlotError, draw_custom_png};

/// Width and height of the figure, px.
const SIZE: (u32, u32) = (900, 750);

/// Draws the gain and phase of `title`'s frequency response into `path`.
/// `freq` in Hz (positive, increasing), `gain_db` and `phase_deg` one per
/// frequency.
pub fn draw_bode(
    path: &Path,
    title: &str,
    freq: &[f64],
    gain_db: &[f64],
    phase_deg: &[f64],
) -> Result<(), PlotError> {
    let lo = freq.first().copied().unwrap_or(0.01);
    let hi = freq.last().copied().unwrap_or(100.0).max(lo * 1.0001);
    draw_custom_png(path, SIZE, |root| {
        paint(root, title, (lo, hi), freq, gain_db, phase_deg)
    })
}

fn paint(
    root: &DrawingArea<GlyphBackend<'_, BitMapBackend<'_>>, Shift>,
    title: &str,
    (lo, hi): (f64, f64),
    freq: &[f64],
    gain_db: &[f64],
    phase_deg: &[f64],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let root = root
        .titled(title, ("sans-serif", 22).into_font())
        .map_err(e)?;
    let panels = root.split_evenly((2, 1));
    let data = [
        ("gain [dB]", gain_db, RGBColor(31, 119, 180)),
        ("phase [deg]", phase_deg, RGBColor(214, 39, 40)),
    ];
    for (panel, (label, ys, color)) in panels.iter().zip(data) {
        let finite = ys.iter().copied().filter(|v| v.is_finite());
        let (ymin, ymax) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (ymin, ymax) = if ymin.is_finite() && ymax > ymin {
            let pad = 0.05 * (ymax - ymin);
            (ymin - pad, ymax + pad)
        } else if ymin.is_finite() {
            (ymin - 1.0, ymin + 1.0)
        } else {
            (-1.0, 1.0)
        };
        let mut ctx = ChartBuilder::on(panel)
            .margin(12)
            .margin_right(36)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((lo..hi).log_scale(), ymin..ymax)
            .map_err(e)?;
        ctx.configure_mesh()
            .x_desc("frequency [Hz]")
            .y_desc(label)
            .axis_desc_style(("sans-serif", 17))
            .label_style(("sans-serif", 14))
            .x_label_formatter(&|v| format_hz(*v))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(244, 244, 244))
            .draw()
            .map_err(e)?;
        let points: Vec<(f64, f64)> = freq
            .iter()
            .zip(ys)
            .filter(|(f, y)| f.is_finite() && **f > 0.0 && y.is_finite())
            .map(|(f, y)| (*f, *y))
            .collect();
        ctx.draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(e)?;
    }
    Ok(())
}

/// A frequency tick: plain decimals, no trailing zeros.
fn format_hz(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::format_hz;

    #[test]
    fn ticks_have_no_trailing_zeros() {
        assert_eq!(format_hz(0.01), "0.01");
        assert_eq!(format_hz(0.5), "0.5");
        assert_eq!(format_hz(100.0), "100");
    }
}
