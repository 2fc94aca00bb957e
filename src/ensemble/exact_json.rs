//! Fast JSON of the exact sums: the bytes serde_json would write, without its per-value cost.
//! This file holds `Exact`'s `Serialize` (a list of decimal strings, or a token, below).
//!
//! A 10⁶-site ensemble holds four arrays of a million 128-bit sums per recorded layer, written as
//! decimal strings. `Partial::to_json` serialises them once for the file and, for the hash, once
//! more "as the file reads back" (through a `serde_json::Value`, which allocates a string per
//! value and sorts the keys). Here every [`Exact`] array is formatted once into bytes, straight
//! from the integers; the document around them (small) is serialised by serde as before, with a
//! *token* string in place of each array, and the arrays' bytes are spliced in for the tokens.
//! The digit strings of an array need no escaping and come back from a `Value` unchanged, so the
//! spliced bytes are those of the plain serde path (tested against it in `checkpoint.rs`).
//!
//! A token is found by its text; should the document hold that text elsewhere (a scenario name
//! chosen to match it), the tokens found do not match the arrays stashed and [`Splicer::splice`] returns
//! `None`: the caller then takes the plain serde path.

use super::exact::Exact;
use std::cell::RefCell;
use std::io::Write;

impl serde::Serialize for Exact {
    /// A list of decimal strings (`["12", "-3"]`: JSON numbers would not keep 128 bits).
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        if let Some(token) = token(self) {
            return s.serialize_str(&token);
        }
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        let mut buf = String::with_capacity(48);
        for x in &self.0 {
            buf.clear();
            // writing into a String cannot fail
            let _ = std::fmt::Write::write_fmt(&mut buf, format_args!("{x}"));
            seq.serialize_element(buf.as_str())?;
        }
        seq.end()
    }
}

/// Text of a token, before its index and the closing quote.
const TOKEN: &str = "forcelattice-exact-array-5f1d0c83a9e4b276-";

/// The arrays formatted while a document is serialised with tokens.
#[derive(Default)]
struct Stash {
    /// Per array: its identity (address and length of its values) and its JSON bytes.
    arrays: Vec<((usize, usize), Vec<u8>)>,
}

thread_local! {
    /// Set while a [`Splicer`] is alive on this thread.
    static STASH: RefCell<Option<Stash>> = const { RefCell::new(None) };
}

/// While a [`Splicer`] is alive on this thread: the token that stands for `e` (its JSON formatted and
/// kept, once per array even when the document is serialised several times). Otherwise `None`.
pub(super) fn token(e: &Exact) -> Option<String> {
    STASH.with(|s| {
        let mut s = s.borrow_mut();
        let stash = s.as_mut()?;
        let id = (e.0.as_ptr() as usize, e.0.len());
        let k = match stash.arrays.iter().position(|(i, _)| *i == id) {
            Some(k) => k,
            None => {
                stash.arrays.push((id, array_json(&e.0)));
                stash.arrays.len() - 1
            }
        };
        Some(format!("{TOKEN}{k}"))
    })
}

/// The JSON of `v` as serde_json writes a `Vec<String>` of its decimal digits: `["1","-2"]`.
fn array_json(v: &[i128]) -> Vec<u8> {
    // at most 40 characters a value, 3 more for the quotes and the comma
    let mut out = Vec::with_capacity(2 + 43 * v.len());
    out.push(b'[');
    for (j, x) in v.iter().enumerate() {
        if j > 0 {
            out.push(b',');
        }
        out.push(b'"');
        // writing into a Vec cannot fail
        let _ = write!(out, "{x}");
        out.push(b'"');
    }
    out.push(b']');
    out
}

/// While alive, every [`Exact`] serialised on this thread becomes a token (see [`token`]);
/// [`Splicer::splice`] puts the arrays back. Dropping it ends the token mode.
pub(super) struct Splicer(());

impl Splicer {
    /// Start the token mode on this thread.
    pub(super) fn new() -> Splicer {
        STASH.with(|s| *s.borrow_mut() = Some(Stash::default()));
        Splicer(())
    }

