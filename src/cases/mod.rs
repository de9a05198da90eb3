//! The validation cases, built once here and shared by the examples, the tests
//! and the benches (so they cannot drift apart).

pub mod bar;
pub mod biaxial;
pub mod block;
pub mod cantilever;
pub mod cell_crossing;
pub mod coupling;
pub mod far_field;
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

/// A point of a D-dimensional scene as TOML text: `x` on the first axis and
/// `rest` on the others (`[0.3, -1.0, -1.0]` for D = 3).
pub fn coordinates(d: usize, x: f64, rest: f64) -> String {
    let mut v = vec![format!("{x:?}")];
    v.extend((1..d).map(|_| format!("{rest:?}")));
    format!("[{}]", v.join(", "))
}
