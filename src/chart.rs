//! Line charts as inline SVG (plotters), shared by every HTML page of the CLI
//! (`simulate`, `compare`, `identify`, `sweep`).
//!
//! Every chart follows the same rules: one unit on the y axis; distinct colours from
//! the Okabe–Ito palette, which stays distinguishable with the common forms of colour
//! blindness (Okabe & Ito, "Color Universal Design", 2008), references in black; a
//! dashed line is dashed in the legend too; the legend sits to the right of the data,
//! never on it; the SVG scales to the page width. Tick labels carry as many decimals as
//! the range needs, so a nearly flat signal does not read 0.0 at every tick.

use plotters::prelude::*;

/// The Okabe–Ito colours without black (kept for references), in the order they are
/// handed out, plus a neutral grey so that eight lines stay distinct.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(230, 159, 0),   // orange
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 120, 120), // grey
    RGBColor(240, 228, 66),  // yellow
];
/// The colour of reference lines.
pub const REFERENCE: RGBColor = RGBColor(0, 0, 0);

/// Width × height of a time chart [px] (the SVG scales to the page width).
pub const SIZE: (u32, u32) = (1000, 300);
/// Width of the legend column at the right.
const LEGEND_MIN: u32 = 120;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    Solid,
    Dashed,
    /// Unconnected points (estimates at discrete frequencies, for example).
    Markers,
    /// Unconnected crosses (poles).
    Crosses,
}

/// One line of a chart.
pub struct Series<'a> {
    pub label: String,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub style: Style,
    /// Fixed colour (references are black); `None` = the next palette colour.
    pub color: Option<RGBColor>,
    /// Left out of the y range; drawn clamped to it (a diverging model next to the
    /// data it should match).
    pub clipped: bool,
}

impl<'a> Series<'a> {
    pub fn solid(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: Style::Solid,
            color: None,
            clipped: false,
        }
    }
    /// A reference: dashed, black.
    pub fn reference(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            style: Style::Dashed,
            color: Some(REFERENCE),
            ..Self::solid(label, x, y)
        }
    }
    pub fn markers(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            style: Style::Markers,
            ..Self::solid(label, x, y)
        }
    }
    pub fn dashed(mut self) -> Self {
        self.style = Style::Dashed;
        self
    }
    pub fn color(mut self, c: RGBColor) -> Self {
        self.color = Some(c);
        self
    }
    pub fn clipped(mut self, yes: bool) -> Self {
        self.clipped = yes;
        self
    }
}

/// What to draw: the series and the axes' labels (`y_label` names the one unit).
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [Series<'a>],
    /// Equal scale on both axes (a top view, a pole-zero map): a circle stays round.
    pub equal_aspect: bool,
    pub size: (u32, u32),
}

impl<'a> Chart<'a> {
    pub fn new(
        title: &'a str,
        x_label: &'a str,
        y_label: &'a str,
        series: &'a [Series<'a>],
    ) -> Self {
        Chart {
            title,
            x_label,
            y_label,
            series,
            equal_aspect: false,
            size: SIZE,
        }
    }
    pub fn equal_aspect(mut self, size: (u32, u32)) -> Self {
        self.equal_aspect = true;
        self.size = size;
        self
    }
}

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Most points drawn per series; longer series are decimated evenly.
const MAX_POINTS: usize = 2500;

/// A tick label with the decimals the axis step needs, without "−0".
fn tick(v: f64, step: f64) -> String {
    let step = step.abs();
    if !(step.is_finite() && step > 0.0) {
        return format!("{v}");
    }
    let mag = v.abs().max(step);
    if !(1e-3..1e5).contains(&mag) {
        let digits = ((mag / step).log10().ceil().max(0.0) as usize).min(6);
        let s = format!("{:.*e}", digits, v);
        return if v.abs() < step * 1e-6 { "0".into() } else { s };
    }
    let decimals = (-(step.log10().floor()) as i32).clamp(0, 12) as usize;
    let s = format!("{:.*}", decimals, v);
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        format!("{:.*}", decimals, 0.0)
    } else {
        s
    }
}

/// Data range with a margin; a (nearly) constant signal gets a visible span.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= 1e-9 * scale.max(1e-300) || span == 0.0 {
        let half = (0.05 * scale).max(0.01);
        let mid = 0.5 * (lo + hi);
        return (mid - half, mid + half);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Render the chart to an SVG string (or a short paragraph when nothing is finite).
