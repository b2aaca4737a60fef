//! Plots (cargo feature `plot`, with `plotters`): line plots, projections
//! of a point set, maps over impact angle and speed, and the pictures of a
//! collision and of a sweep.
//!
//! Every plot is written as an SVG and, when a TrueType font is found (see
//! [`png_font`]), as a PNG beside it; each file is written atomically
//! (a temporary file, then a rename), so a reader never sees half a picture.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod collision;

pub use collision::{ColourBy, sweep_report};
/// The colour of a map's cell ([`impact_map`]).
pub use plotters::style::RGBColor;

/// Register a TrueType font for the plots' text (plotters lays text out with
/// `ab_glyph` for both backends): `$SPED_FONT`, else DejaVu Sans or
/// Liberation Sans where Linux distributions put them, or Arial on macOS.
/// Returns false when none is found, or when `SPED_FONT` is `none` (no
/// pictures, e.g. on a headless node): the PNG copies are then skipped and
/// the SVG fails with a message asking for `SPED_FONT`.
pub fn png_font() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        if std::env::var_os("SPED_FONT").is_some_and(|f| f == "none") {
            return false;
        }
        let mut candidates: Vec<PathBuf> = std::env::var_os("SPED_FONT").map(PathBuf::from).into_iter().collect();
        if let Some(f) = candidates.first().filter(|f| std::fs::metadata(f).is_err()) {
            eprintln!("sped: warning: SPED_FONT = {} cannot be read; looking for a system font", f.display());
        }
        candidates.extend(
            [
                "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                "/usr/share/fonts/TTF/DejaVuSans.ttf",
                "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
                "/System/Library/Fonts/Supplemental/Arial.ttf",
            ]
            .map(PathBuf::from),
        );
        for c in candidates {
            if let Ok(bytes) = std::fs::read(&c) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

/// Draw `$body` (with the drawing area bound to `$root`) into an SVG at
/// `$path` and, when a font is available, a PNG beside it, each written
/// atomically (temp file, then rename).
macro_rules! render_both {
    ($path:expr, $size:expr, $root:ident => $body:block) => {{
        let path: &Path = $path;
        let font = png_font();
        let mut svg = String::new();
        {
            let $root = SVGBackend::with_string(&mut svg, $size).into_drawing_area();
            let draw = || -> Result<(), Box<dyn std::error::Error>> {
                $body
                $root.present()?;
                Ok(())
            };
            draw().map_err(|e| -> Box<dyn std::error::Error> {
                if font { e } else { format!("{e}: no TrueType font found for the plots' text; set SPED_FONT to a .ttf file").into() }
            })?;
        }
        write_text(path, &svg)?;
        if font {
            let png = path.with_extension("png");
            // The encoder picks the format from the extension: keep `.png`.
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let tmp = path.with_file_name(format!(".{stem}.{}.tmp.png", std::process::id()));
            {
                let $root = BitMapBackend::new(&tmp, $size).into_drawing_area();
                $body
                $root.present()?;
            }
            std::fs::rename(&tmp, &png)?;
        }
    }};
}

/// Write `text` to `path` atomically (temp file, then rename): the SVGs,
/// and the CSV tables written beside them.
pub fn write_text(path: &Path, text: &str) -> std::io::Result<()> {
    crate::core::snapshot::write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// One named line of a plot.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// Axis scale.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Logarithmic (positive values only).
    Log,
}

/// A short axis label: three significant digits, scientific notation
/// outside [0.01, 1e4) (log axes otherwise print values such as
/// 0.30000000000000004).
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    }
}

