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
    Run {
        stages: Vec<String>,
        /// Print what would run and why, run nothing.
        #[arg(long)]
        dry_run: bool,
        /// Rerun samples that failed before (they are otherwise kept as failed).
        #[arg(long)]
        retry_failed: bool,
        /// Worker threads (default: runner.jobs of the configuration; 0 = one per core).
        #[arg(long, short)]
        jobs: Option<usize>,
    },
    /// Show, per stage, what is up to date, what would run and what failed.
    Status,
    /// Remove the outputs and ledgers of the named stages (all when none is named).
    Clean { stages: Vec<String> },
    /// Print the embedded default pipeline.toml.
    DefaultConfig,
    /// Print the dataset's files and columns as Markdown.
    Docs,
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
    if let Command::DefaultConfig = cli.command {
        print!("{}", garmentgen::config::DEFAULT_PIPELINE_TOML);
        return Ok(());
    }
    let cfg = load_config(cli.config.as_deref())?;
    let pipeline = build_pipeline(&cfg, cli.out.clone())?;
    match cli.command {
        Command::Run {
            stages,
            dry_run,
            retry_failed,
            jobs,
        } => {
            let t0 = Instant::now();
            let opts = RunOptions {
                targets: stages,
                dry_run,
                retry_failed,
                jobs: jobs.unwrap_or(cfg.config.runner.jobs),
                sample_timeout: Duration::from_secs_f64(
                    cfg.config.runner.sample_timeout_s.max(0.001),
                ),
                compact_every: cfg.config.runner.ledger_compact_every,
            };
            if !dry_run {
                std::fs::create_dir_all(&pipeline.root)
                    .with_context(|| format!("creating {}", pipeline.root.display()))?;
            }
            let summaries = pipeline.run(&opts)?;
            if !dry_run {
                print!("{}", format_summary(&summaries, t0.elapsed()));
                println!("dataset: {}", pipeline.root.display());
            }
        }
        Command::Status => {
            println!(
                "dataset: {} (config {})",
                pipeline.root.display(),
                cfg.source
            );
            for st in pipeline.status()? {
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
        }
        Command::Clean { stages } => {
            for p in pipeline.clean(&stages)? {
                println!("removed {}", p.display());
            }
        }
        Command::Docs => print!("{}", garmentgen::docs::columns_markdown(&pipeline)),
        Command::DefaultConfig => unreachable!(),
    }
    Ok(())
}
