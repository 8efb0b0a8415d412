//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod folders;
pub mod gpu;
pub mod scenes;

use casimir::engine::{self, Engine};
use casimir::output::RunOutcome;
use casimir::scene::{self, Override, Scene};
use casimir::simulation::{self, RunOptions};

/// Parses `key=value` overrides.
pub fn overrides(sets: &[&str]) -> Vec<Override> {
    sets.iter().map(|s| s.parse().unwrap()).collect()
}

/// A preset with overrides.
pub fn preset(name: &str, sets: &[&str]) -> Scene {
    scene::preset(name, &overrides(sets)).unwrap()
}

/// A scene from TOML text with overrides.
pub fn scene_text(text: &str, sets: &[&str]) -> Scene {
    scene::parse(text, "test", &overrides(sets)).unwrap()
}

/// Runs a scene to completion on its engine.
pub fn run(scene: &Scene) -> RunOutcome {
    let mut e = engine::build(scene, casimir::parallel::default_threads()).unwrap();
    simulation::run(scene, e.as_mut(), &RunOptions::default()).unwrap()
}

/// Builds the engine of a scene.
pub fn engine(scene: &Scene) -> Box<dyn Engine> {
    engine::build(scene, casimir::parallel::default_threads()).unwrap()
}
