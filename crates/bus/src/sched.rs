//! CPU affinity and SCHED_FIFO for a Realtime node's own thread (`[nodes.NAME] cpus`,
//! `rt_priority`).
//!
//! Best effort by design: a boat without `CAP_SYS_NICE`, a container with fewer CPUs, or a
//! laptop checking the config must still run the stack, so each refusal is a warning and a
//! count, never a failure.

use crate::exec_config::Sched;

/// Applies `sched` to the calling thread; returns how many settings the OS refused.
#[cfg(target_os = "linux")]
pub(crate) fn apply(node: &str, sched: &Sched) -> u64 {
    let mut refused = 0;
    if let Some(cpus) = &sched.cpus {
        refused += u64::from(!affinity(node, cpus));
    }
    if let Some(p) = sched.rt_priority {
        let param = libc::sched_param { sched_priority: p };
        // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
            let e = std::io::Error::last_os_error();
            tracing::warn!(node, rt_priority = p, error = %e,
                "the OS refused SCHED_FIFO (needs CAP_SYS_NICE or RLIMIT_RTPRIO); the node runs with the default policy");
            refused += 1;
        } else {
            tracing::info!(node, rt_priority = p, "node thread on SCHED_FIFO");
        }
    }
    refused
}

/// Pins the calling thread to `cpus`; false (and a warning) when any is refused.
#[cfg(target_os = "linux")]
fn affinity(node: &str, cpus: &[usize]) -> bool {
    let setsize = libc::CPU_SETSIZE as usize;
    // SAFETY: cpu_set_t is plain bits; zeroed is the empty set.
    let mut allowed: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `allowed` is a valid cpu_set_t of the size passed; pid 0 is the calling thread.
    let have_allowed = unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut allowed) } == 0;
    // The kernel silently drops CPUs that are not there from a mask that has others, so the
    // missing ones are named here, against what this thread may use now.
    let missing: Vec<usize> = cpus
        .iter()
        .copied()
        // SAFETY: `c` is checked against the set's size first.
        .filter(|&c| c >= setsize || (have_allowed && !unsafe { libc::CPU_ISSET(c, &allowed) }))
        .collect();
    let usable: Vec<usize> = cpus.iter().copied().filter(|c| !missing.contains(c)).collect();
    if usable.is_empty() {
        tracing::warn!(
            node,
            ?cpus,
            "none of the node's cpus is available to this process (offline, not on this machine, or outside its cgroup/taskset); the node keeps the default affinity"
        );
        return false;
    }
    // SAFETY: as above.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &c in &usable {
        // SAFETY: `c < CPU_SETSIZE`, so the bit is inside the set.
        unsafe { libc::CPU_SET(c, &mut set) };
    }
    // SAFETY: `set` is a valid cpu_set_t of the size passed; pid 0 is the calling thread.
    if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) } != 0 {
        let e = std::io::Error::last_os_error();
        tracing::warn!(node, ?cpus, error = %e, "the OS refused the node's cpus; the node keeps the default affinity");
        return false;
    }
    if missing.is_empty() {
        tracing::info!(node, ?cpus, "node thread pinned");
        true
    } else {
        tracing::warn!(node, ?cpus, ?missing, pinned = ?usable,
            "some of the node's cpus are not available to this process; pinned to the others");
        false
    }
}

/// Not Linux: neither setting exists; each one asked for is refused.
#[cfg(not(target_os = "linux"))]
pub(crate) fn apply(node: &str, sched: &Sched) -> u64 {
    let n = u64::from(sched.cpus.is_some()) + u64::from(sched.rt_priority.is_some());
    if n > 0 {
        tracing::warn!(node, "cpus and rt_priority are only applied on Linux; ignored");
    }
    n
}
