//! JSON read strictly: a key given twice in one object is an error, where serde_json's
//! maps keep the last silently (a calibration file edited by hand with `"bx"` twice would
//! otherwise apply whichever came last, without a word).

use std::collections::BTreeSet;
use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

/// Walks a JSON value and fails at the first object that names a key twice.
struct UniqueKeys;

impl<'de> DeserializeSeed<'de> for UniqueKeys {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for UniqueKeys {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while seq.next_element_seed(UniqueKeys)?.is_some() {}
        Ok(())
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = BTreeSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                return Err(de::Error::custom(format!(
                    "the key `{key}` is given twice in one object"
                )));
            }
            map.next_value_seed(UniqueKeys)?;
        }
        Ok(())
    }
}

/// Checks that no object in `text` (JSON) names a key twice; the error says which key,
/// with serde_json's line and column.
pub(crate) fn check_unique_keys(text: &str) -> Result<(), String> {
    let mut d = serde_json::Deserializer::from_str(text);
    UniqueKeys.deserialize(&mut d).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::check_unique_keys;

    #[test]
    fn a_key_given_twice_is_found_at_any_depth() {
        assert!(check_unique_keys(r#"{"a": 1, "b": [{"c": 2, "d": 3}], "e": {"a": 1}}"#).is_ok());
        let e = check_unique_keys(r#"{"a": 1, "b": {"x": [1, {"c": 1, "c": 2}]}}"#).unwrap_err();
        assert!(e.contains("the key `c` is given twice"), "{e}");
        let e = check_unique_keys(r#"{"bx": 0.1, "sx": 1.0, "bx": 0.2}"#).unwrap_err();
        assert!(e.contains("`bx`") && e.contains("line 1"), "{e}");
    }

    #[test]
    fn escaped_keys_are_compared_as_the_strings_they_spell() {
        let e = check_unique_keys(r#"{"bx": 1, "b\u0078": 2}"#).unwrap_err();
        assert!(e.contains("`bx`"), "{e}");
    }
}
