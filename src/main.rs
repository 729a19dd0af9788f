use anyhow::Context;
use clap::{Parser, Subcommand};
use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::{format_summary, Decision, RunOptions};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Synthetic datasets of draped made-to-measure garments with their sewing patterns.
#[derive(Parser)]
#[command(name = "garmentgen", version)]
struct Cli {
    /// Pipeline configuration (default ./pipeline.toml, else the embedded default).
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// Dataset root (default: `dataset.out` of the configuration).
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bring stages up to date (all stages when none is named; a named stage runs together with
    /// whatever upstream of it is out of date).
    Run(RunArgs),
    /// Show, per stage, what is up to date, what would run and what failed; with shards (ledger
    /// parts in the dataset, or --shards N), the same per shard.
    Status {
        /// Count per shard of this many (default: the shards that have written ledger parts).
        #[arg(long)]
        shards: Option<u32>,
    },
    /// Write the Slurm job chain into <dataset>/slurm/ (one job array per stage up to --until,
    /// a task per shard, each array after the one before; then a merge job) and, with
    /// --submit, submit it. Resources per stage: [cluster] in pipeline.toml.
    Slurm {
        /// The last stage to run (default: all).
        #[arg(long)]
        until: Option<String>,
        /// Array tasks (shards) per stage (default: cluster.shards).
        #[arg(long)]
        shards: Option<u32>,
        /// Submit the chain with sbatch (job ids in <dataset>/slurm/jobs.tsv).
        #[arg(long)]
        submit: bool,
    },
    /// Remove the outputs and ledgers of the named stages (all when none is named).
    Clean { stages: Vec<String> },
    /// Remove what `run` makes again byte for byte (box meshes, their edge tables, point clouds,
    /// the model's bodies, and the layout's links to them) from a finished dataset, to archive
    /// or share it; the next `run` brings them back without draping again.
    Compact,
    /// Print the embedded default pipeline.toml.
    DefaultConfig,
    /// Print the dataset's files and columns as Markdown.
    Docs,
    /// Write a static site over the dataset, opened from the file system: the garment table
    /// with filters and sorting, a page per garment, the stats tables and charts.
    Browse {
        /// The site's folder (default: <dataset>/browse). Not `--out`: that is the dataset
        /// root, for every command.
        #[arg(long)]
        site: Option<PathBuf>,
    },
    /// Print statistics of the dataset: samples and failures per stage, garment types and
    /// materials, drape times and frames, qc verdicts and reasons, body measurements.
    Stats {
        /// Also write PNG bar charts and histograms into this folder.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Also write one self-contained HTML page with the tables and charts.
        #[arg(long)]
        html: Option<PathBuf>,
        /// Print the tables as Markdown (a heading and a pipe table each) instead of boxes.
        #[arg(long)]
        markdown: bool,
    },
    /// Write the dataset's PLY meshes (box meshes, drapes with their box mesh's UVs, bodies) as
    /// OBJ text under --dest, laid out as the dataset (meshes/<id>/box_mesh.obj,
    /// drapes/<id>/drape.obj, bodies/<id>/body.obj): what `mesh_format = "obj"` writes, without
    /// draping again.
    ExportObj {
        /// The folder to write into (outside the dataset, or under <dataset>/export).
        #[arg(long)]
        dest: PathBuf,
        /// Only these samples (garment ids for box meshes and drapes, body ids for bodies).
        #[arg(long, value_delimiter = ',')]
        samples: Vec<String>,
    },
    /// Print a stage's table (all rows; columns as they fit).
    Show {
        stage: String,
        /// Only these columns.
        #[arg(long, value_delimiter = ',')]
        columns: Vec<String>,
    },
    /// Measure body meshes (OBJ or binary PLY, metres, y up, A-pose): print GarmentCode's body YAML for each.
    Measure {
        objs: Vec<PathBuf>,
        /// Which thigh leg_circ reports.
        #[arg(long, value_enum, default_value_t = LegCirc::Right)]
        leg_circ: LegCirc,
        /// Print the landmarks too (metres, the mesh's frame), as YAML comments.
        #[arg(long)]
        landmarks: bool,
    },
    /// Render a garment (OBJ or PLY, cm) on its body (OBJ or PLY, metres) from the front, the side and the
    /// back into one PNG.
    Preview {
        garment: PathBuf,
        #[arg(long)]
        body: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Height of the image (pixels).
        #[arg(long, default_value_t = 600)]
        height: usize,
    },
    /// Benchmarks; speed is measured here, never in tests.
    Bench {
        #[command(subcommand)]
        what: BenchTarget,
    },
}

#[derive(Subcommand)]
enum BenchTarget {
    /// Time per body of the measurement procedure over bodies sampled from the embedded model.
    Measurements {
        /// Bodies to sample and measure.
        #[arg(long, default_value_t = 100)]
        bodies: usize,
    },
    /// The drape benchmark scene (../shared/scenes): ms per frame and per substep on one thread
    /// and on all, and the final drape as OBJ (scene vertex order, cm) for comparison with peers.
    Drapes(DrapesArgs),
    /// Error against run time where the answer is unique: a hanging sheet and a hammock against
    /// their static equilibrium solved in f64, and the benchmark skirt over a short horizon
    /// against 80 x 4, each at several substep and iteration settings; the per-frame levers;
    /// stiff materials at large time steps (also on a cloth dropped on a sphere). Writes
    /// accuracy.md and accuracy.png under --out.
    Accuracy {
        #[arg(long, default_value = "../shared/scenes/scene.json")]
        scene: PathBuf,
        #[arg(long, default_value = "5k")]
        size: String,
        /// Frames of the skirt's short horizon (the first 10 without gravity).
        #[arg(long, alias = "frames", default_value_t = 50)]
        skirt_frames: u32,
        #[arg(long, default_value = "bench-results")]
        out: PathBuf,
    },
    /// Real garments: the fixed set of data/bench/garments box-meshed and draped with the
    /// pipeline's settings (the configuration's [stages.meshes], [stages.drapes], [stages.qc]),
    /// each garment in a process of its own on --threads threads, --jobs processes at once;
    /// per garment vertices, frames, wall and CPU time, the shares of the searches and the
    /// solver, GarmentCodeData's checks and the qc verdict. Writes garments.parquet and
    /// summary.md under --out. With --baseline BIN each garment is draped by that build too, in
    /// the same batch (the builds' order alternating), and the summary gives the ratios and the
    /// mean vertex distance between the two drapes.
    Garments(GarmentsArgs),
    /// How the browse site grows with the dataset: datasets of --garments garments made from
    /// the configured dataset's stage tables (its designs repeated under new ids, tables only),
    /// the site written over each and, where headless Chromium is found, its garment table
    /// opened with --filter; each figure also as a ratio to the first dataset's. Writes
    /// summary.md and rows.json under --results.
    Browse {
        /// Garments of each dataset (at least; whole copies of the dataset's designs).
        #[arg(long, value_delimiter = ',', default_values_t = [1000usize, 10000, 100000])]
        garments: Vec<usize>,
        /// The part of the table's address after `#` (filters, sort, page).
        #[arg(long, default_value = "f.qc.accepted=false&sort=drapes.time_s&desc=1")]
        filter: String,
        /// Write the sites only; do not open them in a browser.
        #[arg(long)]
        no_browser: bool,
        /// Where the datasets, their sites and the summary go (not `--out`: that is the
        /// dataset root the copies are made from).
        #[arg(long, default_value = "bench-results/browse")]
        results: PathBuf,
    },
    /// Time per garment of box meshing at the default resolution, with the outline-only
    /// triangulation of the same garment as the baseline; best of --repeats runs.
    Meshes {
        /// A folder of GarmentCode specification JSON files.
        #[arg(long, default_value = "../shared/reference/garmentcode/patterns")]
        folder: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
    /// Designs per second on one thread: drawn from the embedded design space, checked, and
    /// fitted to two bodies (GarmentCode body YAMLs), rejected ones redrawn; with the
    /// acceptance rate, the rejection reasons and the garment types.
    Patterns {
        /// Accepted designs to make.
        #[arg(long, default_value_t = 1000)]
        designs: usize,
        #[arg(
            long,
            default_value = "../shared/reference/garmentcode/bodies/mean_all.yaml"
        )]
        neutral: PathBuf,
        #[arg(
            long,
            default_value = "../shared/reference/garmentcode/bodies/mean_female.yaml"
        )]
        other: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

