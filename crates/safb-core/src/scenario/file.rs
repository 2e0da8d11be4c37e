//! Scenario files, TOML or JSON (`std` + `serde`): every key optional (the
//! defaults of [`Scenario::default`]), unknown keys refused by dotted path,
//! so a Rust autopilot, the Python package and the CLI read the same file.

use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{Map, Value};

use super::{ReferenceSpec, Scenario};
use crate::Real;

/// The largest scenario text read, in bytes (8 MiB): larger files are
/// refused before parsing, with their size in the message (a parsed TOML
/// or JSON document takes tens of times its text in memory).
pub const MAX_SCENARIO_BYTES: usize = 8 << 20;

fn check_size(len: usize) -> Result<(), FileError> {
    if len > MAX_SCENARIO_BYTES {
        return Err(FileError(format!(
            "the scenario is {len} bytes, over the {MAX_SCENARIO_BYTES}-byte limit (MAX_SCENARIO_BYTES)"
        )));
    }
    Ok(())
}

/// A JSON document whose objects may not repeat a key (serde_json keeps
/// the last one silently; TOML refuses them, and so does this).
struct UniqueKeys(Value);

impl<'de> serde::Deserialize<'de> for UniqueKeys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = UniqueKeys;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_bool<E>(self, v: bool) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::Bool(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::from(v)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::from(v)))
            }
            fn visit_f64<E>(self, v: f64) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::from(v)))
            }
            fn visit_str<E>(self, v: &str) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::String(v.into())))
            }
            fn visit_string<E>(self, v: String) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::String(v)))
            }
            fn visit_unit<E>(self) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::Null))
            }
            fn visit_none<E>(self) -> Result<UniqueKeys, E> {
                Ok(UniqueKeys(Value::Null))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<UniqueKeys, A::Error> {
                let mut items = Vec::new();
                while let Some(UniqueKeys(v)) = seq.next_element()? {
                    items.push(v);
                }
                Ok(UniqueKeys(Value::Array(items)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<UniqueKeys, A::Error> {
                let mut out = Map::new();
                while let Some(key) = map.next_key::<String>()? {
                    let UniqueKeys(v) = map.next_value()?;
                    if out.contains_key(&key) {
                        return Err(serde::de::Error::custom(format!("duplicate key `{key}`")));
                    }
                    out.insert(key, v);
                }
                Ok(UniqueKeys(Value::Object(out)))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Why a scenario file was refused: the message names the key or section.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileError(pub String);

impl core::fmt::Display for FileError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl core::error::Error for FileError {}

impl<T: Real + Serialize + DeserializeOwned> Scenario<T> {
    /// A scenario from TOML text: every key optional, unknown keys refused
    /// by dotted path, `nan`/`inf` refused, then validated by
    /// [`simulation`](Self::simulation).
    ///
    /// ```
    /// let s = safb_core::Scenario::<f64>::from_toml("duration = 5.0\n[controller]\nlaw = \"tracking\"")?;
    /// assert_eq!(s.controller.law, safb_core::Law::Tracking);
    /// assert!(safb_core::Scenario::<f64>::from_toml("[controler]").is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, FileError> {
        check_size(text.len())?;
        let table: toml::Table = toml::from_str(text).map_err(|e| FileError(format!("invalid TOML: {e}")))?;
        for (key, value) in &table {
            non_finite_float(value, key)?;
        }
        let value = serde_json::to_value(&table).map_err(|e| FileError(format!("invalid TOML: {e}")))?;
        Self::checked(from_value(value)?)
    }

    /// A scenario from JSON text (as [`from_toml`](Self::from_toml)).
    pub fn from_json(text: &str) -> Result<Self, FileError> {
        check_size(text.len())?;
        let UniqueKeys(value) = serde_json::from_str(text).map_err(|e| FileError(format!("invalid JSON: {e}")))?;
        Self::checked(from_value(value)?)
    }

    /// A scenario from a `.toml` or `.json` file; errors begin with the path.
    pub fn load(path: &std::path::Path) -> Result<Self, FileError> {
        let size = std::fs::metadata(path).map_err(|e| FileError(format!("{}: {e}", path.display())))?.len();
        check_size(usize::try_from(size).unwrap_or(usize::MAX))
            .map_err(|e| FileError(format!("{}: {e}", path.display())))?;
        let text = std::fs::read_to_string(path).map_err(|e| FileError(format!("{}: {e}", path.display())))?;
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let parsed = match ext.as_deref() {
            Some("toml") => Self::from_toml(&text),
            Some("json") => Self::from_json(&text),
            _ => return Err(FileError(format!("{}: a scenario file must end in .toml or .json", path.display()))),
        };
        parsed.map_err(|e| FileError(format!("{}: {e}", path.display())))
    }

    /// The scenario as TOML text ([`from_toml`](Self::from_toml) reads it back).
    pub fn to_toml(&self) -> Result<String, FileError> {
        toml::to_string(self).map_err(|e| FileError(e.to_string()))
    }

    /// The scenario as JSON text ([`from_json`](Self::from_json) reads it back).
    pub fn to_json(&self) -> Result<String, FileError> {
        serde_json::to_string_pretty(self).map_err(|e| FileError(e.to_string()))
    }

    fn checked(s: Self) -> Result<Self, FileError> {
        s.validate().map_err(|e| FileError(e.to_string()))?;
        Ok(s)
    }
}

/// TOML can spell `nan` and `inf`, JSON (the intermediate form) cannot:
/// refuse them here, by path.
fn non_finite_float(value: &toml::Value, path: &str) -> Result<(), FileError> {
    match value {
        toml::Value::Float(f) if !f.is_finite() => {
            Err(FileError(format!("`{path}` is {f}: every value must be finite")))
        }
        toml::Value::Array(items) => {
            items.iter().enumerate().try_for_each(|(i, v)| non_finite_float(v, &format!("{path}[{i}]")))
        }
        toml::Value::Table(t) => t.iter().try_for_each(|(k, v)| non_finite_float(v, &format!("{path}.{k}"))),
        _ => Ok(()),
    }
}

/// Every key of `user` that `reference` (the serialized default) lacks, as
/// dotted paths, with the keys that were possible there.
fn unknown_keys(user: &Map<String, Value>, reference: &Map<String, Value>, prefix: &str, out: &mut Vec<String>) {
    for (key, value) in user {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match reference.get(key) {
            None => {
                let known: Vec<&str> = reference.keys().map(String::as_str).collect();
                out.push(format!("`{path}` (expected one of: {})", known.join(", ")));
            }
            Some(Value::Object(sub_ref)) => {
                if let Value::Object(sub_user) = value {
                    unknown_keys(sub_user, sub_ref, &path, out);
                }
            }
            Some(_) => {}
        }
    }
}

/// `user` laid over `base`, table by table.
fn merge(base: &mut Value, user: Value) {
    match (base, user) {
        (Value::Object(b), Value::Object(u)) => {
            for (key, value) in u {
                match b.get_mut(&key) {
                    Some(slot @ Value::Object(_)) if value.is_object() => merge(slot, value),
                    Some(slot) => *slot = value,
                    None => {
                        b.insert(key, value);
                    }
                }
            }
        }
        (b, u) => *b = u,
    }
}

/// A scenario from a parsed document: the reference section's defaults are
/// those of its `kind`; unknown keys refused (all of them named), missing
/// keys filled from the defaults, then the serde derives read it; a type
/// error is located to its section.
fn from_value<T: Real + Serialize + DeserializeOwned>(user: Value) -> Result<Scenario<T>, FileError> {
    let Value::Object(mut user_map) = user else {
        return Err(FileError("a scenario must be a table (TOML) or an object (JSON)".into()));
    };
    let thrust_to_weight = take_thrust_to_weight(&mut user_map)?;
    let json = |e: serde_json::Error| FileError(e.to_string());
    let mut merged = serde_json::to_value(Scenario::<T>::default()).map_err(json)?;
    if let (Some(Value::Object(r)), Value::Object(m)) = (user_map.get("reference"), &mut merged) {
        let kind = match r.get("kind") {
            None => "setpoint",
            Some(Value::String(k)) => k.as_str(),
            Some(other) => return Err(FileError(format!("`reference.kind` must be a string, not {other}"))),
        };
        let Some(spec) = ReferenceSpec::<T>::default_of(kind) else {
            return Err(FileError(format!(
                "`reference.kind` = {kind:?} (expected one of: {})",
                ReferenceSpec::<T>::KINDS.join(", ")
            )));
        };
        m.insert("reference".into(), serde_json::to_value(spec).map_err(json)?);
    }
    if let Value::Object(reference) = &merged {
        let mut unknown = Vec::new();
        unknown_keys(&user_map, reference, "", &mut unknown);
        if !unknown.is_empty() {
            let s = if unknown.len() > 1 { "s" } else { "" };
            return Err(FileError(format!("unknown key{s} {}", unknown.join("; "))));
        }
    }
    merge(&mut merged, Value::Object(user_map));
    let mut scenario =
        serde_json::from_value::<Scenario<T>>(merged.clone()).map_err(|e| match locate_error::<T>(&merged) {
            Some(section) => FileError(format!("in `{section}`: {e}")),
            None => FileError(e.to_string()),
        })?;
    if let Some(ratio) = thrust_to_weight {
        if !(ratio.is_finite() && ratio > 1.0) {
            return Err(FileError(format!(
                "`params.thrust_to_weight` = {ratio}: it must be finite and > 1 (at or below 1 the vehicle cannot hover)"
            )));
        }
        scenario.params = scenario.params.with_thrust_to_weight(crate::real::lit(ratio));
    }
    Ok(scenario)
}

/// `[params] thrust_to_weight`, taken out of the document: the rotor limit
/// `max_rotor_speed` of the nominal vehicle for that ratio
/// ([`Params::with_thrust_to_weight`](crate::Params::with_thrust_to_weight)),
/// so the two may not both be given.
fn take_thrust_to_weight(user: &mut Map<String, Value>) -> Result<Option<f64>, FileError> {
    let Some(Value::Object(params)) = user.get_mut("params") else { return Ok(None) };
    let Some(value) = params.remove("thrust_to_weight") else { return Ok(None) };
    if params.contains_key("max_rotor_speed") {
        return Err(FileError(
            "`params.thrust_to_weight` and `params.max_rotor_speed` both set the rotor limit: give one".into(),
        ));
    }
    value
        .as_f64()
        .map(Some)
        .ok_or_else(|| FileError(format!("`params.thrust_to_weight` must be a number, not {value}")))
}

/// The first top-level section that does not read as its type.
fn locate_error<T: Real + Serialize + DeserializeOwned>(merged: &Value) -> Option<String> {
    let Value::Object(map) = merged else { return None };
    let default = serde_json::to_value(Scenario::<T>::default()).ok()?;
    for (key, value) in map {
        let mut probe = default.clone();
        if let Value::Object(p) = &mut probe {
            p.insert(key.clone(), value.clone());
        }
        if serde_json::from_value::<Scenario<T>>(probe).is_err() {
            return Some(key.clone());
        }
    }
    None
}
