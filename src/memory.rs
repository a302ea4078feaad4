//! Memory bounds checked before memory is taken: the machine's available memory and a check
//! that refuses, with the figure and what would fit, an allocation that cannot fit in it
//! (a 32768 x 32768 film, a cache of billions of voxels), instead of dying in the allocator.

/// Bytes of memory this process can still take: `MemAvailable` of `/proc/meminfo` (Linux),
/// or `None` where it cannot be known (then nothing is refused).
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `n` bytes in GiB, for messages.
pub fn gib(n: u64) -> f64 {
    n as f64 / (1u64 << 30) as f64
}

/// Refuses `what`, estimated at `bytes`, when it exceeds the memory available now; `fit`
/// turns the fraction of the estimate that would fit (in (0, 1)) into advice such as "at most
/// 8000 x 8000 pixels".
pub fn ensure_fits(what: &str, bytes: u64, fit: impl Fn(f64) -> String) -> anyhow::Result<()> {
    check_against(what, bytes, available_bytes(), fit)
}

/// [`ensure_fits`] against a given amount of available memory (`None`: no bound).
pub fn check_against(
    what: &str,
    bytes: u64,
    available: Option<u64>,
    fit: impl Fn(f64) -> String,
) -> anyhow::Result<()> {
    let Some(avail) = available else { return Ok(()) };
    if bytes <= avail {
        return Ok(());
    }
    anyhow::bail!(
        "{what} needs about {:.1} GiB of memory but {:.1} GiB are available; {}",
        gib(bytes),
        gib(avail),
        fit(avail as f64 / bytes as f64)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_with_the_figure_and_what_fits() {
        assert!(check_against("x", 10, Some(10), |_| String::new()).is_ok());
        assert!(check_against("x", u64::MAX, None, |_| String::new()).is_ok());
        let e = check_against("the film", 8 << 30, Some(2 << 30), |f| format!("fits {f}"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("8.0 GiB") && e.contains("2.0 GiB") && e.contains("fits 0.25"),
            "{e}"
        );
        assert!(available_bytes().is_none_or(|b| b > 0));
    }
}
