#![doc = include_str!("../README.md")]

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// DejaVu Sans (Bitstream Vera license, see fonts/LICENSE-DejaVu.txt).
static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| ())
            .expect("the embedded font is valid");
    });
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    #[error("{}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    #[error("figure {title:?}: {reason}")]
    Empty { title: String, reason: String },
}

/// Colours used across figures (paper-like: blue, red, green, orange, purple, ...).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// One line.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry; `None` keeps it out of the legend.
    pub label: Option<String>,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// 1 = opaque.
    pub opacity: f64,
    pub width: u32,
    /// Optional shaded band: (lower, upper) per point.
    pub band: Option<Vec<(f64, f64)>>,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Series {
        Series {
            label: Some(label.into()),
            points,
            color,
            opacity: 1.0,
            width: 2,
            band: None,
        }
    }

    /// A line without a legend entry, drawn at `opacity` (e.g. earlier iterations).
    pub fn faint(points: Vec<(f64, f64)>, color: RGBColor, opacity: f64) -> Series {
        Series {
            label: None,
            points,
            color,
            opacity,
            width: 1,
            band: None,
        }
    }

    pub fn with_band(mut self, band: Vec<(f64, f64)>) -> Series {
        self.band = Some(band);
        self
    }

    pub fn with_width(mut self, width: u32) -> Series {
        self.width = width;
        self
    }
}

/// A bar chart: one bar per category, with symmetric error bars.
#[derive(Debug, Clone)]
pub struct Bars {
    pub categories: Vec<String>,
    pub values: Vec<f64>,
    pub errors: Vec<f64>,
    pub colors: Vec<RGBColor>,
}

/// One chart of a figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub bars: Option<Bars>,
    /// Fixed y range; computed from the data when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Names of the rows at y = 0, 1, 2, ... (e.g. a gait diagram's legs), shown instead of
    /// numbers on the y axis.
    pub y_categories: Option<Vec<String>>,
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }

    pub fn line(mut self, s: Series) -> Panel {
        self.series.push(s);
        self
    }

    pub fn bars(mut self, b: Bars) -> Panel {
        self.bars = Some(b);
        self
    }

    pub fn y_range(mut self, lo: f64, hi: f64) -> Panel {
        self.y_range = Some((lo, hi));
        self
    }

    /// Rows named `names` at y = 0, 1, 2, ... (the y range -0.5 .. n - 0.5).
    pub fn y_categories(mut self, names: Vec<String>) -> Panel {
        self.y_range = Some((-0.5, names.len() as f64 - 0.5));
        self.y_categories = Some(names);
        self
    }

    fn x_bounds(&self) -> (f64, f64) {
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0));
        bounds(xs, 0.0)
    }

    fn y_bounds(&self) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let lines = self.series.iter().flat_map(|s| {
            let band = s.band.iter().flatten().flat_map(|&(lo, hi)| [lo, hi]);
            s.points.iter().map(|p| p.1).chain(band)
        });
        let bars = self.bars.iter().flat_map(|b| {
            b.values
                .iter()
                .zip(&b.errors)
                .flat_map(|(v, e)| [v - e, v + e, 0.0])
        });
        bounds(lines.chain(bars), 0.05)
    }
}

/// Min and max of finite values, padded by `pad` of the span; (0, 1) when empty.
fn bounds(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = if hi - lo > 1e-12 {
        hi - lo
    } else {
        lo.abs().max(1.0)
    };
    (lo - pad * span, hi + pad * span)
}

/// Figure title: font size, line pitch, top offset and side margin (px). One line takes
/// the 40 px header the figures always had; each further line adds a line pitch.
const TITLE_FONT_PX: u32 = 24;
const TITLE_LINE_PX: u32 = 28;
const TITLE_TOP_PX: u32 = 8;
const TITLE_MARGIN_PX: u32 = 10;

fn title_font() -> FontDesc<'static> {
    ("sans-serif", TITLE_FONT_PX).into_font()
}

fn title_height(lines: usize) -> u32 {
    40 + TITLE_LINE_PX * (lines.max(1) as u32 - 1)
}

/// A grid of panels with a title.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    pub columns: usize,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
}

