//! `casimir`: simulation of driven granular fluids (inelastic hard disks with
//! a thermal bath) and the fluctuation-induced force between immobile
//! intruders. Data flows one way: [`scene`] → [`engine`] → [`observe`] →
//! [`output`]; [`theory`] gives the predictions beside the measurements.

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
