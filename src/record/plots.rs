//! Figures people read, drawn with `plotters`: axis titles with units, ticks, a grid, a legend,
//! log-scale errors; each written as SVG and PNG.
//!
//! A log-scale figure plots log₁₀ of its values on a linear axis labelled in powers of ten, so
//! that convergence from centimetres to micrometres reads at a glance.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

/// Where the text of the figures comes from: a TrueType font of the system (Debian's
/// `fonts-dejavu-core`). `plotters` draws no text without one.
const FONT_FILES: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers the font once; the error says which files were tried.
fn font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let bytes = FONT_FILES
            .iter()
            .find_map(|path| std::fs::read(path).ok())
            .ok_or_else(|| {
                format!(
                    "no font for the plots (tried {}; install fonts-dejavu-core)",
                    FONT_FILES.join(", ")
                )
            })?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| "the plots' font cannot be read".to_string())
    })
    .clone()
}

/// One line of a figure.
#[derive(Debug, Clone)]
pub struct Line<'a> {
    pub label: String,
    pub time: &'a [f64],
    pub values: &'a [f64],
    /// Drawn thin and grey: a limit or a reference, not a signal.
    pub reference: bool,
}

/// A time plot: lines over t (s).
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    pub title: String,
    /// The y axis title, with its unit.
    pub y_label: String,
    pub log_y: bool,
    pub lines: Vec<Line<'a>>,
}

/// The files a figure was written to.
#[derive(Debug, Clone)]
pub struct FigureFiles {
    pub svg: PathBuf,
    pub png: PathBuf,
}

const SIZE: (u32, u32) = (960, 540);

/// Decades a log-scale figure shows below its largest value.
const LOG_DECADES: f64 = 5.0;

/// The points of `line` as drawn: finite values, log₁₀ of the positive ones on a log axis.
fn points(line: &Line<'_>, log_y: bool) -> Vec<(f64, f64)> {
    line.time
        .iter()
        .zip(line.values)
        .filter_map(|(&t, &v)| {
            let y = if log_y {
                (v > 0.0).then(|| v.log10())?
            } else {
                v
            };
            (t.is_finite() && y.is_finite()).then_some((t, y))
        })
        .collect()
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    figure: &Figure<'_>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let lines: Vec<(&Line<'_>, Vec<(f64, f64)>)> = figure
        .lines
        .iter()
        .map(|l| (l, points(l, figure.log_y)))
        .collect();
    let all = lines.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = (0.0, 1.0);
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        let mid = if y0.is_finite() { y0 } else { 0.0 };
        (y0, y1) = (mid - 1.0, mid + 1.0);
    }
    if figure.log_y {
        // Five decades below the largest value: what a start exactly on the path (e_p = 0 at
        // t = 0) would stretch to 1e-16 stays readable.
        (y0, y1) = (y0.max(y1 - LOG_DECADES).floor(), y1.ceil());
    } else {
        let pad = 0.05 * (y1 - y0);
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(&figure.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let log_y = figure.log_y;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(figure.y_label.as_str())
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .y_labels(if log_y { (y1 - y0) as usize + 1 } else { 10 })
        .y_label_formatter(&|v: &f64| {
            if !log_y {
                format!("{v:.3}")
            } else if (v - v.round()).abs() < 1e-6 {
                format!("1e{:.0}", v.round())
            } else {
                String::new()
            }
        })
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    let mut colour = 0;
    for (line, mut pts) in lines {
        for p in &mut pts {
            p.1 = p.1.clamp(y0, y1);
        }
        let style = if line.reference {
            ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1)
        } else {
            colour += 1;
            ShapeStyle::from(&Palette99::pick(colour - 1)).stroke_width(2)
        };
        let series = chart
            .draw_series(LineSeries::new(pts, style))
            .map_err(err)?;
        if !line.label.is_empty() {
            series
                .label(line.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        }
    }
    if figure.lines.iter().any(|l| !l.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// A picture `plotters` can draw on any backend, so that it is written as SVG and PNG alike.
pub(super) trait Drawing {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

impl Drawing for Figure<'_> {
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

/// Writes `drawing` to `<stem>.svg` and `<stem>.png`.
pub(super) fn write_svg_and_png(
    drawing: &impl Drawing,
    stem: &Path,
) -> Result<FigureFiles, String> {
    font()?;
    let files = FigureFiles {
        svg: stem.with_extension("svg"),
        png: stem.with_extension("png"),
    };
    let context = |path: &Path, e: String| format!("plot {}: {e}", path.display());
    drawing
        .draw_on(SVGBackend::new(&files.svg, SIZE).into_drawing_area())
        .map_err(|e| context(&files.svg, e))?;
    drawing
        .draw_on(BitMapBackend::new(&files.png, SIZE).into_drawing_area())
        .map_err(|e| context(&files.png, e))?;
    Ok(files)
}

/// Writes `figure` to `<stem>.svg` and `<stem>.png`.
pub fn write_figure(figure: &Figure<'_>, stem: &Path) -> Result<FigureFiles, String> {
    write_svg_and_png(figure, stem)
}
