//! The SVG writers behind [`Chart`] and [`BarChart`].

use std::fmt::Write;

/// Default figure width, px.
const WIDTH: f64 = 640.0;
/// Default figure height, px.
const HEIGHT: f64 = 440.0;
/// Plot-area margins, px: left, right, top, bottom.
const MARGIN: (f64, f64, f64, f64) = (72.0, 24.0, 40.0, 56.0);
/// Series colours, cycled.
const COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A polyline through the points in order.
    Line,
    /// A circle at each point.
    Markers,
}

/// A named x-y series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry.
    pub name: String,
    /// The points (x, y), data units.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: SeriesStyle,
    /// Index into the colour cycle (`None`: the series' position), so that
    /// series that belong together share a colour.
    pub colour: Option<usize>,
}

impl Series {
    /// A polyline series.
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: SeriesStyle::Line,
            colour: None,
        }
    }

    /// A marker (scatter) series.
    pub fn markers(name: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: SeriesStyle::Markers,
            colour: None,
        }
    }

    /// The same series drawn in colour `k` of the cycle.
    pub fn with_colour(mut self, k: usize) -> Self {
        self.colour = Some(k);
        self
    }
}

/// A dashed reference line across the plot.
#[derive(Debug, Clone, PartialEq)]
pub enum RefLine {
    /// Horizontal, at `y`, with a label.
    Horizontal(f64, String),
    /// Vertical, at `x`, with a label.
    Vertical(f64, String),
    /// The line `y = x` (for predicted-vs-actual plots).
    Diagonal,
}

/// An x-y chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    refs: Vec<RefLine>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Tick positions: about `n` "nice" steps (1, 2, 5 × 10^k) covering [lo, hi].
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![lo];
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    let mut out = Vec::new();
    let mut k = 0.0;
    while first + k * step <= hi + 1e-9 * step && out.len() < 50 {
        out.push(first + k * step);
        k += 1.0;
    }
    out
}

fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        let d = lo.abs().max(1.0) * 0.5;
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

impl Chart {
    /// An empty chart with a title and axis labels (name the units in them).
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            refs: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Adds a reference line.
    pub fn with_ref(mut self, r: RefLine) -> Self {
        self.refs.push(r);
        self
    }

