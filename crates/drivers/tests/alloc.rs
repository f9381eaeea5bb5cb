//! No heap allocation per packet after warm-up: the hdl32 capture read, decoded and assembled
//! twice under a counting allocator; the second pass allocates nothing, with the assembler's own
//! buffer and writing into two caller buffers taking turns (as the bus node's loans do).

mod common;

use common::*;
use robotx_drivers::pcap::PcapReader;
use robotx_drivers::velodyne::{DATA_PORT, FrameAssembler, FrameConfig, POSITION_PORT, RotationBuffer, VelodyneModel};
use robotx_msgs::{LidarPoint, LidarScanMeta};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::Cursor;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Counting on this thread (the test harness's other threads are not counted).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting touches only an
// atomic and a const-initialised thread-local.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is System's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Rotation point counts of one pass, in a fixed array (the sink must not allocate either).
fn pass(reader: &mut PcapReader<Cursor<&[u8]>>, asm: &mut FrameAssembler, out: &mut [u32; 16]) -> usize {
    reader.rewind().unwrap();
    asm.reset();
    let mut n = 0;
    let mut sink = |m: &LidarScanMeta, p: &[LidarPoint]| {
        assert_eq!(m.points as usize, p.len());
        out[n] = m.points;
        n += 1;
    };
    let mut packets = 0;
    while let Some(d) = reader.next_udp().unwrap() {
        match d.dst.port() {
            DATA_PORT => {
                asm.push(d.payload, d.time, &mut sink).unwrap();
                packets += 1;
            }
            POSITION_PORT => {
                asm.push_position(d.payload).unwrap();
            }
            _ => {}
        }
    }
    asm.flush(&mut sink);
    assert_eq!(packets, 876);
    n
}

#[test]
fn the_second_pass_allocates_nothing() {
    let bytes = std::fs::read(capture(HDL32)).unwrap();
    let mut reader = PcapReader::new(Cursor::new(bytes.as_slice())).unwrap();
    let mut asm = FrameAssembler::new(FrameConfig::new(VelodyneModel::Hdl32e));
    let (mut first, mut second) = ([0u32; 16], [0u32; 16]);

    // Warm-up: the reader's record buffer grows to the largest record.
    let n1 = pass(&mut reader, &mut asm, &mut first);
    assert_eq!(&first[..n1], [43_908, 44_157, 44_150, 44_590, 44_541, 14_416]);

    // The counter works: an allocation on this thread is seen.
    COUNTING.with(|c| c.set(true));
    let probe = std::hint::black_box(vec![1u8; 3]);
    COUNTING.with(|c| c.set(false));
    drop(probe);
    assert_eq!(ALLOCATIONS.swap(0, Ordering::Relaxed), 1);

    COUNTING.with(|c| c.set(true));
    let n2 = pass(&mut reader, &mut asm, &mut second);
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0, "allocations in the second pass");
    assert_eq!((n2, second), (n1, first));
}

/// Two caller buffers taking turns, as the bus node's loans do; the point counts recorded.
struct Turns {
    bufs: [Vec<LidarPoint>; 2],
    cur: usize,
    counts: [u32; 16],
    n: usize,
}

impl RotationBuffer for Turns {
    fn points_mut(&mut self) -> &mut [LidarPoint] {
        &mut self.bufs[self.cur]
    }
    fn rotation(&mut self, meta: &LidarScanMeta) {
        self.counts[self.n] = meta.points;
        self.n += 1;
        self.cur ^= 1;
    }
}

/// One pass writing into the caller's buffers (`push_into`); the rotations' counts.
fn pass_into(reader: &mut PcapReader<Cursor<&[u8]>>, asm: &mut FrameAssembler, out: &mut Turns) {
    reader.rewind().unwrap();
    asm.reset();
    out.n = 0;
    while let Some(d) = reader.next_udp().unwrap() {
        match d.dst.port() {
            DATA_PORT => {
                asm.push_into(d.payload, d.time, out).unwrap();
            }
            POSITION_PORT => {
                asm.push_position(d.payload).unwrap();
            }
            _ => {}
        }
    }
    asm.flush_into(out);
}

#[test]
fn writing_into_caller_buffers_allocates_nothing_per_rotation() {
    let bytes = std::fs::read(capture(HDL32)).unwrap();
    let mut reader = PcapReader::new(Cursor::new(bytes.as_slice())).unwrap();
    let mut asm = FrameAssembler::new(FrameConfig::new(VelodyneModel::Hdl32e));
    let mut out = Turns {
        bufs: [vec![LidarPoint::default(); 65_536], vec![LidarPoint::default(); 65_536]],
        cur: 0,
        counts: [0; 16],
        n: 0,
    };
    pass_into(&mut reader, &mut asm, &mut out);
    let first = out.counts;
    assert_eq!(&first[..out.n], [43_908, 44_157, 44_150, 44_590, 44_541, 14_416]);
    // The last full turn (the fifth, in buffer 0) is in place: its points are the ones `push`
    // lends to a sink.
    let direct = decode(HDL32, FrameConfig::new(VelodyneModel::Hdl32e));
    assert_eq!(&out.bufs[0][..44_541], &direct.frames[4].points[..]);

    COUNTING.with(|c| c.set(true));
    pass_into(&mut reader, &mut asm, &mut out);
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), 0, "allocations in the second pass");
    assert_eq!(out.counts, first);
}
