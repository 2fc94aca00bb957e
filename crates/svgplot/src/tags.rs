//! The `<g>` tags of the SVG: plotters has no groups, so group tags are drawn as marker
//! texts and spliced in after rendering ([`Splices`]); [`svg_series_names`] and
//! [`svg_ray_names`] read the tagged names back.

use crate::chart::Area;
use crate::style::{font, render_err};
use crate::text::{slug, xml_escape, xml_unescape};
use crate::PlotError;
use plotters::element::Text;

/// Names of all series (`<g class="series" data-name=...>`) in an SVG
/// produced by this crate, in document (= input) order.
pub fn svg_series_names(svg: &str) -> Vec<String> {
    tagged_names(svg, "series")
}

/// Names of all rays (`<g class="ray" data-name=...>`) in a heat-map SVG
/// produced by this crate, in input order.
pub fn svg_ray_names(svg: &str) -> Vec<String> {
    tagged_names(svg, "ray")
}

/// The `data-name`s of all `<g class="CLASS" ...>` tags, unescaped, in document order.
fn tagged_names(svg: &str, class: &str) -> Vec<String> {
    let needle = format!("<g class=\"{class}\"");
    let mut names = Vec::new();
    let mut rest = svg;
    while let Some(pos) = rest.find(&needle) {
        rest = &rest[pos + needle.len()..];
        let tag_end = rest.find('>').unwrap_or(rest.len());
        let tag = &rest[..tag_end];
        if let Some(a) = tag.find("data-name=\"") {
            let value = &tag[a + 11..];
            if let Some(b) = value.find('"') {
                names.push(xml_unescape(&value[..b]));
            }
        }
    }
    names
}

/// Marker text that [`Splices::apply`] replaces by raw SVG.
const MARK: &str = "@@svgplot-splice@@";

/// Raw SVG snippets (group tags, attributes) spliced into plotters' output.
///
/// plotters has no notion of SVG groups. Each snippet is represented while
/// drawing by a one-pixel marker `<text>` element at its place in the
/// document; after rendering, [`Splices::apply`] replaces every marker
/// element by its snippet.
#[derive(Default)]
pub(crate) struct Splices(Vec<String>);

impl Splices {
    /// Places the raw snippet `raw` here in the document.
    pub(crate) fn put(&mut self, area: &Area<'_>, raw: impl Into<String>) -> Result<(), PlotError> {
        let marker = format!("{MARK}{}{MARK}", self.0.len());
        self.0.push(raw.into());
        area.draw(&Text::new(marker, (0, 0), font(1.0)))
            .map_err(render_err)
    }

    /// Opens `<g class="CLASS" id="CLASS-INDEX-SLUG" data-name="NAME"EXTRA>`.
    pub(crate) fn open_group(
        &mut self,
        area: &Area<'_>,
        class: &str,
        index: usize,
        name: &str,
        extra: &str,
    ) -> Result<(), PlotError> {
        self.put(
            area,
            format!(
                "<g class=\"{class}\" id=\"{class}-{index}-{}\" data-name=\"{}\"{extra}>",
                slug(name),
                xml_escape(name)
            ),
        )
    }

    /// Closes the innermost open group.
    pub(crate) fn close_group(&mut self, area: &Area<'_>) -> Result<(), PlotError> {
        self.put(area, "</g>")
    }

    /// Replaces every marker element of the rendered `svg` by its snippet.
    pub(crate) fn apply(&self, svg: &str) -> Result<String, PlotError> {
        let mut out = String::with_capacity(svg.len());
        let mut rest = svg;
        for (i, raw) in self.0.iter().enumerate() {
            let needle = format!(">\n{MARK}{i}{MARK}\n</text>\n");
            let lost = || PlotError::Render(format!("SVG marker {i} not found"));
            let pos = rest.find(&needle).ok_or_else(lost)?;
            let start = rest[..pos].rfind("<text").ok_or_else(lost)?;
            out.push_str(&rest[..start]);
            out.push_str(raw);
            out.push('\n');
            rest = &rest[pos + needle.len()..];
        }
        out.push_str(rest);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_well_formed;
    use crate::{Axis, LinePlot, Series};

    #[test]
    fn no_markers_left_and_fonts_are_plain_svg_text() {
        let x = [0.0, 1.0, 2.0];
        let plot = LinePlot::new("t", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line("a", &x, &x));
        let svg = plot.to_svg().unwrap();
        assert!(!svg.contains(MARK));
        assert!(svg.contains("<text") && svg.contains("font-family=\"sans-serif\""));
        assert!(!svg.contains("<image") && !svg.contains("@font-face"));
    }

    #[test]
    fn names_roundtrip_through_escaping() {
        let x = [0.0, 1.0];
        let name = "a<b & \"c\" 'd'";
        let plot = LinePlot::new("t", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line(name, &x, &x));
        let svg = plot.to_svg().unwrap();
        assert_well_formed(&svg);
        assert_eq!(svg_series_names(&svg), [name]);
        assert!(svg.contains("id=\"series-0-a_b____c___d_\""));
    }

    #[test]
    fn tagged_names_are_read_back_in_order() {
        let svg = concat!(
            "<svg><g class=\"series\" id=\"series-0-a\" data-name=\"a &amp; b\"></g>",
            "<g class=\"ray\" data-name=\"r\"></g><g class=\"series\" data-name=\"c\"></g>",
            "<g class=\"series-extra\" data-name=\"no\"></g></svg>"
        );
        assert_eq!(svg_series_names(svg), ["a & b", "c"]);
        assert_eq!(svg_ray_names(svg), ["r"]);
    }
}
