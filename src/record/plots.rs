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
    /// The line's colour; `None` takes the next of the figure's own sequence.
    pub colour: Option<Rgb>,
}

/// A colour as red, green, blue.
pub type Rgb = [u8; 3];

/// Okabe and Ito's eight colours, told apart with every common colour-vision deficiency; black
/// last.
const SERIES_COLOURS: [Rgb; 8] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [240, 228, 66],
    [0, 0, 0],
];

/// The `i`-th colour of the figures' sequence (Okabe–Ito, then plotters' 99-colour palette).
fn series_colour(i: usize) -> Rgb {
    SERIES_COLOURS.get(i).copied().unwrap_or_else(|| {
        let c = Palette99::pick(i - SERIES_COLOURS.len()).to_rgba();
        [c.0, c.1, c.2]
    })
}

/// One colour per name, the same in every figure and recording of a report: the names sorted,
/// each given the colour of its place.
#[derive(Debug, Clone)]
pub struct ColourKey {
    names: Vec<String>,
}

impl ColourKey {
    pub fn new<'n>(names: impl IntoIterator<Item = &'n str>) -> Self {
        let mut names: Vec<String> = names.into_iter().map(str::to_string).collect();
        names.sort();
        names.dedup();
        Self { names }
    }

    /// The name's colour; a name not in the key gets the colour after the key's own.
    pub fn colour(&self, name: &str) -> Rgb {
        let i = self.names.iter().position(|n| n == name);
        series_colour(i.unwrap_or(self.names.len()))
    }

    /// The names with their colours, in order.
    pub fn entries(&self) -> impl Iterator<Item = (&str, Rgb)> {
        self.names.iter().map(|n| (n.as_str(), self.colour(n)))
    }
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

/// The smallest and largest t and y of `lines` as drawn; `None` when there is no point.
fn extent(lines: &[Vec<(f64, f64)>]) -> Option<[f64; 4]> {
    let mut e = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for &(x, y) in lines.iter().flatten() {
        e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
    }
    e[0].is_finite().then_some(e)
}

/// The union of two extents.
fn union(a: Option<[f64; 4]>, b: Option<[f64; 4]>) -> Option<[f64; 4]> {
    match (a, b) {
        (Some(a), Some(b)) => Some([
            a[0].min(b[0]),
            a[1].max(b[1]),
            a[2].min(b[2]),
            a[3].max(b[3]),
        ]),
        (a, b) => a.or(b),
    }
}

/// The axes' ranges for an extent: a unit range where it is empty or flat, whole decades on a
/// log axis (at most [`LOG_DECADES`] below the top), 5 % padding on a linear one.
fn axes(extent: Option<[f64; 4]>, log_y: bool) -> ((f64, f64), (f64, f64)) {
    let [mut x0, mut x1, mut y0, mut y1] = extent.unwrap_or([0.0, 1.0, f64::NAN, f64::NAN]);
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = (0.0, 1.0);
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        let mid = if y0.is_finite() { y0 } else { 0.0 };
        (y0, y1) = (mid - 1.0, mid + 1.0);
    }
    if log_y {
        // Five decades below the largest value: what a start exactly on the path (e_p = 0 at
        // t = 0) would stretch to 1e-16 stays readable.
        (y0, y1) = (y0.max(y1 - LOG_DECADES).floor(), y1.ceil());
    } else {
        let pad = 0.05 * (y1 - y0);
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    ((x0, x1), (y0, y1))
}

