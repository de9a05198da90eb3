//! What several test files share.

use mpmsph::scene::Scene;
use std::path::{Path, PathBuf};

/// Every sample scene (`scenes/`, `scenes/hard/`, `scenes/peers/`) by file
/// name, coarsened towards `most[D − 1]` for the sum of its bodies' particle
/// bounds: as coarse as that where the scene stays valid (a small body may
/// vanish), else by the square root of the factor, else as written.
pub fn coarse_samples(most: [f64; 3]) -> Vec<(String, Scene)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<PathBuf> = ["", "hard", "peers"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let scene = Scene::from_file(&p).unwrap();
            let bound: f64 = scene.particle_bounds().unwrap().iter().sum();
            let factor = (most[scene.dimension - 1] / bound).powf(1.0 / scene.dimension as f64).min(1.0);
            let small = [factor, factor.sqrt(), 1.0]
                .into_iter()
                .map(|f| scene.clone().refined(f))
                .find(|s| s.build().is_ok())
                .unwrap();
            (p.file_name().unwrap().to_string_lossy().into_owned(), small)
        })
        .collect()
}
