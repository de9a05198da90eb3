//! A law from outside the crate, named in a scene: this file sees only the
//! public API, as a downstream crate does. A custom "hooke" law (linear
//! elasticity under another name, implemented here from scratch) must give
//! the built-in law's run; a name no library knows is refused
//! with the field and the names it does know.

use mpmsph::prelude::*;
use mpmsph::scene::{self, MaterialLibrary, MaterialSpec, NewBody, RunOptions, Scene};
use std::collections::BTreeMap;

// ANCHOR: law
/// Plane-stress Hooke's law written from the Lamé constants, independently
/// of mpmsph's own `LinearElastic`.
#[derive(Clone, Copy)]
struct Hooke {
    lambda: f64,
    mu: f64,
}

impl<const D: usize> Constitutive<D> for Hooke {
    type History = ();
    fn name(&self) -> &str {
        "hooke"
    }
    fn stress_rate(&self, _: &Matrix<D>, l: &Matrix<D>, _: &()) -> Matrix<D> {
        let eps = (l + l.transpose()) * 0.5;
        Matrix::<D>::identity() * (self.lambda * eps.trace()) + eps * (2.0 * self.mu)
    }
    fn wave_speed(&self, density: f64) -> f64 {
        ((self.lambda + 2.0 * self.mu) / density).sqrt()
    }
}

struct Library;

impl MaterialLibrary for Library {
    fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
        body: NewBody<'_, D, K, S>,
    ) -> Result<(), Error>
    where
        Const<D>: Dim<D>,
    {
        match name {
            "hooke" => {
                let (e, nu) = (body.param("young")?, body.param("poisson")?);
                // Plane stress: λ* = 2λμ/(λ + 2μ) = Eν/(1 − ν²).
                let m = Hooke { lambda: e * nu / (1.0 - nu * nu), mu: e / (2.0 * (1.0 + nu)) };
                body.fill_with(m)
            }
            _ => Err(body.unknown(&["hooke"])),
        }
    }
}
// ANCHOR_END: law

fn plate(steps: u64) -> Scene {
    let mut s = scene::default_scene();
    s.run.end_time = None;
    s.run.steps = Some(steps);
    s.output.vtk_every = Some(steps);
    s.output.von_mises_png = false;
    s
}

#[test]
fn a_custom_law_named_in_a_scene_runs_like_a_built_in_one() {
    let builtin = plate(40);
    let mut custom = builtin.clone();
    let params = BTreeMap::from([("young".to_string(), 1.28e11), ("poisson".to_string(), 0.3)]);
    custom.materials.insert("copper".into(), MaterialSpec::Custom { name: "hooke".into(), density: 8960.0, params });
    // The file form of the same scene parses and names the law.
    let text = custom.to_toml();
    assert!(text.contains("model = \"custom\"") && text.contains("name = \"hooke\""), "{text}");
    let custom = Scene::from_toml(&text, "custom.toml").unwrap();
    let dirs: Vec<_> = ["builtin", "custom"]
        .iter()
        .map(|n| std::env::temp_dir().join(format!("mpmsph-custom-{}-{n}", std::process::id())))
        .collect();
    let mut a = builtin.build().unwrap();
    scene::execute(&mut *a, &dirs[0], &RunOptions::default(), |_, _| {}).unwrap();
    let mut b = custom.build_with(&Library).unwrap();
    scene::execute(&mut *b, &dirs[1], &RunOptions::default(), |_, _| {}).unwrap();
    // The same run up to the laws' own rounding (the two write the same
    // algebra; here they even round alike and the frames match byte for
    // byte): the energies agree to 1e-12, and the stress work is far from
    // zero, so the law was exercised.
    let (ra, rb) = (a.report(), b.report());
    assert!(ra.internal > 0.0 && ra.kinetic > 0.0);
    assert!(((ra.internal - rb.internal) / ra.internal).abs() < 1e-12, "{} vs {}", ra.internal, rb.internal);
    assert!(((ra.kinetic - rb.kinetic) / ra.kinetic).abs() < 1e-12, "{} vs {}", ra.kinetic, rb.kinetic);
    for d in dirs {
        std::fs::remove_dir_all(d).ok();
    }
    // Without the library the law is unknown, and the error says where and why.
    let e = custom.build().err().expect("no library knows `hooke`").to_string();
    assert!(e.contains("materials.copper.name") && e.contains("custom model `hooke`"), "{e}");
    // A missing parameter names itself.
    let mut missing = custom.clone();
    if let Some(MaterialSpec::Custom { params, .. }) = missing.materials.get_mut("copper") {
        params.remove("poisson");
    }
    let e = missing.build_with(&Library).err().expect("poisson is missing").to_string();
    assert!(e.contains("materials.copper.params.poisson"), "{e}");
}
