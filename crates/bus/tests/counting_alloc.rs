//! The counting allocator counts the calling thread's allocations: what another thread
//! allocates (the test harness's, say) does not fail a no-allocation test.

use robotx_bus::testing::CountingAlloc;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc::new();

#[test]
fn only_this_threads_allocations_count() {
    let (mine, all) = (GLOBAL.allocations(), GLOBAL.allocations_all());
    let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(64));
    assert_eq!(GLOBAL.allocations() - mine, 1, "one allocation here");
    drop(v);
    let before = GLOBAL.allocations();
    let other = std::thread::spawn(|| {
        let w: Vec<Vec<u8>> = (0..10).map(|k| vec![0u8; 16 + k]).collect();
        std::hint::black_box(w).len()
    });
    assert_eq!(other.join().ok(), Some(10));
    // Spawning and joining allocate on this thread too; the other thread's ten do not count.
    let here = GLOBAL.allocations() - before;
    assert!(GLOBAL.allocations_all() - all >= 11 + here, "{} {here}", GLOBAL.allocations_all() - all);
    assert!(here < 10, "{here}");
}
