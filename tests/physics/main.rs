//! Physics tests: each asserts an analytic solution, a conservation law or a
//! symmetry, with a tolerance whose origin the test states.

mod bar_compression;
mod bar_plastic;
mod bar_reversibility;
mod biaxial;
mod biaxial_plastic;
mod cantilever;
mod conservation;
mod coupling;
mod determinism;
mod errors;
mod far_field;
mod hard;
mod kick;
mod objective;
mod patch;
mod plate;
mod reflection;
mod shock;
mod spin;
mod translation;

/// Run a validation case and assert every one of its measures.
fn assert_case(name: &str) {
    let case = mpmsph::cases::validate::find(name).expect("a known case");
    let measures = (case.run)().unwrap_or_else(|e| panic!("{name}: {e}"));
    for m in &measures {
        eprintln!("{name}: {} = {:.3e} ({})", m.quantity, m.value, m.criterion);
    }
    let failed: Vec<String> = measures
        .iter()
        .filter(|m| !m.pass)
        .map(|m| format!("{} = {:.3e}, needs {}", m.quantity, m.value, m.criterion))
        .collect();
    assert!(failed.is_empty(), "{name}: {}", failed.join("; "));
}
