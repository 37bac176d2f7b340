//! The integration tests, one module per file beside this one, built as one test binary: each
//! test binary re-instantiates and re-optimises the solver's generic loops (opt-level 2 shares no
//! generics across crates), so twenty-odd binaries cost CI most of its build time. Run one file's
//! tests with `cargo test --test suite growth::` (the module path is the file's name).

mod common;

mod checkpoint;
mod cli;
mod conservation;
mod determinism;
mod exact_tracking;
mod failures;
mod glass;
mod growth;
mod individual_steps;
mod modern_scheme;
mod mpi;
mod periodic;
mod proptest_scenes;
mod recording_cli;
mod recording_decode;
mod scaling;
mod scenes;
mod setups;
mod stress;
mod units;
mod verify;
mod worker_pool;
