//! Progress on stderr, one report per stage of a [`taco::progress::Observer`]: bars
//! (indicatif) on a terminal; elsewhere (a Slurm log, `nohup`, a pipe) a plain line per
//! stage every [`PLAIN_EVERY`] (`TACO_PROGRESS_SECONDS` sets the interval), with the
//! count, the share, the time so far and the estimated time left. Nothing under `-q`.

use std::collections::BTreeMap;
use std::io::IsTerminal as _;
use std::sync::{LazyLock, Mutex};
use std::time::{Duration, Instant};

use indicatif::{HumanDuration, MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The interval of the plain lines when stderr is not a terminal.
const PLAIN_EVERY: Duration = Duration::from_secs(60);

/// [`PLAIN_EVERY`], or `TACO_PROGRESS_SECONDS` (read once: a bad value warns once).
static PLAIN_INTERVAL: LazyLock<Duration> =
    LazyLock::new(|| match std::env::var("TACO_PROGRESS_SECONDS") {
        Err(_) => PLAIN_EVERY,
        Ok(s) => s.trim().parse::<u64>().map_or_else(
            |_| {
                tracing::warn!(
                    "TACO_PROGRESS_SECONDS={s}: not a whole number of seconds; a line every {} s",
                    PLAIN_EVERY.as_secs()
                );
                PLAIN_EVERY
            },
            Duration::from_secs,
        ),
    });

pub struct Bars {
    multi: MultiProgress,
    bars: Mutex<BTreeMap<String, ProgressBar>>,
    /// Set when stderr is not a terminal (and not `-q`): plain lines at this interval.
    plain_every: Option<Duration>,
    plain: Mutex<BTreeMap<String, Plain>>,
}

/// A stage reported by plain lines.
struct Plain {
    total: usize,
    done: usize,
    started: Instant,
    reported: Instant,
    /// Whether a line was printed (the last item then gets one too, at 100 %).
    printed: bool,
}

impl Bars {
    pub fn new() -> Bars {
        let multi = MultiProgress::new();
        let quiet = super::out::quiet();
        if quiet {
            multi.set_draw_target(ProgressDrawTarget::hidden());
        }
        let plain_every = (!quiet && !std::io::stderr().is_terminal()).then(|| *PLAIN_INTERVAL);
        Bars {
            multi,
            bars: Mutex::new(BTreeMap::new()),
            plain_every,
            plain: Mutex::new(BTreeMap::new()),
        }
    }

    fn with(&self, stage: &str, f: impl FnOnce(&ProgressBar)) {
        if let Some(b) = self.bars.lock().expect("bars lock").get(stage) {
            f(b);
        }
    }

    /// One item of a plain stage done: a line when the interval has passed since the last.
    fn plain_advance(&self, every: Duration, stage: &str, item: &str) {
        let mut plain = self.plain.lock().expect("progress lock");
        let Some(p) = plain.get_mut(stage) else {
            return;
        };
        p.done += 1;
        let now = Instant::now();
        let due = now.duration_since(p.reported) >= every;
        if !(due || (p.printed && p.done >= p.total)) {
            return;
        }
        p.reported = now;
        p.printed = true;
        let elapsed = now.duration_since(p.started);
        let left = if p.total > p.done {
            let per_item = elapsed.as_secs_f64() / p.done as f64;
            format!(
                ", about {} left",
                HumanDuration(Duration::from_secs_f64(
                    per_item * (p.total - p.done) as f64
                ))
            )
        } else {
            String::new()
        };
        eprintln!(
            "{stage}: {}/{} ({:.0} %) in {}{left}; last {item}",
            p.done,
            p.total,
            100.0 * p.done as f64 / p.total.max(1) as f64,
            HumanDuration(elapsed)
        );
    }
}

impl taco::progress::Observer for Bars {
    fn begin(&self, stage: &str, total: usize) {
        if self.plain_every.is_some() {
            let now = Instant::now();
            self.plain.lock().expect("progress lock").insert(
                stage.to_string(),
                Plain {
                    total,
                    done: 0,
                    started: now,
                    reported: now,
                    printed: false,
                },
            );
            return;
        }
        let pb = self.multi.add(ProgressBar::new(total as u64));
        pb.set_style(
            ProgressStyle::with_template(
                "{prefix:>7} [{bar:30}] {pos}/{len} {wide_msg} ({elapsed}, eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        pb.set_prefix(stage.to_string());
        self.bars
            .lock()
            .expect("bars lock")
            .insert(stage.to_string(), pb);
    }

    fn advance(&self, stage: &str, item: &str) {
        if let Some(every) = self.plain_every {
            return self.plain_advance(every, stage, item);
        }
        self.with(stage, |b| {
            b.set_message(item.to_string());
            b.inc(1);
        });
    }

    fn end(&self, stage: &str) {
        self.plain.lock().expect("progress lock").remove(stage);
        if let Some(b) = self.bars.lock().expect("bars lock").remove(stage) {
            b.finish_and_clear();
            self.multi.remove(&b);
        }
    }
}
