//! `garmentgen compact`: removes from finished samples the output files their stage declares
//! rebuildable ([`garmentgen_core::stage::Stage::rebuildable_files`]), and every other output
//! that is a hard link to one of them (another stage's view of the same file, which would keep
//! its bytes on disk). The ledgers are left as they are: the next `run` finds those outputs
//! missing and runs their samples again, which writes the same bytes (the stages are
//! deterministic); their downstream samples stay up to date, for a fingerprint is made of
//! parameters and upstream fingerprints, not of files.

use super::ledger::{Ledger, Status};
use super::{lock, Pipeline};
use anyhow::Context;
use garmentgen_core::artifact::path_in_dataset;
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// What one compaction removed.
#[derive(Debug, Default, PartialEq)]
pub struct CompactSummary {
    /// Per stage, the files removed and their bytes (each file once: a link to a removed file
    /// counts as a file, its bytes are not counted again).
    pub per_stage: BTreeMap<String, (usize, u64)>,
}

impl CompactSummary {
    /// Files removed, all stages.
    pub fn files(&self) -> usize {
        self.per_stage.values().map(|(n, _)| n).sum()
    }
    /// Bytes freed, all stages.
    pub fn bytes(&self) -> u64 {
        self.per_stage.values().map(|(_, b)| b).sum()
    }
}

/// A file's identity on disk (device and inode): the same for every hard link to it.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn identity(_path: &Path) -> Option<(u64, u64)> {
    None
}

impl Pipeline {
    /// Removes the rebuildable outputs of every finished sample, and the links to them (see the
    /// module's text). Holds the dataset's lock while it works.
    pub fn compact(&self) -> anyhow::Result<CompactSummary> {
        let mut summary = CompactSummary::default();
        if !self.root.exists() {
            return Ok(summary);
        }
        let _lock = lock::DatasetLock::exclusive(&self.root, "compact")?;
        let mut ledgers = Vec::new();
        for name in self.stage_names() {
            ledgers.push((name, Ledger::load(&self.root, name)?));
        }
        // the files the stages declare rebuildable, remembered by identity before they go
        let mut removed: HashSet<(u64, u64)> = HashSet::new();
        for (name, ledger) in &ledgers {
            let stage = self.stage(name).expect("a stage of the pipeline");
            let rebuildable = stage.rebuildable_files();
            if rebuildable.is_empty() {
                continue;
            }
            for path in finished_outputs(&self.root, ledger) {
                let file_name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if rebuildable.contains(&file_name) {
                    let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
                    let id = identity(&path);
                    remove(&path)?;
                    let entry = summary.per_stage.entry(name.to_string()).or_default();
                    entry.0 += 1;
                    // a link to it elsewhere still holds the bytes: counted once, here
                    entry.1 += bytes;
                    removed.extend(id);
                }
            }
        }
        // the other stages' links to them
        if !removed.is_empty() {
            for (name, ledger) in &ledgers {
                for path in finished_outputs(&self.root, ledger) {
                    if identity(&path).is_some_and(|id| removed.contains(&id)) {
                        remove(&path)?;
                        summary.per_stage.entry(name.to_string()).or_default().0 += 1;
                    }
                }
            }
        }
        Ok(summary)
    }
}

/// The output files on disk of a ledger's finished samples.
fn finished_outputs(root: &Path, ledger: &Ledger) -> Vec<PathBuf> {
    ledger
        .entries
        .values()
        .filter(|e| e.status == Status::Ok)
        .flat_map(|e| &e.outputs)
        .filter_map(|o| path_in_dataset(root, &o.path).ok())
        .filter(|p| p.is_file())
        .collect()
}

fn remove(path: &Path) -> anyhow::Result<()> {
    std::fs::remove_file(path).with_context(|| format!("removing {}", path.display()))
}
