//! Bin maps ([`BinMap`]): rectangular cells of a scalar on an (x, depth) plane, each drawn at
//! its own extent (rows of cells need not share their x positions), on a two-part colour map
//! that breaks at a threshold: cool colours from the range's low end up to the threshold, warm
//! ones above it, so "above the threshold" reads at a glance. Cells above the threshold are
//! outlined; cells marked as not counted are drawn grey. Overlaid polylines (solid or dashed)
//! mark lines of the problem (a free surface, a characteristic).

use crate::style::Rgb;
use crate::ticks::{linear_ticks, Tick};
use crate::validate::check_size;
use crate::write::write_atomic;
use crate::PlotError;
use std::fmt::Write as _;
use std::path::Path;

/// One cell of a [`BinMap`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Top (smaller depth).
    pub z0: f64,
    /// Bottom.
    pub z1: f64,
    /// The value (NaN: the cell is not drawn).
    pub value: f64,
    /// Whether the cell counts (others are drawn grey, whatever their value).
    pub counted: bool,
}

/// A line drawn over a [`BinMap`], named in its legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// Legend text.
    pub name: String,
    /// Points `(x, depth)`.
    pub points: Vec<(f64, f64)>,
    /// Dashed (else solid).
    pub dashed: bool,
    /// Colour.
    pub color: Rgb,
}

/// A map of cells on a colour scale that breaks at `threshold` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BinMap<'a> {
    /// Figure title.
    pub title: String,
    /// Horizontal axis label.
    pub x_label: String,
    /// Depth axis label.
    pub z_label: String,
    /// Colour-bar label.
    pub value_label: String,
    /// The cells.
    pub cells: &'a [Cell],
    /// Value range of the colour bar (values outside take the end colours).
    pub range: (f64, f64),
    /// Where the colour map breaks (`None`: one cool-to-warm map over the range).
    pub threshold: Option<f64>,
    /// Legend text of the threshold's tick on the colour bar.
    pub threshold_label: String,
    /// Overlaid lines.
    pub lines: Vec<Polyline>,
    /// Width in pixels (at least 200).
    pub width: u32,
    /// Height in pixels (at least 150).
    pub height: u32,
}

/// Below the threshold: light to dark blue-green.
const COOL: [Rgb; 3] = [
    Rgb(0xf0, 0xf9, 0xe8),
    Rgb(0x7b, 0xcc, 0xc4),
    Rgb(0x08, 0x40, 0x81),
];
/// Above the threshold: yellow through red to dark red.
const WARM: [Rgb; 3] = [
    Rgb(0xfe, 0xe0, 0x8b),
    Rgb(0xe3, 0x4a, 0x33),
    Rgb(0x67, 0x00, 0x0d),
];
/// Cells that do not count.
const GREY: Rgb = Rgb(0xcc, 0xcc, 0xcc);

fn ramp(anchors: &[Rgb; 3], t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if t <= 0.5 {
        Rgb::lerp(anchors[0], anchors[1], 2.0 * t)
    } else {
        Rgb::lerp(anchors[1], anchors[2], 2.0 * t - 1.0)
    }
}

