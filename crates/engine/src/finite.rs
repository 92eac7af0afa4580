//! Every result document holds finite numbers, or the command fails as a numerical error.
//!
//! JSON has no NaN or infinity (serde_json writes them as `null`), so a non-finite number in a
//! result would reach a file as a `null` where a number belongs, and an outside script reading
//! it would fail far from the cause. [`ensure`] walks a document as serde serializes it and
//! refuses the first non-finite `f64` with its path (`cost[1]`, `stages[0].k[2][3]`). Fields
//! that may be missing on purpose are `Option<f64>` (`null` by design: a divergent closed loop)
//! and are not numbers to this walk.

use serde::ser::{self, Serialize};

use crate::Error;

/// Refuses `doc` when it holds a non-finite number: a numerical error naming `stage` (the
/// command or stage that computed it), the number's path in the document, and its value.
pub fn ensure<T: Serialize + ?Sized>(stage: &str, doc: &T) -> Result<(), Error> {
    let mut walk = Walk { path: Vec::new() };
    match doc.serialize(&mut walk) {
        Ok(()) => Ok(()),
        Err(Stop::NonFinite { path, value }) => Err(Error::numerical(format!(
            "{stage}: {} is {value}, not a finite number: the computation left the range of f64 \
             (the problem's numbers are too large or the system too unstable for this request)",
            if path.is_empty() { "the result" } else { &path }
        ))),
        // A document that serde cannot walk is not this check's business: encoding reports it.
        Err(Stop::Other) => Ok(()),
    }
}

#[derive(Debug)]
enum Stop {
    NonFinite { path: String, value: f64 },
    Other,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stop")
    }
}

impl std::error::Error for Stop {}

impl ser::Error for Stop {
    fn custom<M: std::fmt::Display>(_: M) -> Self {
        Stop::Other
    }
}

enum Seg {
    Field(&'static str),
    Index(usize),
}

struct Walk {
    path: Vec<Seg>,
}

impl Walk {
    fn number(&self, v: f64) -> Result<(), Stop> {
        if v.is_finite() {
            return Ok(());
        }
        let mut path = String::new();
        for seg in &self.path {
            match seg {
                Seg::Field(name) if path.is_empty() => path.push_str(name),
                Seg::Field(name) => {
                    path.push('.');
                    path.push_str(name);
                }
                Seg::Index(k) => path.push_str(&format!("[{k}]")),
            }
        }
        Err(Stop::NonFinite { path, value: v })
    }

    fn element<T: Serialize + ?Sized>(&mut self, seg: Seg, value: &T) -> Result<(), Stop> {
        self.path.push(seg);
        let r = value.serialize(&mut *self);
        self.path.pop();
        r
    }
}

/// A sequence, tuple or map being walked, counting its elements for the path.
struct Compound<'a> {
    walk: &'a mut Walk,
    next: usize,
}

/// A compound about to be walked, its elements counted from 0.
fn compound(walk: &mut Walk) -> Compound<'_> {
    Compound { walk, next: 0 }
}

impl Compound<'_> {
    fn indexed<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Stop> {
        let k = self.next;
        self.next += 1;
        self.walk.element(Seg::Index(k), value)
    }
}

macro_rules! ignore {
    ($($name:ident: $ty:ty),* $(,)?) => {
        $(fn $name(self, _: $ty) -> Result<(), Stop> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Walk {
    type Ok = ();
    type Error = Stop;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ignore!(
        serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8],
    );

    fn serialize_f32(self, v: f32) -> Result<(), Stop> {
        self.number(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), Stop> {
        self.number(v)
    }
    fn serialize_none(self) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), Stop> {
        // `null` by design where a field is optional: only a number present must be finite,
        // and a missing `Option<f64>` is how a result says "not finite" on purpose.
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), Stop> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), Stop> {
        self.element(Seg::Field(variant), value)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Stop> {
        Ok(compound(self))
    }
}

macro_rules! indexed {
    ($($trait:ident :: $method:ident),* $(,)?) => {
        $(impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = Stop;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Stop> {
                self.indexed(value)
            }
            fn end(self) -> Result<(), Stop> {
                Ok(())
            }
        })*
    };
}

indexed!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field,
);

macro_rules! named {
    ($($trait:ident),* $(,)?) => {
        $(impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = Stop;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Result<(), Stop> {
                self.walk.element(Seg::Field(key), value)
            }
            fn end(self) -> Result<(), Stop> {
                Ok(())
            }
        })*
    };
}

named!(SerializeStruct, SerializeStructVariant);

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Stop;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, _: &T) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Stop> {
        self.indexed(value)
    }
    fn end(self) -> Result<(), Stop> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Doc {
        horizon: usize,
        cost: Vec<f64>,
        known: Option<f64>,
        rows: Vec<Vec<f64>>,
    }

    #[test]
    fn a_non_finite_number_is_a_numerical_error_naming_its_path() {
        let doc = Doc {
            horizon: 3,
            cost: vec![1.0, 2.0],
            known: None,
            rows: vec![vec![0.5], vec![0.25, f64::INFINITY]],
        };
        let e = ensure("solve", &doc).unwrap_err();
        assert_eq!(e.exit_code(), 1);
        assert!(
            e.message.starts_with("solve: rows[1][1] is inf"),
            "{}",
            e.message
        );
    }

    #[test]
    fn finite_documents_and_missing_options_pass() {
        let doc = Doc {
            horizon: 3,
            cost: vec![1.0, -2.0],
            known: None,
            rows: vec![],
        };
        assert!(ensure("solve", &doc).is_ok());
        let nan = Doc {
            known: Some(f64::NAN),
            ..doc
        };
        assert!(ensure("sweep", &nan)
            .unwrap_err()
            .message
            .contains("known is NaN"));
    }
}
