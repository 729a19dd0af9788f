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
    let tmp = temp_path(path)?;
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

/// As [`write_atomic`], but leaves a file that already holds `bytes` as it is (its time
/// stamps too: a copy with rsync or a web server sees it unchanged). Returns whether it wrote.
pub fn write_atomic_if_changed(path: &Path, bytes: &[u8]) -> io::Result<bool> {
    let same = fs::metadata(path).is_ok_and(|m| m.is_file() && m.len() == bytes.len() as u64)
        && fs::read(path).is_ok_and(|old| old == bytes);
    if same {
        return Ok(false);
    }
    write_atomic(path, bytes).map(|()| true)
}

/// How [`place_atomic`] placed a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// A hard link to the source: one file on disk with two names.
    HardLink,
    /// A copy (the file system refused the link: another device, no hard links, no permission).
    Copy,
}

/// Places the file `source` at `path` atomically, as [`write_atomic`] writes one: a hard link
/// where the file system allows it, else a copy. Creates the parent folders. Returns how it was
/// placed. An error names the path it concerns; a source that cannot be read is an error of
/// kind [`io::ErrorKind::NotFound`] (or whatever reading it gave), naming the source.
pub fn place_atomic(source: &Path, path: &Path) -> io::Result<Placement> {
    place_atomic_with(source, path, |from, to| fs::hard_link(from, to))
}

/// [`place_atomic`] with the linking step given (tests make it fail as another device would).
pub fn place_atomic_with(
    source: &Path,
    path: &Path,
    link: impl Fn(&Path, &Path) -> io::Result<()>,
) -> io::Result<Placement> {
    let meta = fs::metadata(source).map_err(|e| with_path(e, source))?;
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: not a file", source.display()),
        ));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(parent) = parent {
        fs::create_dir_all(parent).map_err(|e| with_path(e, parent))?;
    }
    let tmp = temp_path(path)?;
    let _ = fs::remove_file(&tmp); // a link cannot replace a leftover temporary file
    let result = (|| {
        let placement = match link(source, &tmp) {
            Ok(()) => Placement::HardLink,
            Err(_) => {
                fs::copy(source, &tmp).map_err(|e| {
                    io::Error::new(
                        e.kind(),
                        format!("copying {} to {}: {e}", source.display(), tmp.display()),
                    )
                })?;
                Placement::Copy
            }
        };
        fs::rename(&tmp, path).map_err(|e| with_path(e, path))?;
        // a rename onto a name of the same file (placed again) does nothing and leaves the
        // temporary name: take it away
        if tmp.exists() {
            fs::remove_file(&tmp).map_err(|e| with_path(e, &tmp))?;
        }
        Ok(placement)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The temporary name [`write_atomic`] and [`place_atomic`] use for `path`: hidden, in the same
/// folder, unique per process and thread, ending in `.tmp`.
fn temp_path(path: &Path) -> io::Result<std::path::PathBuf> {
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
    Ok(match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(p) => p.join(tmp_name),
        None => Path::new(&tmp_name).to_path_buf(),
    })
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

    #[cfg(unix)]
    #[test]
    fn a_file_that_holds_the_bytes_already_is_left_as_it_is() {
        use std::os::unix::fs::MetadataExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d/c0_0.js");
        assert!(write_atomic_if_changed(&p, b"GG.chunk(0,0,[1]);").unwrap());
        let ino = fs::metadata(&p).unwrap().ino();
        // the same bytes: not written (the rename of a new file would change the inode)
        assert!(!write_atomic_if_changed(&p, b"GG.chunk(0,0,[1]);").unwrap());
        assert_eq!(fs::metadata(&p).unwrap().ino(), ino);
        // other bytes of the same length, and of another length: written
        assert!(write_atomic_if_changed(&p, b"GG.chunk(0,0,[2]);").unwrap());
        assert_eq!(fs::read(&p).unwrap(), b"GG.chunk(0,0,[2]);");
        assert!(write_atomic_if_changed(&p, b"GG.chunk(0,0,[2,3]);").unwrap());
        assert_eq!(fs::read(&p).unwrap(), b"GG.chunk(0,0,[2,3]);");
    }

    #[cfg(unix)]
    #[test]
    fn a_placed_file_is_a_hard_link_where_the_file_system_allows() {
        use std::os::unix::fs::MetadataExt;
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("up/sim.obj");
        write_atomic(&src, b"v 1 2 3\n").unwrap();
        let dest = dir.path().join("down/x/x_sim.obj");
        assert_eq!(place_atomic(&src, &dest).unwrap(), Placement::HardLink);
        let (a, b) = (fs::metadata(&src).unwrap(), fs::metadata(&dest).unwrap());
        assert_eq!(
            (a.dev(), a.ino()),
            (b.dev(), b.ino()),
            "one file, two names"
        );
        assert_eq!(a.nlink(), 2);
        // placing it again replaces the link; the source is remade by replacing it, and the
        // placed file keeps the content it had
        assert_eq!(place_atomic(&src, &dest).unwrap(), Placement::HardLink);
        write_atomic(&src, b"v 4 5 6\n").unwrap();
        assert_eq!(fs::read(&dest).unwrap(), b"v 1 2 3\n");
        let names: Vec<_> = fs::read_dir(dest.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "no temporary file left: {names:?}");
    }

    #[cfg(unix)]
    #[test]
    fn a_refused_link_falls_back_to_a_copy() {
        use std::os::unix::fs::MetadataExt;
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("a.png");
        write_atomic(&src, b"png bytes").unwrap();
        let dest = dir.path().join("b/a.png");
        let other_device = |_: &Path, _: &Path| -> io::Result<()> {
            Err(io::Error::from(io::ErrorKind::CrossesDevices))
        };
        let placed = place_atomic_with(&src, &dest, other_device).unwrap();
        assert_eq!(placed, Placement::Copy);
        assert_eq!(fs::read(&dest).unwrap(), b"png bytes");
        assert_ne!(
            fs::metadata(&src).unwrap().ino(),
            fs::metadata(&dest).unwrap().ino(),
            "a copy is a file of its own"
        );
        assert_eq!(fs::metadata(&src).unwrap().nlink(), 1);
    }

    #[test]
    fn a_missing_source_is_an_error_naming_it_and_places_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("nowhere/drape.obj");
        let dest = dir.path().join("out/drape.obj");
        let e = place_atomic(&src, &dest).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        assert!(e.to_string().contains("nowhere/drape.obj"), "{e}");
        assert!(!dest.exists());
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