/// What one plot area shows and how.
struct PanelStyle<'s> {
    caption: &'s str,
    caption_size: u32,
    x_label: &'s str,
    y_label: &'s str,
    log_y: bool,
    x: (f64, f64),
    y: (f64, f64),
    /// Draw the lines' labels as a legend in the plot.
    legend: bool,
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Draws `lines` into `area` with the axes of `style`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    lines: &[Line<'_>],
    style: &PanelStyle<'_>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let ((x0, x1), (y0, y1)) = (style.x, style.y);
    let mut chart = ChartBuilder::on(area)
        .caption(style.caption, ("sans-serif", style.caption_size))
        .margin(10)
        .x_label_area_size(if style.x_label.is_empty() { 24 } else { 44 })
        .y_label_area_size(if style.y_label.is_empty() { 52 } else { 78 })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let log_y = style.log_y;
    chart
        .configure_mesh()
        .x_desc(style.x_label)
        .y_desc(style.y_label)
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .x_labels(6)
        .y_labels(if log_y { (y1 - y0) as usize + 1 } else { 6 })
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
    let mut next = 0;
    for line in lines {
        let mut pts = thin(points(line, log_y), area.dim_in_pixel().0 as usize / 2);
        for p in &mut pts {
            p.1 = p.1.clamp(y0, y1);
        }
        // A line starts at its first point above the floor: a start exactly on the path (e_p = 0
        // at t = 0) is no rise from the floor, and plotters' bitmap backend draws that steep
        // first segment of a wide line with a spike below the axis.
        let floor = pts.iter().take_while(|p| p.1 <= y0).count();
        pts.drain(..floor);

        let shape = if line.reference {
            ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1)
        } else {
            let colour = line.colour.unwrap_or_else(|| {
                next += 1;
                series_colour(next - 1)
            });
            ShapeStyle::from(&rgb(colour)).stroke_width(2)
        };
        let series = chart
            .draw_series(LineSeries::new(pts, shape))
            .map_err(err)?;
        if style.legend && !line.label.is_empty() {
            series
                .label(line.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], shape));
        }
    }
    if style.legend && lines.iter().any(|l| !l.label.is_empty()) {
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    Ok(())
}

/// At most two points per one of `buckets` runs of consecutive points: each run's lowest and
/// highest, in their order, so that a line drawn `buckets` pixels wide keeps every peak (and
/// the SVG stays small).
fn thin(points: Vec<(f64, f64)>, buckets: usize) -> Vec<(f64, f64)> {
    let buckets = buckets.max(1);
    if points.len() <= 2 * buckets {
        return points;
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for run in points.chunks(per) {
        let by_y = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(low), Some(high)) = (run.iter().min_by(by_y), run.iter().max_by(by_y)) else {
            continue;
        };
        if low.0 <= high.0 {
            out.extend([*low, *high]);
        } else {
            out.extend([*high, *low]);
        }
    }
    out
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
    let drawn: Vec<Vec<(f64, f64)>> = figure
        .lines
        .iter()
        .map(|l| points(l, figure.log_y))
        .collect();
    let (x, y) = axes(extent(&drawn), figure.log_y);
    let style = PanelStyle {
        caption: &figure.title,
        caption_size: 22,
        x_label: "t (s)",
        y_label: &figure.y_label,
        log_y: figure.log_y,
        x,
        y,
        legend: true,
    };
    draw_panel(&root, &figure.lines, &style)?;
    root.present().map_err(err)
}

/// Draws the labels of `chart`'s series as a legend box at `position`.
pub(super) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(position)
        .draw()
        .map_err(|e| e.to_string())
}

/// A picture `plotters` can draw on any backend, so that it is written as SVG and PNG alike.
pub(super) trait Drawing {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static;

    /// Width and height, pixels.
    fn size(&self) -> (u32, u32) {
        SIZE
    }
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

/// One small plot of a [`SmallMultiples`].
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    pub title: String,
    pub lines: Vec<Line<'a>>,
}

/// A row of panels that share one quantity: its y axis is the same in every panel.
#[derive(Debug, Clone)]
pub struct PanelRow<'a> {
    /// The quantity, with its unit.
    pub y_label: String,
    pub log_y: bool,
    pub panels: Vec<Panel<'a>>,
}

