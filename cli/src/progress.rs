//! What the tool prints beside its results: `--quiet`, the [`report!`]
//! macro for text lines, and the progress spinner of a stage.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

/// `--quiet`, set once in `main`.
pub(crate) static QUIET: AtomicBool = AtomicBool::new(false);

pub(crate) fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Prints a text report line unless `--quiet`.
macro_rules! report {
    ($($t:tt)*) => {
        if !$crate::progress::quiet() {
            println!($($t)*);
        }
    };
}
pub(crate) use report;

/// A progress spinner on stderr for one stage: shown only when stderr is a
/// terminal, without `--quiet`, and once the stage has lasted a second.
pub(crate) struct Stage {
    bar: Option<ProgressBar>,
}

impl Stage {
    pub(crate) fn new(message: &str) -> Stage {
        Stage::on(None, message)
    }

    pub(crate) fn on(multi: Option<&MultiProgress>, message: &str) -> Stage {
        if quiet() || !std::io::stderr().is_terminal() {
            return Stage { bar: None };
        }
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}").expect("valid template"),
        );
        bar.set_message(message.to_string());
        let bar = match multi {
            Some(m) => m.add(bar),
            None => {
                let b = bar.clone();
                // Show it only after a second.
                std::thread::spawn(move || {
                    std::thread::sleep(std::time::Duration::from_secs(1));
                    if !b.is_finished() {
                        b.set_draw_target(ProgressDrawTarget::stderr());
                    }
                });
                bar
            }
        };
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        Stage { bar: Some(bar) }
    }

    pub(crate) fn set(&self, message: &str) {
        if let Some(b) = &self.bar {
            b.set_message(message.to_string());
        }
    }

    pub(crate) fn done(self, message: Option<String>) {
        if let Some(b) = self.bar {
            match message {
                Some(m) => b.finish_with_message(m),
                None => b.finish_and_clear(),
            }
        }
    }
}
