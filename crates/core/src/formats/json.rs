//! Reading JSON input files: the one parser of every JSON input (scenario, batch, damper
//! file, shard results), stricter than serde_json alone on two points.
//!
//! - **Duplicate keys are errors**, naming the key and the object it is in
//!   (`duplicate key `pk` in `damper.params``). serde_json keeps the last copy silently, other
//!   tools the first: a file whose meaning depends on the reader is refused. serde_json has
//!   no option for it and no well-kept crate checks a whole document (serde_with's
//!   `maps_duplicate_key_is_error` covers typed maps only), so [`check`] walks the document
//!   once with a small visitor over serde_json's own deserializer before it is parsed.
//! - **A UTF-8 byte-order mark is an error** with its own message: JSON text must not begin
//!   with one (RFC 8259, section 8.1), and serde_json would report "expected value at line 1
//!   column 1", which does not say what to fix.
//!
//! A top-level `"$schema"` string (the editor's link to `qcar schema`'s output) is dropped.

use std::collections::HashSet;
use std::fmt;

use serde::de::{DeserializeSeed, Error as _, MapAccess, SeqAccess, Visitor};
use serde_json::Value;

use crate::error::Error;
use crate::formats::json_path::{PathStep, format_path};

/// The message of a file that starts with a UTF-8 byte-order mark (defined with the error,
/// [`Error::JsonBom`]).
pub use crate::error::BOM_MESSAGE;

/// Checks JSON text for what serde_json accepts silently: a byte-order mark and duplicate
/// keys. Syntax errors are reported too (with their line and column).
pub fn check(text: &str) -> crate::Result<()> {
    if text.starts_with('\u{feff}') {
        return Err(Error::JsonBom);
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let mut path = Vec::new();
    Walk { path: &mut path }.deserialize(&mut de)?;
    de.end()?;
    Ok(())
}

/// Parses JSON text into a value after [`check`]. A `"$schema"` string at the top of the
/// document (an editor's link to the file's JSON Schema, `qcar schema`) is taken out: every
/// input file may carry one.
pub fn parse(text: &str) -> crate::Result<Value> {
    check(text)?;
    let mut value: Value = serde_json::from_str(text)?;
    if let Value::Object(map) = &mut value
        && map.get("$schema").is_some_and(Value::is_string)
    {
        map.remove("$schema");
    }
    Ok(value)
}

/// Visits a whole JSON value, keeping the path to where it is, and fails on the first
/// object with a key twice.
struct Walk<'a> {
    path: &'a mut Vec<PathStep>,
}

impl<'de> DeserializeSeed<'de> for Walk<'_> {
    type Value = ();

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Walk<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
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
        let path = self.path;
        let mut i = 0;
        loop {
            path.push(PathStep::Index(i));
            let more = seq.next_element_seed(Walk { path: &mut *path })?;
            path.pop();
            if more.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let path = self.path;
        let mut keys = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !keys.insert(key.clone()) {
                let at = if path.is_empty() {
                    "the top-level object".to_string()
                } else {
                    format!("`{}`", format_path(path))
                };
                return Err(A::Error::custom(format!(
                    "duplicate key `{key}` in {at}: a key may appear once in an object (JSON \
                     readers disagree on which copy counts)"
                )));
            }
            path.push(PathStep::Key(key));
            map.next_value_seed(Walk { path: &mut *path })?;
            path.pop();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicate_keys_are_named_with_their_object() {
        let e = check(r#"{"name": "a", "damper": {"params": {"pk": 1, "l": 2, "pk": 3}}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("duplicate key `pk` in `damper.params`"), "{e}");
        let e = check("{\"a\": 1,\n \"a\": 1}").unwrap_err().to_string();
        assert!(
            e.contains("duplicate key `a` in the top-level object"),
            "{e}"
        );
        assert!(e.contains("line 2"), "{e}");
        let e = check(r#"{"road": {"sections": [{}, {"h": 1, "h": 2}]}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`road.sections[1]`"), "{e}");
        // the same key in different objects is fine
        check(r#"{"a": {"x": 1}, "b": {"x": [1, {"x": null}]}}"#).unwrap();
        assert_eq!(parse("[1, 2.5]").unwrap(), serde_json::json!([1, 2.5]));
    }

    #[test]
    fn a_byte_order_mark_gets_its_own_message() {
        let e = parse("\u{feff}{\"a\": 1}").unwrap_err().to_string();
        assert_eq!(e, BOM_MESSAGE);
        assert!(matches!(parse("\u{feff}1"), Err(Error::JsonBom)));
        assert!(parse("{\"a\": 1} x").is_err(), "trailing text is an error");
    }
}
