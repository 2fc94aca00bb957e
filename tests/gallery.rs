//! `docs/gallery.sh` regenerates every picture in docs/: run it with this build's binary into a
//! temporary directory and check that it writes each picture the README and docs/*.md show,
//! and exactly the SVG files docs/ holds (no picture in docs/ that the script cannot
//! regenerate, none it writes that docs/ lacks).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The `.svg` targets of the Markdown image links `![alt](target)` in `text`, as file names
/// inside docs/ (`base` is the directory the Markdown file lives in).
fn image_links(text: &str, base: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("![") {
        rest = &rest[i + 2..];
        let Some(j) = rest.find("](") else { break };
        let after = &rest[j + 2..];
        let Some(k) = after.find(')') else { break };
        let target = after[..k].split_whitespace().next().unwrap_or("");
        if target.ends_with(".svg") && !target.contains("://") {
            out.push(base.join(target));
        }
        rest = &after[k..];
    }
    out
}

/// Every picture the README and docs/*.md link, as paths inside docs/.
fn linked_pictures() -> BTreeSet<String> {
    let root = repo();
    let mut pages = vec![root.join("README.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            pages.push(p);
        }
    }
    let docs = root.join("docs").canonicalize().unwrap();
    let mut out = BTreeSet::new();
    for page in pages {
        let text = std::fs::read_to_string(&page).unwrap();
        for link in image_links(&text, page.parent().unwrap()) {
            let p = link.canonicalize().unwrap_or_else(|e| {
                panic!(
                    "{}: broken picture link {}: {e}",
                    page.display(),
                    link.display()
                )
            });
            assert_eq!(
                p.parent(),
                Some(docs.as_path()),
                "{}: picture {} is not in docs/",
                page.display(),
                link.display()
            );
            out.insert(p.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    out
}

fn svgs_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect()
}

#[test]
fn image_links_are_read_from_markdown() {
    let text = "a ![x](docs/a.svg) b ![y](b.png) ![z](c.svg \"title\") [not](d.svg)";
    let got = image_links(text, Path::new("/r"));
    assert_eq!(
        got,
        [PathBuf::from("/r/docs/a.svg"), PathBuf::from("/r/c.svg")]
    );
}

#[test]
fn gallery_script_regenerates_every_picture_in_docs() {
    let out = std::env::temp_dir().join(format!("fl-gallery-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new("bash")
        .arg(repo().join("docs/gallery.sh"))
        .arg(&out)
        .env("FORCELATTICE_BIN", env!("CARGO_BIN_EXE_forcelattice"))
        .env("FORCELATTICE_SILO_FILLS", silo_fills_example())
        .current_dir(std::env::temp_dir())
        .status()
        .expect("bash runs docs/gallery.sh");
    assert!(status.success(), "docs/gallery.sh failed: {status}");
    let made = svgs_in(&out);
    let linked = linked_pictures();
    assert!(
        linked.len() >= 8,
        "pictures linked from the docs: {linked:?}"
    );
    let missing: Vec<&String> = linked.difference(&made).collect();
    assert!(
        missing.is_empty(),
        "linked but not regenerated: {missing:?}"
    );
    let in_docs = svgs_in(&repo().join("docs"));
    assert_eq!(
        made, in_docs,
        "docs/gallery.sh must write exactly the SVG files of docs/"
    );
    for name in &made {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name} is not an SVG document"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

/// The `silo_fills` example beside the CLI binary (`cargo test` builds the examples into
/// `target/<profile>/examples/`).
fn silo_fills_example() -> std::path::PathBuf {
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_forcelattice"));
    let dir = bin.parent().unwrap_or(std::path::Path::new("."));
    dir.join("examples").join("silo_fills")
}