impl Figure {
    pub fn new(title: impl Into<String>, columns: usize) -> Figure {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            columns: columns.max(1),
            panel_size: (520, 340),
        }
    }

    pub fn panel(mut self, p: Panel) -> Figure {
        self.panels.push(p);
        self
    }

    pub fn panel_size(mut self, w: u32, h: u32) -> Figure {
        self.panel_size = (w, h);
        self
    }

    /// (rows, columns) of the grid: fewer panels than columns use fewer columns, so a
    /// one-panel figure gets the whole width.
    fn grid(&self) -> (usize, usize) {
        let cols = self.columns.min(self.panels.len()).max(1);
        (self.panels.len().div_ceil(cols).max(1), cols)
    }

    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        let width = cols as u32 * self.panel_size.0;
        (
            width,
            rows as u32 * self.panel_size.1 + title_height(self.title_lines(width).len()),
        )
    }

    /// The title broken at spaces into lines that fit `width` px less a margin (a single
    /// word wider than that stays whole), so a long verdict is read, not clipped.
    fn title_lines(&self, width: u32) -> Vec<String> {
        register_font();
        let font = title_font();
        let max_px = width.saturating_sub(2 * TITLE_MARGIN_PX);
        // Width in px of a line; if the font cannot measure it, 0.6 em per character.
        let fits = |line: &str| {
            let px = font
                .box_size(line)
                .map_or(line.chars().count() as u32 * TITLE_FONT_PX * 3 / 5, |b| b.0);
            px <= max_px
        };
        let mut lines: Vec<String> = Vec::new();
        for word in self.title.split(' ').filter(|w| !w.is_empty()) {
            match lines.last_mut() {
                Some(line) if fits(&format!("{line} {word}")) => {
                    line.push(' ');
                    line.push_str(word);
                }
                _ => lines.push(word.to_string()),
            }
        }
        if lines.is_empty() {
            lines.push(String::new());
        }
        lines
    }

    /// Writes `<stem>.png` and `<stem>.svg`; returns both paths.
    pub fn save(&self, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
        if self.panels.is_empty() {
            return Err(PlotError::Empty {
                title: self.title.clone(),
                reason: "has no panels".into(),
            });
        }
        register_font();
        if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| PlotError::Draw {
                path: dir.to_path_buf(),
                message: e.to_string(),
            })?;
        }
        let png = stem.with_extension("png");
        let svg = stem.with_extension("svg");
        let size = self.size();
        let err = |path: &Path| {
            let path = path.to_path_buf();
            move |e: String| PlotError::Draw {
                path: path.clone(),
                message: e,
            }
        };
        {
            let root = BitMapBackend::new(&png, size).into_drawing_area();
            self.draw(&root).map_err(err(&png))?;
            root.present()
                .map_err(|e| e.to_string())
                .map_err(err(&png))?;
        }
        {
            let root = SVGBackend::new(&svg, size).into_drawing_area();
            self.draw(&root).map_err(err(&svg))?;
            root.present()
                .map_err(|e| e.to_string())
                .map_err(err(&svg))?;
        }
        Ok([png, svg])
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let width = root.dim_in_pixel().0;
        let lines = self.title_lines(width);
        let (header, body) = root.split_vertically(title_height(lines.len()));
        let style = TextStyle::from(title_font()).pos(Pos::new(HPos::Center, VPos::Top));
        for (i, line) in lines.iter().enumerate() {
            let y = TITLE_TOP_PX + (i as u32 * TITLE_LINE_PX);
            header
                .draw(&Text::new(
                    line.as_str(),
                    ((width / 2) as i32, y as i32),
                    style.clone(),
                ))
                .map_err(e)?;
        }
        let areas = body.split_evenly(self.grid());
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        Ok(())
    }
}

