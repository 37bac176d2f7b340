//! CPU time of this process and of one thread, for the benchmark, verification and comparison
//! tables.

/// Clock ticks per second of /proc/self/stat (USER_HZ: 100 on Linux, whatever the kernel's HZ).
pub const USER_HZ: f64 = 100.0;

/// CPU seconds used so far by this process, all threads, user + system (fields 14 and 15 of
/// /proc/self/stat, in ticks of 1 / [`USER_HZ`] s, so a resolution of 10 ms); 0 where /proc is
/// not available.
pub fn process_cpu_seconds() -> f64 {
    cpu_seconds_of("/proc/self/stat")
}

/// CPU seconds used so far by the calling thread, user + system (the same fields of
/// /proc/thread-self/stat, Linux 3.17 and later; resolution 10 ms); 0 where it is not available.
pub fn thread_cpu_seconds() -> f64 {
    cpu_seconds_of("/proc/thread-self/stat")
}

/// utime + stime of a /proc `stat` file, in seconds.
fn cpu_seconds_of(path: &str) -> f64 {
    let Ok(stat) = std::fs::read_to_string(path) else { return 0.0 };
    // the command name (field 2) is in parentheses and may contain spaces: split after it
    let Some(rest) = stat.rfind(')').map(|k| &stat[k + 1..]) else { return 0.0 };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // the fields after the name start at field 3 (the state)
    let tick = |k: usize| fields.get(k - 3).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(14) + tick(15)) / USER_HZ
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_busy_thread_counts_its_own_time_only() {
        let spin = |secs: f64| {
            let t0 = thread_cpu_seconds();
            let start = std::time::Instant::now();
            let mut x = 1.0f64;
            while start.elapsed().as_secs_f64() < secs {
                x = (x * 1.000_000_1).sin() + 1.0;
            }
            (thread_cpu_seconds() - t0, x)
        };
        let (mine, _) = spin(0.3);
        // scheduled out on a loaded machine, a thread gets less than its wall time, never more
        assert!(mine > 0.05 && mine < 0.35, "{mine}");
        let idle0 = thread_cpu_seconds();
        std::thread::sleep(std::time::Duration::from_millis(200));
        assert!(thread_cpu_seconds() - idle0 < 0.05);
        assert!(process_cpu_seconds() >= mine);
    }
}
