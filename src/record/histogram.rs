//! Histograms of a campaign's metrics (`plotters`, SVG and PNG): how the samples spread, with the
//! criterion's limit drawn where it falls.

use std::path::Path;

use plotters::prelude::*;

use super::plots::{Drawing, FigureFiles, write_svg_and_png};

/// A histogram of `values` with `bins` equal bins over their range (log₁₀ of them with `log_x`),
/// and the `limit` as a vertical line (the axis stretches to it).
pub struct Histogram<'a> {
    pub title: String,
    /// The x axis title, with its unit.
    pub x_label: String,
    pub values: &'a [f64],
    pub limit: Option<f64>,
    pub log_x: bool,
    pub bins: usize,
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    h: &Histogram<'_>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let map = |v: f64| {
        if h.log_x {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    };
    let xs: Vec<f64> = h
        .values
        .iter()
        .filter_map(|&v| map(v))
        .filter(|x| x.is_finite())
        .collect();
    let limit = h.limit.and_then(map).filter(|x| x.is_finite());
    // Bins span the samples; the axis also reaches the limit.
    let (mut lo, mut hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        let mid = if lo.is_finite() { lo } else { 0.0 };
        let half = if mid == 0.0 { 0.5 } else { 0.05 * mid.abs() };
        (lo, hi) = (mid - half, mid + half);
    }
    let bins = h.bins.max(1);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for &x in &xs {
        let b = (((x - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let (mut x0, mut x1) = (lo, hi);
    if let Some(l) = limit {
        (x0, x1) = (x0.min(l), x1.max(l));
    }
    let pad = 0.03 * (x1 - x0);
    let mut chart = ChartBuilder::on(&root)
        .caption(&h.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), 0.0..top)
        .map_err(err)?;
    let log_x = h.log_x;
    chart
        .configure_mesh()
        .x_desc(h.x_label.as_str())
        .y_desc("samples")
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v: &f64| {
            if log_x {
                format!("{:.2e}", 10f64.powf(*v))
            } else {
                format!("{v:.3e}")
            }
        })
        .y_label_formatter(&|v: &f64| format!("{v:.0}"))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    let bar = ShapeStyle::from(&RGBColor(70, 130, 180)).filled();
    chart
        .draw_series(counts.iter().enumerate().map(|(b, &c)| {
            let x0 = lo + b as f64 * width;
            Rectangle::new([(x0, 0.0), (x0 + width * 0.95, c as f64)], bar)
        }))
        .map_err(err)?
        .label(format!("{} samples", xs.len()))
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], bar));
    if let Some(l) = limit {
        let red = ShapeStyle::from(&RGBColor(200, 40, 40)).stroke_width(2);
        chart
            .draw_series(LineSeries::new([(l, 0.0), (l, top)], red))
            .map_err(err)?
            .label("criterion's limit")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], red));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

impl Drawing for Histogram<'_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self)
    }
}

/// Writes the histogram to `<stem>.svg` and `<stem>.png`.
pub fn write_histogram(h: &Histogram<'_>, stem: &Path) -> Result<FigureFiles, String> {
    write_svg_and_png(h, stem)
}
