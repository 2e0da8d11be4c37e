//! Scenario files, TOML or JSON (`std` + `serde`): every key optional (the
//! defaults of [`Scenario::default`]), unknown keys refused by dotted path,
//! so a Rust autopilot, the Python package and the CLI read the same file;
//! and a scenario with values set by dotted path
//! ([`Scenario::with_overrides`], what a sweep's axes change).

use std::format;
use std::string::{String, ToString};
use std::vec;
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

    /// The scenario with the values at dotted paths replaced: `plant.mass`,
    /// `tracking_gains.roll.c1`, `initial_state.attitude[0]`,
    /// `params.thrust_to_weight`, … Paths are the scenario file's
    /// (`controller.tracking.roll.c1`), or the keywords of the Python
    /// `Scenario` where they differ: `controller` (the law, as
    /// `controller.law`), and `tracking_gains`, `pid_gains` and `gain_rule`
    /// (under `controller`). A path must lead to a
    /// value of this scenario (which may be unset, as `plant.mass`); a whole
    /// vector or table may be set too. `params.thrust_to_weight` sets the
    /// rotor limit as [`Params::with_thrust_to_weight`](crate::Params::with_thrust_to_weight)
    /// does, after the other changes. The result is validated as
    /// [`from_json`](Self::from_json) validates.
    ///
    /// # Errors
    ///
    /// A path that leads nowhere (named, with what was possible there), or
    /// a value the scenario refuses: the message begins with the path and
    /// value that caused it (`` `plant.mass` = -1.0: … ``), or every change
    /// when no single one does.
    ///
    /// ```
    /// use serde_json::json;
    /// let base = safb_core::Scenario::<f64>::default();
    /// let s = base.with_overrides(&[("plant.mass", json!(0.8)), ("controller", json!("tracking"))])?;
    /// assert_eq!(s.plant.mass, Some(0.8));
    /// assert_eq!(s.controller.law, safb_core::Law::Tracking);
    /// let e = base.with_overrides(&[("plant.mas", json!(0.8))]).unwrap_err();
    /// assert!(e.0.starts_with("`plant.mas`: unknown field `mas`"));
    /// # Ok::<(), safb_core::FileError>(())
    /// ```
    pub fn with_overrides<S: AsRef<str>>(&self, changes: &[(S, Value)]) -> Result<Self, FileError> {
        let mut parsed = Vec::with_capacity(changes.len());
        for (path, value) in changes {
            let path = path.as_ref();
            parsed.push((path, parse_path(path)?, value));
        }
        let all: Vec<&Change<'_>> = parsed.iter().collect();
        let error = match overlay(self, &all) {
            Ok(s) => return Ok(s),
            Err(Refused::Path(e)) => return Err(e),
            Err(Refused::Value(e)) => e,
        };
        let named = |(path, _, value): &Change<'_>| format!("`{path}` = {value}");
        // The one change that is refused alone, if any, else all of them.
        for change in &parsed {
            match overlay(self, &[change]) {
                Err(Refused::Path(e)) => return Err(e),
                Err(Refused::Value(alone)) => return Err(FileError(format!("{}: {alone}", named(change)))),
                Ok(_) => {}
            }
        }
        let all: Vec<String> = parsed.iter().map(named).collect();
        Err(FileError(format!("{}: {error}", all.join(", "))))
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

/// One step of a dotted path: a field or an element.
#[derive(Debug, Clone, Copy)]
enum Step<'a> {
    Field(&'a str),
    Index(usize),
}

/// A dotted path's steps, the Python keywords mapped to the file's layout:
/// `controller` alone is `controller.law`; `tracking_gains`, `pid_gains`
/// and `gain_rule` are under `controller`.
fn parse_path(path: &str) -> Result<Vec<Step<'_>>, FileError> {
    let bad = |why: &str| FileError(format!("`{path}`: {why} (a dotted path such as `plant.mass` or `initial_state.attitude[0]`)"));
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(bad(&format!("`{part}` is not a name with optional [i] indices")));
        }
        steps.push(Step::Field(name));
        while !rest.is_empty() {
            let close = rest.find(']').filter(|_| rest.starts_with('['));
            let index = close.and_then(|c| rest.get(1..c)).and_then(|i| i.parse::<usize>().ok());
            let (Some(c), Some(i)) = (close, index) else {
                return Err(bad(&format!("`{part}` is not a name with optional [i] indices")));
            };
            steps.push(Step::Index(i));
            rest = rest.get(c + 1..).unwrap_or_default();
        }
    }
    let aliased = match steps.as_slice() {
        [Step::Field("controller")] => vec![Step::Field("controller"), Step::Field("law")],
        [Step::Field(head @ ("tracking_gains" | "pid_gains" | "gain_rule")), rest @ ..] => {
            let field = match *head {
                "tracking_gains" => "tracking",
                "pid_gains" => "pid",
                _ => "gain_rule",
            };
            [Step::Field("controller"), Step::Field(field)].into_iter().chain(rest.iter().copied()).collect()
        }
        _ => steps,
    };
    Ok(aliased)
}

