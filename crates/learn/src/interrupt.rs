//! Ctrl-C as a request to stop cleanly. Inside a training loop (while a [`Deferral`] is
//! alive) the first Ctrl-C lets the update in progress finish; the loop then writes its
//! checkpoint and returns, and the command says how to resume. Outside training, or at a
//! second Ctrl-C, the process exits at once: every file is written atomically, so nothing
//! is left half-written, and the last checkpoint stays the place to resume from.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static DEFERRING: AtomicUsize = AtomicUsize::new(0);
/// How to continue the running command, said when Ctrl-C ends it at once.
static CONTINUE_WITH: Mutex<Option<String>> = Mutex::new(None);

/// The exit status of a process stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_CODE: u8 = 130;

/// A training loop stopped because Ctrl-C was pressed.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("interrupted by Ctrl-C")]
pub struct Interrupted;

/// Installs the Ctrl-C handler (the command line does; a library user may not want it).
pub fn install_handler() -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) || DEFERRING.load(Ordering::SeqCst) == 0 {
            match CONTINUE_WITH.lock().ok().and_then(|c| c.clone()) {
                Some(command) => {
                    eprintln!("\ninterrupted; continue from the last checkpoint with `{command}`")
                }
                None => eprintln!("\ninterrupted"),
            }
            std::process::exit(i32::from(EXIT_CODE));
        }
        eprintln!(
            "\nstopping after this update to write a checkpoint (Ctrl-C again to exit at once)"
        );
    })?;
    Ok(())
}

/// Records how to continue the running command, for the message of a Ctrl-C that ends
/// it at once.
pub fn set_continue_with(command: String) {
    if let Ok(mut c) = CONTINUE_WITH.lock() {
        *c = Some(command);
    }
}

/// Whether Ctrl-C asked the running loop to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// `Err(Interrupted)` once Ctrl-C asked to stop: protocols call it after each training
/// chunk, so they do not go on to evaluate a run that stopped early.
pub fn check() -> Result<(), Interrupted> {
    if requested() {
        Err(Interrupted)
    } else {
        Ok(())
    }
}

/// While alive, a first Ctrl-C is left to the training loop that holds it.
#[must_use]
pub struct Deferral(());

pub fn defer() -> Deferral {
    DEFERRING.fetch_add(1, Ordering::SeqCst);
    Deferral(())
}

impl Drop for Deferral {
    fn drop(&mut self) {
        DEFERRING.fetch_sub(1, Ordering::SeqCst);
    }
}
