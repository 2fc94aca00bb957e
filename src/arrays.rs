//! ndarray helpers shared by the result types: serialise arrays as the plain JSON lists
//! result.json has always had, and borrow them as slices for the plots; and the switch that
//! leaves the big arrays out of result.json when they are written to `.npy` files only.
//!
//! # Inline or in files
//! Every array of the document that grows with the run (a profile's columns, the field's bins,
//! row forces, the histogram, the predicted base profile) is a column of a table that the
//! writer puts in a `.npy` file (`crate::report`'s `arrays` block names them). Serialised as
//! usual, the document holds these arrays inline as JSON lists (tests, sweeps and front ends
//! that serialise the in-memory document see everything). Inside [`without_tables`], the fields
//! marked `skip_serializing_if = "crate::arrays::in_files"` (or [`none_or_in_files`]) are left
//! out: that is how result.json is written when the tables are too big to be inline.

use ndarray::{Array1, ArrayBase, Data, Ix1};
use serde::{Serialize, Serializer};
use std::borrow::Cow;
use std::cell::Cell;

thread_local! {
    /// True while [`without_tables`] runs on this thread.
    static IN_FILES: Cell<bool> = const { Cell::new(false) };
}

/// Restores the previous mode when dropped (also on a panic).
struct Mode(bool);

impl Drop for Mode {
    fn drop(&mut self) {
        IN_FILES.with(|m| m.set(self.0));
    }
}

/// Run `f` (a serialisation) with the table columns left out of the document: every field
/// marked with [`in_files`] or [`none_or_in_files`] is skipped.
pub(crate) fn without_tables<R>(f: impl FnOnce() -> R) -> R {
    let _restore = Mode(IN_FILES.with(|m| m.replace(true)));
    f()
}

/// `skip_serializing_if` for a table column: skipped inside [`without_tables`].
pub(crate) fn in_files<T: ?Sized>(_: &T) -> bool {
    IN_FILES.with(Cell::get)
}

/// `skip_serializing_if` for an optional table column: skipped when absent, and inside
/// [`without_tables`].
pub(crate) fn none_or_in_files<T>(v: &Option<T>) -> bool {
    v.is_none() || in_files(v)
}

/// A 1-D array (or view) serialised as a plain JSON list, like a `Vec` (ndarray's own serde
/// format, with its `v`/`dim`/`data` object, is not used).
pub(crate) struct List<'a, S: Data>(pub &'a ArrayBase<S, Ix1>);

impl<S> Serialize for List<'_, S>
where
    S: Data,
    S::Elem: Serialize,
{
    fn serialize<Z: Serializer>(&self, s: Z) -> Result<Z::Ok, Z::Error> {
        s.collect_seq(self.0.iter())
    }
}

/// A 1-D float array serialised as a JSON list in which an undefined (non-finite) value is an
/// explicit `null`: for columns where "no value" is a documented outcome (the mobilised friction
/// angle of a bin without stress), so the NaN check ([`crate::finite`]) never sees a NaN there.
pub(crate) struct NullableList<'a, S: Data<Elem = f64>>(pub &'a ArrayBase<S, Ix1>);

impl<S: Data<Elem = f64>> Serialize for NullableList<'_, S> {
    fn serialize<Z: Serializer>(&self, s: Z) -> Result<Z::Ok, Z::Error> {
        s.collect_seq(self.0.iter().map(|v| v.is_finite().then_some(*v)))
    }
}

/// `serialize_with` for an `Array1` field: a plain JSON list.
pub(crate) fn list<T: Serialize, Z: Serializer>(a: &Array1<T>, s: Z) -> Result<Z::Ok, Z::Error> {
    List(a).serialize(s)
}

/// `serialize_with` for an `Option<Array1>` field (use with `skip_serializing_if =
/// "Option::is_none"`): a plain JSON list, or `null`.
pub(crate) fn option_list<T: Serialize, Z: Serializer>(
    a: &Option<Array1<T>>,
    s: Z,
) -> Result<Z::Ok, Z::Error> {
    a.as_ref().map(List).serialize(s)
}

