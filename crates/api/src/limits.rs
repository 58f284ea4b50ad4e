//! Bounds on what one request can make the coordinator hold.
//!
//! Counts are enforced while the body is deserialised (the `bounded_*`
//! functions, used as `deserialize_with`), so a body of many tiny items
//! (`[0,0,0,...]` makes 8 bytes of `f64` from 2 bytes of JSON) is refused at
//! the first item over the bound instead of growing a collection first.
//! String lengths and numeric ranges are checked after parsing, by the
//! coordinator, with the same constants. The OpenAPI schema repeats them as
//! literals (its attributes take no constants); a coordinator test compares
//! the document with these values.

use serde::de::{Deserialize, Deserializer, Error, MapAccess, SeqAccess, Visitor};
use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{
    ArrayBuilder, KnownFormat, Object, ObjectBuilder, Schema, SchemaFormat, Type,
};

/// Longest campaign, worker or host name, characters.
pub const MAX_NAME_LEN: usize = 200;
/// Longest parameter, series, label, stage or column name, characters.
pub const MAX_KEY_LEN: usize = 64;
/// Longest free-form string (a program path, an argument, a label value, a warning).
pub const MAX_TEXT_LEN: usize = 4096;
/// Longest error text a worker may post, characters.
pub const MAX_ERROR_LEN: usize = 8192;
/// Most free parameters of a campaign.
pub const MAX_FREE_PARAMETERS: usize = 32;
/// Most fixed parameters of a campaign.
pub const MAX_FIXED_PARAMETERS: usize = 64;
/// Most points of one target of a campaign.
pub const MAX_TARGET_POINTS: usize = 10_000;
/// Most targets of a campaign (each parameter set runs one job per target).
pub const MAX_TARGETS: usize = 16;
/// Most points of a posted curve.
pub const MAX_CURVE_POINTS: usize = 100_000;
/// Most extra series of a posted curve.
pub const MAX_CURVE_SERIES: usize = 16;
/// Most arguments of a `command` model, stages of an observable, warnings of
/// a result or labels of a worker.
pub const MAX_LIST_ITEMS: usize = 64;
/// Most iterations one `extend` may add (the submission's own bound).
pub const MAX_ITERATIONS: usize = 1_000;
/// Most particles of a DEM sample, clusters × particles per cluster (the
/// thesis sample is 300 × 50 = 15 000).
pub const MAX_DEM_PARTICLES: usize = 200_000;
/// Longest data file a `spheres` model carries, characters: a small start
/// state (the peers' 1000-sphere files are about 100 000), since every
/// leased job carries it.
pub const MAX_SPHERE_DATA_LEN: usize = 524_288;
/// Largest step limit of one stage of a `spheres` protocol.
pub const MAX_STAGE_STEPS: u64 = 1_000_000_000;
/// Largest record interval of a `spheres` protocol, steps.
pub const MAX_SAMPLE_EVERY: u64 = 1_000_000;
/// Longest wall-clock limit of one job, seconds (a week, as the lease bound).
pub const MAX_TIMEOUT_S: u64 = 7 * 86_400;

/// A sequence of at most `N` items.
pub fn bounded_vec<'de, D, T, const N: usize>(d: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct V<T, const N: usize>(PhantomData<T>);
    impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for V<T, N> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "a list of at most {N} items")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(N).min(1024));
            while let Some(item) = seq.next_element()? {
                if out.len() == N {
                    return Err(A::Error::custom(format!(
                        "more than {N} items; expected at most {N}"
                    )));
                }
                out.push(item);
            }
            Ok(out)
        }
    }
    d.deserialize_seq(V::<T, N>(PhantomData))
}

/// An optional sequence of at most `N` numbers (`null` or absent: `None`).
pub fn optional_bounded_vec<'de, D, const N: usize>(d: D) -> Result<Option<Vec<f64>>, D::Error>
where
    D: Deserializer<'de>,
{
    /// The sequence, bounded as it is read.
    struct Bounded<const N: usize>(Vec<f64>);
    impl<'de, const N: usize> Deserialize<'de> for Bounded<N> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            bounded_vec::<D, f64, N>(d).map(Self)
        }
    }
    Ok(Option::<Bounded<N>>::deserialize(d)?.map(|b| b.0))
}

/// A map of at most `N` entries.
pub fn bounded_map<'de, D, V, const N: usize>(d: D) -> Result<BTreeMap<String, V>, D::Error>
where
    D: Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct M<V, const N: usize>(PhantomData<V>);
    impl<'de, V: Deserialize<'de>, const N: usize> Visitor<'de> for M<V, N> {
        type Value = BTreeMap<String, V>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "an object of at most {N} entries")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some((k, v)) = map.next_entry::<String, V>()? {
                if out.len() == N && !out.contains_key(&k) {
                    return Err(A::Error::custom(format!(
                        "more than {N} entries; expected at most {N}"
                    )));
                }
                out.insert(k, v);
            }
            Ok(out)
        }
    }
    d.deserialize_map(M::<V, N>(PhantomData))
}