/// A change: its dotted path, the path's steps, the value.
type Change<'a> = (&'a str, Vec<Step<'a>>, &'a Value);

/// Why a change was refused: a path that leads nowhere (the message
/// names it) or a value the scenario refuses.
enum Refused {
    Path(FileError),
    Value(String),
}

/// The top-level fields of a scenario, as a file names them.
const SECTIONS: [&str; 14] = [
    "params",
    "gains",
    "initial_state",
    "setpoint",
    "initial_estimates",
    "duration",
    "dt",
    "controller",
    "reference",
    "plant",
    "airframe",
    "disturbance",
    "noise",
    "metrics",
];

/// `base` with `changes` set, each section touched serialized, changed and
/// read back alone (the others are not converted), then validated.
fn overlay<T: Real + Serialize + DeserializeOwned>(
    base: &Scenario<T>,
    changes: &[&Change<'_>],
) -> Result<Scenario<T>, Refused> {
    let mut s = base.clone();
    let mut ratio = None;
    let mut heads: Vec<&str> = Vec::new();
    for (path, steps, value) in changes {
        match steps.first() {
            _ if *path == "params.thrust_to_weight" => ratio = Some(*value),
            Some(Step::Field(head)) if !heads.contains(head) => heads.push(head),
            _ => {}
        }
    }
    for head in heads {
        let edits: Vec<&Change<'_>> = changes
            .iter()
            .copied()
            .filter(|(path, steps, _)| {
                *path != "params.thrust_to_weight" && matches!(steps.first(), Some(Step::Field(h)) if *h == head)
            })
            .collect();
        macro_rules! sections {
            ($($name:ident)*) => {
                match head {
                    $(stringify!($name) => edit(&mut s.$name, head, &edits)?,)*
                    _ => {
                        let path = edits.first().map_or(head, |c| c.0);
                        return Err(Refused::Path(FileError(format!(
                            "`{path}`: unknown field `{head}` in the scenario (expected one of: {})",
                            SECTIONS.join(", ")
                        ))));
                    }
                }
            };
        }
        sections!(params gains initial_state setpoint initial_estimates duration dt controller reference plant airframe disturbance noise metrics);
    }
    if let Some(value) = ratio {
        match value.as_f64() {
            Some(r) if r.is_finite() && r > 1.0 => s.params = s.params.with_thrust_to_weight(crate::real::lit(r)),
            _ => return Err(Refused::Value("it must be a finite number > 1 (at or below 1 the vehicle cannot hover)".into())),
        }
    }
    s.validate().map_err(|e| Refused::Value(e.to_string()))?;
    Ok(s)
}

/// One section of a scenario with `edits` (its changes) set.
fn edit<F: Serialize + DeserializeOwned>(field: &mut F, head: &str, edits: &[&Change<'_>]) -> Result<(), Refused> {
    let mut tree = serde_json::to_value(&*field).map_err(|e| Refused::Value(e.to_string()))?;
    for (path, steps, value) in edits {
        *slot(&mut tree, path, head, steps.get(1..).unwrap_or_default()).map_err(Refused::Path)? = (*value).clone();
    }
    *field = serde_json::from_value(tree).map_err(|e| Refused::Value(e.to_string()))?;
    Ok(())
}

/// The value at `steps` in `tree` (the section `at`), or why there is none (`path` names it).
fn slot<'t>(tree: &'t mut Value, path: &str, at: &str, steps: &[Step<'_>]) -> Result<&'t mut Value, FileError> {
    let mut node = tree;
    let mut at = at.to_string();
    for step in steps {
        let here = format!("`{at}`");
        node = match (*step, node) {
            (Step::Field(key), Value::Object(map)) => {
                if !map.contains_key(key) {
                    let known: Vec<&str> = map.keys().map(String::as_str).collect();
                    return Err(FileError(format!(
                        "`{path}`: unknown field `{key}` in {here} (expected one of: {})",
                        known.join(", ")
                    )));
                }
                at = if at.is_empty() { key.to_string() } else { format!("{at}.{key}") };
                map.get_mut(key).ok_or_else(|| FileError(format!("`{path}`: no field `{key}`")))?
            }
            (Step::Index(i), Value::Array(items)) => {
                let n = items.len();
                at = format!("{at}[{i}]");
                items.get_mut(i).ok_or_else(|| {
                    FileError(format!("`{path}`: index [{i}] is out of range ({here} has {n} elements)"))
                })?
            }
            (Step::Field(key), Value::Null) => {
                return Err(FileError(format!("`{path}`: {here} is unset in this scenario, it has no field `{key}`")))
            }
            (Step::Index(i), Value::Null) => {
                return Err(FileError(format!("`{path}`: {here} is unset in this scenario (cannot index [{i}])")))
            }
            (Step::Field(key), _) => return Err(FileError(format!("`{path}`: {here} has no fields (`{key}`)"))),
            (Step::Index(i), _) => return Err(FileError(format!("`{path}`: {here} is not a vector (cannot index [{i}])"))),
        };
    }
    Ok(node)
}
