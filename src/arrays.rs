//! ndarray helpers shared by the result types: serialise arrays as the plain JSON lists
//! result.json has always had, and borrow them as slices for the plots.

use ndarray::{Array1, ArrayBase, Data, Ix1};
use serde::{Serialize, Serializer};
use std::borrow::Cow;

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
