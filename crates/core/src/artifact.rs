//! Content hashes and atomic writes: a reader never sees a half-written file.

use std::fs;
use std::io::{self, Read, Write};
use std::path::Path;

/// A BLAKE3 content hash, as 64 lowercase hex digits.
pub fn hash_bytes(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// The BLAKE3 hash of a file's content.
pub fn hash_file(path: &Path) -> io::Result<String> {
    let mut hasher = blake3::Hasher::new();
    let mut file = fs::File::open(path)?;
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher.finalize().to_hex().to_string())
}

/// `relative`, read from a ledger or a table, as a path under the dataset `root`: only when it is
/// relative and stays inside the root (plain names, no `..`, no root or drive prefix, not
/// empty). A path that would leave the dataset is an error naming it, before anything reads,
/// writes or deletes it.
pub fn path_in_dataset(root: &Path, relative: &str) -> Result<std::path::PathBuf, String> {
    check_dataset_relative(relative).map_err(|e| format!("{e} {}", root.display()))?;
    Ok(root.join(relative))
}

/// Whether `relative` is a path that stays inside whatever dataset root it is joined to (the
/// check of [`path_in_dataset`], for a path read before its root is known).
pub fn check_dataset_relative(relative: &str) -> Result<(), String> {
    use std::path::Component;
    let p = Path::new(relative);
    let plain = !relative.is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        && p.components().any(|c| matches!(c, Component::Normal(_)));
    if plain {
        Ok(())
    } else {
        Err(format!(
            "path {relative:?} is not a relative path inside the dataset"
        ))
    }
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same folder, then renamed
/// over the destination. Creates the parent folders. A crash at any point leaves either the old
/// file or the new one, never a truncated mix (temporary files end in `.tmp` and are ignored).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(parent) = parent {
        fs::create_dir_all(parent).map_err(|e| with_path(e, parent))?;
    }
    let file_name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let tmp_name = format!(
        ".{}.{}.{:?}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        std::thread::current().id()
    )
    .replace(['(', ')'], "");
    let tmp = match parent {
        Some(p) => p.join(tmp_name),
        None => Path::new(&tmp_name).to_path_buf(),
    };
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|e| with_path(e, path))
}

/// The error with its path in the message; the kind (no space, permission, ...) is kept.
pub fn with_path(e: io::Error, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a/b/c.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        assert_eq!(hash_file(&p).unwrap(), hash_bytes(b"two"));
    }

    #[test]
    fn only_relative_paths_inside_the_root_resolve() {
        let root = Path::new("/data/ds");
        assert_eq!(
            path_in_dataset(root, "meshes/a/box_mesh.obj").unwrap(),
            root.join("meshes/a/box_mesh.obj")
        );
        assert!(path_in_dataset(root, "./bodies/x.obj").is_ok());
        for bad in [
            "../../x",
            "/etc/passwd",
            "a/../../b",
            "",
            ".",
            "a/..",
            "meshes/../../x",
        ] {
            let e = path_in_dataset(root, bad).unwrap_err();
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }

    #[test]
    fn a_failed_write_names_its_path() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f");
        fs::write(&file, b"x").unwrap();
        // a folder cannot be made under a file
        let e = write_atomic(&file.join("g/h.txt"), b"y").unwrap_err();
        assert!(e.to_string().contains(&file.display().to_string()), "{e}");
    }
}