/// Draw `series` as lines with markers, their names in a legend right of
/// the chart, into an SVG at `path` and a PNG beside it (atomically).
pub fn plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    scales: (Scale, Scale),
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error>> {
    let pts = || series.iter().flat_map(|s| s.points.iter().copied());
    let ok = |v: f64, s: Scale| v.is_finite() && (s == Scale::Linear || v > 0.0);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in pts() {
        if ok(x, scales.0) && ok(y, scales.1) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    // No drawable point (an empty plot): a unit range; one value: a range
    // around it that stays positive on a log axis.
    let widen = |lo: f64, hi: f64, s: Scale| {
        if !lo.is_finite() {
            match s {
                Scale::Log => (1.0, 10.0),
                Scale::Linear => (0.0, 1.0),
            }
        } else if lo < hi {
            (lo, hi)
        } else {
            match s {
                Scale::Log => (lo / 2.0, lo * 2.0),
                Scale::Linear => (lo - 1.0, lo + 1.0),
            }
        }
    };
    let (x0, x1) = widen(x0, x1, scales.0);
    let (y0, y1) = widen(y0, y1, scales.1);
    let pad = |lo: f64, hi: f64, s: Scale| match s {
        Scale::Log => (lo / 1.5, hi * 1.5),
        Scale::Linear => (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)),
    };
    let (x0, x1) = pad(x0, x1, scales.0);
    let (y0, y1) = pad(y0, y1, scales.1);
    // The legend in a column of its own right of the chart, wide enough
    // for its longest name, so that it never covers a line.
    let longest = series.iter().map(|s| s.name.chars().count()).max().unwrap_or(0);
    let legend_width = if series.is_empty() { 0 } else { (40 + 8 * longest as u32).min(480) };
    render_both!(path, (800 + legend_width, 560), root => {
        root.fill(&WHITE)?;
        let (chart_area, legend_area) = root.split_horizontally(800);
        let mut y = 60;
        for (k, s) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            legend_area.draw(&PathElement::new(vec![(4, y), (28, y)], color.stroke_width(2)))?;
            legend_area.draw(&Circle::new((16, y), 3, color.filled()))?;
            legend_area.draw(&Text::new(s.name.clone(), (34, y - 7), ("sans-serif", 14)))?;
            y += 22;
        }
        let mut builder = ChartBuilder::on(&chart_area);
        builder.caption(title, ("sans-serif", 22)).margin(12).x_label_area_size(45).y_label_area_size(70);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .x_label_formatter(&|v| tick(*v))
                    .y_label_formatter(&|v| tick(*v))
                    .draw()?;
                for (k, s) in series.iter().enumerate() {
                    let color = Palette99::pick(k).to_rgba();
                    let points: Vec<(f64, f64)> =
                        s.points.iter().copied().filter(|&(x, y)| ok(x, scales.0) && ok(y, scales.1)).collect();
                    chart.draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))?;
                    chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
                }
            }};
        }
        match scales {
            (Scale::Log, Scale::Log) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?),
            (Scale::Linear, Scale::Log) => draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?),
            (Scale::Log, Scale::Linear) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?),
            (Scale::Linear, Scale::Linear) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
        }
    });
    Ok(())
}

/// The colour of `v ∈ [0, 1]` in [`projections`]: blue (0) to red (1).
pub fn blue_red(v: f64) -> RGBColor {
    let v = v.clamp(0.0, 1.0);
    RGBColor((255.0 * v) as u8, 40, (255.0 * (1.0 - v)) as u8)
}

/// A vertical colour bar of `colour` over `[lo, hi]` labelled `label`, on
/// `area`.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    label: &str,
    (lo, hi): (f64, f64),
    colour: &dyn Fn(f64) -> RGBColor,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let mut bar = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(40)
        .margin_right(8)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v))
        // (Fixed sizes: the defaults scale with the narrow bar's area.)
        .y_label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    let n = 100;
    bar.draw_series((0..n).map(|k| {
        let (a, b) = (lo + (hi - lo) * k as f64 / n as f64, lo + (hi - lo) * (k + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a), (1.0, b)], colour((k as f64 + 0.5) / n as f64).filled())
    }))?;
    Ok(())
}

/// How the points of [`projections`] are coloured.
#[derive(Clone, Copy, Debug)]
pub enum Colouring<'a> {
    /// By a value, blue at `range.0` to red at `range.1`, with a colour bar
    /// labelled `label` (with its unit).
    Field {
        /// One value a point.
        values: &'a [f64],
        /// The colour bar's label.
        label: &'a str,
        /// The values at the bar's ends.
        range: (f64, f64),
    },
    /// By category: point `k` in the colour of `names[index[k]]`, with a
    /// legend of the names.
    Categories {
        /// One category a point.
        index: &'a [usize],
        /// The categories' names and colours.
        names: &'a [(&'a str, RGBColor)],
    },
}

