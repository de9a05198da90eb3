//! Thousands of generated scene files thrown at the parser, the validator and
//! the builder: each gives an error or a valid scene, never a panic, and a
//! valid scene survives a round trip through TOML unchanged.

mod common;

use mpmsph::scene::{RunOptions, Scene};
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

/// Every sample scene, coarsened to a few hundred particles so that
/// thousands can be built and run, as TOML tables.
fn sample_tables() -> Vec<(String, toml::Table)> {
    common::coarse_samples([100.0, 80.0, 60.0])
        .into_iter()
        .map(|(name, mut small)| {
            small.output.von_mises_png = false;
            (name, toml::from_str(&small.to_toml()).unwrap())
        })
        .collect()
}

/// The paths of every value in a table: keys, array elements, nested tables.
fn leaves(v: &toml::Value, path: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(Step::Key(k.clone()));
                out.push(path.clone());
                leaves(v, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(Step::Index(i));
                out.push(path.clone());
                leaves(v, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut toml::Value, path: &[Step]) -> &'a mut toml::Value {
    path.iter().fold(v, |v, s| match s {
        Step::Key(k) => &mut v.as_table_mut().unwrap()[k],
        Step::Index(i) => &mut v.as_array_mut().unwrap()[*i],
    })
}

/// Give the value at `path` another value, or delete it (`None`).
fn set(v: &mut toml::Value, path: &[Step], value: &Option<toml::Value>) {
    let (last, parent) = path.split_last().unwrap();
    let parent = at(v, parent);
    match (last, value) {
        (Step::Key(k), None) => {
            parent.as_table_mut().unwrap().remove(k);
        }
        (Step::Index(i), None) => {
            parent.as_array_mut().unwrap().remove(*i);
        }
        (_, Some(x)) => *at(parent, std::slice::from_ref(last)) = x.clone(),
    }
}

/// Values a field may be given by a hostile or careless hand.
fn hostile() -> Vec<Option<toml::Value>> {
    use toml::Value as V;
    let f = |x: f64| Some(V::Float(x));
    let i = |x: i64| Some(V::Integer(x));
    let s = |x: &str| Some(V::String(x.into()));
    vec![
        None, // the key deleted
        f(0.0),
        f(-0.0),
        f(-1.0),
        f(0.5),
        f(1e-300),
        f(5e-324),
        f(1e300),
        f(-1e300),
        f(f64::MAX),
        f(f64::NAN),
        f(f64::INFINITY),
        f(f64::NEG_INFINITY),
        i(0),
        i(-1),
        i(3),
        i(1_000_000_000_000),
        i(i64::MAX),
        i(i64::MIN),
        s(""),
        s("nope"),
        s("../../escape"),
        s("sph"),
        Some(V::Boolean(true)),
        Some(V::Array(vec![])),
        Some(V::Array(vec![V::Float(1.0); 4])),
        Some(V::Table(toml::Table::new())),
    ]
}

/// Words a scene uses, any of which may land in any string field.
const WORDS: &[&str] = &[
    "sph",
    "mpm",
    "linear",
    "gimp",
    "quadratic_bspline",
    "cubic_bspline",
    "apic",
    "flip",
    "leapfrog",
    "symplectic_euler",
    "predictor_corrector",
    "consistent",
    "paper",
    "blended",
    "uncoupled",
    "cubic_spline",
    "wendland_c2",
    "min",
    "max",
    "plane_strain",
    "plane_stress",
    "solid",
    "bar",
    "jaumann",
    "least_squares",
    "mass_weighted",
    "linear_elastic",
    "drucker_prager",
    "stress_xx",
    "velocity_x",
];

/// Values near a field's own: the number scaled or negated, the integer
/// one off, another word, the flag flipped, a list one shorter or longer.
fn plausible(v: &toml::Value, rng: &mut Rng) -> Vec<Option<toml::Value>> {
    use toml::Value as V;
    match v {
        V::Float(x) => [0.5, 0.9, 1.1, 2.0, -1.0, 1.5].iter().map(|f| Some(V::Float(x * f))).collect(),
        V::Integer(n) => [n + 1, n - 1, n * 2, n + 2].iter().map(|&m| Some(V::Integer(m))).collect(),
        V::String(_) => {
            (0..6).map(|_| Some(V::String(WORDS[(rng.next() % WORDS.len() as u64) as usize].into()))).collect()
        }
        V::Boolean(b) => vec![Some(V::Boolean(!b))],
        V::Array(a) if !a.is_empty() => {
            let mut longer = a.clone();
            longer.push(a[a.len() - 1].clone());
            vec![Some(V::Array(a[..a.len() - 1].to_vec())), Some(V::Array(longer))]
        }
        _ => vec![],
    }
}

/// A small deterministic generator (xorshift64*): the same scenes on every
/// run and machine.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

/// How one hostile scene went.
enum Outcome {
    Refused,
    Ran,
    /// Valid, but costlier than three times its sample (a finer spacing, a
    /// wider kernel): not run, its sample at that size is.
    Large,
    /// Stopped by the physics (a blow-up, a point off the grid, a collapsed
    /// step): what `check` cannot know.
    BlewUp,
    Bad(String),
}

fn try_scene(dir: &std::path::Path, file: &str, bytes: &[u8], budget: f64) -> Outcome {
    use mpmsph::error::Error;
    let path = dir.join(file);
    std::fs::write(&path, bytes).unwrap();
    let outcome = std::panic::catch_unwind(|| {
        if let Ok(text) = std::str::from_utf8(bytes)
            && let Ok(scene) = Scene::from_toml(text, file)
            && scene.memory_estimate().is_ok_and(|m| m.bytes > budget)
        {
            return Outcome::Large;
        }
        match Scene::build_file(&path) {
            Err(Error::Scene { file: f, line, column, message }) => {
                let named = message.starts_with('`') && message[1..].contains('`');
                if f.ends_with(file) && line > 0 && column > 0 && named {
                    Outcome::Refused
                } else {
                    Outcome::Bad(format!(
                        "refusal without file, line, column and field: {f}:{line}:{column}: {message}"
                    ))
                }
            }
            Err(e) => Outcome::Bad(format!("refusal not placed in the file: {e}")),
            Ok((_, mut runner)) => {
                let options = RunOptions { until_step: Some(3), ..Default::default() };
                let out = dir.join(format!("{file}.out"));
                let t0 = std::time::Instant::now();
                let ran = mpmsph::scene::execute(&mut *runner, &out, &options, |_, _| {});
                let _ = std::fs::remove_dir_all(&out);
                // Not a measure of speed: a guard against runs that never end.
                if t0.elapsed().as_secs_f64() > 30.0 {
                    return Outcome::Bad(format!("3 steps took {:.0} s", t0.elapsed().as_secs_f64()));
                }
                match ran {
                    Ok(_) => Outcome::Ran,
                    Err(
                        Error::NonFinite { .. } | Error::ParticleOutsideGrid { .. } | Error::TimeStepCollapsed { .. },
                    ) => Outcome::BlewUp,
                    Err(e) => Outcome::Bad(format!("accepted by check, then failed in run: {e}")),
                }
            }
        }
    });
    let _ = std::fs::remove_file(&path);
    outcome.unwrap_or_else(|p| {
        let why = p.downcast_ref::<String>().cloned().or(p.downcast_ref::<&str>().map(|s| s.to_string()));
        Outcome::Bad(format!("panicked: {}", why.unwrap_or_default()))
    })
}

/// 10⁴ hostile scenes from every sample scene, each read, built and run
/// for three steps: none panics, aborts or hangs, every refusal names file,
/// line, column and field, and no scene that `check` accepts fails in the
/// run for a reason other than its physics.
#[test]
fn ten_thousand_hostile_scenes_are_refused_with_their_field_or_run() {
    use rayon::prelude::*;
    let bases = sample_tables();
    let budgets: Vec<f64> = bases
        .iter()
        .map(|(_, t)| {
            let s: Scene = toml::from_str(&toml::to_string(t).unwrap()).unwrap();
            3.0 * s.memory_estimate().unwrap().bytes
        })
        .collect();
    let dir0 = std::env::temp_dir().join(format!("mpmsph-fuzz-base-{}", std::process::id()));
    std::fs::create_dir_all(&dir0).unwrap();
    for (name, table) in &bases {
        let o = try_scene(&dir0, name, toml::to_string(table).unwrap().as_bytes(), f64::INFINITY);
        assert!(
            matches!(o, Outcome::Ran),
            "{name}: the coarsened sample does not run: {}",
            match o {
                Outcome::Bad(w) => w,
                Outcome::Refused => "refused".into(),
                _ => "blew up".into(),
            }
        );
    }
    let values = hostile();
    let mut rng = Rng(0x6d70_6d73_7068_2026);
    let mut cases: Vec<(usize, Vec<u8>)> = Vec::new();
    for (b, (_, table)) in bases.iter().enumerate() {
        let root = toml::Value::Table(table.clone());
        let mut paths = Vec::new();
        leaves(&root, &mut Vec::new(), &mut paths);
        for path in &paths {
            // Every field gets a few hostile values, a different few each,
            // and values a careless hand gives: scaled, negated, another word.
            let here = at(&mut root.clone(), path).clone();
            let mut tries: Vec<Option<toml::Value>> =
                (0..4).map(|_| values[(rng.next() % values.len() as u64) as usize].clone()).collect();
            let near = plausible(&here, &mut rng);
            tries.extend(near.iter().cloned());
            for value in &tries {
                let mut v = root.clone();
                set(&mut v, path, value);
                cases.extend(toml::to_string(&v).ok().map(|t| (b, t.into_bytes())));
            }
            // Each careless value again with a second field changed, which
            // the scene must agree with (a list's length, a region's scheme).
            for value in near.iter().cycle().take(3 * near.len()) {
                let mut v = root.clone();
                set(&mut v, path, value);
                let other = &paths[(rng.next() % paths.len() as u64) as usize];
                let there = at(&mut root.clone(), other).clone();
                let second = plausible(&there, &mut rng);
                if !second.is_empty() && !other.starts_with(path) && !path.starts_with(other) {
                    set(&mut v, other, &second[(rng.next() % second.len() as u64) as usize]);
                    cases.extend(toml::to_string(&v).ok().map(|t| (b, t.into_bytes())));
                }
            }
        }
        // And bytes: overwritten, cut short, made invalid UTF-8.
        let text = toml::to_string(table).unwrap().into_bytes();
        for _ in 0..40 {
            let mut t = text.clone();
            let i = (rng.next() % t.len() as u64) as usize;
            match rng.next() % 3 {
                0 => t[i] = (rng.next() % 256) as u8,
                1 => t.truncate(i),
                _ => t.insert(i, 0xff),
            }
            cases.push((b, t));
        }
    }
    assert!(cases.len() >= 10_000, "only {} scenes", cases.len());
    let dir = std::env::temp_dir().join(format!("mpmsph-fuzz-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The panic messages of the cases are the test's own output.
    let outcomes: Vec<(usize, Outcome)> = cases
        .par_iter()
        .enumerate()
        .map(|(k, (b, bytes))| (*b, try_scene(&dir, &format!("{k}-{}", bases[*b].0), bytes, budgets[*b])))
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    let count = |f: fn(&Outcome) -> bool| outcomes.iter().filter(|(_, o)| f(o)).count();
    let (refused, ran, blew) = (
        count(|o| matches!(o, Outcome::Refused)),
        count(|o| matches!(o, Outcome::Ran)),
        count(|o| matches!(o, Outcome::BlewUp)),
    );
    let bad: Vec<String> = outcomes
        .iter()
        .filter_map(|(b, o)| match o {
            Outcome::Bad(why) => Some(format!("{}: {why}", bases[*b].0)),
            _ => None,
        })
        .collect();
    let large = count(|o| matches!(o, Outcome::Large));
    println!(
        "{} scenes: {refused} refused, {ran} ran, {blew} stopped by their physics, {large} valid but too large to run here",
        cases.len()
    );
    let mut kinds: Vec<String> =
        bad.iter().map(|b| b.split(": ").skip(2).collect::<Vec<_>>().join(": ").chars().take(70).collect()).collect();
    kinds.sort();
    kinds.dedup();
    println!("{}", kinds.join("\n"));
    assert!(
        bad.is_empty(),
        "{} of {} scenes went wrong, e.g.:\n{}",
        bad.len(),
        cases.len(),
        bad[..bad.len().min(40)].join("\n")
    );
    // At least 10⁴ of them reach the run, not only the parser.
    assert!(ran + blew >= 10_000, "only {} scenes ran", ran + blew);
}
