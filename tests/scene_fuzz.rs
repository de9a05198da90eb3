//! Thousands of generated scene files thrown at the parser, the validator and
//! the builder: each gives an error or a valid scene, never a panic, and a
//! valid scene survives a round trip through TOML unchanged.

use mpmsph::scene::Scene;
use proptest::prelude::*;

/// A small coupled 1-D bar, the coarse plate with a hole, and a small 3-D block:
/// every section and most kinds of value a scene has.
fn bases() -> Vec<String> {
    let plate = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/plate_hole.toml"))
        .unwrap()
        .replace("cell = 0.001 ", "cell = 0.01 ")
        .replace("spacing = 0.0005", "spacing = 0.005");
    let bar = r#"
name = "bar"
dimension = 1
default_scheme = "mpm"
[grid]
cell = 0.1
lo = [-0.2]
hi = [1.2]
[materials.copper]
model = "linear_elastic"
young = 1.28e11
poisson = 0.0
density = 8960.0
[[bodies]]
material = "copper"
spacing = 0.05
shape = { box = { lo = [0.0], hi = [1.0] } }
[[regions]]
scheme = "sph"
shape = { box = { lo = [0.3], hi = [0.7] } }
[[layer_stress]]
where = { layers = { axis = 0, side = "max", count = 2 } }
stress = [[-1.0e6]]
ramp = { rise = 1.0e-4 }
[[node_velocity]]
where = { box = { lo = [-0.3], hi = [0.05] } }
axis = 0
value = 0.0
[effects]
artificial_viscosity = { alpha = 1.0, beta = 1.0 }
[numerics]
integrator = "leapfrog"
shape_function = "linear"
[run]
steps = 10
[[output.probe]]
name = "axis"
from = [0.0]
to = [1.0]
points = 5
fields = ["stress_xx", "velocity_x"]
"#;
    let block = r#"
name = "block"
dimension = 3
[grid]
cell = 0.25
[materials.steel]
model = "linear_elastic"
young = 2.0e11
poisson = 0.3
density = 7850.0
[[bodies]]
material = "steel"
spacing = 0.125
shape = { union = [{ box = { lo = [0.0, 0.0, 0.0], hi = [1.0, 1.0, 0.5] } }, { ball = { centre = [0.5, 0.5, 0.5], radius = 0.3 } }] }
[[regions]]
scheme = "sph"
shape = { intersection = [{ box = { lo = [0.25, 0.25, 0.0], hi = [0.75, 0.75, 1.0] } }] }
[[traction]]
where = { layers = { axis = 2, side = "min", count = 1 } }
normal = [0.0, 0.0, -1.0]
stress = -1.0e5
ramp = { rise = 1.0e-5, hold = 1.0e-5 }
[effects]
gravity = [0.0, 0.0, -9.81]
damping = 10.0
artificial_stress = { epsilon = 0.3, exponent = 4 }
[numerics]
kernel = "wendland_c2"
courant = 0.3
[run]
end_time = 1.0e-5
[output]
vtk_every = 5
"#;
    vec![bar.to_string(), plate, block.to_string()]
}

/// Values a fuzzed field may get: wrong types, out-of-range numbers, edge cases.
const VALUES: &[&str] = &[
    "-1.0",
    "0",
    "0.0",
    "-0.0",
    "1",
    "2",
    "3",
    "4",
    "0.5",
    "0.49",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "\"\"",
    "\"sph\"",
    "\"mpm\"",
    "\"nope\"",
    "\"gimp\"",
    "\"leapfrog\"",
    "\"plane_strain\"",
    "true",
    "[]",
    "[1.0]",
    "[0.0, 0.0]",
    "[0.0, 0.0, 0.0]",
    "[[1.0]]",
    "{}",
    "{ box = { lo = [0.0], hi = [1.0] } }",
    "{ ball = { centre = [0.5, 0.5], radius = -1.0 } }",
    "{ layers = { axis = 5, side = \"max\", count = 0 } }",
    "18446744073709551615",
    "-9223372036854775808",
];

#[derive(Clone, Debug)]
enum Edit {
    /// Give the value of the n-th `key = value` line another value.
    Value(usize, usize),
    /// Delete a line.
    Delete(usize),
    /// Repeat a line.
    Repeat(usize),
    /// Overwrite one byte.
    Byte(usize, u8),
    /// Cut the text.
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 0..VALUES.len()).prop_map(|(l, v)| Edit::Value(l, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Repeat),
        2 => (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Edit::Byte(p, b)),
        1 => any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, e: &Edit) -> String {
    if text.is_empty() {
        return String::new();
    }
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    match *e {
        Edit::Value(l, v) => {
            let assignments: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
            if assignments.is_empty() {
                return text.to_string();
            }
            let i = assignments[l % assignments.len()];
            let key = lines[i].split(" = ").next().unwrap().to_string();
            lines[i] = format!("{key} = {}", VALUES[v]);
        }
        Edit::Delete(_) | Edit::Repeat(_) if lines.is_empty() => {}
        Edit::Delete(l) => {
            lines.remove(l % lines.len());
        }
        Edit::Repeat(l) => {
            let i = l % lines.len();
            let line = lines[i].clone();
            lines.insert(i, line);
        }
        Edit::Byte(p, b) => {
            let mut bytes = text.as_bytes().to_vec();
            let i = p % bytes.len();
            bytes[i] = b;
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        Edit::Truncate(p) => {
            let cut = p % text.len();
            return text.char_indices().take_while(|(i, _)| *i < cut).map(|(_, c)| c).collect();
        }
    }
    lines.join("\n")
}

proptest! {
    // A fixed seed: the same 2,000 files on every run and machine (a failure
    // is reproducible, and the test's time does not vary from run to run).
    #![proptest_config(ProptestConfig {
        cases: 2000,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d70_6d73_7068),
        ..ProptestConfig::default()
    })]
    #[test]
    fn a_scene_file_gives_an_error_or_a_valid_scene_never_a_panic(
        base in 0usize..3,
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let text = edits.iter().fold(bases()[base].clone(), |t, e| apply(&t, e));
        match Scene::from_toml(&text, "fuzz.toml") {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(scene) => {
                let again = Scene::from_toml(&scene.to_toml(), "again.toml");
                prop_assert!(again.as_ref().is_ok_and(|s| *s == scene), "round trip: {:?}", again.err());
                // Building costs time in proportion to the particles: build the
                // scenes small enough to build by the thousand (most are).
                if let Ok(bounds) = scene.particle_bounds()
                    && bounds.iter().sum::<f64>() <= 20_000.0
                    && let Ok(mut r) = scene.build()
                {
                    prop_assert!(r.particle_count() > 0);
                    // A few steps: a bad time step or a blow-up is an error too.
                    let _ = r.advance(2);
                }
            }
        }
    }
}
