//! Stopping a run from outside (DESIGN 5): SIGINT (Ctrl-C), SIGTERM (`kill`, `timeout`, a batch
//! scheduler's time limit) and SIGHUP (the terminal closed) each only set a flag; the run loop
//! ([`crate::driver::run_until`] with [`received`] as its `stop`) ends at the next step boundary
//! with [`crate::error::Error::Interrupted`] naming the signal, and the caller closes the
//! recording and writes the snapshot (and, later, a checkpoint) of that step. The process then
//! exits with 128 + the signal number: 130, 143, 129.
//!
//! A second signal while the first is being handled exits at once with the same convention,
//! without waiting for the outputs (a flush to a wedged disk or viewer cannot hold the process).
//! On Unix the handlers are `signal-hook`'s async-signal-safe flag actions; elsewhere only Ctrl-C
//! is caught (through `ctrlc`).

#[cfg(unix)]
use std::sync::atomic::AtomicBool;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::Signal;

/// The number of the last signal received, 0 for none.
static RECEIVED: AtomicUsize = AtomicUsize::new(0);

/// Set by the first signal: from then on, another one exits at once.
#[cfg(unix)]
static ARMED: AtomicBool = AtomicBool::new(false);

/// Installs the handlers of SIGINT, SIGTERM and SIGHUP for the rest of the process. Call it once,
/// only for the commands that check [`received`] (others keep the default action: a signal
/// ends them at once).
#[cfg(unix)]
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    use signal_hook::flag;
    for sig in [SIGINT, SIGTERM, SIGHUP] {
        // the order matters: the exit is armed by the first signal's own last action
        flag::register_conditional_shutdown(sig, 128 + sig, &ARMED)?;
        flag::register_usize(sig, &RECEIVED, sig as usize)?;
        flag::register(sig, &ARMED)?;
    }
    Ok(())
}

/// Installs the Ctrl-C handler (the only signal this platform has).
#[cfg(not(unix))]
pub fn install() -> std::io::Result<()> {
    ctrlc::set_handler(|| RECEIVED.store(Signal::Interrupt.number() as usize, Ordering::SeqCst))
        .map_err(std::io::Error::other)
}

/// The signal that asked the run to stop, if any has arrived.
pub fn received() -> Option<Signal> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        n => Some(i32::try_from(n).ok().and_then(Signal::from_number).unwrap_or(Signal::Interrupt)),
    }
}
