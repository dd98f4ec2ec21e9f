//! A progress bar on a terminal (indicatif draws only when stderr is a
//! terminal: nothing appears when the output is piped or in CI).

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar over `total` steps.
pub struct Progress(ProgressBar);

impl Progress {
    /// A bar labelled `what`.
    pub fn new(total: u64, what: &str) -> Self {
        let bar = ProgressBar::new(total);
        if let Ok(style) =
            ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} points ({eta})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(what.to_string());
        Self(bar)
    }

    /// One step done.
    pub fn inc(&self) {
        self.0.inc(1);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}
