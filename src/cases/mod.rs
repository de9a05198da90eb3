//! The validation cases, built once here and shared by the examples, the tests
//! and the benches (so they cannot drift apart).

pub mod bar;
pub mod biaxial;
pub mod block;
pub mod cantilever;
pub mod cell_crossing;
pub mod coupling;
pub mod plate_hole;
pub mod reflection;
pub mod rotation;
pub mod shock;
pub mod spin;
pub mod stability;
pub mod study;
pub mod tension;
pub mod validate;
pub mod vibration;
