//! Scan files: TOML of `version = 1`, a base scene, `[set]` and `[vary]`,
//! parsed into a [`ScanSpec`] with errors that name the key.

use super::{Base, Product, SCAN_VERSION, ScanSpec};
use crate::error::{Error, Result};
use crate::scene;
use std::path::Path;

/// A value as short text: numbers as Rust prints them (60, 8.5, 0.725),
/// strings bare, anything else as TOML.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format!("{x}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// A value as JSON (for the point list).
pub(super) fn value_json(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::Float(x) => serde_json::json!(x),
        toml::Value::Integer(i) => serde_json::json!(i),
        toml::Value::Boolean(b) => serde_json::json!(b),
        other => serde_json::Value::String(value_text(other)),
    }
}

/// Flattens a table of overrides into dotted keys: `"run.duration" = 1`
/// and `[set.run] duration = 1` both give `run.duration`.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// The position in the file text of every leaf of a table (dotted keys),
/// to keep `[vary]` in the order the file writes it.
fn leaf_positions(prefix: &str, table: &toml::de::DeTable<'_>, out: &mut Vec<(String, usize)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        match v.get_ref() {
            toml::de::DeValue::Table(t) => leaf_positions(&key, t, out),
            _ => out.push((key, k.span().start)),
        }
    }
}

/// Parses scan file text; `path` is where it was read (named in errors,
/// and the folder a relative `scene` is read from).
pub fn parse_scan(text: &str, path: &Path) -> Result<ScanSpec> {
    let table = parse_table(text, &path.display().to_string())?;
    check_header(&table)?;
    let base = base(&table, path)?;
    let mut set = Vec::new();
    flatten("", &section(&table, "set")?, &mut set);
    let vary = varied(text, &table, &set)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scan".into());
    Ok(ScanSpec {
        name,
        parts: vec![Product { base, set, vary }],
    })
}

/// The text as a TOML table (bad input naming `origin` and the line).
fn parse_table(text: &str, origin: &str) -> Result<toml::Table> {
    text.parse().map_err(|e: toml::de::Error| {
        let at = e
            .span()
            .map(|s| format!(" (line {})", text[..s.start].matches('\n').count() + 1))
            .unwrap_or_default();
        Error::input(
            origin,
            format!("not valid TOML{at}: {}", e.message().replace('\n', " ")),
        )
    })
}

/// Only the scan file's keys, and its version.
fn check_header(table: &toml::Table) -> Result<()> {
    for k in table.keys() {
        if !["version", "preset", "scene", "set", "vary"].contains(&k.as_str()) {
            return Err(Error::input(
                k,
                "unknown key in a scan file; known: version, preset, scene, [set], [vary]",
            ));
        }
    }
    match table.get("version") {
        Some(toml::Value::Integer(v)) if *v == SCAN_VERSION as i64 => Ok(()),
        Some(v) => Err(Error::input(
            "version",
            format!("this program reads scan files of version {SCAN_VERSION}, got {v}"),
        )),
        None => Err(Error::input(
            "version",
            format!("missing; write `version = {SCAN_VERSION}`"),
        )),
    }
}

/// The base scene: exactly one of `preset` and `scene` (a file relative to
/// the scan file's folder).
fn base(table: &toml::Table, path: &Path) -> Result<Base> {
    let text_of = |key: &str| match table.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s.clone())),
        Some(v) => Err(Error::input(
            key,
            format!("must be a string, got {}", v.type_str()),
        )),
    };
    match (text_of("preset")?, text_of("scene")?) {
        (Some(p), None) => {
            if scene::preset_text(&p).is_none() {
                return Err(Error::input(
                    "preset",
                    format!(
                        "unknown preset `{p}`; known: {}",
                        scene::PRESET_NAMES.join(", ")
                    ),
                ));
            }
            Ok(Base::Preset(p))
        }
        (None, Some(f)) => {
            let file = path.parent().unwrap_or(Path::new("")).join(&f);
            let text = std::fs::read_to_string(&file).map_err(|e| {
                Error::input(
                    "scene",
                    format!("cannot read the scene file {}: {e}", file.display()),
                )
            })?;
            Ok(Base::File { path: file, text })
        }
        _ => Err(Error::input(
            "preset",
            "give exactly one of `preset = \"NAME\"` and `scene = \"file.toml\"`",
        )),
    }
}

/// A section of the scan file as a table (empty if absent).
fn section(table: &toml::Table, key: &str) -> Result<toml::Table> {
    match table.get(key) {
        None => Ok(toml::Table::new()),
        Some(toml::Value::Table(t)) => Ok(t.clone()),
        Some(v) => Err(Error::input(
            key,
            format!("must be a table, got {}", v.type_str()),
        )),
    }
}

/// The varied keys in the file's order (the parsed table is sorted), each a
/// non-empty list of distinct values and not also fixed in `set`.
fn varied(
    text: &str,
    table: &toml::Table,
    set: &[(String, toml::Value)],
) -> Result<Vec<(String, Vec<toml::Value>)>> {
    let mut flat = Vec::new();
    flatten("", &section(table, "vary")?, &mut flat);
    let mut positions = Vec::new();
    if let Ok(doc) = toml::de::DeTable::parse(text) {
        let vary = doc.get_ref().iter().find(|(k, _)| k.get_ref() == "vary");
        if let Some(toml::de::DeValue::Table(t)) = vary.map(|v| v.1.get_ref()) {
            leaf_positions("", t, &mut positions);
        }
    }
    let at = |k: &str| {
        positions
            .iter()
            .find(|p| p.0 == k)
            .map_or(usize::MAX, |p| p.1)
    };
    flat.sort_by_key(|(k, _)| at(k));
    let mut vary = Vec::new();
    for (k, v) in flat {
        let key = format!("vary.{k}");
        let toml::Value::Array(values) = v else {
            return Err(Error::input(
                key,
                format!("must be a list of values, got {}", v.type_str()),
            ));
        };
        if values.is_empty() {
            return Err(Error::input(key, "must list at least one value"));
        }
        for (i, x) in values.iter().enumerate() {
            if values[..i].contains(x) {
                return Err(Error::input(key, format!("lists {} twice", value_text(x))));
            }
        }
        if set.iter().any(|(s, _)| s == &k) {
            return Err(Error::input(key, "is also fixed in [set]; remove one"));
        }
        vary.push((k, values));
    }
    Ok(vary)
}

/// Loads a scan file (an unreadable file is bad input naming it).
pub fn load_scan(path: &Path) -> Result<ScanSpec> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::input(
            path.display().to_string(),
            format!("cannot read the scan file: {e}"),
        )
    })?;
    parse_scan(&text, path)
}
