//! A scene's `stress_rate = "jaumann"`: a pre-stressed body spinning
//! rigidly turns its stress with it, σ̇ = Wσ − σW (physics reference §13.2),
//! at every interior particle of SPH, MPM and coupled bodies, in 2-D (and
//! SPH and MPM in 3-D); with the default small-strain rate the stress does
//! not turn.

use mpmsph::math::{Dim, Matrix};
use mpmsph::prelude::*;
use mpmsph::scene::Scene;
use nalgebra::Const;

fn scene(d: usize, sph_below: f64, jaumann: bool) -> Scene {
    let v = |x: f64| vec![x; d];
    let rate = if jaumann { "stress_rate = \"jaumann\"" } else { "" };
    let text = format!(
        r#"
name = "spin"
dimension = {d}
default_scheme = "mpm"
[grid]
cell = 0.1
lo = {lo:?}
hi = {hi:?}
[materials.steel]
model = "linear_elastic"
young = 2.0e11
poisson = 0.3
density = 7800.0
{rate}
[[bodies]]
material = "steel"
spacing = 0.05
shape = {{ box = {{ lo = {blo:?}, hi = {bhi:?} }} }}
[[regions]]
scheme = "sph"
shape = {{ box = {{ lo = {rlo:?}, hi = {rhi:?} }} }}
[run]
steps = 1
"#,
        lo = v(-0.8),
        hi = v(0.8),
        blo = v(-0.5),
        bhi = v(0.5),
        rlo = v(-2.0),
        rhi = {
            let mut h = v(2.0);
            h[0] = sph_below;
            h
        },
    );
    Scene::from_toml(&text, "spin.toml").unwrap()
}

/// The worst error of the interior particles' stress rate against Wσ₀ − σ₀W,
/// relative to its size, over one short step from a rigid spin about the
/// body's centre.
fn spin<const D: usize>(sph_below: f64, jaumann: bool) -> f64
where
    Const<D>: Dim<D>,
{
    let s = scene(D, sph_below, jaumann);
    let mut sim = mpmsph::scene::simulation::<D, _, _>(&s, CubicSpline, Gimp).unwrap();
    let omega = 50.0;
    // Spin in the x–y plane: L = ∂v/∂x has L₀₁ = −ω, L₁₀ = ω, and W = L.
    let mut w = Matrix::<D>::zeros();
    w[(0, 1)] = -omega;
    w[(1, 0)] = omega;
    let mut s0 = Matrix::<D>::zeros();
    for i in 0..D {
        for j in 0..D {
            s0[(i, j)] = 1.0e6 * (1.0 + i as f64 + 2.0 * j as f64 + 3.0 * (i * j) as f64);
        }
    }
    let s0 = (s0 + s0.transpose()) * 0.5;
    for p in 0..sim.state().len() {
        let x = sim.state().x[p];
        sim.state_mut().v[p] = w * x;
        sim.state_mut().stress[p] = s0;
    }
    let dt = 1e-5 * sim.dt();
    sim.set_dt(dt).unwrap();
    let interior: Vec<usize> = (0..sim.state().len()).filter(|&p| sim.state().x[p].amax() < 0.2).collect();
    sim.advance().unwrap();
    let expected = w * s0 - s0 * w;
    let worst = interior.iter().map(|&p| ((sim.state().stress[p] - s0) / dt - expected).amax()).fold(0.0, f64::max);
    worst / expected.amax()
}

fn every_method<const D: usize>()
where
    Const<D>: Dim<D>,
{
    // The coupled block in 3-D is left out: its band set-up alone takes a
    // minute (8,000 particles), and the rate is the same code in every D.
    let methods: &[(&str, f64)] =
        if D == 3 { &[("MPM", -1.5), ("SPH", 2.0)] } else { &[("MPM", -1.5), ("SPH", 2.0), ("coupled", 0.0)] };
    for &(label, sph_below) in methods {
        let with = spin::<D>(sph_below, true);
        let without = spin::<D>(sph_below, false);
        eprintln!("spin {D}-D {label}: Jaumann {with:.2e}, small strain {without:.2e}");
        // One step from a rigid spin: the interior's strain rate is zero but
        // for the step's own stretching (no centripetal force acts on the
        // uniform stress, so the predictor–corrector's second stage sees
        // D = −Δt W²): an error of about E Δt ω / |σ₀| ≈ 3e-5.
        assert!(with < 1e-3, "{D}-D {label}: the Jaumann rate is off by {with:e}");
        // The small-strain rate does not turn the stress at all.
        assert!(without > 0.99, "{D}-D {label}: the small-strain rate turned the stress ({without:e})");
    }
}

#[test]
fn a_scene_names_the_jaumann_rate_and_a_spinning_pre_stress_turns_with_the_body() {
    every_method::<2>();
    every_method::<3>();
}
