//! The dataset lock: one writer at a time on a dataset folder.
//!
//! `run` and `clean` hold `<root>/.garmentgen/lock` with an exclusive OS lock (`flock` on Unix,
//! `LockFileEx` on Windows) for as long as they write. A second writer stops at once with a
//! message naming the holder (its PID, host and command, which the holder writes into the lock
//! file). The OS drops the lock when the holder dies, even by kill -9, so a stale lock file
//! never blocks anyone: only a live holder does.
//!
//! Sharded runs (`run --shard K/N`) of one dataset run at the same time: each holds the dataset
//! lock *shared* and its own shard's lock, `lock.shard-K-of-N`, exclusively. They write separate
//! ledger parts and table partitions, so they need no more. An unsharded run or `clean` cannot
//! start while any shard runs (it needs the dataset lock exclusively), the same shard cannot run
//! twice, and shards of another split (K/M with M ≠ N) are refused while a shard of N runs,
//! since their samples overlap.
//!
//! `status`, `show`, `stats` and `run --dry-run` read without a lock.

use super::shard::Shard;
use anyhow::bail;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A held dataset lock; dropping it releases the lock.
#[derive(Debug)]
pub struct DatasetLock {
    _held: Vec<File>,
}

fn lock_dir(root: &Path) -> PathBuf {
    root.join(".garmentgen")
}

/// The dataset's lock file.
pub fn lock_path(root: &Path) -> PathBuf {
    lock_dir(root).join("lock")
}

fn shard_lock_path(root: &Path, shard: Shard) -> PathBuf {
    lock_dir(root).join(format!("lock.{}", shard.part_name()))
}

/// Opens (or creates) a lock file. `None` when the dataset cannot be written at all (a read-only
/// file system or folder without a lock file): no one can write there, so there is nothing to
/// lock, and a run with nothing to do still works. A stage that has to write fails later with
/// an error naming the path.
fn open_lock_file(path: &Path) -> anyhow::Result<Option<(File, bool)>> {
    let read_only = |e: &std::io::Error| {
        matches!(
            e.kind(),
            std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem
        )
    };
    if let Some(dir) = path.parent() {
        if let Err(e) = std::fs::create_dir_all(dir) {
            if read_only(&e) {
                return Ok(None);
            }
            bail!("{}: cannot create the folder: {e}", dir.display());
        }
    }
    let rw = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path);
    match rw {
        Ok(f) => Ok(Some((f, true))),
        // a lock works on a file opened for reading too: a read-only holder still excludes
        // writers of other users
        Err(e) if read_only(&e) => match File::open(path) {
            Ok(f) => Ok(Some((f, false))),
            Err(_) => Ok(None),
        },
        Err(e) => bail!("{}: cannot open the lock file: {e}", path.display()),
    }
}

/// What a holder writes into its lock file: PID, host, command and start time.
fn holder_line(what: &str) -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| std::env::var("COMPUTERNAME").ok())
        .unwrap_or_else(|| "unknown host".into());
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    format!(
        "pid {} on {host} (garmentgen {what}, since {})\n",
        std::process::id(),
        utc_time(since)
    )
}

/// `2026-12-18 08:54 UTC` from Unix seconds (the civil calendar from days, Howard Hinnant's
/// algorithm).
fn utc_time(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let (hour, minute) = ((unix_s % 86_400) / 3600, (unix_s % 3600) / 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {hour:02}:{minute:02} UTC")
}

fn write_holder(file: &mut File, path: &Path, what: &str) -> anyhow::Result<()> {
    let io =
        |e: std::io::Error| anyhow::anyhow!("{}: cannot write the lock file: {e}", path.display());
    file.set_len(0).map_err(io)?;
    file.write_all(holder_line(what).as_bytes()).map_err(io)?;
    file.flush().map_err(io)
}

/// Who holds the locks of `root` now, as their lock files say (one line per holder).
fn holders(root: &Path) -> String {
    let mut files = vec![lock_path(root)];
    files.extend(shard_lock_files(root).into_iter().map(|(_, p)| p));
    let lines: Vec<String> = files
        .iter()
        .filter(|p| is_held(p))
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .map(|t| t.trim().to_string())
        .filter(|t| !t.is_empty())
        .collect();
    if lines.is_empty() {
        "another garmentgen process".into()
    } else {
        lines.join("; ")
    }
}

/// Whether some process holds `path` exclusively now.
fn is_held(path: &Path) -> bool {
    let Ok(f) = File::open(path) else {
        return false;
    };
    matches!(f.try_lock_shared(), Err(TryLockError::WouldBlock))
}

fn busy(root: &Path, what: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "dataset {} is in use by {}: garmentgen {what} cannot run beside it. Run it again when \
         that one has finished, or stop that one first; status, show, stats and run --dry-run \
         work meanwhile",
        root.display(),
        holders(root)
    )
}

