//! blastwave: explosions by smoothed particle hydrodynamics (SPH) in 1, 2 and 3 dimensions,
//! streamed live to the Rerun viewer.
//!
//! The physics ([`kernel`], [`physics`]) is kept apart from the machinery ([`neighbours`],
//! [`smoothing`], [`solver`], `record` with the feature `rerun`). A scene ([`scene::Scene`])
//! names its physics and scheme, and the solver runs only those terms, monomorphised over the
//! dimension, the kernel and the scheme. ARCHITECTURE.md (at the top of the repository) is the map.
//!
//! ```no_run
//! use blastwave::{scene::presets, solver::{build, RunOptions}};
//! let scene = presets::preset("gas-ball-2d").expect("a preset");
//! let mut sim = build(&scene, &RunOptions::default())?;
//! blastwave::driver::run_to_end(sim.as_mut())?;
//! println!("front radius {}", sim.diagnostics().front_radius);
//! # Ok::<(), blastwave::error::Error>(())
//! ```

pub mod analysis;
pub mod bench;
pub mod checkpoint;
pub mod codec;
pub mod cputime;
pub mod diagnostics;
pub mod distributed;
pub mod domain;
pub mod driver;
pub mod error;
pub mod exact;
pub mod frame;
pub mod interrupt;
pub mod kernel;
pub mod neighbours;
pub mod outputs;
pub mod particles;
pub mod physics;
pub mod progress;
#[cfg(feature = "rerun")]
pub mod record;
pub mod reference;
pub mod scene;
pub mod smoothing;
pub mod snapshot;
pub mod solver;
pub mod space;
pub mod verify;

pub use error::{Error, Result};
pub use scene::Scene;
pub use solver::{RunOptions, Sim, build};
