//! `casimir`: simulation of driven granular fluids (inelastic hard disks with
//! a thermal bath) and the fluctuation-induced force between immobile
//! intruders.
//!
//! The modules are layers, each importing only from those below it
//! (docs/architecture.md): [`cli`] → [`scan`], [`compare`] →
//! [`simulation`] → [`output`] → [`engine`] → [`observe`] → [`scene`] →
//! [`theory`], [`parallel`] → [`physics`], [`error`]. Data flows one way:
//! a [`scene`] builds an [`engine`], whose tallies the [`observe`]rs turn
//! into what [`output`] writes; [`theory`] gives the predictions beside
//! the measurements.

pub mod cli;
pub mod compare;
pub mod engine;
pub mod error;
pub mod observe;
pub mod output;
pub mod parallel;
pub mod physics;
pub mod scan;
pub mod scene;
pub mod simulation;
pub mod theory;
