//! The worker pool: `--threads N` means N computing workers. The pool used to be entered once
//! around the scene threads, which parked one worker in `join`: `--threads 1` (or
//! `RAYON_NUM_THREADS=1`, or a one-CPU machine) then hung forever at 0% CPU.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs blastwave with `args` (and `env`) as a child, killing it after `limit`; returns the exit
/// code, or `None` if it had to be killed.
fn finishes_within(args: &[&str], env: &[(&str, &str)], limit: Duration) -> Option<i32> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_blastwave"));
    cmd.args(args).env("CI", "1").stdout(Stdio::null()).stderr(Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("start blastwave");
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait for blastwave") {
            return status.code();
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Generous: each run below takes well under a second.
const LIMIT: Duration = Duration::from_secs(120);

#[test]
fn one_thread_finishes() {
    let run = ["run", "square-2d", "--headless", "--quiet", "--max-steps", "5", "--threads", "1"];
    assert_eq!(finishes_within(&run, &[], LIMIT), Some(0), "run --threads 1 hung or failed");
}

#[test]
fn one_thread_compare_finishes() {
    let cmp =
        ["compare", "square-2d", "square-2d-dense", "--headless", "--quiet", "--max-steps", "5", "--threads", "1"];
    assert_eq!(finishes_within(&cmp, &[], LIMIT), Some(0), "compare --threads 1 hung or failed");
}

#[test]
fn rayon_num_threads_1_finishes() {
    let run = ["run", "square-2d", "--headless", "--quiet", "--max-steps", "5"];
    assert_eq!(finishes_within(&run, &[("RAYON_NUM_THREADS", "1")], LIMIT), Some(0));
}