/// The options of `run`.
#[derive(clap::Args)]
struct RunArgs {
    stages: Vec<String>,
    /// Print what would run and why, run nothing.
    #[arg(long)]
    dry_run: bool,
    /// Rerun samples that failed before (they are otherwise kept as failed).
    #[arg(long)]
    retry_failed: bool,
    /// Run only the named stages; upstream stages are read as they stand (finished and
    /// failed samples), none of their samples runs. Not while another run writes them.
    #[arg(long, requires = "stages")]
    only: bool,
    /// Worker threads (default: runner.jobs of the configuration; 0 = one per core).
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Run shard K of N (K from 1 to N): a fixed share of every stage's samples, chosen by
    /// sample id; shards write their own ledger parts and table partitions, so they can run
    /// at once on different machines over one dataset folder. `slurm` takes K and N from a
    /// Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT). A run without
    /// --shard afterwards brings the shards' work together into the stage tables.
    #[arg(long)]
    shard: Option<String>,
}

/// The options of `bench garments`.
#[derive(clap::Args)]
struct GarmentsArgs {
    #[arg(long, default_value = "data/bench/garments")]
    set: PathBuf,
    /// Only these garments (names in the set).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Threads per drape.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Drapes at once (worker processes).
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// A drape running longer counts as a timeout (s; default runner.sample_timeout_s).
    #[arg(long)]
    time_limit_s: Option<f64>,
    /// Drape backend (the configuration's auto is not used: say which).
    #[arg(long, value_enum, default_value_t = BenchBackend::Cpu)]
    backend: BenchBackend,
    /// Another build of garmentgen to drape the same set with, side by side.
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// The baseline's configuration (default: --config, else its embedded default). Without
    /// --baseline, this build drapes the set a second time with it: two settings side by side.
    #[arg(long)]
    baseline_config: Option<PathBuf>,
    /// Labels of this build and of the baseline in the table.
    #[arg(long, default_value = "current")]
    label: String,
    #[arg(long, default_value = "baseline")]
    baseline_label: String,
    #[arg(long, default_value = "bench-results/garments")]
    out: PathBuf,
    /// Internal: drape the one garment of --only into --out (the batch's worker process).
    #[arg(long, hide = true)]
    worker: bool,
}

