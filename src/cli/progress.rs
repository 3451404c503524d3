//! Progress bars on stderr (indicatif), one per stage of a [`taco::progress::Observer`]
//! report; nothing is drawn under `-q` or when stderr is not a terminal.

use std::collections::BTreeMap;
use std::sync::Mutex;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Bars {
    multi: MultiProgress,
    bars: Mutex<BTreeMap<String, ProgressBar>>,
}

impl Bars {
    pub fn new() -> Bars {
        let multi = MultiProgress::new();
        if super::out::quiet() {
            multi.set_draw_target(ProgressDrawTarget::hidden());
        }
        Bars {
            multi,
            bars: Mutex::new(BTreeMap::new()),
        }
    }

    fn with(&self, stage: &str, f: impl FnOnce(&ProgressBar)) {
        if let Some(b) = self.bars.lock().expect("bars lock").get(stage) {
            f(b);
        }
    }
}

impl taco::progress::Observer for Bars {
    fn begin(&self, stage: &str, total: usize) {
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
        self.with(stage, |b| {
            b.set_message(item.to_string());
            b.inc(1);
        });
    }

    fn end(&self, stage: &str) {
        if let Some(b) = self.bars.lock().expect("bars lock").remove(stage) {
            b.finish_and_clear();
            self.multi.remove(&b);
        }
    }
}
