//! Bad input gets a clear error that names the problem, and a simulation that
//! goes non-finite stops and says at which step, particle and field, leaving
//! the last finite state in place.

use mpmsph::cases::bar::{self, Method};
use mpmsph::prelude::*;

#[test]
fn a_time_step_above_the_stability_limit_is_refused_with_the_limit() {
    let mut sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 0.1, |_| 0.0).unwrap();
    let ok = sim.dt();
    match sim.set_dt(20.0 * ok) {
        Err(Error::TimeStepTooLarge { dt, limit, why }) => {
            assert!(dt > limit && (limit / ok - 10.0).abs() < 1e-9, "limit {limit} for Courant-0.1 step {ok}");
            let msg = Error::TimeStepTooLarge { dt, limit, why }.to_string();
            assert!(msg.contains("stability limit") && msg.contains("particle spacing"), "{msg}");
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert!(sim.set_courant(1.5).is_err());
}

#[test]
fn a_non_finite_state_stops_the_run_naming_step_particle_and_field() {
    let mut sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::PredictorCorrector, 0.1, |_| 0.0).unwrap();
    sim.run(3, |_| {}).unwrap();
    let before = sim.state().clone();
    sim.state_mut().v[7][0] = f64::NAN;
    let kept = sim.state().clone();
    match sim.advance() {
        Err(e @ Error::NonFinite { .. }) => {
            let Error::NonFinite { step, field, .. } = &e else { unreachable!() };
            assert_eq!(*step, 4);
            assert!(!field.is_empty());
            assert!(e.to_string().contains("step 4"), "{e}");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    // The state is the one before the failed step, untouched by it.
    assert_eq!(sim.step, 3);
    assert_eq!(sim.state().x, kept.x);
    assert_eq!(before.x, kept.x);
}

#[test]
fn bad_parameters_and_material_points_off_the_grid_are_refused() {
    assert!(matches!(LinearElastic::plane_strain(1e9, 0.5), Err(Error::InvalidParameter { .. })));
    let grid = Grid::<1>::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.1).unwrap();
    let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
    let pts = lattice(Vector::repeat(0.0), Vector::repeat(1.0), 0.05);
    b.body(&pts, 0.05, 8960.0, LinearElastic::bar(1.28e11).unwrap(), |_| Scheme::Mpm).unwrap();
    b.body(&[Vector::repeat(1.04)], 0.05, 8960.0, LinearElastic::bar(1.28e11).unwrap(), |_| Scheme::Mpm).unwrap();
    match b.build(IntegratorKind::Leapfrog, 0.1) {
        Err(Error::ParticleOutsideGrid { particle, .. }) => assert_eq!(particle, 20),
        Err(e) => panic!("expected ParticleOutsideGrid, got {e}"),
        Ok(_) => panic!("expected ParticleOutsideGrid, got a simulation"),
    }
    let grid = Grid::<1>::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.1).unwrap();
    let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
    assert!(b.body(&[], 0.05, 8960.0, LinearElastic::bar(1.28e11).unwrap(), |_| Scheme::Sph).is_err());
    assert!(b.body(&[Vector::repeat(0.5)], 0.05, -1.0, LinearElastic::bar(1.28e11).unwrap(), |_| Scheme::Sph).is_err());
}

/// A node condition among SPH particles holds no particle: an error naming
/// it, not a condition that silently does nothing. One no particle reaches
/// yet is a wall the body may meet, and is accepted.
#[test]
fn a_node_condition_that_holds_no_particle_is_refused_naming_it() {
    let scene = |lo: f64, hi: f64, sph_below: f64| {
        let text = format!(
            r#"
name = "held"
dimension = 2
default_scheme = "mpm"
[grid]
cell = 0.1
lo = [-0.3, -0.3]
hi = [1.3, 0.6]
[materials.steel]
model = "linear_elastic"
young = 2.0e11
poisson = 0.3
density = 7800.0
[[bodies]]
material = "steel"
spacing = 0.05
shape = {{ box = {{ lo = [0.0, 0.0], hi = [1.0, 0.3] }} }}
[[regions]]
scheme = "sph"
shape = {{ box = {{ lo = [-1.0, -1.0], hi = [{sph_below}, 1.0] }} }}
[[node_velocity]]
where = {{ box = {{ lo = [-1.0, -1.0], hi = [0.05, 1.0] }} }}
axis = 0
value = 0.0
[[node_velocity]]
where = {{ box = {{ lo = [{lo}, -1.0], hi = [{hi}, 1.0] }} }}
axis = 1
value = 0.0
[run]
steps = 1
"#
        );
        mpmsph::scene::Scene::from_toml(&text, "held.toml").unwrap().build().err().map(|e| e.to_string())
    };
    // Both conditions on the material points' nodes: accepted.
    assert_eq!(scene(0.9, 1.1, -0.5), None);
    // The second one beyond the body's end: a wall, accepted.
    assert_eq!(scene(1.15, 1.3, -0.5), None);
    // The first one beside an SPH region.
    let e = scene(0.9, 1.1, 0.4).expect("refused");
    assert!(e.contains("node_velocity[0]") && e.contains("holds no particle"), "{e}");
}

#[test]
fn a_viscous_boundary_needs_an_axis_normal_and_a_law_that_knows_its_shear_waves() {
    use mpmsph::cases::far_field::{End, Outflow, Wave, scene};
    let o = Outflow { method: Method::Mpm, wave: Wave::P, cell: 0.02, width_cells: 10.0, end: End::Dashpots(1.0) };
    let mut s = scene::<2>(&o).unwrap();
    s.viscous_boundary[0].normal = vec![0.6, 0.8];
    match s.validate() {
        Err(Error::InvalidParameter { path, .. }) => assert_eq!(path, "viscous_boundary[0].normal"),
        other => panic!("expected an invalid normal, got {other:?}"),
    }
    // A law that does not say how fast its shear waves run cannot be matched in 2-D.
    struct Silent(LinearElastic);
    impl Constitutive<2> for Silent {
        type History = ();
        fn name(&self) -> &str {
            "silent"
        }
        fn stress_rate(&self, s: &Matrix<2>, l: &Matrix<2>, h: &()) -> Matrix<2> {
            self.0.stress_rate(s, l, h)
        }
        fn wave_speed(&self, density: f64) -> f64 {
            <LinearElastic as Constitutive<2>>::wave_speed(&self.0, density)
        }
    }
    let grid = Grid::<2>::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.1).unwrap();
    let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
    let pts = lattice(Vector::repeat(0.0), Vector::repeat(1.0), 0.05);
    b.body(&pts, 0.05, 8960.0, Silent(LinearElastic::plane_strain(1.28e11, 0.3).unwrap()), |_| Scheme::Mpm).unwrap();
    let face = b.outer_layers(0, true, 1);
    match b.viscous_boundary(face, Vector::<2>::new(1.0, 0.0)) {
        Err(Error::InvalidParameter { path, reason }) => {
            assert_eq!(path, "viscous_boundary");
            assert!(reason.contains("silent") && reason.contains("shear wave"), "{reason}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}
