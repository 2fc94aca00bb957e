//! Helpers of the unit tests: temporary paths, a well-formedness check of SVG documents and
//! readers of legend texts and cell colours.

use crate::style::Rgb;
use crate::text::xml_unescape;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

pub(crate) fn tmp_path(tag: &str) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    std::env::temp_dir().join(format!(
        "svgplot-test-{}-{}-{}.svg",
        tag,
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Checks that the document is one `<svg>` element with balanced tags.
pub(crate) fn assert_well_formed(svg: &str) {
    let s = svg.trim();
    assert!(s.starts_with("<svg"), "must start with <svg");
    assert!(s.ends_with("</svg>"), "must end with </svg>");
    let mut stack: Vec<&str> = Vec::new();
    let mut rest = s;
    let mut roots = 0;
    while let Some(lt) = rest.find('<') {
        assert!(
            !rest[..lt].contains('>'),
            "stray '>' in text: {:?}",
            &rest[..lt.min(80)]
        );
        rest = &rest[lt..];
        if let Some(after) = rest.strip_prefix("<!--") {
            let end = after.find("-->").expect("unterminated comment");
            rest = &after[end + 3..];
            continue;
        }
        let gt = rest.find('>').expect("unterminated tag");
        let tag = &rest[1..gt];
        assert!(!tag.contains('<'), "'<' inside tag: {tag:?}");
        assert_eq!(
            tag.matches('"').count() % 2,
            0,
            "unbalanced quotes: {tag:?}"
        );
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack.pop().expect("closing tag without opening");
            assert_eq!(open, name.trim(), "mismatched closing tag");
        } else if !tag.ends_with('/') {
            let name = tag.split_whitespace().next().expect("empty tag");
            if stack.is_empty() {
                roots += 1;
            }
            stack.push(name);
        } else if stack.is_empty() {
            roots += 1;
        }
        rest = &rest[gt + 1..];
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    assert_eq!(roots, 1, "exactly one root element");
}

pub(crate) fn read_and_remove(path: &Path) -> String {
    let s = std::fs::read_to_string(path).expect("plot file written");
    std::fs::remove_file(path).unwrap();
    s
}

/// The text shown in each legend entry (the content of its `<text>`).
pub(crate) fn legend_texts(svg: &str) -> Vec<String> {
    let needle = "<g class=\"legend-entry\"";
    svg.match_indices(needle)
        .map(|(i, _)| {
            let rest = &svg[i..];
            let rest = &rest[..rest.find("</g>").unwrap()];
            let t = rest.find("<text").unwrap();
            let rest = &rest[t..];
            let body = &rest[rest.find('>').unwrap() + 1..rest.find("</text>").unwrap()];
            xml_unescape(body.trim())
        })
        .collect()
}

/// Fill colours of the heat-map cells.
pub(crate) fn cell_fills(svg: &str) -> Vec<Rgb> {
    let start = svg.find("<g class=\"heatmap-cells\"").unwrap();
    let cells = &svg[start..start + svg[start..].find("</g>").unwrap()];
    cells
        .match_indices("<rect ")
        .map(|(i, _)| {
            let tag = &cells[i..i + cells[i..].find("/>").unwrap()];
            let hex = &tag[tag.find("fill=\"#").unwrap() + 7..][..6];
            let c = |k: usize| u8::from_str_radix(&hex[k..k + 2], 16).unwrap();
            Rgb(c(0), c(2), c(4))
        })
        .collect()
}

#[test]
fn well_formed_checker_rejects_bad_documents() {
    assert_well_formed("<svg a=\"1\"><g><rect/></g></svg>\n");
    for bad in [
        "<svg><g></svg>",
        "<svg></g></svg>",
        "<svg><g></g>",
        "<svg/><svg/>",
    ] {
        let r = std::panic::catch_unwind(|| assert_well_formed(bad));
        assert!(r.is_err(), "accepted {bad:?}");
    }
}