    /// `skeleton` (serialised while `self` was alive) with the arrays' bytes in place of their
    /// tokens; `None` when a token was not found exactly once for an array or names none (then
    /// the caller serialises without tokens).
    pub(super) fn splice(&self, skeleton: &[u8]) -> Option<Vec<u8>> {
        STASH.with(|s| splice(skeleton, &s.borrow().as_ref()?.arrays))
    }
}

impl Drop for Splicer {
    fn drop(&mut self) {
        STASH.with(|s| *s.borrow_mut() = None);
    }
}

/// `skeleton` with every `"TOKEN<k>"` replaced by the bytes of array `k`; `None` unless each
/// token found names a stashed array and no array's token is found twice.
fn splice(skeleton: &[u8], arrays: &[((usize, usize), Vec<u8>)]) -> Option<Vec<u8>> {
    let pat = format!("\"{TOKEN}");
    let pat = pat.as_bytes();
    let mut seen = vec![false; arrays.len()];
    let mut out = Vec::new();
    let mut pieces: Vec<(usize, usize, usize)> = Vec::new(); // (start, end, array) of each token
    let mut i = 0;
    while let Some(at) = find(&skeleton[i..], pat).map(|a| a + i) {
        let digits = at + pat.len();
        let len = skeleton[digits..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count();
        let end = digits + len;
        if len == 0 || skeleton.get(end) != Some(&b'"') {
            return None;
        }
        let k: usize = std::str::from_utf8(&skeleton[digits..end])
            .ok()?
            .parse()
            .ok()?;
        if *seen.get(k)? {
            return None;
        }
        seen[k] = true;
        pieces.push((at, end + 1, k));
        i = end + 1;
    }
    if !seen.iter().all(|&b| b) {
        return None;
    }
    let size = skeleton.len() + pieces.iter().map(|p| arrays[p.2].1.len()).sum::<usize>();
    out.reserve_exact(size);
    let mut from = 0;
    for (a, b, k) in pieces {
        out.extend_from_slice(&skeleton[from..a]);
        out.extend_from_slice(&arrays[k].1);
        from = b;
    }
    out.extend_from_slice(&skeleton[from..]);
    Some(out)
}

/// The first position of `pat` in `hay`.
fn find(hay: &[u8], pat: &[u8]) -> Option<usize> {
    let first = *pat.first()?;
    let mut i = 0;
    while i + pat.len() <= hay.len() {
        let at = hay[i..].iter().position(|&b| b == first)? + i;
        if hay.get(at..at + pat.len())? == pat {
            return Some(at);
        }
        i = at + 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_are_serde_jsons_strings() {
        let v = vec![
            0,
            -1,
            7,
            i128::MAX,
            i128::MIN,
            10i128.pow(30),
            -(10i128.pow(35)) + 3,
        ];
        let strings: Vec<String> = v.iter().map(|x| x.to_string()).collect();
        assert_eq!(array_json(&v), serde_json::to_vec(&strings).expect("json"));
        assert_eq!(array_json(&[]), b"[]");
    }

    #[test]
    fn a_token_twice_is_refused() {
        let arrays = vec![((1, 1), b"[\"5\"]".to_vec())];
        let one = format!("{{\"a\":\"{TOKEN}0\"}}");
        assert_eq!(
            splice(one.as_bytes(), &arrays).as_deref(),
            Some(&b"{\"a\":[\"5\"]}"[..])
        );
        let twice = format!("[\"{TOKEN}0\",\"{TOKEN}0\"]");
        assert_eq!(splice(twice.as_bytes(), &arrays), None);
        assert_eq!(splice(b"[]", &arrays), None, "a missing array");
        let unknown = format!("[\"{TOKEN}1\"]");
        assert_eq!(splice(unknown.as_bytes(), &arrays), None);
        let bad = format!("[\"{TOKEN}x\"]");
        assert_eq!(splice(bad.as_bytes(), &arrays), None);
    }
}