/// The options of `bench drapes`.
#[derive(clap::Args)]
struct DrapesArgs {
    #[arg(long, default_value = "../shared/scenes/scene.json")]
    scene: PathBuf,
    #[arg(long, default_value = "30k")]
    size: String,
    #[arg(long, default_value_t = 300)]
    frames: u32,
    /// Where to write the final drapes (<dir>/garmentgen_<size>_<threads>t.obj).
    #[arg(long, default_value = "bench-results")]
    out: PathBuf,
    /// Which runs: cpu1 (CPU backend, one thread), cpu (all threads), gpu (wgpu backend);
    /// each with -noself for self-collision off (the cost of self-collision).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "cpu1,cpu,gpu"
    )]
    runs: Vec<DrapeRun>,
}

/// Which thigh `leg_circ` reports (`measure --leg-circ`).
#[derive(Clone, Copy, clap::ValueEnum)]
enum LegCirc {
    Right,
    Min,
    Max,
}

impl LegCirc {
    fn rule(self) -> garmentgen_measure::LegCircRule {
        match self {
            LegCirc::Right => garmentgen_measure::LegCircRule::Right,
            LegCirc::Min => garmentgen_measure::LegCircRule::Min,
            LegCirc::Max => garmentgen_measure::LegCircRule::Max,
        }
    }

    fn name(self) -> &'static str {
        match self {
            LegCirc::Right => "right",
            LegCirc::Min => "min",
            LegCirc::Max => "max",
        }
    }
}

/// The drape backend of `bench garments --backend`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum BenchBackend {
    Cpu,
    Gpu,
}

impl BenchBackend {
    /// The `[stages.drapes] backend` it drapes on.
    fn drape_backend(self) -> garmentgen_drape::Backend {
        match self {
            BenchBackend::Cpu => garmentgen_drape::Backend::Cpu,
            BenchBackend::Gpu => garmentgen_drape::Backend::Gpu,
        }
    }
}

/// One run of `bench drapes --runs`: a backend and thread count, with or without
/// self-collision.
#[derive(Clone, Copy, clap::ValueEnum)]
enum DrapeRun {
    Cpu1,
    Cpu,
    Gpu,
    #[value(name = "cpu1-noself")]
    Cpu1Noself,
    #[value(name = "cpu-noself")]
    CpuNoself,
    #[value(name = "gpu-noself")]
    GpuNoself,
}

impl DrapeRun {
    /// (threads, 0 for all; on the GPU; with self-collision)
    fn setup(self) -> (usize, bool, bool) {
        match self {
            DrapeRun::Cpu1 => (1, false, true),
            DrapeRun::Cpu => (0, false, true),
            DrapeRun::Gpu => (0, true, true),
            DrapeRun::Cpu1Noself => (1, false, false),
            DrapeRun::CpuNoself => (0, false, false),
            DrapeRun::GpuNoself => (0, true, false),
        }
    }
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let open = || -> anyhow::Result<_> {
        let cfg = load_config(cli.config.as_deref())?;
        let pipeline = build_pipeline(&cfg, cli.out.clone())?;
        Ok((cfg, pipeline))
    };
    match &cli.command {
        Command::DefaultConfig => {
            print!("{}", garmentgen::config::DEFAULT_PIPELINE_TOML);
            Ok(())
        }
        Command::Measure {
            objs,
            leg_circ,
            landmarks,
        } => measure(objs, *leg_circ, *landmarks),
        Command::Preview {
            garment,
            body,
            out,
            height,
        } => preview(garment, body, out, *height),
        Command::Bench { what } => bench(&cli, what),
        Command::Run(args) => {
            let (cfg, pipeline) = open()?;
            run_stages(&cfg, &pipeline, args)
        }
        Command::Status { shards } => {
            let (cfg, pipeline) = open()?;
            print_status(&cfg, &pipeline, *shards)
        }
        Command::Slurm {
            until,
            shards,
            submit,
        } => {
            let (cfg, pipeline) = open()?;
            write_slurm_chain(&cfg, &pipeline, until.as_deref(), *shards, *submit)
        }
        Command::Clean { stages } => {
            let (_, pipeline) = open()?;
            for p in pipeline.clean(stages)? {
                println!("removed {}", p.display());
            }
            Ok(())
        }
        Command::Compact => {
            let (_, pipeline) = open()?;
            let s = pipeline.compact()?;
            for (stage, (files, bytes)) in &s.per_stage {
                println!("{stage}: {files} files removed, {bytes} bytes");
            }
            println!(
                "compact: {} files, {:.1} MB freed; `garmentgen run` makes them again",
                s.files(),
                s.bytes() as f64 / 1e6
            );
            Ok(())
        }
        Command::ExportObj { dest, samples } => {
            let (_, pipeline) = open()?;
            let only: Option<std::collections::BTreeSet<String>> =
                (!samples.is_empty()).then(|| samples.iter().cloned().collect());
            let s = garmentgen::export::export_obj(&pipeline.root, dest, only.as_ref())?;
            println!(
                "export-obj: {} box meshes, {} drapes, {} bodies written under {}; {} OBJ already",
                s.box_meshes,
                s.drapes,
                s.bodies,
                dest.display(),
                s.already_obj
            );
            for f in &s.failures {
                eprintln!("export-obj: {f}");
            }
            if !s.failures.is_empty() {
                anyhow::bail!("export-obj: {} samples failed", s.failures.len());
            }
            Ok(())
        }
        Command::Browse { site } => {
            let (_, pipeline) = open()?;
            let out = site.clone().unwrap_or_else(|| pipeline.root.join("browse"));
            let s = garmentgen::browse::write_site(&pipeline, &out)?;
            println!(
                "{} garments, {} columns in {} data files; thumbnails: {} made, {} up to date",
                s.garments, s.columns, s.data_files, s.thumbnails_made, s.thumbnails_kept
            );
            println!("open {}", s.index.display());
            Ok(())
        }
        Command::Docs => {
            let (_, pipeline) = open()?;
            print!("{}", garmentgen::docs::columns_markdown(&pipeline));
            Ok(())
        }
        Command::Stats {
            plot,
            html,
            markdown,
        } => {
            let (_, pipeline) = open()?;
            let format = if *markdown {
                garmentgen::stats::StatsFormat::Markdown
            } else {
                garmentgen::stats::StatsFormat::Text
            };
            print_stats(&pipeline, plot.as_deref(), html.as_deref(), format)
        }
        Command::Show { stage, columns } => {
            let (_, pipeline) = open()?;
            show_table(&pipeline, stage, columns)
        }
    }
}

