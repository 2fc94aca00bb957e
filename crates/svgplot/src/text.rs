//! Text in the SVG: XML escaping, text as plotters writes it, and slugs for SVG ids.

/// `s` escaped for XML text and attribute values; characters XML 1.0 forbids become spaces.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Characters not allowed in XML 1.0.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// The inverse of [`xml_escape`] (for the five entities it writes).
pub(crate) fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Text as plotters' SVG backend writes it: XML-escaped, control characters
/// (which XML 1.0 forbids) replaced by spaces before plotters sees them.
pub(crate) fn plain_text(s: &str) -> String {
    s.chars()
        .map(|c| if (c as u32) < 0x20 { ' ' } else { c })
        .collect()
}

/// `s` reduced to `[A-Za-z0-9_-]` for an SVG id (`unnamed` when empty).
pub(crate) fn slug(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() {
        "unnamed".into()
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_roundtrips_and_drops_control_characters() {
        let s = "a<b & \"c\" 'd' > e";
        assert_eq!(
            xml_escape(s),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos; &gt; e"
        );
        assert_eq!(xml_unescape(&xml_escape(s)), s);
        assert_eq!(xml_unescape("&amp;lt;"), "&lt;");
        assert_eq!(xml_escape("a\u{1}b\tc"), "a b\tc");
        assert_eq!(plain_text("a\nb\u{7}"), "a b ");
    }

    #[test]
    fn slugs_keep_only_safe_characters() {
        assert_eq!(slug("σzz (mean) a-b_c"), "_zz__mean__a-b_c");
        assert_eq!(slug(""), "unnamed");
    }
}