/// Small multiples: a grid of small time plots, one row per quantity, with one t axis for all and
/// one y axis per row, and one legend for the figure (each series keeps its colour in every
/// panel).
#[derive(Debug, Clone)]
pub struct SmallMultiples<'a> {
    pub title: String,
    pub rows: Vec<PanelRow<'a>>,
    /// The series' names and colours, drawn once above the grid.
    pub legend: Vec<(String, Rgb)>,
}

/// Each line of one panel, as drawn.
type PanelPoints = Vec<Vec<(f64, f64)>>;

/// Height of one row of small multiples, and of the title and legend strip, pixels.
const PANEL_HEIGHT: u32 = 250;
const HEADER_HEIGHT: u32 = 70;
const GRID_WIDTH: u32 = 1200;

impl SmallMultiples<'_> {
    fn columns(&self) -> usize {
        self.rows
            .iter()
            .map(|r| r.panels.len())
            .max()
            .unwrap_or(1)
            .max(1)
    }
}

fn draw_grid<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    grid: &SmallMultiples<'_>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let (header, body) = root.split_vertically(HEADER_HEIGHT);
    header
        .draw(&Text::new(
            grid.title.as_str(),
            (12, 8),
            ("sans-serif", 22).into_font(),
        ))
        .map_err(err)?;
    let mut x = 14;
    for (label, colour) in &grid.legend {
        let shape = ShapeStyle::from(&rgb(*colour)).stroke_width(3);
        header
            .draw(&PathElement::new(vec![(x, 52), (x + 24, 52)], shape))
            .map_err(err)?;
        header
            .draw(&Text::new(
                label.as_str(),
                (x + 30, 44),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(err)?;
        x += 40 + 9 * label.chars().count() as i32;
    }
    let columns = grid.columns();
    let drawn: Vec<Vec<PanelPoints>> = grid
        .rows
        .iter()
        .map(|row| {
            row.panels
                .iter()
                .map(|p| p.lines.iter().map(|l| points(l, row.log_y)).collect())
                .collect()
        })
        .collect();
    let t_extent = drawn
        .iter()
        .flatten()
        .map(|panel| extent(panel))
        .fold(None, union);
    let areas = body.split_evenly((grid.rows.len().max(1), columns));
    for (r, row) in grid.rows.iter().enumerate() {
        let row_extent = drawn[r].iter().map(|panel| extent(panel)).fold(None, union);
        let (_, y) = axes(row_extent, row.log_y);
        let (t, _) = axes(t_extent, row.log_y);
        for (c, panel) in row.panels.iter().enumerate() {
            let style = PanelStyle {
                caption: &panel.title,
                caption_size: 16,
                x_label: if r + 1 == grid.rows.len() {
                    "t (s)"
                } else {
                    ""
                },
                y_label: if c == 0 { &row.y_label } else { "" },
                log_y: row.log_y,
                x: t,
                y,
                legend: false,
            };
            draw_panel(&areas[r * columns + c], &panel.lines, &style)?;
        }
    }
    root.present().map_err(err)
}

impl Drawing for SmallMultiples<'_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw_grid(root, self)
    }

    fn size(&self) -> (u32, u32) {
        (
            GRID_WIDTH,
            HEADER_HEIGHT + PANEL_HEIGHT * self.rows.len().max(1) as u32,
        )
    }
}

/// Writes `grid` to `<stem>.svg` and `<stem>.png`.
pub fn write_small_multiples(
    grid: &SmallMultiples<'_>,
    stem: &Path,
) -> Result<FigureFiles, String> {
    write_svg_and_png(grid, stem)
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
        .draw_on(SVGBackend::new(&files.svg, drawing.size()).into_drawing_area())
        .map_err(|e| context(&files.svg, e))?;
    drawing
        .draw_on(BitMapBackend::new(&files.png, drawing.size()).into_drawing_area())
        .map_err(|e| context(&files.png, e))?;
    Ok(files)
}

/// Writes `figure` to `<stem>.svg` and `<stem>.png`.
pub fn write_figure(figure: &Figure<'_>, stem: &Path) -> Result<FigureFiles, String> {
    write_svg_and_png(figure, stem)
}