/// `garmentgen bench ...`
fn bench(cli: &Cli, what: &BenchTarget) -> anyhow::Result<()> {
    match what {
        BenchTarget::Measurements { bodies } => {
            let model =
                garmentgen_body::BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL)?;
            print!(
                "{}",
                garmentgen::bench::bench_measurements(&model, *bodies).report()
            );
        }
        BenchTarget::Drapes(args) => bench_drapes(args)?,
        BenchTarget::Accuracy {
            scene,
            size,
            skirt_frames,
            out,
        } => {
            std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
            let report = garmentgen::bench_accuracy::bench_accuracy(
                &garmentgen::bench_accuracy::AccuracyOptions {
                    scene: scene.clone(),
                    size: size.clone(),
                    skirt_frames: *skirt_frames,
                },
            )?;
            garmentgen_core::artifact::write_atomic(&out.join("accuracy.png"), &report.png)?;
            garmentgen_core::artifact::write_atomic(
                &out.join("accuracy.md"),
                report.markdown.as_bytes(),
            )?;
            print!("{}", report.markdown);
            println!("plot: {}", out.join("accuracy.png").display());
        }
        BenchTarget::Meshes { folder, repeats } => {
            print!("{}", garmentgen::bench::bench_meshes(folder, *repeats)?);
        }
        BenchTarget::Patterns {
            designs,
            neutral,
            other,
            seed,
        } => {
            print!(
                "{}",
                garmentgen::bench::bench_patterns(*designs, neutral, other, *seed)?
            );
        }
        BenchTarget::Garments(args) => {
            let cfg = load_config(cli.config.as_deref())?;
            bench_garments(cli, &cfg, args)?;
        }
        BenchTarget::Browse {
            garments,
            filter,
            no_browser,
            results: out,
        } => {
            use garmentgen::bench_browse as bb;
            let cfg = load_config(cli.config.as_deref())?;
            let source = build_pipeline(&cfg, cli.out.clone())?;
            let browser = if *no_browser {
                None
            } else {
                let b = bb::find_chromium();
                if b.is_none() {
                    eprintln!("bench browse: no headless Chromium found (chromium, chromium-browser, google-chrome): the sites are written, not opened");
                }
                b
            };
            std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
            let out = absolute_path(out)?;
            let rows = bb::bench_browse(
                &source,
                |root| build_pipeline(&cfg, Some(root)),
                garments,
                &out,
                browser,
                filter,
            )?;
            let md = bb::summary(garments, &source.root, &rows, filter);
            garmentgen_core::artifact::write_atomic(&out.join("summary.md"), md.as_bytes())?;
            garmentgen_core::artifact::write_atomic(
                &out.join("rows.json"),
                &serde_json::to_vec_pretty(&rows)?,
            )?;
            print!("{md}");
            println!(
                "wrote {} and {} (the figures themselves)",
                out.join("summary.md").display(),
                out.join("rows.json").display()
            );
        }
    }
    Ok(())
}

