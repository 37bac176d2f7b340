//! The library's error type. Each kind maps to one exit code of the command line (DESIGN 7):
//! bad input 2, a run gone numerically wrong 3, interrupted 130 (Ctrl-C), 143 (SIGTERM) or 129
//! (SIGHUP).

/// Errors from building or running a simulation.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input, refused before anything runs (exit code 2). The message names the field.
    #[error("{0}")]
    Input(String),
    /// The state became unphysical: non-finite values, h collapsing, or dt below its floor (exit 3).
    #[error("numerical failure at step {step} (t = {time:.6e}), particle {particle}: {quantity} = {value:e}")]
    Numerical {
        /// Step at which the failure was detected.
        step: u64,
        /// Simulation time.
        time: f64,
        /// Particle id (its index at creation).
        particle: u32,
        /// Which quantity went wrong.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// A diagnostic of the whole state (an energy, a momentum, the front radius) is not finite,
    /// although every particle's own values are (e.g. a kinetic energy that overflows): exit 3.
    #[error(
        "numerical failure at step {step} (t = {time:.6e}): {quantity} = {value:e} (a diagnostic of the whole state)"
    )]
    Diagnostic {
        /// Step at which the failure was detected.
        step: u64,
        /// Simulation time.
        time: f64,
        /// Which diagnostic went wrong.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// Stopped by a signal (exit 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP).
    #[error("interrupted at step {step} (t = {time:.6e}) by {signal}")]
    Interrupted {
        /// Last completed step.
        step: u64,
        /// Simulation time.
        time: f64,
        /// What stopped it.
        signal: Signal,
    },
    /// An I/O failure while writing output.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl Error {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Numerical { .. } | Error::Diagnostic { .. } => 3,
            Error::Interrupted { signal, .. } => signal.exit_code(),
            Error::Io { .. } => 1,
        }
    }
    /// Shorthand for an input error.
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }
}

/// The signals that stop a run cleanly (the recording closed, the snapshot written at the
/// interrupted step); each has the shell's exit code for it, 128 + its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// SIGINT (Ctrl-C), exit 130.
    Interrupt,
    /// SIGTERM (`kill`, `timeout`, batch schedulers at their time limit), exit 143.
    Terminate,
    /// SIGHUP (the terminal closed), exit 129.
    Hangup,
}

impl Signal {
    /// The POSIX signal number (SIGINT 2, SIGTERM 15, SIGHUP 1 on every Unix).
    pub fn number(self) -> i32 {
        match self {
            Signal::Interrupt => 2,
            Signal::Terminate => 15,
            Signal::Hangup => 1,
        }
    }
    /// The signal with POSIX number `n`, if it is one of these.
    pub fn from_number(n: i32) -> Option<Signal> {
        [Signal::Interrupt, Signal::Terminate, Signal::Hangup].into_iter().find(|s| s.number() == n)
    }
    /// The process exit code after it: 128 + the signal number (the shell's convention).
    pub fn exit_code(self) -> i32 {
        128 + self.number()
    }
}

impl std::fmt::Display for Signal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Signal::Interrupt => "Ctrl-C (SIGINT)",
            Signal::Terminate => "SIGTERM",
            Signal::Hangup => "SIGHUP",
        })
    }
}

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A value refused by validation: the field (its TOML path, e.g. `physics.eos.gamma`) and why.
/// Each type validates itself and names fields relative to itself; the enclosing type prefixes
/// its own path with [`Invalid::within`], and the scene turns the result into [`Error::Input`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Invalid {
    /// The field's path.
    pub field: String,
    /// Why it is refused ("must be > 1 (got 0.5)").
    pub why: String,
}

impl Invalid {
    /// `field` refused because `why`.
    pub fn new(field: impl Into<String>, why: impl Into<String>) -> Self {
        Invalid { field: field.into(), why: why.into() }
    }
    /// The same refusal, with the field's path under `prefix`.
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = if self.field.is_empty() { prefix.to_string() } else { format!("{prefix}.{}", self.field) };
        self
    }
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.field, self.why)
    }
}

/// The outcome of a validation.
pub type Checked = std::result::Result<(), Invalid>;

/// `Ok` if `ok`, else `field` refused with the message `why()` (built only on failure).
pub fn check(ok: bool, field: &str, why: impl FnOnce() -> String) -> Checked {
    if ok { Ok(()) } else { Err(Invalid::new(field, why())) }
}

/// Whether `x` is finite and > 0.
pub fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}
