//! Memory bounds checked before memory is taken: the memory this process can still take and
//! a check that refuses, with the figure and what would fit, an allocation that cannot fit in
//! it (a 32768 x 32768 film, a cache of billions of voxels), instead of dying in the allocator.
//!
//! What "can still take" means (Linux; elsewhere nothing is known and nothing is refused): the
//! smaller of the machine's `MemAvailable` (`/proc/meminfo`) and, when the process runs under
//! an address-space cap (`ulimit -v`, `RLIMIT_AS`, read from `/proc/self/limits`), the cap
//! less the address space already mapped (`VmSize` of `/proc/self/status`). Under such a cap
//! an allocation past it fails however much memory the machine has, so both bound it.

use thiserror::Error;

/// An allocation refused because its estimate exceeds the memory available.
#[derive(Debug, Error)]
#[error(
    "{what} needs about {:.1} GiB of memory but {:.1} GiB are available; {advice}",
    gib(*needed),
    gib(*available)
)]
pub struct NotEnoughMemory {
    /// What would have been allocated, e.g. "a 32768 x 32768 render".
    pub what: String,
    /// Its estimate, bytes.
    pub needed: u64,
    /// The memory available, bytes ([`available_bytes`]).
    pub available: u64,
    /// What would fit instead, e.g. "at most about 8000 x 8000 pixels would fit".
    pub advice: String,
}

/// Bytes of memory this process can still take (see the module doc), or `None` where it
/// cannot be known (then nothing is refused).
pub fn available_bytes() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let machine = read("/proc/meminfo").and_then(|t| mem_available(&t));
    let capped = match (read("/proc/self/limits"), read("/proc/self/status")) {
        (Some(limits), Some(status)) => address_space_left(&limits, &status),
        _ => None,
    };
    machine.into_iter().chain(capped).min()
}

/// `MemAvailable` of a `/proc/meminfo` text, bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    kib_field(meminfo, "MemAvailable:")
}

/// The address space left under the soft `Max address space` limit of a `/proc/self/limits`
/// text, given the `VmSize` of a `/proc/self/status` text; `None` when unlimited.
fn address_space_left(limits: &str, status: &str) -> Option<u64> {
    let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
    let soft: u64 = line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    let mapped = kib_field(status, "VmSize:")?;
    Some(soft.saturating_sub(mapped))
}

/// The value of a `NAME:  1234 kB` line, bytes.
fn kib_field(text: &str, name: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(name))?;
    let kib: u64 = line[name.len()..].split_whitespace().next()?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `n` bytes in GiB, for messages.
pub fn gib(n: u64) -> f64 {
    n as f64 / (1u64 << 30) as f64
}

/// Refuses `what`, estimated at `bytes`, when it exceeds the memory available now; `fit`
/// turns the fraction of the estimate that would fit (in (0, 1)) into advice such as "at most
/// 8000 x 8000 pixels".
pub fn ensure_fits(what: &str, bytes: u64, fit: impl Fn(f64) -> String) -> Result<(), NotEnoughMemory> {
    check_against(what, bytes, available_bytes(), fit)
}

/// [`ensure_fits`] against a given amount of available memory (`None`: no bound).
pub fn check_against(
    what: &str,
    bytes: u64,
    available: Option<u64>,
    fit: impl Fn(f64) -> String,
) -> Result<(), NotEnoughMemory> {
    let Some(avail) = available else { return Ok(()) };
    if bytes <= avail {
        return Ok(());
    }
    Err(NotEnoughMemory {
        what: what.to_string(),
        needed: bytes,
        available: avail,
        advice: fit(avail as f64 / bytes as f64),
    })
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

    #[test]
    fn an_address_space_cap_bounds_what_is_available() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max processes             512                  512                  processes \n\
                      Max address space         4294967296           unlimited            bytes     \n";
        let status = "Name:\ttranslucent\nVmPeak:\t  999999 kB\nVmSize:\t  1048576 kB\n";
        assert_eq!(address_space_left(limits, status), Some(3 << 30));
        let unlimited = limits.replace("4294967296  ", "unlimited   ");
        assert_eq!(address_space_left(&unlimited, status), None);
        // Mapped past the cap (possible when it was lowered later): nothing is left.
        let big = status.replace("1048576", "8388608");
        assert_eq!(address_space_left(limits, &big), Some(0));
        assert_eq!(
            mem_available("MemTotal: 100 kB\nMemAvailable:   2048 kB\n"),
            Some(2 << 20)
        );
    }
}
