//! The machinery without a scene file: a 2-D elastic column, MPM in its
//! lower half and SPH in its upper half, standing on a sliding base of held
//! grid nodes and settling under gravity with damping. Once at rest its
//! vertical stress is the weight above, σ_yy(y) = −ρ g (H − y), to within
//! O(dp) (the free surface is resolved to a particle spacing).
//!
//! `cargo run --release --example step_loop`

// ANCHOR: main
use mpmsph::prelude::*;

fn main() -> Result<(), Error> {
    let (width, height, dp) = (0.2, 1.0, 0.025);
    let (rho, young, g) = (1000.0, 1e7, 9.81);
    // The cell is the SPH support radius: two particle spacings.
    let grid =
        Grid::<2>::covering(Vector::<2>::new(-0.2, -0.2), Vector::<2>::new(width + 0.2, height + 0.2), 2.0 * dp)?;
    let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
    let pts = lattice(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(width, height), dp);
    let material = LinearElastic::plane_strain(young, 0.3)?;
    b.body(&pts, dp, rho, material, |x| if x[1] < 0.5 * height { Scheme::Mpm } else { Scheme::Sph })?;
    // The base: the nodes at and below y = 0 hold their vertical velocity at
    // zero (a GIMP point in the bottom cell reaches the row below).
    let base = b.nodes_where(|x| x[1] < 1e-9);
    let c = (young / rho).sqrt();
    let mut sim = b
        .node_velocity(NodeVelocity::constant(base, 1, 0.0))
        .gravity(Vector::<2>::new(0.0, -g))
        .damping(0.5 * std::f64::consts::PI * c / height) // about critical for the first mode
        .build(IntegratorKind::PredictorCorrector, 0.2)?;

    // The step loop: advance, watch, stop once at rest.
    let settle = 20.0 * 4.0 * height / c;
    let mut last_print = 0.0;
    while sim.time < settle {
        sim.advance()?;
        if sim.time - last_print > settle / 10.0 {
            last_print = sim.time;
            let d = sim.diagnostics();
            println!("t = {:.4} s  step {:>6}  kinetic {:.3e} J", sim.time, sim.step, d.kinetic);
        }
    }

    // σ_yy against the weight above, in bands of height.
    let st = sim.state();
    println!("{:>6} {:>12} {:>12} {:>8}", "y (m)", "σ_yy (Pa)", "−ρg(H−y)", "scheme");
    for band in 1..10 {
        let y = band as f64 * 0.1;
        let near: Vec<usize> = (0..st.len()).filter(|&p| (st.x[p][1] - y).abs() < 0.5 * dp + 1e-9).collect();
        let mean = near.iter().map(|&p| st.stress[p][(1, 1)]).sum::<f64>() / near.len() as f64;
        let scheme = if y < 0.5 * height { "mpm" } else { "sph" };
        println!("{y:>6.2} {mean:>12.1} {:>12.1} {scheme:>8}", -rho * g * (height - y));
    }
    Ok(())
}
// ANCHOR_END: main
