//! `--set key.path=value` overrides, applied to the parsed TOML table before
//! it is checked against the schema, so an override is validated exactly like
//! a value written in the file.

use crate::error::{Error, Result};
use toml::{Table, Value};

/// One `key.path=value` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted key, e.g. `grains.density`.
    pub key: String,
    /// The value, parsed as a TOML value (a bare word is taken as a string).
    pub value: Value,
}

impl std::str::FromStr for Override {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        let (key, raw) = s
            .split_once('=')
            .ok_or_else(|| Error::input("--set", format!("expected key.path=value, got `{s}`")))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(Error::input("--set", format!("bad key `{key}` in `{s}`")));
        }
        let raw = raw.trim();
        // A TOML literal (number, bool, quoted string, array) if it parses as
        // one, else the raw text as a string (so `run.engine=gpu` works).
        let value = format!("v = {raw}")
            .parse::<Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| Value::String(raw.to_string()));
        Ok(Override {
            key: key.to_string(),
            value,
        })
    }
}

/// Applies overrides in order. `box.size` and `box.lx`/`box.ly` replace each
/// other so that a preset's square box can be overridden either way.
pub fn apply(table: &mut Table, overrides: &[Override]) -> Result<()> {
    for o in overrides {
        let path: Vec<&str> = o.key.split('.').collect();
        if path.first() == Some(&"box") && path.len() == 2 {
            normalise_box(table, path[1]);
        }
        let (last, parents) = path.split_last().expect("keys are non-empty");
        let mut node = &mut *table;
        for (depth, part) in parents.iter().enumerate() {
            let entry = node
                .entry(part.to_string())
                .or_insert_with(|| Value::Table(Table::new()));
            node = entry.as_table_mut().ok_or_else(|| {
                Error::input(
                    path[..=depth].join("."),
                    format!("is a value, not a section, so `{}` cannot be set", o.key),
                )
            })?;
        }
        node.insert(last.to_string(), o.value.clone());
    }
    Ok(())
}

/// Before `box.<side>` is set: setting `size` drops `lx`/`ly`; setting `lx`
/// or `ly` turns an existing `size` into both sides first.
fn normalise_box(table: &mut Table, side: &str) {
    let Some(Value::Table(b)) = table.get_mut("box") else {
        return;
    };
    match side {
        "size" => {
            b.remove("lx");
            b.remove("ly");
        }
        "lx" | "ly" => {
            if let Some(size) = b.remove("size") {
                b.insert("lx".into(), size.clone());
                b.insert("ly".into(), size);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_word_becomes_string_and_numbers_stay_numbers() {
        let o: Override = "run.engine=gpu".parse().unwrap();
        assert_eq!(o.value, Value::String("gpu".into()));
        let o: Override = "grains.density=0.5".parse().unwrap();
        assert_eq!(o.value, Value::Float(0.5));
    }

    #[test]
    fn box_size_replaces_sides() {
        let mut t: Table = "[box]\nlx = 10.0\nly = 20.0".parse().unwrap();
        apply(&mut t, &["box.size=30.0".parse().unwrap()]).unwrap();
        assert_eq!(t["box"].as_table().unwrap().len(), 1);
        apply(&mut t, &["box.lx=40.0".parse().unwrap()]).unwrap();
        assert_eq!(t["box"]["ly"], Value::Float(30.0));
        assert_eq!(t["box"]["lx"], Value::Float(40.0));
    }
}