/// Three orthogonal projections of a point set (on the planes of the axes
/// `frame[0]`–`frame[1]`, `frame[0]`–`frame[2]`, `frame[1]`–`frame[2]`,
/// named a, b, c, in km), each point coloured as `colouring` says, with
/// its colour bar or legend, into an SVG at `path` (atomically).
pub fn projections(
    path: &Path,
    title: &str,
    points: &[crate::math::DVec3],
    colouring: Colouring<'_>,
    frame: [crate::math::DVec3; 3],
) -> Result<(), Box<dyn std::error::Error>> {
    let colour_of = |k: usize| match colouring {
        Colouring::Field { values, range: (lo, hi), .. } => {
            let v = values.get(k).copied().unwrap_or(lo);
            blue_red(if hi > lo { ((v - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.0 })
        }
        Colouring::Categories { index, names } => {
            index.get(k).and_then(|&c| names.get(c)).map_or(RGBColor(0, 0, 0), |n| n.1)
        }
    };
    let coords: Vec<[f64; 3]> =
        points.iter().map(|p| [p.dot(frame[0]) / 1e3, p.dot(frame[1]) / 1e3, p.dot(frame[2]) / 1e3]).collect();
    let r = coords.iter().flat_map(|c| c.iter().map(|v| v.abs())).fold(0.0, f64::max).max(f64::MIN_POSITIVE) * 1.05;
    render_both!(path, (1320, 460), root => {
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 20))?;
        let (plots, key) = root.split_horizontally(1210);
        let panels = plots.split_evenly((1, 3));
        for (panel, (i, j)) in panels.iter().zip([(0, 1), (0, 2), (1, 2)]) {
            let names = ["a", "b", "c"];
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(-r..r, -r..r)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .x_desc(format!("{} (km)", names[i]))
                .y_desc(format!("{} (km)", names[j]))
                .draw()?;
            // Draw in order of the hidden coordinate so nearer points cover.
            let hidden = 3 - i - j;
            let mut order: Vec<usize> = (0..coords.len()).collect();
            order.sort_by(|&a, &b| coords[a][hidden].total_cmp(&coords[b][hidden]));
            chart.draw_series(
                order.iter().map(|&k| Circle::new((coords[k][i], coords[k][j]), 2, colour_of(k).filled())),
            )?;
        }
        match colouring {
            Colouring::Field { label, range, .. } => colour_bar(&key, label, range, &blue_red)?,
            Colouring::Categories { names, .. } => {
                for (n, (name, colour)) in names.iter().enumerate() {
                    let y = 60 + 26 * n as i32;
                    key.draw(&Circle::new((12, y), 6, colour.filled()))?;
                    key.draw(&Text::new(name.to_string(), (24, y - 8), ("sans-serif", 15)))?;
                }
            }
        }
    });
    Ok(())
}

/// What tells a map's colours apart: a colour bar (the mass map) or a
/// legend of named colours (the class map).
#[derive(Clone, Copy)]
pub enum MapKey<'a> {
    /// A colour bar over `range`, `colour` taking `[0, 1]` across it.
    Bar {
        /// Its label (with the unit).
        label: &'a str,
        /// The values at its ends.
        range: (f64, f64),
        /// The colour of a value's position in the range.
        colour: &'a dyn Fn(f64) -> RGBColor,
    },
    /// One swatch per name.
    Legend(&'a [(&'a str, RGBColor)]),
}

impl std::fmt::Debug for MapKey<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MapKey::Bar { label, range, .. } => write!(f, "Bar({label}, {range:?})"),
            MapKey::Legend(names) => write!(f, "Legend({} names)", names.len()),
        }
    }
}

/// A line on a map: its label, style, dashes (on, off in pixels; `None`
/// solid) and points (θ, v).
type MapLine = (String, ShapeStyle, Option<(u32, u32)>, Vec<(f64, f64)>);