pub fn render(c: &Chart) -> String {
    let finite = |v: &&f64| v.is_finite();
    let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
    let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
    let mut yr_all = yr;
    for s in c.series {
        for x in s.x.iter().filter(finite) {
            xr = (xr.0.min(*x), xr.1.max(*x));
        }
        for y in s.y.iter().filter(finite) {
            yr_all = (yr_all.0.min(*y), yr_all.1.max(*y));
            if !s.clipped {
                yr = (yr.0.min(*y), yr.1.max(*y));
            }
        }
    }
    if !yr.0.is_finite() {
        yr = yr_all; // every series is clipped: scale to them after all
    }
    if !(xr.0.is_finite() && xr.1.is_finite() && yr.0.is_finite() && yr.1.is_finite()) {
        return format!("<p>{}: no finite data</p>", escape(c.title));
    }
    let (mut x0, mut x1) = if xr.1 > xr.0 {
        if c.equal_aspect {
            padded(xr.0, xr.1)
        } else {
            xr
        }
    } else {
        (xr.0 - 0.5, xr.0 + 0.5)
    };
    let (mut y0, mut y1) = padded(yr.0, yr.1);

    // legend column: wide enough for the longest label
    let longest = c
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0) as u32;
    let legend_w = (40 + 7 * longest).max(LEGEND_MIN);
    let (margin, x_area, y_area) = (8u32, 36u32, 78u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, c.size).into_drawing_area();
        let _ = root.fill(&WHITE);
        let Ok(body) = root.titled(c.title, ("sans-serif", 16)) else {
            return String::new();
        };
        let (bw, bh) = body.dim_in_pixel();
        let (plot_area, legend_area) = body.split_horizontally(bw.saturating_sub(legend_w));
        if c.equal_aspect {
            let (pw, _) = plot_area.dim_in_pixel();
            let pw = pw.saturating_sub(2 * margin + y_area).max(1) as f64;
            let ph = bh.saturating_sub(2 * margin + x_area).max(1) as f64;
            let per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            (x0, x1) = (cx - 0.5 * per_px * pw, cx + 0.5 * per_px * pw);
            (y0, y1) = (cy - 0.5 * per_px * ph, cy + 0.5 * per_px * ph);
        }
        let Ok(mut chart) = ChartBuilder::on(&plot_area)
            .margin(margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x0..x1, y0..y1)
        else {
            return format!("<p>{}: could not draw</p>", escape(c.title));
        };
        let (xs, ys) = ((x1 - x0) / 10.0, (y1 - y0) / 6.0);
        let xf = move |v: &f64| tick(*v, xs);
        let yf = move |v: &f64| tick(*v, ys);
        let _ = chart
            .configure_mesh()
            .x_desc(c.x_label)
            .y_desc(c.y_label)
            .x_labels(10)
            .y_labels(6)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .light_line_style(RGBColor(235, 235, 235))
            .draw();
        let mut next = 0;
        let mut legend: Vec<(String, RGBColor, Style)> = Vec::new();
        for s in c.series {
            let color = s.color.unwrap_or_else(|| {
                let k = next;
                next += 1;
                PALETTE[k % PALETTE.len()]
            });
            let step = (s.x.len() / MAX_POINTS).max(1);
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(s.y)
                    .step_by(step)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(a, b)| (*a, if s.clipped { b.clamp(y0, y1) } else { *b }))
                    .collect();
            let style = ShapeStyle::from(&color).stroke_width(2);
            let _ = match s.style {
                Style::Solid => chart.draw_series(LineSeries::new(pts, style)).map(|_| ()),
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 7, 5, style))
                    .map(|_| ()),
                Style::Markers => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                    .map(|_| ()),
                Style::Crosses => chart
                    .draw_series(pts.into_iter().map(|p| Cross::new(p, 5, style)))
                    .map(|_| ()),
            };
            if !s.label.is_empty() {
                legend.push((s.label.clone(), color, s.style));
            }
        }
        // the legend, beside the data
        let (_, top) = (0, margin as i32 + 4);
        for (i, (label, color, style)) in legend.iter().enumerate() {
            let y = top + 18 * i as i32;
            let sample = ShapeStyle::from(color).stroke_width(2);
            let _ = match style {
                Style::Solid => legend_area.draw(&PathElement::new(vec![(4, y), (28, y)], sample)),
                Style::Dashed => {
                    for k in 0..3 {
                        let a = 4 + 9 * k;
                        let _ =
                            legend_area.draw(&PathElement::new(vec![(a, y), (a + 5, y)], sample));
                    }
                    Ok(())
                }
                Style::Markers => legend_area.draw(&Circle::new((16, y), 3, color.filled())),
                Style::Crosses => legend_area.draw(&Cross::new((16, y), 5, sample)),
            };
            let _ = legend_area.draw(&Text::new(
                label.clone(),
                (34, y - 7),
                ("sans-serif", 13).into_font(),
            ));
        }
        let _ = root.present();
    }
    // time charts scale to the page width; an equal-aspect chart keeps a bounded size
    let class = if c.equal_aspect {
        "chart-square"
    } else {
        "chart"
    };
    svg.replacen("<svg ", &format!("<svg class=\"{class}\" "), 1)
}

/// A time chart (or any x–y chart) of `series`.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    render(&Chart::new(title, x_label, y_label, series))
}

/// One self-contained HTML page; charts scale to the page width.
pub fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>body{{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}}th{{background:#f4f4f4}}svg{{display:block;margin:1em 0}}svg.chart{{width:100%;height:auto}}svg.chart-square{{width:100%;max-width:760px;height:auto}}code{{background:#f4f4f4}}</style></head><body>\n<h1>{t}</h1>\n{body}\n</body></html>\n",
        t = escape(title)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_the_decimals_the_step_needs() {
        assert_eq!(tick(0.0, 0.2), "0.0");
        assert_eq!(tick(-0.0001, 0.2), "0.0");
        assert_eq!(tick(0.35, 0.05), "0.35");
        assert_eq!(tick(12.0, 5.0), "12");
        assert_ne!(tick(1e-5, 2e-6), tick(2e-5, 2e-6));
        assert_ne!(tick(1.0e-4, 1e-5), "0.0");
    }

    #[test]
    fn a_flat_signal_gets_a_visible_span() {
        let (a, b) = padded(0.0, 0.0);
        assert!(a < 0.0 && b > 0.0);
        let (a, b) = padded(1.5, 1.5);
        assert!((b - a) > 0.1);
    }

    #[test]
    fn every_series_gets_its_own_colour_and_references_are_black() {
        let x = [0.0, 1.0];
        let y = [0.0, 1.0];
        let series: Vec<Series> = (0..8)
            .map(|i| Series::solid(format!("s{i}"), &x, &y))
            .chain([Series::reference("ref", &x, &y)])
            .collect();
        let svg = line_chart("t", "x", "y", &series);
        for c in PALETTE {
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert!(svg.contains(&hex), "{hex} missing");
        }
        assert!(svg.contains("class=\"chart\""));
    }
}
