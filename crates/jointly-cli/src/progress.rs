//! A progress bar on a terminal (indicatif draws only when stderr is a
//! terminal: nothing appears when the output is piped or in CI, and then no
//! bar is kept at all, so a step costs nothing).

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar over `total` steps (none when it would not be drawn).
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A bar labelled `what`.
    pub fn new(total: u64, what: &str) -> Self {
        let bar = ProgressBar::new(total);
        if bar.is_hidden() {
            return Self(None);
        }
        if let Ok(style) =
            ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} points ({eta})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(what.to_string());
        Self(Some(bar))
    }

    /// One step done.
    pub fn inc(&self) {
        if let Some(bar) = &self.0 {
            bar.inc(1);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}