/// `garmentgen bench drapes`: the benchmark scene per run, a table row each and the final
/// drapes as OBJ.
fn bench_drapes(args: &DrapesArgs) -> anyhow::Result<()> {
    let DrapesArgs {
        scene,
        size,
        frames,
        out,
        runs,
    } = args;
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    println!("| backend | threads | self-collision | frames | wall ms/frame (median) | mean | ms/substep (median) | contact search share | self search share | min body distance cm | vertices inside | body / self intersections | max edge strain |");
    println!("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for run in runs {
        let (threads, gpu, self_collision) = run.setup();
        let r = match garmentgen::bench::bench_scene(
            scene,
            size,
            *frames,
            threads,
            gpu,
            self_collision,
        ) {
            Ok(r) => r,
            Err(e) if gpu => {
                println!("| gpu | | | | {e} | | | | | | | | |");
                continue;
            }
            Err(e) => return Err(e),
        };
        println!(
            "| {} | {} | {} | {} | {:.1} | {:.1} | {:.2} | {:.1} % | {:.1} % | {:.3} | {} | {} / {} | {:.1} % |",
            if gpu { "gpu" } else { "cpu" },
            r.threads,
            if self_collision { "on" } else { "off" },
            r.frames,
            r.ms_per_frame_median,
            r.ms_per_frame_mean,
            r.ms_per_substep_median,
            r.contact_search_share * 100.0,
            r.self_search_share * 100.0,
            r.min_body_distance_cm,
            r.inside,
            r.body_intersections,
            r.self_intersections,
            r.stretch_max * 100.0
        );
        let mut obj = String::new();
        for p in &r.final_positions {
            obj.push_str(&format!("v {:.5} {:.5} {:.5}\n", p[0], p[1], p[2]));
        }
        let suffix = if self_collision { "" } else { "_noself" };
        let name = if gpu {
            format!("garmentgen_{size}_gpu{suffix}.obj")
        } else {
            format!("garmentgen_{size}_{}t{suffix}.obj", r.threads)
        };
        garmentgen_core::artifact::write_atomic(&out.join(name), obj.as_bytes())?;
    }
    Ok(())
}

/// `garmentgen run`: brings the stages up to date and prints the summary.
fn run_stages(
    cfg: &garmentgen::config::LoadedConfig,
    pipeline: &garmentgen::runner::Pipeline,
    args: &RunArgs,
) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let opts = RunOptions {
        shard,
        targets: args.stages.clone(),
        only: args.only,
        dry_run: args.dry_run,
        retry_failed: args.retry_failed,
        jobs: args.jobs.unwrap_or(cfg.config.runner.jobs),
        sample_timeout: cfg.config.runner.sample_timeout_s.duration(),
        compact_every: cfg.config.runner.ledger_compact_every,
        table_every: Duration::from_secs(60),
    };
    if let Some(s) = shard {
        eprintln!("shard {s}: this run's samples are those of shard {s}");
    }
    if !args.dry_run {
        std::fs::create_dir_all(&pipeline.root)
            .with_context(|| format!("creating {}", pipeline.root.display()))?;
    }
    let summaries = pipeline.run(&opts)?;
    if !args.dry_run {
        print!("{}", format_summary(&summaries, t0.elapsed()));
        println!("dataset: {}", pipeline.root.display());
    }
    Ok(())
}

/// `garmentgen status`: per stage what is done, failed and pending, and per shard of `shards`
/// (default: the shards that wrote ledger parts).
fn print_status(
    cfg: &garmentgen::config::LoadedConfig,
    pipeline: &garmentgen::runner::Pipeline,
    shards: Option<u32>,
) -> anyhow::Result<()> {
    println!(
        "dataset: {} (config {})",
        pipeline.root.display(),
        cfg.source
    );
    let shards = shards.or_else(|| {
        pipeline
            .stage_names()
            .iter()
            .flat_map(|s| garmentgen::runner::ledger::Ledger::parts(&pipeline.root, s))
            .map(|s| s.count)
            .max()
    });
    let statuses = pipeline.status()?;
    for st in &statuses {
        let (stage, by, failures) = (&st.stage, &st.by_decision, &st.failures);
        let total: usize = by.values().map(Vec::len).sum();
        let ok = by.get(&Decision::UpToDate).map_or(0, Vec::len);
        let failed = by.get(&Decision::KeptFailure).map_or(0, Vec::len);
        println!(
            "{stage}: {total} planned, {ok} done, {failed} failed, {} pending",
            total - ok - failed
        );
        for (d, ids) in by {
            if *d != Decision::UpToDate && *d != Decision::KeptFailure {
                let shown: Vec<&str> = ids.iter().take(5).map(String::as_str).collect();
                println!(
                    "  {:>6}  {}: {}{}",
                    ids.len(),
                    d.describe(),
                    shown.join(", "),
                    if ids.len() > 5 { ", …" } else { "" }
                );
            }
        }
        for (id, reason) in failures.iter().take(10) {
            println!("  failed {id}: {reason}");
        }
    }
    if let Some(n) = shards.filter(|&n| n > 0) {
        println!("per shard of {n} (done / failed / pending):");
        print!("{:<16}", "stage");
        for k in 1..=n {
            print!(" {:>14}", format!("{k}/{n}"));
        }
        println!();
        for st in &statuses {
            print!("{:<16}", st.stage);
            for [d, f, p] in st.by_shard(n) {
                print!(" {:>14}", format!("{d} / {f} / {p}"));
            }
            println!();
        }
    }
    Ok(())
}

