//! Every float a document would write, checked: [`non_finite_paths`] walks any `Serialize` value
//! (result.json's `ResultDoc`, a sweep table) and lists where a NaN or an infinity sits.
//!
//! `serde_json` writes a non-finite float as `null` without a word, so a NaN in a result would
//! reach the file looking like "no value". The writers call this before writing and refuse such a
//! document; the tests run it over hostile scenarios.

use serde::ser::{self, Serialize};
use std::fmt;

/// The paths (`base.sigma_zz[3]`, `walls.left.fx`, ...) of every NaN or infinite float in
/// `value`, in serialisation order (at most [`MAX_REPORTED`]; the count of the rest is appended).
pub fn non_finite_paths<T: Serialize + ?Sized>(value: &T) -> Vec<String> {
    let mut w = Walker::default();
    // the walker never fails: an error can only come from a Serialize impl itself
    if let Err(e) = value.serialize(&mut w) {
        w.found.push(format!("(not serialisable: {e})"));
    }
    if w.more > 0 {
        w.found.push(format!("... and {} more", w.more));
    }
    w.found
}

/// Most paths [`non_finite_paths`] lists.
pub const MAX_REPORTED: usize = 20;

/// One step of the path to a value: an element's index or a field's (map key's) name. Indices
/// stay numbers until a non-finite value is found, so walking a long array allocates nothing.
enum Segment {
    Index(usize),
    Key(String),
}

#[derive(Default)]
struct Walker {
    path: Vec<Segment>,
    found: Vec<String>,
    more: usize,
}

impl Walker {
    #[inline]
    fn float(&mut self, v: f64) {
        if !v.is_finite() {
            self.non_finite(v);
        }
    }

    /// Record the path of a non-finite `v`.
    #[cold]
    fn non_finite(&mut self, v: f64) {
        if self.found.len() >= MAX_REPORTED {
            self.more += 1;
            return;
        }
        let mut p = String::new();
        for s in &self.path {
            match s {
                Segment::Index(i) => p.push_str(&format!("[{i}]")),
                Segment::Key(k) => {
                    if !p.is_empty() {
                        p.push('.');
                    }
                    p.push_str(k);
                }
            }
        }
        self.found.push(format!("{p} = {v}"));
    }
}

/// The walker's error (never produced by the walker itself).
#[derive(Debug)]
pub struct WalkError(String);

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for WalkError {}
impl ser::Error for WalkError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        WalkError(msg.to_string())
    }
}

type R = Result<(), WalkError>;

/// A sequence, tuple or map being walked: counts its elements for the path.
struct Compound<'a> {
    w: &'a mut Walker,
    index: usize,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.w.path.push(Segment::Index(self.index));
        self.index += 1;
        let r = v.serialize(&mut *self.w);
        self.w.path.pop();
        r
    }
    fn field<T: Serialize + ?Sized>(&mut self, key: &str, v: &T) -> R {
        self.w.path.push(Segment::Key(key.to_string()));
        let r = v.serialize(&mut *self.w);
        self.w.path.pop();
        r
    }
}

macro_rules! ignore {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _v: $t) -> R { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = WalkError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ignore!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8]);

    fn serialize_f32(self, v: f32) -> R {
        self.float(f64::from(v));
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> R {
        self.float(v);
        Ok(())
    }
    fn serialize_none(self) -> R {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_unit(self) -> R {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> R {
        Compound { w: self, index: 0 }.field(variant, v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, WalkError> {
        Ok(Compound { w: self, index: 0 })
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, WalkError> {
        Ok(Compound { w: self, index: 0 })
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, WalkError> {
        Ok(Compound { w: self, index: 0 })
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, WalkError> {
        self.path.push(Segment::Key(variant.to_string()));
        Ok(Compound { w: self, index: 0 })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, WalkError> {
        Ok(Compound { w: self, index: 0 })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, WalkError> {
        Ok(Compound { w: self, index: 0 })
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, WalkError> {
        self.path.push(Segment::Key(variant.to_string()));
        Ok(Compound { w: self, index: 0 })
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        Ok(())
    }
}
impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        Ok(())
    }
}
impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        Ok(())
    }
}
impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        self.w.path.pop();
        Ok(())
    }
}
impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, _: &T) -> R {
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> R {
        self.element(v)
    }
    fn end(self) -> R {
        Ok(())
    }
}
impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> R {
        self.field(key, v)
    }
    fn end(self) -> R {
        Ok(())
    }
}
impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> R {
        self.field(key, v)
    }
    fn end(self) -> R {
        self.w.path.pop();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::non_finite_paths;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Inner {
        v: Vec<f64>,
        o: Option<f32>,
    }
    #[derive(Serialize)]
    struct Doc {
        a: f64,
        inner: Inner,
        m: BTreeMap<String, f64>,
        t: (f64, [f64; 2]),
    }

    #[test]
    fn every_non_finite_float_is_found_with_its_path() {
        let mut m = BTreeMap::new();
        m.insert("k".to_string(), f64::NEG_INFINITY);
        let d = Doc {
            a: 1.0,
            inner: Inner {
                v: vec![0.0, f64::NAN, 2.0],
                o: Some(f32::INFINITY),
            },
            m,
            t: (5e-324, [f64::MAX, f64::NAN]),
        };
        assert_eq!(
            non_finite_paths(&d),
            vec![
                "inner.v[1] = NaN",
                "inner.o = inf",
                "m[0] = -inf",
                "t[1][1] = NaN"
            ]
        );
        let fine = Inner {
            v: vec![f64::MIN_POSITIVE, -f64::MAX],
            o: None,
        };
        assert!(non_finite_paths(&fine).is_empty());
        let many: Vec<f64> = vec![f64::NAN; 25];
        let found = non_finite_paths(&many);
        assert_eq!(found.len(), 21);
        assert_eq!(found[20], "... and 5 more");
    }
}