fn with_opacity(c: RGBColor, opacity: f64) -> RGBAColor {
    c.mix(opacity.clamp(0.0, 1.0))
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let (y0, y1) = panel.y_bounds();
    if let Some(bars) = &panel.bars {
        let n = bars.categories.len().max(1);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16).into_font())
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.5..n as f64 - 0.5, y0..y1)
            .map_err(e)?;
        let cats = bars.categories.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_labels(n)
            .y_desc(&panel.y_label)
            .x_desc(&panel.x_label)
            .x_label_formatter(&|v| {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    cats.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        for (i, (&v, &err)) in bars.values.iter().zip(&bars.errors).enumerate() {
            let color = bars
                .colors
                .get(i)
                .copied()
                .unwrap_or(PALETTE[i % PALETTE.len()]);
            let v = if v.is_finite() { v } else { 0.0 };
            let x = i as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.35, 0.0), (x + 0.35, v)],
                    color.mix(0.8).filled(),
                )))
                .map_err(e)?;
            if err.is_finite() && err > 0.0 {
                chart
                    .draw_series(std::iter::once(ErrorBar::new_vertical(
                        x,
                        v - err,
                        v,
                        v + err,
                        BLACK.stroke_width(1),
                        8,
                    )))
                    .map_err(e)?;
            }
        }
        return Ok(());
    }

    let (x0, x1) = panel.x_bounds();
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16).into_font())
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let row_name = |v: &f64| {
        let names = panel.y_categories.as_deref().unwrap_or_default();
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 {
            names.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style(("sans-serif", 12))
        .light_line_style(WHITE.mix(0.0));
    if let Some(names) = &panel.y_categories {
        mesh.y_labels(names.len().max(1))
            .y_label_formatter(&row_name);
    }
    mesh.draw().map_err(e)?;
    for s in &panel.series {
        if let Some(band) = &s.band {
            let upper = s.points.iter().zip(band).map(|(p, b)| (p.0, b.1));
            let lower = s.points.iter().zip(band).rev().map(|(p, b)| (p.0, b.0));
            let poly: Vec<(f64, f64)> = upper.chain(lower).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    poly,
                    with_opacity(s.color, 0.2 * s.opacity).filled(),
                )))
                .map_err(e)?;
        }
    }
    let mut any_label = false;
    for s in &panel.series {
        let style = with_opacity(s.color, s.opacity).stroke_width(s.width);
        let pts = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let drawn = chart.draw_series(LineSeries::new(pts, style)).map_err(e)?;
        if let Some(label) = &s.label {
            any_label = true;
            let c = s.color;
            drawn.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
            });
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_png_and_svg_with_lines_bands_and_bars() {
        let dir = tempfile::tempdir().unwrap();
        let sine: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64, (i as f64 / 10.0).sin()))
            .collect();
        let band = sine.iter().map(|p| (p.1 - 0.1, p.1 + 0.1)).collect();
        let fig = Figure::new("test figure", 2)
            .panel(
                Panel::new("lines", "t (s)", "angle (rad)")
                    .line(Series::new("sin", sine.clone(), PALETTE[0]).with_band(band))
                    .line(Series::faint(
                        sine.iter().map(|p| (p.0, -p.1)).collect(),
                        PALETTE[1],
                        0.3,
                    )),
            )
            .panel(Panel::new("bars", "", "m/s").bars(Bars {
                categories: vec!["a".into(), "b".into()],
                values: vec![0.1, 0.2],
                errors: vec![0.01, 0.02],
                colors: vec![],
            }));
        let [png, svg] = fig.save(&dir.path().join("sub/fig")).unwrap();
        let png_bytes = std::fs::read(&png).unwrap();
        assert_eq!(&png_bytes[1..4], b"PNG");
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        assert!(svg_text.contains("<svg") && svg_text.contains("test figure"));
        assert!(svg_text.contains("angle (rad)"), "axis label missing");
    }

    #[test]
    fn fewer_panels_than_columns_take_the_whole_width() {
        let panel = || {
            Panel::new("the panel", "x", "y").line(Series::new(
                "l",
                vec![(0.0, 0.0), (1.0, 1.0)],
                PALETTE[0],
            ))
        };
        let one = Figure::new("one", 2).panel(panel());
        assert_eq!((one.grid(), one.size()), ((1, 1), (520, 380)));
        let three = Figure::new("three", 2)
            .panel(panel())
            .panel(panel())
            .panel(panel());
        assert_eq!((three.grid(), three.size()), ((2, 2), (1040, 720)));
        // The panel is drawn over the whole width: its caption is centred at x = 260 px.
        let dir = tempfile::tempdir().unwrap();
        let [_, svg] = one.save(&dir.path().join("one")).unwrap();
        let text = std::fs::read_to_string(svg).unwrap();
        let caption = text.find(">\nthe panel\n</text>").expect("panel caption");
        let start = text[..caption]
            .rfind("<text x=\"")
            .expect("caption element")
            + 9;
        let x: f64 = text[start..].split('"').next().unwrap().parse().unwrap();
        assert_eq!(x, 260.0, "caption x");
    }

    #[test]
    fn a_long_title_wraps_inside_the_figure() {
        let panel = Panel::new("p", "x", "y").line(Series::new(
            "l",
            vec![(0.0, 0.0), (1.0, 1.0)],
            PALETTE[0],
        ));
        let words: Vec<String> = (0..60).map(|i| format!("failure{i}")).collect();
        let fig = Figure::new(words.join(" "), 2).panel(panel);
        let (width, height) = fig.size();
        let lines = fig.title_lines(width);
        assert!(lines.len() >= 3, "{lines:?}");
        // Every word, in order, on lines that fit inside the margins.
        assert_eq!(lines.join(" "), words.join(" "));
        for line in &lines {
            let px = title_font().box_size(line).unwrap().0;
            assert!(px <= width - 2 * TITLE_MARGIN_PX, "{line}: {px} px");
        }
        // The header grows by a line pitch per extra line, the panel keeps its size.
        assert_eq!(height, 340 + 40 + TITLE_LINE_PX * (lines.len() as u32 - 1));
        let dir = tempfile::tempdir().unwrap();
        let [_, svg] = fig.save(&dir.path().join("long")).unwrap();
        let text = std::fs::read_to_string(svg).unwrap();
        for line in &lines {
            assert!(text.contains(line.as_str()), "{line} not drawn");
        }
        // A short title stays on one line.
        assert_eq!(Figure::new("one line", 1).title_lines(520), ["one line"]);
    }

    #[test]
    fn an_empty_figure_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        assert!(Figure::new("x", 1).save(&dir.path().join("f")).is_err());
    }
}