impl BinMap<'_> {
    /// The colour of value `v`.
    pub fn color(&self, v: f64) -> Rgb {
        let (lo, hi) = self.range;
        match self.threshold {
            Some(th) if v > th => ramp(&WARM, (v - th) / (hi - th)),
            Some(th) => ramp(&COOL, (v - lo) / (th - lo)),
            None => {
                let t = (v - lo) / (hi - lo);
                if t <= 0.5 {
                    ramp(&COOL, 2.0 * t)
                } else {
                    ramp(&WARM, 2.0 * t - 1.0)
                }
            }
        }
    }

    /// The figure as an SVG document (what [`bin_map`] writes).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.check()?;
        Ok(self.render())
    }

    fn check(&self) -> Result<(), PlotError> {
        check_size(self.width, self.height)?;
        let (lo, hi) = self.range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(PlotError::InvalidParameter(format!(
                "bin map range ({lo}, {hi}) must be finite with min < max"
            )));
        }
        if let Some(th) = self.threshold {
            if !(th > lo && th < hi) {
                return Err(PlotError::InvalidParameter(format!(
                    "bin map threshold {th} must lie inside the range ({lo}, {hi})"
                )));
            }
        }
        let drawn = self.cells.iter().filter(|c| c.value.is_finite());
        if drawn.clone().next().is_none() {
            return Err(PlotError::EmptyGrid);
        }
        for c in self.cells {
            let edges = [c.x0, c.x1, c.z0, c.z1];
            if edges.iter().any(|e| !e.is_finite()) || c.x1 <= c.x0 || c.z1 <= c.z0 {
                return Err(PlotError::NonFinite {
                    what: "bin map cell edges (finite, x0 < x1, z0 < z1)".into(),
                });
            }
        }
        for l in &self.lines {
            if l.points
                .iter()
                .any(|(x, z)| !(x.is_finite() && z.is_finite()))
            {
                return Err(PlotError::NonFinite {
                    what: format!("bin map line `{}`", l.name),
                });
            }
        }
        Ok(())
    }

    fn render(&self) -> String {
        let drawn: Vec<&Cell> = self.cells.iter().filter(|c| c.value.is_finite()).collect();
        let xmin = drawn.iter().map(|c| c.x0).fold(f64::INFINITY, f64::min);
        let xmax = drawn.iter().map(|c| c.x1).fold(f64::NEG_INFINITY, f64::max);
        let zmin = drawn
            .iter()
            .map(|c| c.z0)
            .fold(f64::INFINITY, f64::min)
            .min(0.0);
        let zmax = drawn.iter().map(|c| c.z1).fold(f64::NEG_INFINITY, f64::max);
        let (w, h) = (self.width as f64, self.height as f64);
        // Layout: [z labels | map | colour bar | legend]; x and depth are scaled separately to
        // fill the map (the caller says in the axis label if depth is stretched).
        // title lines after the first (a subtitle: `\n` in the title) push the map down
        let title_lines: Vec<&str> = self.title.split('\n').collect();
        let extra = 17.0 * (title_lines.len().max(1) - 1) as f64;
        let (left, top, bottom_pad) = (70.0, 40.0 + extra, 90.0);
        let legend_w = if self.lines.is_empty() { 0.0 } else { 250.0 };
        let right_block = 120.0 + legend_w;
        let (aw, ah) = (w - left - right_block, h - top - bottom_pad);
        let (dx, dz) = (xmax - xmin, zmax - zmin);
        let (sx, sz) = (aw / dx, ah / dz);
        let (pw, ph) = (aw, ah);
        let px = |x: f64| left + (x - xmin) * sx;
        let pz = |z: f64| top + (z - zmin) * sz;
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
        );
        let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        for (k, line) in title_lines.iter().enumerate() {
            let size = if k == 0 { 15 } else { 12 };
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" font-size="{size}" text-anchor="middle">{}</text>"#,
                w / 2.0,
                22.0 + 17.0 * k as f64,
                esc(line)
            );
        }
        // cells
        s += r#"<g class="binmap-cells" shape-rendering="crispEdges">"#;
        for c in &drawn {
            let fill = if c.counted { self.color(c.value) } else { GREY };
            let _ = write!(
                s,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}"/>"#,
                px(c.x0),
                pz(c.z0),
                (c.x1 - c.x0) * sx,
                (c.z1 - c.z0) * sz,
                fill.hex()
            );
        }
        s += "</g>";
        // outlines of the counted cells above the threshold
        if let Some(th) = self.threshold {
            s += r##"<g class="binmap-above" fill="none" stroke="#000000" stroke-width="0.5">"##;
            for c in drawn.iter().filter(|c| c.counted && c.value > th) {
                let _ = write!(
                    s,
                    r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/>"#,
                    px(c.x0),
                    pz(c.z0),
                    (c.x1 - c.x0) * sx,
                    (c.z1 - c.z0) * sz
                );
            }
            s += "</g>";
        }
        // lines, clipped to the map
        let _ = write!(
            s,
            r#"<clipPath id="binmap-clip"><rect x="{left}" y="{top}" width="{pw}" height="{ph}"/></clipPath>"#
        );
        s += r#"<g class="binmap-lines" clip-path="url(#binmap-clip)" fill="none">"#;
        for l in &self.lines {
            let pts: Vec<String> = l
                .points
                .iter()
                .map(|&(x, z)| format!("{:.2},{:.2}", px(x), pz(z)))
                .collect();
            let dash = if l.dashed {
                r#" stroke-dasharray="7,4""#
            } else {
                ""
            };
            let _ = write!(
                s,
                r#"<polyline points="{}" stroke="{}" stroke-width="1.8"{dash}><title>{}</title></polyline>"#,
                pts.join(" "),
                l.color.hex(),
                esc(&l.name)
            );
        }
        s += "</g>";
        // frame and ticks
        let _ = write!(
            s,
            r##"<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#000000"/>"##
        );
        for t in linear_ticks(xmin, xmax, 7) {
            let x = px(t.value);
            let _ = write!(
                s,
                r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#000000"/><text x="{x}" y="{}" font-size="12" text-anchor="middle">{}</text>"##,
                top + ph,
                top + ph + 5.0,
                top + ph + 19.0,
                label(&t)
            );
        }
        for t in linear_ticks(zmin, zmax, 6) {
            let z = pz(t.value);
            let _ = write!(
                s,
                r##"<line x1="{}" y1="{z}" x2="{left}" y2="{z}" stroke="#000000"/><text x="{}" y="{}" font-size="12" text-anchor="end">{}</text>"##,
                left - 5.0,
                left - 8.0,
                z + 4.0,
                label(&t)
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
            left + pw / 2.0,
            top + ph + 40.0,
            esc(&self.x_label)
        );
        let _ = write!(
            s,
            r#"<text x="18" y="{}" font-size="13" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
            top + ph / 2.0,
            top + ph / 2.0,
            esc(&self.z_label)
        );
        self.colorbar(&mut s, left + pw + 25.0, top, ph);
        if !self.lines.is_empty() {
            self.legend(&mut s, left + pw + 135.0, top);
        }
        s += "</svg>\n";
        s
    }

    fn colorbar(&self, s: &mut String, x: f64, top: f64, len: f64) {
        let (lo, hi) = self.range;
        let n = 128;
        let bw = 18.0;
        s.push_str(r#"<g class="binmap-colorbar" shape-rendering="crispEdges">"#);
        for i in 0..n {
            // top of the bar is the high end
            let v = hi - (hi - lo) * (i as f64 + 0.5) / n as f64;
            let _ = write!(
                s,
                r#"<rect x="{x}" y="{:.2}" width="{bw}" height="{:.2}" fill="{}"/>"#,
                top + len * i as f64 / n as f64,
                len / n as f64 + 0.3,
                self.color(v).hex()
            );
        }
        s.push_str("</g>");
        let _ = write!(
            s,
            r##"<rect x="{x}" y="{top}" width="{bw}" height="{len}" fill="none" stroke="#000000"/>"##
        );
        let py = |v: f64| top + len * (hi - v) / (hi - lo);
        for t in linear_ticks(lo, hi, 6) {
            let y = py(t.value);
            let _ = write!(
                s,
                r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#000000"/><text x="{}" y="{}" font-size="11">{}</text>"##,
                x + bw,
                x + bw + 4.0,
                x + bw + 6.0,
                y + 4.0,
                label(&t)
            );
        }
        if let Some(th) = self.threshold {
            let y = py(th);
            let _ = write!(
                s,
                r##"<line class="binmap-threshold" x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#000000" stroke-width="2.5"/><text x="{}" y="{}" font-size="11" font-weight="bold">{}</text>"##,
                x - 4.0,
                x + bw + 26.0,
                x + bw + 29.0,
                y + 4.0,
                esc(&self.threshold_label)
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" font-size="12" text-anchor="middle" transform="rotate(-90 {} {})">{}</text>"#,
            x - 10.0,
            top + len / 2.0,
            x - 10.0,
            top + len / 2.0,
            esc(&self.value_label)
        );
    }

    fn legend(&self, s: &mut String, x: f64, top: f64) {
        let mut entries: Vec<(String, String)> = self
            .lines
            .iter()
            .map(|l| {
                let dash = if l.dashed {
                    r#" stroke-dasharray="7,4""#
                } else {
                    ""
                };
                (
                    format!(r#"stroke="{}" stroke-width="1.8"{dash}"#, l.color.hex()),
                    l.name.clone(),
                )
            })
            .collect();
        entries.dedup_by(|a, b| a.1 == b.1);
        for (i, (style, name)) in entries.iter().enumerate() {
            let y = top + 8.0 + 20.0 * i as f64;
            let _ = write!(
                s,
                r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" {style}/><text x="{}" y="{}" font-size="12">{}</text>"#,
                x + 26.0,
                x + 32.0,
                y + 4.0,
                esc(name)
            );
        }
        let y = top + 8.0 + 20.0 * entries.len() as f64;
        let _ = write!(
            s,
            r##"<rect x="{x}" y="{}" width="26" height="10" fill="{}"/><text x="{}" y="{}" font-size="12">not counted</text>"##,
            y - 5.0,
            GREY.hex(),
            x + 32.0,
            y + 4.0
        );
        if self.threshold.is_some() {
            let y = y + 20.0;
            let _ = write!(
                s,
                r##"<rect x="{x}" y="{}" width="26" height="10" fill="none" stroke="#000000"/><text x="{}" y="{}" font-size="12">above the break</text>"##,
                y - 5.0,
                x + 32.0,
                y + 4.0
            );
        }
    }
}

fn label(t: &Tick) -> String {
    t.label.as_ref().map(|l| esc(&l.text())).unwrap_or_default()
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes a [`BinMap`] as SVG to `path`.
pub fn bin_map(path: impl AsRef<Path>, map: &BinMap<'_>) -> Result<(), PlotError> {
    let svg = map.to_svg()?;
    write_atomic(path.as_ref(), &svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(cells: &[Cell]) -> BinMap<'_> {
        BinMap {
            title: "t".into(),
            x_label: "x".into(),
            z_label: "z".into(),
            value_label: "v".into(),
            cells,
            range: (0.0, 90.0),
            threshold: Some(30.0),
            threshold_label: "φ".into(),
            lines: vec![Polyline {
                name: "surface".into(),
                points: vec![(0.0, 0.0), (2.0, 1.0)],
                dashed: true,
                color: Rgb(0, 0, 0),
            }],
            width: 900,
            height: 600,
        }
    }

    fn cell(x0: f64, v: f64) -> Cell {
        Cell {
            x0,
            x1: x0 + 1.0,
            z0: 0.0,
            z1: 1.0,
            value: v,
            counted: true,
        }
    }

    /// The colours break at the threshold: cool below, warm above; the cells above are
    /// outlined, NaN cells are not drawn.
    #[test]
    fn colours_break_at_the_threshold() {
        let cells = [cell(0.0, 10.0), cell(1.0, 31.0), cell(2.0, f64::NAN)];
        let m = map(&cells);
        assert_eq!(m.color(0.0), COOL[0]);
        assert_eq!(m.color(30.0), COOL[2]);
        assert_eq!(m.color(30.0 + 1e-9), WARM[0]);
        assert_eq!(m.color(90.0), WARM[2]);
        let svg = m.to_svg().unwrap();
        let cells_g = svg.split("binmap-cells").nth(1).unwrap();
        let cells_g = cells_g.split("</g>").next().unwrap();
        assert_eq!(cells_g.matches("<rect").count(), 2);
        let above = svg.split("binmap-above").nth(1).unwrap();
        assert_eq!(
            above.split("</g>").next().unwrap().matches("<rect").count(),
            1
        );
        assert!(svg.contains("binmap-threshold"));
    }

    #[test]
    fn bad_input_is_refused() {
        let cells = [cell(0.0, f64::NAN)];
        assert!(map(&cells).to_svg().is_err());
        let cells = [cell(0.0, 1.0)];
        let mut m = map(&cells);
        m.threshold = Some(95.0);
        assert!(m.to_svg().is_err());
    }
}