/// A map over (angle, speed): one coloured cell per case with its label,
/// the seed's three lines (v = 100 m/s, v sin θ = 30 m/s, θ = 30°, black)
/// and this library's estimates `estimates = (v_crit, (v sin θ)_crit)` (blue)
/// on top, a legend of the lines and the colours' key, into an SVG at
/// `path` (atomically). `cells` are (θ, v, colour, label).
pub fn impact_map(
    path: &Path,
    title: &str,
    cells: &[(f64, f64, RGBColor, String)],
    angle_step: f64,
    speed_step: f64,
    estimates: (f64, f64),
    key: MapKey<'_>,
) -> Result<(), Box<dyn std::error::Error>> {
    let (t0, t1) = cells.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.0), b.max(c.0)));
    let (v0, v1) = cells.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.1), b.max(c.1)));
    let (t0, t1) = (t0 - 0.5 * angle_step, t1 + 0.5 * angle_step);
    let (v0, v1) = (v0 - 0.5 * speed_step, v1 + 0.5 * speed_step);
    render_both!(path, (1160, 640), root => {
        root.fill(&WHITE)?;
        let (map, side) = root.split_horizontally(800);
        let (side, lines_key) = side.split_vertically(400);
        let mut chart = ChartBuilder::on(&map)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, v0..v1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .x_desc("impact angle θ (°)")
            .y_desc("impact speed v (m/s)")
            .draw()?;
        chart.draw_series(cells.iter().map(|(t, v, c, _)| {
            Rectangle::new(
                [(t - 0.5 * angle_step, v - 0.5 * speed_step), (t + 0.5 * angle_step, v + 0.5 * speed_step)],
                c.filled(),
            )
        }))?;
        let shear = |s: f64| -> Vec<(f64, f64)> {
            (0..=200)
                .map(|k| t0.max(0.5) + (t1 - t0.max(0.5)) * k as f64 / 200.0)
                .map(|t| (t, s / t.to_radians().sin()))
                .filter(|(_, v)| *v <= v1 && *v >= v0)
                .collect()
        };
        // The seed's lines black, the estimates blue; a speed solid, an
        // angle dashed, a shear speed dotted (each told apart in the key
        // beside the map, which covers no cell).
        // (The seed's lines wider: an estimate on one leaves it visible.)
        let (seed, ours) = (BLACK.stroke_width(4), RGBColor(0, 60, 200).stroke_width(2));
        let lines: [MapLine; 5] = [
            ("seed: v = 100 m/s".into(), seed, None, vec![(t0, 100.0), (t1, 100.0)]),
            ("seed: θ = 30°".into(), seed, Some((10, 6)), vec![(30.0, v0), (30.0, v1)]),
            ("seed: v sin θ = 30 m/s".into(), seed, Some((3, 4)), shear(30.0)),
            (format!("estimate: v = {:.0} m/s", estimates.0), ours, None, vec![(t0, estimates.0), (t1, estimates.0)]),
            (format!("estimate: v sin θ = {:.0} m/s", estimates.1), ours, Some((3, 4)), shear(estimates.1)),
        ];
        for (_, style, dash, points) in &lines {
            match dash {
                None => {
                    chart.draw_series(LineSeries::new(points.clone(), *style))?;
                }
                Some((on, off)) => {
                    chart.draw_series(DashedLineSeries::new(points.clone(), *on, *off, *style))?;
                }
            }
        }
        // The cells' labels over the lines.
        chart.draw_series(
            cells.iter().map(|(t, v, _, l)| Text::new(l.clone(), (*t - 0.4 * angle_step, *v), ("sans-serif", 12))),
        )?;
        for (k, (label, style, dash, _)) in lines.iter().enumerate() {
            let y = 20 + 26 * k as i32;
            let ends = vec![(8, y), (48, y)];
            match dash {
                None => lines_key.draw(&PathElement::new(ends, *style))?,
                Some((on, off)) => lines_key.draw(&DashedPathElement::new(ends, *on, *off, *style))?,
            }
            lines_key.draw(&Text::new(label.clone(), (56, y - 8), ("sans-serif", 14)))?;
        }
        match key {
            MapKey::Bar { label, range, colour } => {
                let (lo, hi) = range;
                colour_bar(&side, label, range, &|x| colour(lo + (hi - lo) * x))?;
            }
            MapKey::Legend(names) => {
                for (k, (name, c)) in names.iter().enumerate() {
                    let y = 60 + 28 * k as i32;
                    side.draw(&Rectangle::new([(8, y), (28, y + 18)], c.filled()))?;
                    side.draw(&Rectangle::new([(8, y), (28, y + 18)], BLACK.stroke_width(1)))?;
                    side.draw(&Text::new(name.to_string(), (34, y + 2), ("sans-serif", 14)))?;
                }
            }
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_without_points_or_with_one_is_drawn() {
        let dir = std::env::temp_dir().join(format!("sped-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let one = [Series { name: "one".into(), points: vec![(0.5, 0.5)] }];
        let none = [Series { name: "none".into(), points: vec![(f64::NAN, 1.0)] }];
        for (k, series) in [&one[..], &none[..], &[]].into_iter().enumerate() {
            for scales in [(Scale::Log, Scale::Log), (Scale::Linear, Scale::Linear), (Scale::Linear, Scale::Log)] {
                let path = dir.join(format!("plot_{k}.svg"));
                plot(&path, "t", "x", "y", scales, series).unwrap();
                assert!(std::fs::metadata(&path).unwrap().len() > 0);
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
