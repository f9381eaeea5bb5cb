//! The radix sort, `slice::sort_unstable` and `radsort` put the keys the `sort` bench times
//! (`benches/keys/mod.rs`) in the same order: by key, then point index.

#[path = "../benches/keys/mod.rs"]
mod keys;
#[path = "../benches/scene/mod.rs"]
mod scene;

use robotx_lidar::grid::radix_sort;

#[test]
fn radix_sort_std_and_radsort_agree_on_the_benchmarked_keys() {
    assert!(std::path::Path::new(keys::CAPTURE).is_file(), "missing capture {}", keys::CAPTURE);
    let sets = keys::key_sets();
    assert_eq!(sets.len(), 4);
    for k in sets {
        // The radix path: keys of at most 32 bits, tens of thousands of them.
        assert!(k.bits <= 32 && k.packed.len() > 5_000, "{}: {} keys of {} bits", k.name, k.packed.len(), k.bits);
        let mut ours = k.packed.clone();
        radix_sort(&mut ours, &mut Vec::new(), k.bits);
        let mut std_sorted = k.packed.clone();
        std_sorted.sort_unstable();
        let mut rad = k.packed.clone();
        radsort::sort_by_key(&mut rad, |e| (e >> 32) as u32);
        assert!(ours.windows(2).all(|w| w[0] < w[1]), "{}: not by key then index", k.name);
        assert_eq!(ours, std_sorted, "{}", k.name);
        assert_eq!(ours, rad, "{}", k.name);
        // Not already sorted: the sort had work to do.
        assert_ne!(ours, k.packed, "{}", k.name);
    }
}
