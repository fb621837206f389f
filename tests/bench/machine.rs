//! The machine a benchmark ran on, shared by the bench targets (`#[path]`-included).

/// The CPU's model name and the number of logical cores, from /proc/cpuinfo.
pub fn cpu() -> (String, usize) {
    let text = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let name = text
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map_or("unknown CPU".to_string(), |s| s.trim().to_string());
    let cores = text.lines().filter(|l| l.starts_with("processor")).count();
    (name, cores)
}
