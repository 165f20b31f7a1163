//! The pipeline's progress as terminal bars.

use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// One bar per stage, replaced when the next stage starts; nothing when hidden.
pub struct Bars {
    bar: Mutex<Option<ProgressBar>>,
    hidden: bool,
}

impl Bars {
    pub fn new(hidden: bool) -> Bars {
        Bars { bar: Mutex::new(None), hidden }
    }

    fn with(&self, f: impl FnOnce(&ProgressBar)) {
        if let Ok(guard) = self.bar.lock() {
            if let Some(b) = guard.as_ref() {
                f(b);
            }
        }
    }
}

impl slamcorr_pipeline::Progress for Bars {
    fn start(&self, stage: &str, total: usize) {
        let b = if self.hidden { ProgressBar::hidden() } else { ProgressBar::new(total as u64) };
        b.set_style(
            ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {msg} {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b.set_prefix(stage.to_string());
        if let Ok(mut guard) = self.bar.lock() {
            if let Some(old) = guard.replace(b) {
                old.finish_and_clear();
            }
        }
    }

    fn item(&self, name: &str) {
        self.with(|b| b.set_message(name.to_string()));
    }

    fn advance(&self, n: usize) {
        self.with(|b| b.inc(n as u64));
    }

    fn finish(&self) {
        if let Ok(mut guard) = self.bar.lock() {
            if let Some(b) = guard.take() {
                b.finish_and_clear();
            }
        }
    }
}
