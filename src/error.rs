//! The library's error type. Each kind maps to one exit code of the command line (DESIGN 7):
//! bad input 2, a run gone numerically wrong 3, interrupted 130.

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
    /// Stopped by Ctrl-C (exit 130).
    #[error("interrupted at step {step} (t = {time:.6e})")]
    Interrupted {
        /// Last completed step.
        step: u64,
        /// Simulation time.
        time: f64,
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
            Error::Numerical { .. } => 3,
            Error::Interrupted { .. } => 130,
            Error::Io { .. } => 1,
        }
    }
    /// Shorthand for an input error.
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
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
