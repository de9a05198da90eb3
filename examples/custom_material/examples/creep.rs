//! Run this crate's creeping Maxwell bar (`scenes/creep_bar.toml`) through
//! mpmsph's scene runner: VTK frames, `summary.json`, the probe, exactly as
//! `mpmsph run` writes them, with the crate's law resolved by its Library.
//!
//! `cargo run --release -p mpmsph-custom-material --example creep -- [--out DIR] [SCENE]`

use mpmsph::scene::{RunOptions, Scene, execute};
use mpmsph_custom_material::Library;
use std::path::{Path, PathBuf};

fn main() {
    let mut out = PathBuf::from("out/maxwell-creep");
    let mut scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/creep_bar.toml");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().expect("--out needs a folder").into(),
            _ => scene = a.into(),
        }
    }
    if let Err(e) = run(&scene, &out) {
        eprintln!("creep: {e}");
        std::process::exit(1);
    }
}

fn run(path: &Path, out: &Path) -> Result<(), mpmsph::error::Error> {
    let scene = Scene::from_file(path)?;
    let mut runner = scene.build_with(&Library)?;
    println!("{}: {} particles, active: {}", scene.name, runner.particle_count(), runner.active_effects().join(", "));
    let summary = execute(runner.as_mut(), out, &RunOptions::default(), |_, _| {})?;
    println!("{} steps in {:.2} s; results in {}", summary.end.step, summary.wall_s, out.display());
    Ok(())
}
