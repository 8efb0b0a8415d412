//! A scan before and after its points are resolved: the base scene, the
//! fixed and varied keys of each Cartesian product, and each point's
//! scene.

use super::MAX_POINTS;
use super::file::value_text;
use crate::error::{Error, InputError, Result};
use crate::scene::{self, Override, Scene};
use std::path::PathBuf;

/// The scene a part of a scan starts from.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    /// A built-in scene.
    Preset(String),
    /// A scene file's text, and where it was read (named in errors).
    File {
        /// The file.
        path: PathBuf,
        /// Its text.
        text: String,
    },
}

impl Base {
    fn text_and_origin(&self) -> Result<(String, String)> {
        match self {
            Base::Preset(p) => scene::preset_text(p)
                .map(|t| (t, p.clone()))
                .ok_or_else(|| {
                    Error::input(
                        "preset",
                        format!(
                            "unknown preset `{p}`; known: {}",
                            scene::PRESET_NAMES.join(", ")
                        ),
                    )
                }),
            Base::File { path, text } => Ok((text.clone(), path.display().to_string())),
        }
    }
}

/// One Cartesian product: a base scene, fixed overrides, varied keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Product {
    /// The base scene.
    pub base: Base,
    /// Fixed overrides, in order.
    pub set: Vec<(String, toml::Value)>,
    /// Varied keys with their values, the first varying slowest.
    pub vary: Vec<(String, Vec<toml::Value>)>,
}

/// A scan before its points are resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanSpec {
    /// Name (the built-in's, or the scan file's stem).
    pub name: String,
    /// The products, run one after the other.
    pub parts: Vec<Product>,
}

/// One point of a scan, resolved.
#[derive(Debug, Clone)]
pub struct Point {
    /// Position in the scan, from 0.
    pub index: usize,
    /// Folder name under `points/`.
    pub name: String,
    /// The varied keys' values at this point, in the scan's key order.
    pub values: Vec<(String, toml::Value)>,
    /// The point's scene.
    pub scene: Scene,
}

/// A scan with every point resolved.
#[derive(Debug, Clone)]
pub struct Scan {
    /// Name.
    pub name: String,
    /// Every varied key, in order of first appearance.
    pub varied: Vec<String>,
    /// The points, in scan order.
    pub points: Vec<Point>,
}

/// A folder-name-safe version of a value or key.
fn safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl ScanSpec {
    /// Resolves every point with `extra` overrides (the command line's
    /// `--set`, applied after `[set]`; a varied key cannot be set). An
    /// invalid point is bad input naming the scene key and the point.
    pub fn resolve(&self, extra: &[Override]) -> Result<Scan> {
        let mut varied: Vec<String> = Vec::new();
        for p in &self.parts {
            for (k, _) in &p.vary {
                if !varied.contains(k) {
                    varied.push(k.clone());
                }
            }
        }
        for o in extra {
            if varied.contains(&o.key) {
                return Err(Error::input(
                    "--set",
                    format!("{} is varied by the scan and cannot be set", o.key),
                ));
            }
        }
        let total: usize = self
            .parts
            .iter()
            .map(|p| p.vary.iter().map(|v| v.1.len()).product::<usize>())
            .sum();
        if total > MAX_POINTS {
            return Err(Error::input(
                "vary",
                format!("gives {total} points, more than {MAX_POINTS}"),
            ));
        }
        let width = (total.max(1) - 1).to_string().len().max(3);
        let mut points = Vec::with_capacity(total);
        for part in &self.parts {
            let (text, origin) = part.base.text_and_origin()?;
            let n: usize = part.vary.iter().map(|v| v.1.len()).product();
            for j in 0..n {
                // Mixed radix, the last key fastest.
                let mut rest = j;
                let mut values = vec![None; part.vary.len()];
                for (slot, (k, vs)) in values.iter_mut().zip(&part.vary).rev() {
                    *slot = Some((k.clone(), vs[rest % vs.len()].clone()));
                    rest /= vs.len();
                }
                let values: Vec<(String, toml::Value)> = values.into_iter().flatten().collect();
                let index = points.len();
                let mut overrides: Vec<Override> = part
                    .set
                    .iter()
                    .map(|(k, v)| Override {
                        key: k.clone(),
                        value: v.clone(),
                    })
                    .collect();
                overrides.extend_from_slice(extra);
                overrides.extend(values.iter().map(|(k, v)| Override {
                    key: k.clone(),
                    value: v.clone(),
                }));
                let describe = || {
                    values
                        .iter()
                        .map(|(k, v)| format!("{k} = {}", value_text(v)))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let scene = scene::parse(&text, &origin, &overrides).map_err(|e| match e {
                    Error::Input(InputError { key, message }) => Error::input(
                        key,
                        format!("{message} (scan point {index}: {})", describe()),
                    ),
                    other => other,
                })?;
                let mut name = format!("{index:0width$}");
                for (k, v) in &values {
                    name.push('-');
                    name.push_str(&safe(&format!("{k}={}", value_text(v))));
                }
                points.push(Point {
                    index,
                    name,
                    values,
                    scene,
                });
            }
        }
        Ok(Scan {
            name: self.name.clone(),
            varied,
            points,
        })
    }
}
