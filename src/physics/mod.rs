//! Physics both engines share, below the scene: the contact rule, the bath
//! kicks, the counter-based random streams, two-vectors and the periodic
//! box's lattices. (The initial state, which reads the scene, is the
//! engines': `engine::init`.)

pub mod bath;
pub mod contact;
pub mod lattice;
pub mod rng;
pub mod vec2;

pub use vec2::Vec2;
