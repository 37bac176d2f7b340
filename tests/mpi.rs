//! One scene over several MPI ranks (the feature `mpi`, issue 15): `mpirun -n 2` and `-n 3`
//! give byte-identical snapshots to one process, for global and individual stepping, free and
//! periodic, in 2D and 3D; the lead alone prints and writes; a numerical failure ends every rank
//! with exit 3 and one message; what is not distributed is refused. Needs `mpirun` on the PATH
//! (Debian's openmpi-bin); `.ci/run` installs it and runs these with
//! `cargo test --profile mpi-test --no-default-features --features mpi --test suite mpi::`.
#![cfg(feature = "mpi")]

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{self, stderr};

/// Generous: each run below takes a few seconds on one core.
const LIMIT: Duration = Duration::from_secs(300);

/// Runs `cmd`, killing it after [`LIMIT`] (a rank waiting for another that has gone would
/// otherwise hang the test).
fn run_limited(mut cmd: Command) -> Output {
    cmd.env("CI", "1").stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("start");
    let started = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if started.elapsed() > LIMIT {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!("killed after {LIMIT:?}: {}", String::from_utf8_lossy(&out.stderr));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// blastwave with `args` on `ranks` MPI ranks (one thread each, as two ranks share two cores).
fn mpirun(ranks: usize, args: &[&str]) -> Output {
    let mut cmd = Command::new("mpirun");
    cmd.args(["--allow-run-as-root", "--oversubscribe", "-n", &ranks.to_string()])
        .arg(env!("CARGO_BIN_EXE_blastwave"))
        .args(args)
        .args(["--threads", "1"])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1");
    run_limited(cmd)
}

/// blastwave with `args` in one process, without mpirun.
fn alone(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_blastwave"));
    cmd.args(args).args(["--threads", "1"]);
    run_limited(cmd)
}

/// The snapshot of `args` (a run) alone and on 2 and 3 ranks, which must be the same bytes.
#[track_caller]
fn same_bits(tag: &str, args: &[&str]) {
    let path = |k: usize| -> PathBuf { common::tmp(&format!("{tag}-{k}.csv")) };
    let with = |k: usize| {
        let p = path(k);
        let mut a: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        a.extend(["--headless".into(), "--snapshot".into(), p.to_str().expect("path").into()]);
        a
    };
    let one = with(1);
    let one: Vec<&str> = one.iter().map(String::as_str).collect();
    let o = alone(&one);
    assert!(o.status.success(), "{tag} alone: {}", stderr(&o));
    let want = std::fs::read(path(1)).expect("snapshot alone");
    for ranks in [2, 3] {
        let a = with(ranks);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = mpirun(ranks, &a);
        let err = stderr(&o);
        assert!(o.status.success(), "{tag} on {ranks} ranks: {err}");
        assert!(err.contains(&format!("{ranks} ranks: ")), "{tag}: the lead reports the cut: {err}");
        assert_eq!(err.matches("snapshot written to").count(), 1, "{tag}: one rank writes: {err}");
        let got = std::fs::read(path(ranks)).expect("snapshot of the ranks");
        assert!(got == want, "{tag}: the snapshot on {ranks} ranks differs from one process's");
    }
}

#[test]
fn individual_steps_in_2d_give_the_bits_of_one_process() {
    same_bits("sedov-2d", &["run", "sedov-2d", "--particles", "1600", "--max-steps", "40"]);
}

#[test]
fn individual_steps_in_3d_give_the_bits_of_one_process() {
    same_bits("sedov-3d", &["run", "sedov-3d", "--particles", "4096", "--max-steps", "12"]);
}

#[test]
fn a_periodic_box_gives_the_bits_of_one_process() {
    same_bits(
        "sedov-2d-periodic",
        &["run", "sedov-2d", "--particles", "1600", "--max-steps", "30", "--set", "boundary.kind=periodic"],
    );
}

#[test]
fn global_steps_give_the_bits_of_one_process() {
    same_bits("cloud-3d", &["run", "cloud-3d", "--particles", "2000", "--max-steps", "10"]);
    same_bits("square-2d", &["run", "square-2d", "--max-steps", "20"]);
}

#[test]
fn a_numerical_failure_ends_every_rank_with_exit_3_and_one_message() {
    // dt ~ 1e-2 is below the floor of 1e-12 t_end when t_end = 1e13 (as tests/cli.rs)
    let o = mpirun(2, &["run", "square-2d", "--headless", "--t-end", "1e13"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(err.matches("numerical failure").count(), 1, "one message, from the lead: {err}");
    assert!(!err.contains("rank 1: "), "no rank but the lead speaks: {err}");
}

#[test]
fn what_is_not_distributed_is_refused_with_exit_2() {
    let o = mpirun(2, &["compare", "square-2d", "square-2d-dense", "--headless"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.matches("only `run` and `resume` are distributed").count(), 1, "{err}");
}
