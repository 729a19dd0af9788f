//! Sharded runs (`run --shard K/N`): four shards, each run stage by stage as a job array would
//! run them, make the same dataset as one machine, file by file; no two shards write the same
//! file; a run without --shard afterwards runs nothing and folds the shards' ledger parts and
//! table partitions into the stage ledgers and tables.

mod common;
use common::dataset_files;
use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::shard::Shard;
use garmentgen::runner::{Pipeline, RunOptions};
use garmentgen_core::table::{read_parquet, read_stage_table};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

fn pipeline(dir: &Path) -> Pipeline {
    let text = "[dataset]\nsize = 4\nseed = 11\nout = \"ds\"\n";
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.join("pipeline.toml"))).unwrap();
    build_pipeline(&cfg, None).unwrap()
}

fn opts(targets: &[&str]) -> RunOptions {
    RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(300),
        compact_every: 3,
        ..RunOptions::for_targets(targets)
    }
}

const STAGES: [&str; 4] = ["bodies", "measurements", "patterns", "meshes"];

#[test]
fn four_shards_make_the_dataset_one_machine_makes() {
    let one = tempfile::tempdir().unwrap();
    let single = pipeline(one.path());
    single.run(&opts(&["meshes"])).unwrap();

    let many = tempfile::tempdir().unwrap();
    let sharded = pipeline(many.path());
    let n = 4;
    let mut ran: BTreeMap<&str, usize> = BTreeMap::new();
    // one job array per stage: each stage's shards run after all shards of the stage before
    for stage in STAGES {
        for k in 1..=n {
            let o = RunOptions {
                only: true,
                shard: Some(Shard { index: k, count: n }),
                ..opts(&[stage])
            };
            let s = sharded.run(&o).unwrap();
            let st = s.iter().find(|x| x.stage == stage).unwrap();
            assert_eq!(st.failed, 0, "{stage} shard {k}");
            *ran.entry(stage).or_default() += st.done;
            // a shard runs its own samples only: the others are done (by the shards before
            // it) or left to the shards after it
            assert_eq!(
                st.done + st.skipped + st.other_shards,
                st.planned,
                "{stage} shard {k}"
            );
            assert_eq!(st.skipped, ran[stage] - st.done, "{stage} shard {k}");
        }
        // each sample ran once, in its own shard, into its shard's ledger part
        let ledger = Ledger::load(&sharded.root, stage).unwrap();
        assert_eq!(ran[stage], ledger.entries.len(), "{stage}");
        assert!(ledger.entries.values().all(|e| e.status == Status::Ok));
        let parts = Ledger::parts(&sharded.root, stage);
        assert!(parts.len() >= 2, "{stage}: {parts:?}");
        let mut seen = BTreeMap::new();
        for part in parts {
            let (p, _) = Ledger::part_paths(&sharded.root, stage, part);
            let df = read_parquet(&p).unwrap();
            let ids = df.column("sample_id").unwrap().str().unwrap().clone();
            for id in ids.iter().flatten() {
                assert!(part.owns(id), "{stage}: {id} in the part of shard {part}");
                assert!(seen.insert(id.to_string(), part).is_none(), "{id} twice");
            }
        }
        assert_eq!(seen.len(), ledger.entries.len());
    }
    // the table partitions hold every row once
    let parts: Vec<_> = std::fs::read_dir(sharded.root.join("meshes/shards"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    let rows: usize = parts
        .iter()
        .map(|p| read_parquet(p).unwrap().height())
        .sum();
    assert_eq!(rows, 8, "{parts:?}");
    // and read together they are the table one machine writes, in another row order
    let ids = |df: &polars::prelude::DataFrame| {
        let mut v = garmentgen_core::table::str_column(df, "sample_id").unwrap();
        v.sort();
        v
    };
    let together = read_stage_table(&sharded.root.join("meshes/meshes.parquet"))
        .unwrap()
        .unwrap();
    let whole = read_parquet(&single.root.join("meshes/meshes.parquet")).unwrap();
    assert_eq!(ids(&together), ids(&whole));
    assert_eq!(together.get_column_names(), whole.get_column_names());

    // a run without --shard: nothing to do, and the shards' parts become the stage's own
    let s = sharded.run(&opts(&["meshes"])).unwrap();
    for st in &s {
        assert_eq!((st.done, st.failed), (0, 0), "{}", st.stage);
    }
    for stage in STAGES {
        assert!(Ledger::parts(&sharded.root, stage).is_empty(), "{stage}");
    }
    assert!(!sharded.root.join("meshes/shards").exists());
    let (a, b) = (
        dataset_files(&single.root, &[".garmentgen"]),
        dataset_files(&sharded.root, &[".garmentgen"]),
    );
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    for (path, bytes) in &a {
        assert!(bytes == &b[path], "{path} differs");
    }
    assert!(a.contains_key("meshes/meshes.parquet") && a.len() > 40);
}