/// `garmentgen slurm`: writes the job chain up to `until` (and submits it).
fn write_slurm_chain(
    cfg: &garmentgen::config::LoadedConfig,
    pipeline: &garmentgen::runner::Pipeline,
    until: Option<&str>,
    shards: Option<u32>,
    submit: bool,
) -> anyhow::Result<()> {
    let mut cluster = cfg.config.cluster.clone();
    if let Some(n) = shards {
        cluster.shards = n;
    }
    cluster.check(&pipeline.stage_names())?;
    let targets: Vec<String> = until.map(str::to_string).into_iter().collect();
    let order = pipeline.order(&targets)?;
    let stages: Vec<&str> = order.iter().map(|s| s.name()).collect();
    std::fs::create_dir_all(&pipeline.root)
        .with_context(|| format!("creating {}", pipeline.root.display()))?;
    let root = std::fs::canonicalize(&pipeline.root)
        .with_context(|| pipeline.root.display().to_string())?;
    let config = if cfg.source.starts_with('<') {
        // the embedded default: the tasks read a copy
        let p = root.join("slurm").join("pipeline.toml");
        garmentgen_core::artifact::write_atomic(
            &p,
            garmentgen::config::DEFAULT_PIPELINE_TOML.as_bytes(),
        )?;
        p
    } else {
        std::fs::canonicalize(&cfg.source).with_context(|| format!("config {}", cfg.source))?
    };
    let garmentgen = if cluster.garmentgen.is_empty() {
        std::env::current_exe()?
    } else {
        PathBuf::from(&cluster.garmentgen)
    };
    let inv = garmentgen::slurm::Invocation {
        garmentgen,
        config,
        root: root.clone(),
    };
    let jobs = garmentgen::slurm::jobs(&cluster, &stages, &inv);
    let scripts = garmentgen::slurm::write_scripts(&root, &jobs)?;
    for p in &scripts {
        println!("wrote {}", p.display());
    }
    if submit {
        for (name, id) in garmentgen::slurm::submit(&root, &jobs, &scripts)? {
            println!("submitted {name}: job {id}");
        }
    } else {
        println!(
            "submit with {} (or garmentgen slurm --submit)",
            root.join("slurm/submit.sh").display()
        );
    }
    Ok(())
}

/// `garmentgen stats`: the tables, and the plots and HTML page asked for.
fn print_stats(
    pipeline: &garmentgen::runner::Pipeline,
    plot: Option<&std::path::Path>,
    html: Option<&std::path::Path>,
    format: garmentgen::stats::StatsFormat,
) -> anyhow::Result<()> {
    let tables = garmentgen::stats::dataset_stats(pipeline)?;
    print!("{}", garmentgen::stats::format_stats(&tables, format));
    if let Some(dir) = plot {
        for f in garmentgen::stats::write_plots(pipeline, &tables, dir)? {
            println!("wrote {}", f.display());
        }
    }
    if let Some(file) = html {
        let page = garmentgen::stats::html_report(pipeline, &tables)?;
        garmentgen_core::artifact::write_atomic(file, page.as_bytes())
            .with_context(|| file.display().to_string())?;
        println!("wrote {}", file.display());
    }
    Ok(())
}

/// `garmentgen show`: a stage's table, or some of its columns.
fn show_table(
    pipeline: &garmentgen::runner::Pipeline,
    stage: &str,
    columns: &[String],
) -> anyhow::Result<()> {
    let st = pipeline
        .stages()
        .iter()
        .find(|s| s.name() == stage)
        .with_context(|| format!("no stage {stage:?}"))?;
    let path = pipeline.root.join(st.name()).join(st.table().file);
    let df = garmentgen_core::table::read_stage_table(&path)?
        .with_context(|| format!("{}: no table yet", path.display()))?;
    let df = if columns.is_empty() {
        df
    } else {
        df.select(columns.iter().map(String::as_str))?
    };
    std::env::set_var("POLARS_FMT_MAX_ROWS", "1000");
    std::env::set_var("POLARS_FMT_MAX_COLS", "30");
    println!("{df}");
    Ok(())
}

fn measure(objs: &[PathBuf], leg_circ: LegCirc, landmarks: bool) -> anyhow::Result<()> {
    let options = garmentgen_measure::MeasureOptions {
        leg_circ: leg_circ.rule(),
    };
    let mut failed = 0;
    for obj in objs {
        let result = garmentgen_mesh::mesh_file::read_mesh_file(obj)
            .map_err(anyhow::Error::from)
            .and_then(|mesh| Ok(garmentgen_measure::measure_body_with(&mesh, &options)?));
        match result {
            Ok(m) => {
                let mut comment = format!(
                    "{} (cm, degrees; leg_circ: {} thigh)",
                    obj.display(),
                    leg_circ.name()
                );
                if landmarks {
                    for (name, p) in &m.landmarks {
                        comment.push_str(&format!(
                            "\nlandmark {name}: [{:.5}, {:.5}, {:.5}]",
                            p[0], p[1], p[2]
                        ));
                    }
                }
                print!("{}", m.garmentcode_yaml(&comment));
            }
            Err(e) => {
                failed += 1;
                eprintln!("error: {}: {e:#}", obj.display());
            }
        }
    }
    if failed > 0 {
        anyhow::bail!("{failed} of {} bodies could not be measured", objs.len());
    }
    Ok(())
}

