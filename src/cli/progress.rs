//! Progress bars on stderr for long offline work.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar for `total` steps of `what`, drawn on stderr (hidden when stderr is not a terminal,
/// so logs and CI output stay clean).
pub fn bar(what: &str, total: usize) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>24} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}
