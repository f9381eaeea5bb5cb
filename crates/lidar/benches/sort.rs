//! The radix sort of packed keys against `slice::sort_unstable` and `radsort` on the same keys
//! (`keys/mod.rs`; `tests/sort.rs` checks all three give the same order): the voxel step's keys
//! of the real HDL-32E rotation and of the dense 72k scan, and the clusterer's keys. Each
//! iteration sorts a fresh copy of the keys in index order, as `SortedKeys` fills them. Not run
//! in CI: `cargo bench -p robotx-lidar --bench sort`.

mod keys;
mod scene;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use robotx_lidar::grid::radix_sort;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    for k in keys::key_sets() {
        eprintln!("{}: {} keys of {} bits", k.name, k.packed.len(), k.bits);
        let mut g = c.benchmark_group(format!("sort_{}", k.name));
        g.measurement_time(Duration::from_secs(3));
        let mut tmp = Vec::with_capacity(k.packed.len());
        g.bench_function("radix_sort", |b| {
            b.iter_batched_ref(
                || k.packed.clone(),
                |v| radix_sort(black_box(v), &mut tmp, k.bits),
                BatchSize::LargeInput,
            )
        });
        g.bench_function("sort_unstable", |b| {
            b.iter_batched_ref(|| k.packed.clone(), |v| black_box(v).sort_unstable(), BatchSize::LargeInput)
        });
        g.bench_function("radsort", |b| {
            b.iter_batched_ref(
                || k.packed.clone(),
                |v| radsort::sort_by_key(black_box(v), |e| (e >> 32) as u32),
                BatchSize::LargeInput,
            )
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
