//! One scene over several MPI ranks (the feature `mpi`, issue 15): `mpirun -n 2`, `-n 3` and
//! `-n 4` give byte-identical snapshots to one process, for global and individual stepping, free
//! and periodic, in 2D and 3D, and a checkpoint written on 2 ranks resumes on 3 bit for bit; the
//! lead alone prints and writes; bad input ends every rank with exit 2 and a numerical failure
//! with exit 3, each with one message; a rank killed mid-run ends the job within seconds; what is
//! not distributed is refused. Needs `mpirun` on the PATH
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
    same_bits_on(tag, args, &[2, 3]);
}

/// The snapshot of `args` alone and on each of `ranks`, which must be the same bytes.
#[track_caller]
fn same_bits_on(tag: &str, args: &[&str], ranks: &[usize]) {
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
    for &ranks in ranks {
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
    same_bits_on("sedov-3d", &["run", "sedov-3d", "--particles", "5832", "--max-steps", "12"], &[2, 3, 4]);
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
    same_bits_on("cloud-3d", &["run", "cloud-3d", "--particles", "2000", "--max-steps", "10"], &[2, 3, 4]);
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

#[test]
fn a_checkpoint_written_on_2_ranks_resumes_on_3_bitwise() {
    let (straight, resumed, ckpt) = (common::tmp("straight.csv"), common::tmp("resumed.csv"), common::tmp("run.ckpt"));
    let p = |p: &PathBuf| p.to_str().expect("path").to_string();
    let base = ["run", "sedov-3d", "--particles", "5832", "--headless"];
    let o = alone(&[&base[..], &["--max-steps", "16", "--snapshot", &p(&straight)]].concat());
    assert!(o.status.success(), "alone: {}", stderr(&o));
    let o =
        mpirun(2, &[&base[..], &["--max-steps", "8", "--checkpoint", &p(&ckpt), "--checkpoint-every", "3"]].concat());
    let err = stderr(&o);
    assert!(o.status.success(), "2 ranks: {err}");
    assert_eq!(err.matches("checkpoint written to").count(), 1, "the lead alone writes it: {err}");
    let o = mpirun(3, &["resume", &p(&ckpt), "--headless", "--max-steps", "16", "--snapshot", &p(&resumed)]);
    assert!(o.status.success(), "resumed on 3 ranks: {}", stderr(&o));
    let (a, b) = (std::fs::read(&straight).expect("straight"), std::fs::read(&resumed).expect("resumed"));
    assert!(a == b, "16 steps alone differ from 8 on 2 ranks + 8 resumed on 3");
}

#[test]
fn bad_input_is_refused_on_every_rank_with_exit_2_and_one_message() {
    for args in [
        &["run", "no-such-scene", "--headless"][..],
        &["run", "sedov-2d", "--headless", "--set", "physics.eos.gamma=-1"][..],
        &["run", "sedov-2d", "--headless", "--particles", "0"][..],
    ] {
        let o = mpirun(2, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let messages = err.lines().filter(|l| l.starts_with("error: ") || l.starts_with("rank ")).count();
        assert_eq!(messages, 1, "{args:?}: one message, from the lead: {err}");
    }
}

/// The pid of the process of the job tagged `tag` whose MPI rank is `rank`, if it is running
/// (Open MPI hands its launcher's environment, with the tag, to the ranks it starts).
fn rank_pid(tag: &str, rank: usize) -> Option<u32> {
    let (want_tag, want_rank) = (format!("BLASTWAVE_TEST_JOB={tag}"), format!("OMPI_COMM_WORLD_RANK={rank}"));
    for entry in std::fs::read_dir("/proc").ok()?.flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        let Ok(env) = std::fs::read(entry.path().join("environ")) else { continue };
        let vars: Vec<&[u8]> = env.split(|&b| b == 0).collect();
        if vars.contains(&want_tag.as_bytes()) && vars.contains(&want_rank.as_bytes()) {
            return Some(pid);
        }
    }
    None
}

#[test]
fn a_rank_killed_mid_run_ends_the_job_within_seconds() {
    let tag = format!("killed-{}", std::process::id());
    let mut cmd = Command::new("mpirun");
    cmd.args(["--allow-run-as-root", "--oversubscribe", "-n", "2"])
        .arg(env!("CARGO_BIN_EXE_blastwave"))
        .args(["run", "sedov-3d", "--headless", "--threads", "1"])
        .env("CI", "1")
        .env("BLASTWAVE_TEST_JOB", &tag)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    let mut job = cmd.spawn().expect("start mpirun");
    // rank 1 is found once it runs; give the job a moment more to be inside its steps
    let started = Instant::now();
    let victim = loop {
        if let Some(pid) = rank_pid(&tag, 1) {
            break pid;
        }
        assert!(job.try_wait().expect("wait").is_none(), "the job ended before rank 1 was seen");
        assert!(started.elapsed() < LIMIT, "rank 1 never started");
        std::thread::sleep(Duration::from_millis(20));
    };
    std::thread::sleep(Duration::from_secs(3));
    assert!(job.try_wait().expect("wait").is_none(), "the job ended by itself within 3 s");
    let killed = Command::new("kill").args(["-KILL", &victim.to_string()]).status().expect("kill");
    assert!(killed.success(), "kill -KILL {victim}");
    let since = Instant::now();
    let status = loop {
        if let Some(status) = job.try_wait().expect("wait") {
            break status;
        }
        if since.elapsed() > Duration::from_secs(60) {
            let _ = job.kill();
            panic!("the job still runs 60 s after rank 1 was killed");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let waited = since.elapsed();
    assert!(!status.success(), "the job must fail when a rank is killed");
    assert!(waited < Duration::from_secs(20), "the job took {waited:?} to end after rank 1 was killed");
    assert!(rank_pid(&tag, 0).is_none(), "rank 0 outlived the job");
}