/// A map of at most `N` series of at most `L` numbers each.
pub fn bounded_series<'de, D, const N: usize, const L: usize>(
    d: D,
) -> Result<BTreeMap<String, Vec<f64>>, D::Error>
where
    D: Deserializer<'de>,
{
    /// One series, bounded as it is read.
    struct Series<const L: usize>(Vec<f64>);
    impl<'de, const L: usize> Deserialize<'de> for Series<L> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            bounded_vec::<D, f64, L>(d).map(Self)
        }
    }
    let map = bounded_map::<D, Series<L>, N>(d)?;
    Ok(map.into_iter().map(|(k, v)| (k, v.0)).collect())
}

/// Whether `s` has nothing but spaces, tabs, CRs and LFs: the complement of
/// the schemas' `pattern = "[^ \t\r\n]"` on names, so that the document and
/// the server agree on every character.
pub fn is_blank(s: &str) -> bool {
    s.chars().all(|c| matches!(c, ' ' | '\t' | '\r' | '\n'))
}

/// Schema of a map keyed by parameter-like names (1 to [`MAX_KEY_LEN`]
/// characters) with at most `max` entries of `values`.
fn keyed_map(values: Schema, max: usize) -> Object {
    ObjectBuilder::new()
        .schema_type(Type::Object)
        .property_names(Some(
            ObjectBuilder::new()
                .schema_type(Type::String)
                .min_length(Some(1))
                .max_length(Some(MAX_KEY_LEN)),
        ))
        .additional_properties(Some(values))
        .max_properties(Some(max))
        .build()
}

fn number() -> Schema {
    ObjectBuilder::new()
        .schema_type(Type::Number)
        .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
        .into()
}

/// Schema of `CreateCampaign.fixed`.
pub fn fixed_schema() -> Object {
    keyed_map(number(), MAX_FIXED_PARAMETERS)
}

/// Schema of `Curve.series`.
pub fn series_schema() -> Object {
    let series = ArrayBuilder::new()
        .items(RefOr::T(number()))
        .min_items(Some(1))
        .max_items(Some(MAX_CURVE_POINTS));
    keyed_map(series.into(), MAX_CURVE_SERIES)
}

/// Schema of `RegisterWorker.labels`.
pub fn labels_schema() -> Object {
    let value = ObjectBuilder::new()
        .schema_type(Type::String)
        .max_length(Some(MAX_TEXT_LEN));
    keyed_map(value.into(), MAX_LIST_ITEMS)
}

/// Checks a string's length in characters; the message names `field`.
pub fn check_len(field: &str, value: &str, min: usize, max: usize) -> Result<(), String> {
    let n = value.chars().count();
    if n < min || n > max {
        return Err(format!("{field}: {n} characters; expected {min} to {max}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    struct Holder {
        #[serde(deserialize_with = "bounded_vec::<_, _, 3>")]
        v: Vec<f64>,
        #[serde(default, deserialize_with = "bounded_map::<_, _, 2>")]
        m: BTreeMap<String, f64>,
        #[serde(default, deserialize_with = "bounded_series::<_, 1, 2>")]
        s: BTreeMap<String, Vec<f64>>,
        #[serde(default, deserialize_with = "optional_bounded_vec::<_, 2>")]
        o: Option<Vec<f64>>,
    }

    #[test]
    fn collections_at_their_bound_parse_and_one_more_item_is_refused() {
        let ok: Holder =
            serde_json::from_str(r#"{"v":[1,2,3],"m":{"a":1,"b":2},"s":{"e":[1,2]}}"#).unwrap();
        assert_eq!((ok.v.len(), ok.m.len(), ok.s["e"].len()), (3, 2, 2));
        assert_eq!(ok.o, None);
        let some: Holder = serde_json::from_str(r#"{"v":[],"o":[1,2]}"#).unwrap();
        assert_eq!(some.o, Some(vec![1.0, 2.0]));
        for (body, says) in [
            (r#"{"v":[1,2,3,4]}"#, "at most 3"),
            (r#"{"v":[],"m":{"a":1,"b":2,"c":3}}"#, "at most 2"),
            (r#"{"v":[],"s":{"e":[1],"f":[2]}}"#, "at most 1"),
            (r#"{"v":[],"s":{"e":[1,2,3]}}"#, "at most 2"),
            (r#"{"v":[],"o":[1,2,3]}"#, "at most 2"),
        ] {
            let err = serde_json::from_str::<Holder>(body)
                .unwrap_err()
                .to_string();
            assert!(err.contains(says), "{body}: {err}");
        }
    }

    #[test]
    fn a_repeated_key_at_the_bound_is_not_an_extra_entry() {
        // JSON objects may repeat a key (the last one wins); that holds no more.
        let h: Holder = serde_json::from_str(r#"{"v":[],"m":{"a":1,"b":2,"b":3}}"#).unwrap();
        assert_eq!(h.m["b"], 3.0);
    }

    #[test]
    fn string_lengths_count_characters_and_name_the_field() {
        assert_eq!(check_len("name", "été", 1, 3), Ok(()));
        let err = check_len("name", "", 1, 3).unwrap_err();
        assert!(err.starts_with("name: 0 characters"), "{err}");
        assert!(check_len("name", "abcd", 1, 3).is_err());
    }
}
