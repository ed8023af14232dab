//! What the machine's memory is: the `MemAvailable` and `MemTotal` lines of Linux's
//! `/proc/meminfo`, `None` where that file or line is missing (another system, a sandbox).
//! The assembly refuses a scene whose operators would not fit the available memory; the
//! bandwidth report names the total.

/// Bytes the machine can give now (`MemAvailable`).
pub fn available_memory() -> Option<u64> {
    meminfo("MemAvailable:")
}

/// Bytes of the machine's memory (`MemTotal`).
pub fn total_memory() -> Option<u64> {
    meminfo("MemTotal:")
}

/// The value of the `/proc/meminfo` line starting with `key`, in bytes (the file gives kB).
fn meminfo(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse(&text, key)
}

fn parse(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_kilobytes_of_a_line() {
        let text = "MemTotal:       24576000 kB\nMemFree:  100 kB\nMemAvailable:   12288000 kB\n";
        assert_eq!(parse(text, "MemAvailable:"), Some(12288000 * 1024));
        assert_eq!(parse(text, "MemTotal:"), Some(24576000 * 1024));
        assert_eq!(parse(text, "SwapTotal:"), None);
        assert_eq!(parse("MemAvailable: many kB", "MemAvailable:"), None);
    }
}
