//! Files a model names: relative paths that must stay inside the model's
//! own folder (glTF URIs, OBJ material libraries).

use std::path::{Component, Path, PathBuf};

/// `name` as a path relative to a model's folder, or why it is refused:
/// an absolute path, or a `..` that climbs out of the folder.
pub fn inside_folder(name: &str) -> Result<PathBuf, String> {
    let mut rel = PathBuf::new();
    for c in Path::new(name).components() {
        match c {
            Component::Normal(p) => rel.push(p),
            Component::CurDir => {}
            Component::ParentDir => {
                if !rel.pop() {
                    return Err("escapes the model's folder".into());
                }
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(
                    "is an absolute path; only paths inside the model's folder are allowed".into(),
                );
            }
        }
    }
    Ok(rel)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_inside_the_folder() {
        assert_eq!(
            inside_folder("a/./b/../c.bin"),
            Ok(PathBuf::from("a/c.bin"))
        );
        assert!(inside_folder("../x").unwrap_err().contains("escapes"));
        assert!(inside_folder("a/../../x").unwrap_err().contains("escapes"));
        assert!(
            inside_folder("/etc/passwd")
                .unwrap_err()
                .contains("absolute")
        );
    }
}
