//! The obstacle manager's geometry against `parry2d-f64` on the same inputs
//! (`scenes/mod.rs`; `tests/parry.rs` checks they give the same answers): per scene, the
//! support values of every track's history (ours: straight from the positions; parry: the
//! convex hull, then its support points), the gap queries the manager makes (ours: GJK on the
//! positions; parry: distance between the hulls, and parry's GJK on the positions), and the
//! two together as one cycle. Not run in CI: `cargo bench -p robotx-tracking --bench gjk`.

mod scenes;

use criterion::{Criterion, criterion_group, criterion_main};
use scenes::*;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    for (name, snaps) in scenes() {
        let clouds: usize = snaps.iter().map(|s| s.clouds.len()).sum();
        let queries: usize = snaps.iter().map(|s| s.queries.len()).sum();
        eprintln!("{name}: {} cycles, {clouds} hulls, {queries} gap queries", snaps.len());
        let parry_clouds: Vec<_> = snaps.iter().map(|s| to_parry(&s.clouds)).collect();
        let parry_built: Vec<_> = parry_clouds.iter().map(|c| parry_hulls(c)).collect();
        let mut g = c.benchmark_group(format!("gjk_{name}"));
        g.measurement_time(Duration::from_secs(3));
        g.bench_function("support_ours", |b| {
            b.iter(|| {
                for s in &snaps {
                    black_box(ours_support(black_box(&s.clouds)));
                }
            })
        });
        g.bench_function("support_parry_hulls", |b| {
            b.iter(|| {
                for c in &parry_clouds {
                    let hulls = parry_hulls(black_box(c));
                    black_box(hulls.iter().flatten().map(|h| h.support()).collect::<Vec<_>>());
                }
            })
        });
        g.bench_function("gaps_ours", |b| {
            b.iter(|| {
                for s in &snaps {
                    black_box(ours_gaps(black_box(s)));
                }
            })
        });
        g.bench_function("gaps_parry_hulls", |b| {
            b.iter(|| {
                for (s, h) in snaps.iter().zip(&parry_built) {
                    black_box(parry_gaps(black_box(h), &s.queries));
                }
            })
        });
        g.bench_function("gaps_parry_gjk_points", |b| {
            b.iter(|| {
                for (s, c) in snaps.iter().zip(&parry_clouds) {
                    black_box(parry_gjk_gaps(black_box(c), &s.queries));
                }
            })
        });
        g.bench_function("cycle_ours", |b| {
            b.iter(|| {
                for s in &snaps {
                    black_box(ours_support(black_box(&s.clouds)));
                    black_box(ours_gaps(s));
                }
            })
        });
        g.bench_function("cycle_parry_hulls", |b| {
            b.iter(|| {
                for (s, c) in snaps.iter().zip(&parry_clouds) {
                    let hulls = parry_hulls(black_box(c));
                    black_box(hulls.iter().flatten().map(|h| h.support()).collect::<Vec<_>>());
                    black_box(parry_gaps(&hulls, &s.queries));
                }
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