fn try_exclusive(file: &File, path: &Path) -> anyhow::Result<bool> {
    match file.try_lock() {
        Ok(()) => Ok(true),
        Err(TryLockError::WouldBlock) => Ok(false),
        Err(TryLockError::Error(e)) => bail!("{}: cannot lock: {e}", path.display()),
    }
}

impl DatasetLock {
    /// The whole dataset, for an unsharded `run` or `clean` (`what` names the command in the
    /// lock file and in a second writer's message).
    pub fn exclusive(root: &Path, what: &str) -> anyhow::Result<Self> {
        let path = lock_path(root);
        let Some((mut file, writable)) = open_lock_file(&path)? else {
            return Ok(Self { _held: vec![] });
        };
        if !try_exclusive(&file, &path)? {
            return Err(busy(root, what));
        }
        if writable {
            write_holder(&mut file, &path, what)?;
        }
        Ok(Self { _held: vec![file] })
    }

    /// One shard's share of the dataset, for `run --shard K/N`.
    pub fn shard(root: &Path, shard: Shard, what: &str) -> anyhow::Result<Self> {
        let path = lock_path(root);
        let Some((file, _)) = open_lock_file(&path)? else {
            return Ok(Self { _held: vec![] });
        };
        match file.try_lock_shared() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => return Err(busy(root, what)),
            Err(TryLockError::Error(e)) => bail!("{}: cannot lock: {e}", path.display()),
        }
        // a running shard of another split owns samples this one would compute too
        for other in running_shards(root) {
            if other.count != shard.count {
                bail!(
                    "dataset {}: shard {other} is running, and its samples overlap shard \
                     {shard}'s (the shards of one dataset must use one N): {}",
                    root.display(),
                    holders(root)
                );
            }
        }
        let shard_path = shard_lock_path(root, shard);
        let Some((mut shard_file, writable)) = open_lock_file(&shard_path)? else {
            return Ok(Self { _held: vec![file] });
        };
        if !try_exclusive(&shard_file, &shard_path)? {
            return Err(busy(root, what));
        }
        if writable {
            write_holder(&mut shard_file, &shard_path, what)?;
        }
        Ok(Self {
            _held: vec![file, shard_file],
        })
    }
}

/// The shard lock files of `root`, in name order.
fn shard_lock_files(root: &Path) -> Vec<(Shard, PathBuf)> {
    let mut out: Vec<(Shard, PathBuf)> = std::fs::read_dir(lock_dir(root))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let shard = Shard::from_part_name(name.strip_prefix("lock.")?)?;
            Some((shard, e.path()))
        })
        .collect();
    out.sort_by(|a, b| a.1.cmp(&b.1));
    out
}

/// The shards whose lock a live process holds now.
fn running_shards(root: &Path) -> Vec<Shard> {
    shard_lock_files(root)
        .into_iter()
        .filter(|(_, p)| is_held(p))
        .map(|(s, _)| s)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard(k: u32, n: u32) -> Shard {
        Shard { index: k, count: n }
    }

    #[test]
    fn utc_time_of_known_instants() {
        assert_eq!(utc_time(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc_time(951_782_400), "2000-02-29 00:00 UTC");
        assert_eq!(utc_time(1_797_583_284), "2026-12-18 08:41 UTC");
    }

    #[test]
    fn one_writer_at_a_time_and_the_message_names_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        let held = DatasetLock::exclusive(root, "run").unwrap();
        let e = DatasetLock::exclusive(root, "clean")
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        assert!(e.contains("garmentgen run"), "{e}");
        assert!(DatasetLock::shard(root, shard(1, 2), "run").is_err());
        drop(held);
        // released: the next writer gets it
        DatasetLock::exclusive(root, "run").unwrap();
    }

    #[test]
    fn shards_of_one_split_run_together_and_nothing_else_does() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        let one = DatasetLock::shard(root, shard(1, 2), "run --shard 1/2").unwrap();
        let two = DatasetLock::shard(root, shard(2, 2), "run --shard 2/2").unwrap();
        let e = DatasetLock::shard(root, shard(1, 2), "run --shard 1/2")
            .unwrap_err()
            .to_string();
        assert!(e.contains("run --shard 1/2"), "{e}");
        let e = DatasetLock::shard(root, shard(1, 3), "run --shard 1/3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("overlap"), "{e}");
        assert!(DatasetLock::exclusive(root, "run").is_err());
        drop(one);
        assert!(
            DatasetLock::exclusive(root, "run").is_err(),
            "shard 2 still runs"
        );
        drop(two);
        // a lock file left by a finished shard blocks no one
        DatasetLock::shard(root, shard(1, 3), "run --shard 1/3").unwrap();
    }
}
