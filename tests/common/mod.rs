//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use wavetrace::render::scene::RenderScene;
use wavetrace::{Scene, load_scene};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared`, where the reference images and assets live; `None` (with a
/// printed notice) on a fresh clone without it.
pub fn shared(what: &str) -> Option<PathBuf> {
    let p = repo().join("..").join("shared");
    if p.is_dir() {
        Some(p)
    } else {
        // Written to the stream itself, not through eprintln!, so the test
        // harness does not capture it: the skip is visible in every run.
        use std::io::Write;
        let _ = writeln!(std::io::stderr(), "notice: ../shared is absent; skipping {what}");
        None
    }
}

pub fn scene(name: &str) -> Scene {
    load_scene(&repo().join("scenes").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn extract(scene: &mut Scene) -> RenderScene {
    wavetrace::systems::run_frame_systems(scene).0
}

pub fn scenes_dir_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

pub fn exists(p: &Path) -> bool {
    p.exists()
}