fn preview(
    garment: &std::path::Path,
    body: &std::path::Path,
    out: &std::path::Path,
    height: usize,
) -> anyhow::Result<()> {
    use garmentgen_render::{png_bytes, render, side_by_side, Drawable, View};
    let g = garmentgen_mesh::mesh_file::read_mesh_file(garment)?;
    let b = garmentgen_mesh::mesh_file::read_mesh_file(body)?;
    let gp: Vec<[f32; 3]> = g.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let bp: Vec<[f32; 3]> = b
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32 * 100.0))
        .collect();
    let items = [
        Drawable {
            positions: &bp,
            faces: &b.faces,
            colour: [0.8, 0.8, 0.8],
        },
        Drawable {
            positions: &gp,
            faces: &g.faces,
            colour: [0.35, 0.55, 0.9],
        },
    ];
    let views: Vec<_> = [View::Front, View::Side, View::Back]
        .iter()
        .map(|v| render(&items, *v, height))
        .collect();
    let (w, h, img) = side_by_side(&views);
    garmentgen_core::artifact::write_atomic(
        out,
        &png_bytes(w, h, &img).map_err(anyhow::Error::msg)?,
    )?;
    println!("{}", out.display());
    Ok(())
}

/// `--shard K/N`, or `--shard slurm` for the task of a Slurm job array.
fn parse_shard(text: &str) -> anyhow::Result<garmentgen::runner::shard::Shard> {
    use garmentgen::runner::shard::Shard;
    if text != "slurm" {
        return Shard::parse(text);
    }
    let var = |k: &str| {
        std::env::var(k).with_context(|| {
            format!("--shard slurm: {k} is not set (not inside a Slurm job array task?)")
        })
    };
    let (id, count, min) = (
        var("SLURM_ARRAY_TASK_ID")?,
        var("SLURM_ARRAY_TASK_COUNT")?,
        std::env::var("SLURM_ARRAY_TASK_MIN").unwrap_or_else(|_| "1".into()),
    );
    // arrays written by `garmentgen slurm` run 1-N; a 0-based array is shifted by its minimum
    let (id, min): (u32, u32) = (
        id.parse().context("SLURM_ARRAY_TASK_ID")?,
        min.parse().context("SLURM_ARRAY_TASK_MIN")?,
    );
    Shard::parse(&format!("{}/{count}", id - min + 1))
}

/// `garmentgen bench garments`: the worker drapes one garment; the parent runs the batch.
fn bench_garments(
    cli: &Cli,
    cfg: &garmentgen::config::LoadedConfig,
    args: &GarmentsArgs,
) -> anyhow::Result<()> {
    use garmentgen::bench_garments as bg;
    let backend = args.backend.drape_backend();
    if let Some(t) = args.time_limit_s.filter(|t| !(t.is_finite() && *t > 0.0)) {
        anyhow::bail!("--time-limit-s {t}: give seconds, more than 0 and finite");
    }
    let time_limit_s = args
        .time_limit_s
        .unwrap_or(cfg.config.runner.sample_timeout_s.seconds());
    if args.worker {
        return bench_garments_worker(cfg, args, backend, time_limit_s);
    }
    let all = bg::garment_names(&args.set)?;
    let names = if args.only.is_empty() {
        all
    } else {
        for n in &args.only {
            if !all.contains(n) {
                anyhow::bail!("--only: no garment {n:?} in {}", args.set.display());
            }
        }
        args.only.clone()
    };
    let builds = bench_garments_builds(cli, args)?;
    std::fs::create_dir_all(&args.out).with_context(|| args.out.display().to_string())?;
    let (set, out) = (&absolute_path(&args.set)?, &absolute_path(&args.out)?);
    let mut worker_args = Vec::from([
        "--threads".to_string(),
        args.threads.to_string(),
        "--backend".to_string(),
        backend.to_string(),
    ]);
    // no limit (runner.sample_timeout_s = "none") is no --time-limit-s
    if time_limit_s.is_finite() {
        worker_args.extend(["--time-limit-s".to_string(), time_limit_s.to_string()]);
    }
    let opts = bg::BatchOptions {
        set: set.clone(),
        names,
        builds,
        jobs: args.jobs,
        out: out.clone(),
        worker_args,
    };
    let t = Instant::now();
    let runs = bg::run_batch(&opts)?;
    let header = bench_garments_header(&opts, args, backend, time_limit_s, t.elapsed());
    let (parquet, summary) = bg::report(&opts, &runs, &header)?;
    garmentgen_core::artifact::write_atomic(&out.join("garments.parquet"), &parquet)?;
    garmentgen_core::artifact::write_atomic(&out.join("summary.md"), summary.as_bytes())?;
    print!("{summary}");
    eprintln!(
        "wrote {} and {}",
        out.join("garments.parquet").display(),
        out.join("summary.md").display()
    );
    Ok(())
}

/// A path made absolute (the bench's workers run in their own output folders).
fn absolute_path(p: &std::path::Path) -> anyhow::Result<PathBuf> {
    std::fs::canonicalize(p).with_context(|| p.display().to_string())
}

