//! Progress of a stage: an indicatif bar on a terminal, plain log lines otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct StageProgress {
    stage: String,
    bar: Option<ProgressBar>,
    total: usize,
    done: usize,
    failed: usize,
    started: Instant,
    last_line: Instant,
}

impl StageProgress {
    pub fn new(stage: &str, total: usize, skipped: usize) -> Self {
        let bar = if std::io::stdout().is_terminal() && total > 0 {
            let b = ProgressBar::new(total as u64);
            b.set_style(
                ProgressStyle::with_template(
                    "{prefix:>12} [{bar:32}] {pos}/{len} {per_sec} ETA {eta} {msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_prefix(stage.to_string());
            b.enable_steady_tick(Duration::from_millis(250));
            Some(b)
        } else {
            if total > 0 || skipped > 0 {
                println!("{stage}: {total} to run, {skipped} up to date");
            }
            None
        };
        Self {
            stage: stage.into(),
            bar,
            total,
            done: 0,
            failed: 0,
            started: Instant::now(),
            last_line: Instant::now(),
        }
    }

    pub fn finished(&mut self, ok: bool, sample: &str, reason: Option<&str>) {
        self.done += 1;
        if !ok {
            self.failed += 1;
        }
        match &self.bar {
            Some(b) => {
                b.inc(1);
                if !ok {
                    b.println(format!(
                        "{}: {sample} failed: {}",
                        self.stage,
                        reason.unwrap_or("")
                    ));
                    b.set_message(format!("{} failed", self.failed));
                }
            }
            None => {
                if !ok {
                    println!("{}: {sample} failed: {}", self.stage, reason.unwrap_or(""));
                }
                let step = (self.total / 10).max(1);
                if self.done == self.total
                    || self.done.is_multiple_of(step)
                    || self.last_line.elapsed() > Duration::from_secs(10)
                {
                    let el = self.started.elapsed().as_secs_f64();
                    let rate = self.done as f64 / el.max(1e-9);
                    let eta = (self.total - self.done) as f64 / rate.max(1e-9);
                    println!(
                        "{}: {}/{} done ({} failed), {:.1}/s, ETA {:.0} s",
                        self.stage, self.done, self.total, self.failed, rate, eta
                    );
                    self.last_line = Instant::now();
                }
            }
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}
