//! Integer request fields that also take a whole-number float.
//!
//! JSON has one number type and JSON Schema counts `243.0` as an integer, so
//! a client (or a generator working from the OpenAPI document) may write an
//! integer field that way. Serde alone refuses it; [`whole_number`], used as
//! `deserialize_with`, takes it and still refuses `243.5`, a non-finite
//! value or one out of the field's range.

use serde::de::{Deserializer, Error, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// An integer written as `243` or `243.0`; `243.5` is refused.
pub fn whole_number<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: TryFrom<i64> + TryFrom<u64>,
{
    struct V<T>(PhantomData<T>);
    impl<'de, T: TryFrom<i64> + TryFrom<u64>> Visitor<'de> for V<T> {
        type Value = T;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a whole number (e.g. 243 or 243.0)")
        }
        fn visit_i64<E: Error>(self, v: i64) -> Result<T, E> {
            T::try_from(v).map_err(|_| E::custom(format!("{v} is out of this field's range")))
        }
        fn visit_u64<E: Error>(self, v: u64) -> Result<T, E> {
            T::try_from(v).map_err(|_| E::custom(format!("{v} is out of this field's range")))
        }
        fn visit_f64<E: Error>(self, v: f64) -> Result<T, E> {
            // Exact in f64 only below 2^53; beyond it a float is no integer a
            // client meant, so it is refused like a fraction.
            const EXACT: f64 = 9_007_199_254_740_992.0;
            if v.is_finite() && v.fract() == 0.0 && v.abs() <= EXACT {
                self.visit_i64(v as i64)
            } else {
                Err(E::custom(format!(
                    "{v} is not a whole number; expected e.g. 243 or 243.0"
                )))
            }
        }
    }
    d.deserialize_any(V::<T>(PhantomData))
}
