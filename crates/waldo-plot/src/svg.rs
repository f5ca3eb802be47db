//! A finished SVG document and the few drawing primitives the figures use.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::PlotError;

/// A complete, self-contained SVG document (no scripts, no external references).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Svg(String);

impl Svg {
    /// The document text.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Take the document text.
    pub fn into_string(self) -> String {
        self.0
    }

    /// Write the document to `path` atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> Result<(), PlotError> {
        Ok(waldo_io::write_atomic(path, self.0.as_bytes())?)
    }
}

impl std::fmt::Display for Svg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Escape text for use in XML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A pixel coordinate, two decimals, never `NaN` (callers only pass finite values;
/// anything else is drawn at 0 rather than corrupting the document).
pub fn px(v: f64) -> String {
    if !v.is_finite() {
        return "0".into();
    }
    let s = format!("{:.2}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A polyline vertex: one decimal (a tenth of a pixel) is all a line needs.
fn px1(v: f64) -> String {
    if !v.is_finite() {
        return "0".into();
    }
    let s = format!("{:.1}", v);
    let s = s.strip_suffix(".0").unwrap_or(&s);
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Text anchoring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

impl Anchor {
    fn attr(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// An SVG document under construction.
pub struct Canvas {
    body: String,
    width: f64,
    height: f64,
}

impl Canvas {
    pub fn new(width: f64, height: f64) -> Self {
        Canvas { body: String::new(), width, height }
    }

    pub fn raw(&mut self, s: &str) {
        self.body.push_str(s);
    }

    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, style: &str) {
        let _ = writeln!(
            self.body,
            r#"<rect x="{}" y="{}" width="{}" height="{}" {style}/>"#,
            px(x),
            px(y),
            px(w.max(0.0)),
            px(h.max(0.0))
        );
    }

    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, style: &str) {
        let _ =
            writeln!(self.body, r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {style}/>"#, px(x0), px(y0), px(x1), px(y1));
    }

    /// A polyline through pixel points (nothing for fewer than two).
    pub fn polyline(&mut self, pts: &[(f64, f64)], style: &str) {
        if pts.len() < 2 {
            return;
        }
        let mut d = String::with_capacity(pts.len() * 14);
        for (i, (x, y)) in pts.iter().enumerate() {
            if i > 0 {
                d.push(' ');
            }
            d.push_str(&px1(*x));
            d.push(',');
            d.push_str(&px1(*y));
        }
        let _ = writeln!(self.body, r#"<polyline points="{d}" fill="none" {style}/>"#);
    }

    pub fn circle(&mut self, x: f64, y: f64, r: f64, style: &str) {
        let _ = writeln!(self.body, r#"<circle cx="{}" cy="{}" r="{}" {style}/>"#, px(x), px(y), px(r));
    }

    /// Text at a point; `rotate` in degrees about that point.
    #[allow(clippy::too_many_arguments)]
    pub fn text(&mut self, x: f64, y: f64, s: &str, size: f64, anchor: Anchor, rotate: f64, style: &str) {
        let tr = if rotate != 0.0 {
            format!(r#" transform="rotate({} {} {})""#, px(rotate), px(x), px(y))
        } else {
            String::new()
        };
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}" font-size="{}" text-anchor="{}"{tr} {style}>{}</text>"#,
            px(x),
            px(y),
            px(size),
            anchor.attr(),
            escape(s)
        );
    }

    /// Open a group clipped to a rectangle (close with [`Canvas::end_group`]).
    pub fn clip_group(&mut self, id: &str, x: f64, y: f64, w: f64, h: f64) {
        let _ = writeln!(
            self.body,
            r#"<clipPath id="{id}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath><g clip-path="url(#{id})">"#,
            px(x),
            px(y),
            px(w.max(0.0)),
            px(h.max(0.0))
        );
    }

    pub fn end_group(&mut self) {
        self.body.push_str("</g>\n");
    }

    /// The finished document.
    pub fn finish(self, title: &str) -> Svg {
        let mut s = String::with_capacity(self.body.len() + 400);
        let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif">"#,
            w = px(self.width),
            h = px(self.height)
        );
        let _ = writeln!(s, "<title>{}</title>", escape(title));
        let _ =
            writeln!(s, r#"<rect x="0" y="0" width="{}" height="{}" fill="white"/>"#, px(self.width), px(self.height));
        s.push_str(&self.body);
        s.push_str("</svg>\n");
        Svg(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px_is_short_and_finite() {
        assert_eq!(px(1.0), "1");
        assert_eq!(px(1.256), "1.26");
        assert_eq!(px(-0.001), "0");
        assert_eq!(px(f64::NAN), "0");
    }

    #[test]
    fn escape_covers_markup() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
