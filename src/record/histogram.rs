//! Histograms of a campaign's metrics (`plotters`, SVG and PNG): how the samples spread, with the
//! criterion's limit drawn where it falls.

use std::path::Path;

use plotters::prelude::*;

use super::plots::{Drawing, FigureFiles, draw_legend, write_svg_and_png};

/// A histogram of `values` with `bins` equal bins over their range (log₁₀ of them with `log_x`),
/// and the `limit` as a vertical line. The axis stretches to the limit only while that leaves
/// the bars readable (the limit at most [`LIMIT_REACH`] data spans away); a limit further off is
/// named in the legend with the side it lies on.
pub struct Histogram<'a> {
    pub title: String,
    /// The x axis title, with its unit.
    pub x_label: String,
    pub values: &'a [f64],
    pub limit: Option<f64>,
    pub log_x: bool,
    pub bins: usize,
    /// Samples without a value (they did not run to the end): counted in the legend.
    pub unmeasured: usize,
}

/// How many spans of the data the axis may stretch beyond them to show the limit.
const LIMIT_REACH: f64 = 2.0;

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
    let most = counts.iter().copied().max().unwrap_or(0).max(1);
    let top = most as f64 + 0.5;
    let reach = LIMIT_REACH * (hi - lo);
    let shown_limit = limit.filter(|&l| l >= lo - reach && l <= hi + reach);
    let (mut x0, mut x1) = (lo, hi);
    if let Some(l) = shown_limit {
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
    let unit = |v: f64| if log_x { 10f64.powf(v) } else { v };
    chart
        .configure_mesh()
        .x_desc(h.x_label.as_str())
        .y_desc("samples")
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        // A tick within rounding of zero is zero, not 1e-16.
        .x_label_formatter(&|v: &f64| match v.abs() < 1e-9 * (x1 - x0) {
            true if !log_x => "0".to_string(),
            _ => format!("{:.3e}", unit(*v)),
        })
        // Whole counts only, each once.
        .y_labels((most + 1).min(11))
        .y_label_formatter(&|v: &f64| {
            if (v - v.round()).abs() < 1e-9 {
                format!("{v:.0}")
            } else {
                String::new()
            }
        })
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
        .label(if h.unmeasured == 0 {
            format!("{} samples", xs.len())
        } else {
            format!(
                "{} samples; {} did not run to the end",
                xs.len(),
                h.unmeasured
            )
        })
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], bar));
    let red = ShapeStyle::from(&RGBColor(200, 40, 40)).stroke_width(2);
    match (limit, shown_limit) {
        (Some(l), Some(_)) => {
            chart
                .draw_series(LineSeries::new([(l, 0.0), (l, top)], red))
                .map_err(err)?
                .label("criterion's limit")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], red));
        }
        (Some(l), None) => {
            // Off the axis: named in the legend, with the side it lies on.
            let side = if l > hi { "→" } else { "←" };
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(err)?
                .label(format!(
                    "criterion's limit {:.3e} {side} (off the axis)",
                    unit(l)
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], red));
        }
        _ => {}
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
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
