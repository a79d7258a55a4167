//! The machine's CPU time by state over a span (Linux `/proc/stat`, through
//! the procfs crate), to tell a slow run from a slow machine: on a virtual
//! machine, time the hypervisor gave to other guests shows as steal, and a
//! run that suffered it took longer by wall clock than its work needs.

/// Shares of all CPU time over a span (all CPUs), in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HostShare {
    /// user + nice + system + irq + softirq.
    pub busy: f64,
    /// Time the hypervisor ran something else while a CPU wanted to run.
    pub steal: f64,
}

/// One reading of the counters, in ticks.
#[derive(Debug, Clone, Copy)]
pub struct Reading {
    busy: u64,
    steal: u64,
    total: u64,
}

/// The counters now; `None` where they cannot be read (not Linux, no /proc).
pub fn read() -> Option<Reading> {
    #[cfg(target_os = "linux")]
    {
        use procfs::CurrentSI;
        let t = procfs::KernelStats::current().ok()?.total;
        let (irq, soft, steal, iowait) = (t.irq.unwrap_or(0), t.softirq.unwrap_or(0), t.steal.unwrap_or(0), t.iowait.unwrap_or(0));
        let busy = t.user + t.nice + t.system + irq + soft;
        Some(Reading { busy, steal, total: busy + steal + t.idle + iowait })
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// The shares between two readings; `None` if no tick passed.
pub fn share(a: &Reading, b: &Reading) -> Option<HostShare> {
    let total = b.total.checked_sub(a.total)?;
    if total == 0 {
        return None;
    }
    let d = |x: u64, y: u64| y.saturating_sub(x) as f64 / total as f64;
    Some(HostShare { busy: d(a.busy, b.busy), steal: d(a.steal, b.steal) })
}

/// CPU time the calling thread has run so far, s (Linux
/// `/proc/thread-self/schedstat`); `None` where it cannot be read.
pub fn thread_cpu_seconds() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        use procfs::FromRead;
        let s = procfs::process::Schedstat::from_file("/proc/thread-self/schedstat").ok()?;
        Some(s.sum_exec_runtime as f64 * 1e-9)
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// CPU time this process's threads (not its children) have run so far, s
/// (`/proc/self/stat`, in clock ticks); `None` where it cannot be read.
pub fn process_cpu_seconds() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        let s = procfs::process::Process::myself().ok()?.stat().ok()?;
        Some((s.utime + s.stime) as f64 / procfs::ticks_per_second() as f64)
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_of_a_span() {
        let a = Reading { busy: 100, steal: 10, total: 1000 };
        let b = Reading { busy: 250, steal: 60, total: 1200 };
        assert_eq!(share(&a, &b), Some(HostShare { busy: 0.75, steal: 0.25 }));
        assert_eq!(share(&a, &a), None);
        assert_eq!(share(&b, &a), None);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn reads_this_machine() {
        let a = read().expect("/proc/stat");
        std::thread::sleep(std::time::Duration::from_millis(50));
        let b = read().unwrap();
        assert!(b.total >= a.total && b.busy >= a.busy && b.steal >= a.steal);
        if let Some(s) = share(&a, &b) {
            assert!((0.0..=1.0).contains(&s.busy) && (0.0..=1.0).contains(&s.steal) && s.busy + s.steal <= 1.0 + 1e-12);
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn counts_the_cpu_time_of_this_thread_and_process() {
        let (t0, p0) = (thread_cpu_seconds().expect("schedstat"), process_cpu_seconds().expect("stat"));
        // Spin until this thread has run 0.1 s (however busy the machine),
        // checking that its count never runs backwards.
        let start = std::time::Instant::now();
        let (mut x, mut last) = (1u64, t0);
        while last - t0 < 0.1 {
            assert!(start.elapsed().as_secs_f64() < 20.0, "the thread's CPU time does not advance: {t0} -> {last}");
            for _ in 0..10_000 {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
            }
            let t = thread_cpu_seconds().unwrap();
            assert!(t >= last);
            last = t;
        }
        // The thread ran no longer than the wall time it had.
        assert!(last - t0 <= start.elapsed().as_secs_f64() + 1e-3);
        // The process holds the thread's time (to two 10 ms clock ticks).
        let p1 = process_cpu_seconds().unwrap();
        assert!(p1 - p0 >= 0.1 - 0.02, "process {p0} -> {p1}");
    }
}
