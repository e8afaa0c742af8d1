//! Memory estimates checked before anything is allocated: a scene that does not fit the
//! host's available memory is refused with both numbers and the largest size that fits.

/// Host memory available for new allocations [bytes]: `MemAvailable` of `/proc/meminfo`
/// (Linux); `None` where it cannot be read (the check is then skipped).
pub fn available_host_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// `Err` naming `key`, the need and the available memory when `count` items of
/// `bytes_per_item` bytes (`item`: "grains", "nodes") do not fit the host's available
/// memory.
pub fn check_host(key: &str, count: u64, bytes_per_item: u64, item: &str) -> std::result::Result<(), String> {
    let Some(available) = available_host_bytes() else { return Ok(()) };
    let need = count.saturating_mul(bytes_per_item);
    if need <= available {
        return Ok(());
    }
    Err(format!(
        "key `{key}`: {count} {item} need about {:.1} GiB of host memory ({bytes_per_item} B per {}), more than the {:.1} GiB available: at most about {} {item} fit",
        need as f64 / GIB,
        item.trim_end_matches('s'),
        available as f64 / GIB,
        available / bytes_per_item.max(1)
    ))
}

/// The `check` line on host memory: what `count` items of `bytes_per_item` need against
/// what is available now, and the largest count that fits.
pub fn host_fit_line(count: u64, bytes_per_item: u64, item: &str) -> String {
    let need = count.saturating_mul(bytes_per_item);
    match available_host_bytes() {
        Some(avail) => format!(
            "host memory: {:.2} GiB for {count} {item} ({bytes_per_item} B each) of {:.1} GiB available: {}; the largest that fits: about {} {item}",
            need as f64 / GIB,
            avail as f64 / GIB,
            if need <= avail { "fits" } else { "does NOT fit" },
            avail / bytes_per_item.max(1)
        ),
        None => format!("host memory: {:.2} GiB for {count} {item} ({bytes_per_item} B each); the available memory cannot be read here", need as f64 / GIB),
    }
}

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
