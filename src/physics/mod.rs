//! Physics both engines share: the contact rule, the bath kicks, the
//! counter-based random streams and the initial state.

pub mod bath;
pub mod contact;
pub mod init;
pub mod rng;
pub mod vec2;

pub use vec2::Vec2;