/// The elements of `a` in logical (row-major) order as one slice: borrowed when `a` is laid out
/// that way (every array this crate builds), copied otherwise.
pub(crate) fn row_major<S, D>(a: &ArrayBase<S, D>) -> Cow<'_, [f64]>
where
    S: Data<Elem = f64>,
    D: ndarray::Dimension,
{
    match a.as_slice() {
        Some(v) => Cow::Borrowed(v),
        None => Cow::Owned(a.iter().copied().collect()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{array, s};

    #[derive(Serialize)]
    struct Doc {
        #[serde(serialize_with = "list")]
        a: Array1<f64>,
        #[serde(
            serialize_with = "option_list",
            skip_serializing_if = "Option::is_none"
        )]
        b: Option<Array1<u64>>,
        #[serde(
            serialize_with = "option_list",
            skip_serializing_if = "Option::is_none"
        )]
        c: Option<Array1<u64>>,
    }

    #[derive(Serialize)]
    struct OldDoc {
        a: Vec<f64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        b: Option<Vec<u64>>,
        #[serde(skip_serializing_if = "Option::is_none")]
        c: Option<Vec<u64>>,
    }

    /// Arrays serialise exactly as the `Vec`s they replace, compact and pretty.
    #[test]
    fn lists_serialise_like_vecs() {
        let new = Doc {
            a: array![0.1, -2.5e-300, 3.0],
            b: Some(array![1, 2]),
            c: None,
        };
        let old = OldDoc {
            a: vec![0.1, -2.5e-300, 3.0],
            b: Some(vec![1, 2]),
            c: None,
        };
        assert_eq!(
            serde_json::to_string(&new).unwrap(),
            serde_json::to_string(&old).unwrap()
        );
        assert_eq!(
            serde_json::to_string_pretty(&new).unwrap(),
            serde_json::to_string_pretty(&old).unwrap()
        );
        let empty = Doc {
            a: Array1::zeros(0),
            b: Some(Array1::zeros(0)),
            c: None,
        };
        assert_eq!(
            serde_json::to_string_pretty(&empty).unwrap(),
            "{\n  \"a\": [],\n  \"b\": []\n}"
        );
    }

    /// Inside `without_tables` the marked fields are left out; outside (and after it, even
    /// when it unwinds) they are written.
    #[test]
    fn table_columns_are_skipped_only_inside_without_tables() {
        #[derive(Serialize)]
        struct T {
            layer: usize,
            #[serde(skip_serializing_if = "in_files")]
            x: Vec<f64>,
            #[serde(skip_serializing_if = "none_or_in_files")]
            e: Option<Vec<f64>>,
        }
        let t = T {
            layer: 3,
            x: vec![1.5],
            e: Some(vec![2.5]),
        };
        let full = r#"{"layer":3,"x":[1.5],"e":[2.5]}"#;
        assert_eq!(serde_json::to_string(&t).unwrap(), full);
        let lean = without_tables(|| serde_json::to_string(&t).unwrap());
        assert_eq!(lean, r#"{"layer":3}"#);
        assert_eq!(serde_json::to_string(&t).unwrap(), full);
        let caught = std::panic::catch_unwind(|| without_tables(|| panic!("inside")));
        assert!(caught.is_err());
        assert_eq!(serde_json::to_string(&t).unwrap(), full);
    }

    /// A strided view is copied into row-major order; a standard array is borrowed.
    #[test]
    fn row_major_borrows_standard_arrays() {
        let a = array![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        assert!(matches!(row_major(&a), Cow::Borrowed(_)));
        let cols = a.slice(s![.., 1..]);
        assert_eq!(row_major(&cols).as_ref(), &[2.0, 3.0, 5.0, 6.0]);
        assert_eq!(row_major(&a.t()).as_ref(), &[1.0, 4.0, 2.0, 5.0, 3.0, 6.0]);
    }
}