/// `bench garments --worker`: one garment of the set draped with the pipeline's settings.
fn bench_garments_worker(
    cfg: &garmentgen::config::LoadedConfig,
    args: &GarmentsArgs,
    backend: garmentgen_drape::Backend,
    time_limit_s: f64,
) -> anyhow::Result<()> {
    use garmentgen::bench_garments as bg;
    let [name] = args.only.as_slice() else {
        anyhow::bail!("--worker drapes exactly one garment (--only NAME)");
    };
    let c = &cfg.config;
    let model = garmentgen_body::BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL)?;
    let m = &c.stages.meshes;
    let q = &c.stages.qc;
    let opts = bg::DrapeOptions {
        threads: args.threads,
        time_limit_s,
        drapes: garmentgen_drape::DrapeSettings {
            backend,
            ..c.stages.drapes.clone()
        },
        meshes: garmentgen_boxmesh::BoxMeshParams {
            resolution_cm: m.resolution_cm,
            min_angle_deg: m.min_angle_deg,
            refine: true,
            layer_gap_cm: m.layer_gap_cm,
        },
        qc: garmentgen_quality::Thresholds {
            require_static: q.require_static,
            max_body_intersections: q.max_body_intersections,
            max_self_intersections: q.max_self_intersections,
            max_slide_cm: q.max_slide_cm,
        },
    };
    opts.drapes.validate()?;
    bg::worker(&model, &args.set, name, &opts, &args.out)
}

/// The builds a bench of real garments compares: this one with its configuration and, with
/// `--baseline` or `--baseline-config`, the baseline (another build, or this one with another
/// configuration).
fn bench_garments_builds(
    cli: &Cli,
    args: &GarmentsArgs,
) -> anyhow::Result<Vec<garmentgen::bench_garments::Build>> {
    use garmentgen::bench_garments::Build;
    let config = cli.config.as_deref().map(absolute_path).transpose()?;
    let mut builds = vec![Build {
        label: args.label.clone(),
        binary: std::env::current_exe()?,
        config: config.clone(),
    }];
    if args.baseline.is_some() || args.baseline_config.is_some() {
        let binary = match &args.baseline {
            Some(b) => b.clone(),
            None => std::env::current_exe()?,
        };
        let config = match &args.baseline_config {
            Some(p) => Some(absolute_path(p)?),
            None => config,
        };
        builds.push(Build {
            label: args.baseline_label.clone(),
            binary,
            config,
        });
    }
    if builds.len() > 1 && builds[0].label == builds[1].label {
        anyhow::bail!("--label and --baseline-label must differ");
    }
    Ok(builds)
}

/// The first lines of a bench's summary.md: the command, the set, the settings and the builds'
/// configurations, and the batch's wall time.
fn bench_garments_header(
    opts: &garmentgen::bench_garments::BatchOptions,
    args: &GarmentsArgs,
    backend: garmentgen_drape::Backend,
    time_limit_s: f64,
    elapsed: std::time::Duration,
) -> String {
    let configurations = opts
        .builds
        .iter()
        .map(|b| {
            let config = b.config.as_ref().map_or_else(
                || "its embedded default".to_string(),
                |p| p.display().to_string(),
            );
            format!("{}: {config}", b.label)
        })
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "# Drapes of real garments\n\n`garmentgen bench garments{}` on {} garments of {}: {} thread(s) per drape, {} drapes at once, backend {}, time limit {} s, configurations {}; {:.0} s in all. CPU times in seconds; a timeout counts with the time it ran.",
        opts.builds
            .get(1)
            .map_or(String::new(), |b| format!(" --baseline {}", b.binary.display())),
        opts.names.len(),
        opts.set.display(),
        args.threads,
        args.jobs,
        backend,
        time_limit_s,
        configurations,
        elapsed.as_secs_f64()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use std::path::Path;

    /// `browse --site` and `bench browse --results` name their folders and the global `--out`
    /// the dataset root, each on its own (a subcommand's `--out` would be the global one again).
    #[test]
    fn the_site_and_the_dataset_root_are_separate_options() {
        let cli = Cli::try_parse_from([
            "garmentgen",
            "--out",
            "/data/ds",
            "browse",
            "--site",
            "/tmp/site",
        ])
        .unwrap();
        assert_eq!(cli.out.as_deref(), Some(Path::new("/data/ds")));
        match &cli.command {
            Command::Browse { site } => assert_eq!(site.as_deref(), Some(Path::new("/tmp/site"))),
            _ => panic!("not browse"),
        }
        let cli = Cli::try_parse_from(["garmentgen", "browse", "--site", "/tmp/site"]).unwrap();
        assert_eq!(cli.out, None);
        // bench browse reads the dataset at --out and writes under --results
        let cli = Cli::try_parse_from([
            "garmentgen",
            "--out",
            "/data/ds",
            "bench",
            "browse",
            "--results",
            "/tmp/r",
        ])
        .unwrap();
        assert_eq!(cli.out.as_deref(), Some(Path::new("/data/ds")));
        match &cli.command {
            Command::Bench {
                what: BenchTarget::Browse { results, .. },
            } => assert_eq!(results, Path::new("/tmp/r")),
            _ => panic!("not bench browse"),
        }
    }
}
