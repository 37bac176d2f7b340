//! CPU time of this process, for the benchmark and verification tables.

/// Clock ticks per second of /proc/self/stat (USER_HZ: 100 on Linux, whatever the kernel's HZ).
pub const USER_HZ: f64 = 100.0;

/// CPU seconds used so far by this process, all threads, user + system (fields 14 and 15 of
/// /proc/self/stat, in ticks of 1 / [`USER_HZ`] s, so a resolution of 10 ms); 0 where /proc is
/// not available.
pub fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    // the command name (field 2) is in parentheses and may contain spaces: split after it
    let Some(rest) = stat.rfind(')').map(|k| &stat[k + 1..]) else { return 0.0 };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // the fields after the name start at field 3 (the state)
    let tick = |k: usize| fields.get(k - 3).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(14) + tick(15)) / USER_HZ
}
