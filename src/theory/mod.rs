//! Theory: hard-disk thermodynamics, the homogeneous driven (mean-field)
//! state, Enskog transport, fluctuating hydrodynamics and the predicted
//! fluctuation-induced force. Independent of the engines. Physics:
//! `docs/model.md`.

pub mod boundary;
pub mod dense;
pub mod eos;
pub mod force;
pub mod hydro;
pub mod ksum;
pub mod lyapunov;
pub mod meanfield;
pub mod temperature;
pub mod transport;
