//! Shared looks of every figure: colours and the series palette, font sizes, text-width
//! estimate, and the small conversions into plotters' colour, font and pixel types.

use crate::PlotError;
use plotters::style::{IntoFont, RGBColor, TextStyle};

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb` notation.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    /// The colour a fraction `t` of the way from `a` to `b` (channels rounded).
    pub(crate) fn lerp(a: Rgb, b: Rgb, t: f64) -> Rgb {
        let f = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
        Rgb(f(a.0, b.0), f(a.1, b.1), f(a.2, b.2))
    }
}

/// Default series colours (the "tab10" palette), in the order they are used.
pub const PALETTE: [Rgb; 10] = [
    Rgb(0x1f, 0x77, 0xb4),
    Rgb(0xff, 0x7f, 0x0e),
    Rgb(0x2c, 0xa0, 0x2c),
    Rgb(0xd6, 0x27, 0x28),
    Rgb(0x94, 0x67, 0xbd),
    Rgb(0x8c, 0x56, 0x4b),
    Rgb(0xe3, 0x77, 0xc2),
    Rgb(0x7f, 0x7f, 0x7f),
    Rgb(0xbc, 0xbd, 0x22),
    Rgb(0x17, 0xbe, 0xcf),
];

/// Dash and gap of dashed series, pixels.
pub(crate) const SERIES_DASH: (u32, u32) = (7, 4);

/// Dash and gap of marks, pixels.
pub(crate) const MARK_DASH: (u32, u32) = (3, 3);

/// Tick-label font size, SVG pixels.
pub(crate) const FONT_TICK: f64 = 12.0;
/// Axis-title font size, SVG pixels.
pub(crate) const FONT_LABEL: f64 = 14.0;
/// Figure-title font size, SVG pixels.
pub(crate) const FONT_TITLE: f64 = 17.0;
/// Subtitle font size (title lines after the first), SVG pixels.
pub(crate) const FONT_SUBTITLE: f64 = 13.0;
/// Legend font size, SVG pixels.
pub(crate) const FONT_LEGEND: f64 = 13.0;

/// Rough text width for layout (sans-serif averages ~0.6 em per glyph).
pub(crate) fn text_width(chars: usize, size: f64) -> f64 {
    chars as f64 * size * 0.6
}

/// A plotters drawing error as a [`PlotError::Render`].
pub(crate) fn render_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Render(e.to_string())
}

/// The plotters colour of `c`.
pub(crate) fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A plotters text style of `px` SVG pixels (plotters' SVG backend writes
/// `font-size = size / 1.24`).
pub(crate) fn font(px: f64) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", px * 1.24).into_font())
}

/// A pixel coordinate: rounded, and kept within ±10⁶ so that no value overflows.
pub(crate) fn px(v: f64) -> i32 {
    v.round().clamp(-1e6, 1e6) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_and_pixels() {
        assert_eq!(PALETTE[0].hex(), "#1f77b4");
        assert_eq!(
            Rgb::lerp(Rgb(0, 0, 0), Rgb(255, 255, 255), 0.5),
            Rgb(128, 128, 128)
        );
        assert_eq!(color(Rgb(1, 2, 3)), RGBColor(1, 2, 3));
        assert_eq!((px(2.5), px(-2.4)), (3, -2));
        assert_eq!((px(f64::INFINITY), px(-1e9)), (1_000_000, -1_000_000));
        assert_eq!(text_width(10, 12.0), 72.0);
    }
}
