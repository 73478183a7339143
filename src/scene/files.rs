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

/// Reads `rel` (from [`inside_folder`]) in the model folder `dir`, after
/// resolving symlinks: the file must still lie inside `dir` and be a
/// regular file (not a device, a FIFO or a folder), at most
/// [`MAX_FILE_BYTES`] long. `Err` says why, for the caller to name.
pub fn read_inside(dir: &Path, rel: &Path) -> Result<Vec<u8>, String> {
    let full = dir.join(rel);
    let folder = dir
        .canonicalize()
        .map_err(|e| format!("the model's folder {}: {e}", dir.display()))?;
    let real = full
        .canonicalize()
        .map_err(|e| format!("{}: {e}", full.display()))?;
    if !real.starts_with(&folder) {
        return Err(format!(
            "{} leads outside the model's folder (to {})",
            full.display(),
            real.display()
        ));
    }
    read_regular(&real).map_err(|e| format!("{}: {e}", full.display()))
}

/// Largest file a model may name, bytes.
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// Reads `path` if it is a regular file of at most [`MAX_FILE_BYTES`].
pub fn read_regular(path: &Path) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} bytes is past the limit of {MAX_FILE_BYTES}", meta.len()),
        ));
    }
    std::fs::read(path)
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

    #[cfg(unix)]
    #[test]
    fn symlinks_out_of_the_folder_and_special_files_are_refused() {
        let root = std::env::temp_dir().join(format!("wavetrace-files-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let model = root.join("model");
        std::fs::create_dir_all(model.join("sub")).unwrap();
        std::fs::write(root.join("secret.bin"), b"outside").unwrap();
        std::fs::write(model.join("inside.bin"), b"inside").unwrap();
        let link =
            |to: &Path, name: &str| std::os::unix::fs::symlink(to, model.join(name)).unwrap();
        link(&root.join("secret.bin"), "escape.bin");
        link(&root, "tree");
        link(Path::new("/dev/zero"), "zero.bin");
        link(&model.join("inside.bin"), "alias.bin");
        assert_eq!(
            read_inside(&model, Path::new("inside.bin")).unwrap(),
            b"inside"
        );
        // A link that stays inside is fine.
        assert_eq!(
            read_inside(&model, Path::new("alias.bin")).unwrap(),
            b"inside"
        );
        for (name, why) in [
            ("escape.bin", "outside the model's folder"),
            ("tree/secret.bin", "outside the model's folder"),
            ("zero.bin", "outside the model's folder"),
            ("sub", "not a regular file"),
        ] {
            let e = read_inside(&model, Path::new(name)).unwrap_err();
            assert!(e.contains(why), "{name}: {e}");
            // The refused file's bytes are never echoed.
            assert!(
                !e.contains("outside\"") && !e.contains("b\"outside"),
                "{name}: {e}"
            );
        }
        // /dev/zero itself: not a regular file.
        assert!(read_regular(Path::new("/dev/zero")).is_err());
        let _ = std::fs::remove_dir_all(&root);
    }
}
