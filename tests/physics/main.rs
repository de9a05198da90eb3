//! Physics tests: each asserts an analytic solution, a conservation law or a
//! symmetry, with a tolerance whose origin the test states.

mod bar_compression;
mod bar_reversibility;
mod biaxial;
mod conservation;
mod coupling;
mod determinism;
mod errors;
mod patch;
mod plate;
mod translation;
