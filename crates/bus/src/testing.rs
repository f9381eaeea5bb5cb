//! Test helpers: topics for the bus's own tests and benchmarks (`test/*`) and the peer process
//! they talk to (`robotx-bus-peer`), never recorded; core pinning for benchmarks; the counting
//! allocator of the no-allocation tests; a scripted publisher for system tests.

use iceoryx2::prelude::ZeroCopySend;
use robotx_msgs::{SliceTopic, Topic};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A 16-byte probe: sequence number and checksum of the payload (the send time travels in the
/// bus envelope).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
pub struct Probe {
    /// Sequence number.
    pub seq: u64,
    /// FNV-1a of the payload bytes.
    pub checksum: u64,
}

/// 1-byte elements, for raw byte payloads.
pub type Byte = u8;

/// Parent to peer, fixed-size.
#[derive(Debug)]
pub struct PingFixed;
impl Topic for PingFixed {
    const NAME: &'static str = "test/ping_fixed";
    const DEPTH: usize = 64;
    const WRITER: &'static str = "test";
    type Msg = Probe;
}

/// Peer to parent, fixed-size.
#[derive(Debug)]
pub struct PongFixed;
impl Topic for PongFixed {
    const NAME: &'static str = "test/pong_fixed";
    const DEPTH: usize = 64;
    const WRITER: &'static str = "test peer";
    type Msg = Probe;
}

/// Parent to peer, a byte slice.
#[derive(Debug)]
pub struct PingSlice;
impl SliceTopic for PingSlice {
    const NAME: &'static str = "test/ping_slice";
    const DEPTH: usize = 4;
    const WRITER: &'static str = "test";
    type Meta = Probe;
    type Elem = Byte;
    const INITIAL_LEN: usize = 1 << 20;
}

/// Peer to parent, a byte slice.
#[derive(Debug)]
pub struct PongSlice;
impl SliceTopic for PongSlice {
    const NAME: &'static str = "test/pong_slice";
    const DEPTH: usize = 4;
    const WRITER: &'static str = "test peer";
    type Meta = Probe;
    type Elem = Byte;
    const INITIAL_LEN: usize = 1 << 20;
}

/// FNV-1a 64 of `b`: cheap, good enough to catch a corrupted or stale buffer.
pub fn fnv1a(b: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &x in b {
        h ^= x as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// A deterministic test pattern of `len` bytes for sequence `seq`.
pub fn pattern(seq: u64) -> impl Fn(usize) -> u8 {
    move |i| ((i as u64).wrapping_mul(2_654_435_761) ^ seq.wrapping_mul(0x9E37_79B9)) as u8
}

/// Raw iceoryx2 service names used by the latency benchmark's baseline.
pub mod raw {
    /// 16-byte pings.
    pub const PING16: &str = "raw/ping16";
    /// Byte-slice pings.
    pub const PING_SLICE: &str = "raw/ping_slice";
    /// 16-byte pongs.
    pub const PONG: &str = "raw/pong";
}

/// Pins the calling thread (and the threads it starts later) to CPU 0, so a benchmark measures
/// "on one core".
pub fn pin_to_one_core() {
    // SAFETY: a zeroed cpu_set_t with one bit set, for this thread.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        libc::CPU_SET(0, &mut set);
        libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}

/// A global allocator that counts allocations (`alloc`, `alloc_zeroed` and `realloc`; frees
/// are not counted), for the tests that a steady-state step allocates nothing. A test binary
/// installs it with `#[global_allocator] static A: CountingAlloc = CountingAlloc::new();` and
/// compares [`CountingAlloc::allocations`] before and after, on the thread that runs the step.
/// The count is that thread's: the test harness's own thread allocates now and then while a
/// test runs (more so on a loaded machine), and a process-wide count failed a no-allocation
/// test that way. [`CountingAlloc::allocations_all`] is the process-wide count.
pub struct CountingAlloc {
    count: std::sync::atomic::AtomicUsize,
}

std::thread_local! {
    // A const-initialised `Cell` needs no lazy set-up and no destructor, so reading it inside
    // the allocator allocates nothing and cannot recurse.
    static THIS_THREAD: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

impl CountingAlloc {
    /// A counter at zero.
    pub const fn new() -> Self {
        Self { count: std::sync::atomic::AtomicUsize::new(0) }
    }

    /// Allocations so far on the calling thread.
    pub fn allocations(&self) -> usize {
        THIS_THREAD.with(|c| c.get())
    }

    /// Allocations so far on every thread.
    pub fn allocations_all(&self) -> usize {
        self.count.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn count_one(&self) {
        self.count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // During thread teardown the slot may be gone; the process-wide count still has it.
        let _ = THIS_THREAD.try_with(|c| c.set(c.get() + 1));
    }
}

impl Default for CountingAlloc {
    fn default() -> Self {
        Self::new()
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl std::alloc::GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        self.count_one();
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { std::alloc::System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        // SAFETY: as above.
        unsafe { std::alloc::System.dealloc(p, l) }
    }
    unsafe fn alloc_zeroed(&self, l: std::alloc::Layout) -> *mut u8 {
        self.count_one();
        // SAFETY: as above.
        unsafe { std::alloc::System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
        self.count_one();
        // SAFETY: as above.
        unsafe { std::alloc::System.realloc(p, l, n) }
    }
}

/// A node that publishes what a script gives, every `period`: commands, e-stops and other
/// inputs of a system under test, from a function of simulated time.
pub struct Script<T: Topic> {
    name: &'static str,
    period: std::time::Duration,
    script: Box<dyn FnMut(robotx_msgs::Stamp) -> Option<T::Msg> + Send>,
    out: Option<crate::Output<T>>,
}

impl<T: Topic> Script<T> {
    /// Publishes `script(now)` on `T` every `period` when it is `Some`.
    pub fn new(
        name: &'static str,
        period: std::time::Duration,
        script: impl FnMut(robotx_msgs::Stamp) -> Option<T::Msg> + Send + 'static,
    ) -> Self {
        Self { name, period, script: Box::new(script), out: None }
    }
}

impl<T: Topic> crate::Node for Script<T> {
    fn name(&self) -> &str {
        self.name
    }

    fn setup(&mut self, s: &mut crate::Setup<'_>) -> Result<(), crate::BusError> {
        self.out = Some(s.publish::<T>()?);
        s.period(self.period);
        Ok(())
    }

    fn tick(&mut self, ctx: &mut crate::Context<'_>) -> Result<(), crate::NodeError> {
        let out = self.out.ok_or("script not set up")?;
        if let Some(m) = (self.script)(ctx.now()) {
            ctx.publish(&out, &m);
        }
        Ok(())
    }
}

/// A Python interpreter with the PyPI packages `packages` for tests that check our files with
/// an independent reader (`mcap`): `ROBOTX_PYTHON` when set (CI makes one), else a venv made
/// once under `dir` (a test's `CARGO_TARGET_TMPDIR`) with `python3 -m venv` and `pip install`,
/// shared by every test and test process (the first to come makes it; the others wait).
pub fn python_with(dir: &std::path::Path, packages: &[&str]) -> Result<std::path::PathBuf, String> {
    use std::process::Command;
    if let Ok(p) = std::env::var("ROBOTX_PYTHON") {
        return Ok(p.into());
    }
    let venv = dir.join(format!("py-{}", packages.join("-")));
    let python = venv.join("bin/python");
    let ready = venv.join(".ready");
    let lock = dir.join(format!("py-{}.lock", packages.join("-")));
    std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(600);
    loop {
        if ready.exists() {
            return Ok(python);
        }
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&lock) {
            Ok(_) => break,
            Err(_) if std::time::Instant::now() < deadline => std::thread::sleep(std::time::Duration::from_millis(200)),
            Err(e) => return Err(format!("waiting for another test to make the venv ({}): {e}", lock.display())),
        }
    }
    // This process makes it.
    let made = (|| {
        let run = |c: &mut Command| -> Result<(), String> {
            let out = c.output().map_err(|e| format!("{c:?}: {e}"))?;
            if out.status.success() {
                Ok(())
            } else {
                Err(format!("{c:?} failed:\n{}", String::from_utf8_lossy(&out.stderr)))
            }
        };
        if !python.exists() {
            run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
        }
        run(Command::new(&python).args(["-m", "pip", "install", "-q", "--disable-pip-version-check"]).args(packages))?;
        std::fs::write(&ready, b"").map_err(|e| format!("{}: {e}", ready.display()))
    })();
    let _ = std::fs::remove_file(&lock);
    made.map(|_| python)
}