    /// Renders the chart as an SVG document.
    pub fn render(&self) -> String {
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let mut xs: Vec<f64> = pts().map(|p| p.0).collect();
        let mut ys: Vec<f64> = pts().map(|p| p.1).collect();
        for r in &self.refs {
            match r {
                RefLine::Horizontal(y, _) => ys.push(*y),
                RefLine::Vertical(x, _) => xs.push(*x),
                RefLine::Diagonal => {}
            }
        }
        let (mut x0, mut x1) = range(xs.into_iter());
        let (mut y0, mut y1) = range(ys.into_iter());
        if self.refs.contains(&RefLine::Diagonal) {
            x0 = x0.min(y0);
            y0 = x0;
            x1 = x1.max(y1);
            y1 = x1;
        }
        let (l, r, t, b) = MARGIN;
        let pw = WIDTH - l - r;
        let ph = HEIGHT - t - b;
        let sx = |x: f64| l + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| t + ph - (y - y0) / (y1 - y0) * ph;
        let mut s = header(&self.title);
        axes(&mut s, MARGIN.0, &self.x_label, &self.y_label);
        for tx in ticks(x0, x1, 6) {
            let _ = writeln!(
                s,
                r##"<line x1="{0:.2}" y1="{1:.2}" x2="{0:.2}" y2="{2:.2}" stroke="#ddd"/><text x="{0:.2}" y="{3:.2}" text-anchor="middle" font-size="11">{4}</text>"##,
                sx(tx),
                t,
                t + ph,
                t + ph + 16.0,
                fmt_num(tx)
            );
        }
        for ty in ticks(y0, y1, 6) {
            let _ = writeln!(
                s,
                r##"<line x1="{0:.2}" y1="{1:.2}" x2="{2:.2}" y2="{1:.2}" stroke="#ddd"/><text x="{3:.2}" y="{4:.2}" text-anchor="end" font-size="11">{5}</text>"##,
                l,
                sy(ty),
                l + pw,
                l - 6.0,
                sy(ty) + 4.0,
                fmt_num(ty)
            );
        }
        for rl in &self.refs {
            match rl {
                RefLine::Horizontal(y, lab) => {
                    let _ = writeln!(
                        s,
                        r##"<line x1="{0:.2}" y1="{1:.2}" x2="{2:.2}" y2="{1:.2}" stroke="#555" stroke-dasharray="6,4"/><text x="{3:.2}" y="{4:.2}" text-anchor="end" font-size="11">{5}</text>"##,
                        l,
                        sy(*y),
                        l + pw,
                        l + pw - 4.0,
                        sy(*y) - 4.0,
                        esc(lab)
                    );
                }
                RefLine::Vertical(x, lab) => {
                    let _ = writeln!(
                        s,
                        r##"<line x1="{0:.2}" y1="{1:.2}" x2="{0:.2}" y2="{2:.2}" stroke="#555" stroke-dasharray="6,4"/><text x="{3:.2}" y="{4:.2}" font-size="11">{5}</text>"##,
                        sx(*x),
                        t,
                        t + ph,
                        sx(*x) + 4.0,
                        t + 12.0,
                        esc(lab)
                    );
                }
                RefLine::Diagonal => {
                    let _ = writeln!(
                        s,
                        r##"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#555" stroke-dasharray="6,4"/>"##,
                        sx(x0),
                        sy(x0),
                        sx(x1),
                        sy(x1)
                    );
                }
            }
        }
        for (k, se) in self.series.iter().enumerate() {
            let c = COLOURS[se.colour.unwrap_or(k) % COLOURS.len()];
            let fin: Vec<(f64, f64)> = se
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            match se.style {
                SeriesStyle::Line => {
                    let d: Vec<String> = fin
                        .iter()
                        .map(|(x, y)| format!("{:.2},{:.2}", sx(*x), sy(*y)))
                        .collect();
                    let _ = writeln!(
                        s,
                        r#"<polyline fill="none" stroke="{c}" stroke-width="1.6" points="{}"/>"#,
                        d.join(" ")
                    );
                }
                SeriesStyle::Markers => {
                    for (x, y) in &fin {
                        let _ = writeln!(
                            s,
                            r#"<circle cx="{:.2}" cy="{:.2}" r="3.5" fill="{c}"/>"#,
                            sx(*x),
                            sy(*y)
                        );
                    }
                }
            }
            let ly = t + 14.0 + 16.0 * k as f64;
            let _ = writeln!(
                s,
                r#"<rect x="{:.2}" y="{:.2}" width="10" height="10" fill="{c}"/><text x="{:.2}" y="{:.2}" font-size="11">{}</text>"#,
                l + 10.0,
                ly - 9.0,
                l + 24.0,
                ly,
                esc(&se.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

fn header(title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{:.1}\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">{}</text>\n",
        WIDTH / 2.0,
        esc(title)
    )
}

fn axes(s: &mut String, l: f64, x_label: &str, y_label: &str) {
    let (_, r, t, b) = MARGIN;
    let _ = writeln!(
        s,
        r#"<rect x="{l}" y="{t}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        WIDTH - l - r,
        HEIGHT - t - b
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="12">{}</text>"#,
        l + (WIDTH - l - r) / 2.0,
        HEIGHT - 14.0,
        esc(x_label)
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(16,{:.1}) rotate(-90)" text-anchor="middle" font-size="12">{}</text>"#,
        t + (HEIGHT - t - b) / 2.0,
        esc(y_label)
    );
}

/// A horizontal bar chart (bars sorted as given, top to bottom), with
/// optional vertical reference lines (e.g. a Pareto chart's t limit).
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    title: String,
    x_label: String,
    bars: Vec<(String, f64, bool)>,
    refs: Vec<(f64, String)>,
}

impl BarChart {
    /// An empty bar chart; `x_label` names the bar length's quantity and unit.
    pub fn new(title: &str, x_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            bars: Vec::new(),
            refs: Vec::new(),
        }
    }

    /// Adds a bar of length `value`; `highlight` draws it in the second colour
    /// (the Pareto chart uses it for negative effects).
    pub fn bar(mut self, label: &str, value: f64, highlight: bool) -> Self {
        self.bars.push((label.into(), value, highlight));
        self
    }

    /// Adds a vertical reference line at `x`.
    pub fn with_ref(mut self, x: f64, label: &str) -> Self {
        self.refs.push((x, label.into()));
        self
    }

    /// Renders the chart as an SVG document.
    pub fn render(&self) -> String {
        let (l, r, t, b) = (MARGIN.0 + 24.0, MARGIN.1, MARGIN.2, MARGIN.3);
        let pw = WIDTH - l - r;
        let ph = HEIGHT - t - b;
        let vals = self
            .bars
            .iter()
            .map(|x| x.1)
            .chain(self.refs.iter().map(|x| x.0))
            .chain(std::iter::once(0.0));
        let (x0, x1) = range(vals.clone());
        // Bars grow from 0: no padding below 0 unless a bar is negative.
        let x0 = if vals.fold(0.0f64, |a, v| if v.is_finite() { a.min(v) } else { a }) < 0.0 {
            x0
        } else {
            0.0
        };
        let sx = |x: f64| l + (x - x0) / (x1 - x0) * pw;
        let mut s = header(&self.title);
        axes(&mut s, l, &self.x_label, "");
        for tx in ticks(x0, x1, 6) {
            let _ = writeln!(
                s,
                r##"<line x1="{0:.2}" y1="{1:.2}" x2="{0:.2}" y2="{2:.2}" stroke="#ddd"/><text x="{0:.2}" y="{3:.2}" text-anchor="middle" font-size="11">{4}</text>"##,
                sx(tx),
                t,
                t + ph,
                t + ph + 16.0,
                fmt_num(tx)
            );
        }
        let n = self.bars.len().max(1) as f64;
        let slot = ph / n;
        for (k, (lab, v, hi)) in self.bars.iter().enumerate() {
            let c = if *hi { COLOURS[1] } else { COLOURS[0] };
            let y = t + slot * k as f64 + 0.15 * slot;
            let v = if v.is_finite() { *v } else { 0.0 };
            let (a, z) = (sx(0.0).min(sx(v)), sx(0.0).max(sx(v)));
            let _ = writeln!(
                s,
                r#"<rect x="{a:.2}" y="{y:.2}" width="{:.2}" height="{:.2}" fill="{c}"/><text x="{:.2}" y="{:.2}" text-anchor="end" font-size="11">{}</text>"#,
                z - a,
                0.7 * slot,
                l - 6.0,
                y + 0.35 * slot + 4.0,
                esc(lab)
            );
        }
        for (k, (x, lab)) in self.refs.iter().enumerate() {
            // Stagger the labels so that neighbouring lines stay readable.
            let _ = writeln!(
                s,
                r##"<line x1="{0:.2}" y1="{1:.2}" x2="{0:.2}" y2="{2:.2}" stroke="#555" stroke-dasharray="6,4"/><text x="{3:.2}" y="{4:.2}" font-size="11">{5}</text>"##,
                sx(*x),
                t,
                t + ph,
                sx(*x) + 4.0,
                t + 12.0 + 14.0 * k as f64,
                esc(lab)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_cover_the_range() {
        let t = ticks(0.0, 10.0, 5);
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(ticks(1.0, 1.0, 5), vec![1.0]);
    }

    #[test]
    fn series_given_a_colour_share_it_and_others_cycle_by_position() {
        let svg = Chart::new("c", "x", "y")
            .with(Series::markers("a", vec![(0.0, 0.0)]))
            .with(Series::markers("b", vec![(1.0, 1.0)]))
            .with(Series::line("a's bar", vec![(0.0, 1.0), (1.0, 1.0)]).with_colour(0))
            .with(Series::line("third", vec![(0.0, 2.0), (1.0, 2.0)]))
            .render();
        let stroke = |c: &str| svg.matches(&format!(r#"stroke="{c}""#)).count();
        // the bar takes the first series' colour, the unnamed fourth its own
        assert_eq!(stroke(COLOURS[0]), 1, "{svg}");
        assert_eq!(stroke(COLOURS[2]), 0);
        assert_eq!(stroke(COLOURS[3]), 1);
    }

    #[test]
    fn renders_degenerate_input_without_panicking() {
        let svg = Chart::new("t<&>", "x", "y")
            .with(Series::line(
                "nan",
                vec![(f64::NAN, 1.0), (0.0, f64::INFINITY)],
            ))
            .with(Series::markers("one", vec![(2.0, 2.0)]))
            .with_ref(RefLine::Diagonal)
            .render();
        assert!(svg.contains("t&lt;&amp;&gt;") && svg.ends_with("</svg>\n"));
        let svg = BarChart::new("p", "t")
            .bar("A", -3.0, true)
            .with_ref(2.0, "t crit")
            .render();
        assert!(svg.contains("<rect"));
        assert!(Chart::new("", "", "").render().contains("</svg>"));
    }
}
