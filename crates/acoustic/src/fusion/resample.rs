//! Systematic (low-variance) resampling.
//!
//! One uniform `u ~ U[0, 1)` places `N` evenly spaced pointers `(u + k) / N`, `k = 0..N`, on the
//! cumulative weights `c_j = w_0 + ... + w_j`; particle `j` is copied once for every pointer in
//! `[c_{j-1}, c_j)`. Particle `j` then has `floor(N w_j)` or `ceil(N w_j)` copies: the least
//! resampling noise of the usual schemes, in one `O(N)` pass with one random number.

/// Writes into `parents[k]` the particle the `k`-th new particle copies, for normalised weights
/// `w` (`parents.len() == w.len()`) and `u` in `[0, 1)`.
pub fn systematic(w: &[f64], u: f64, parents: &mut [u32]) {
    let n = w.len();
    debug_assert_eq!(parents.len(), n);
    if n == 0 {
        return;
    }
    let step = 1.0 / n as f64;
    let mut pointer = u * step;
    let mut j = 0usize;
    let mut c = w[0];
    for p in parents.iter_mut() {
        // Rounding can leave the sum of `w` just under 1: the last particle takes the rest.
        while pointer >= c && j + 1 < n {
            j += 1;
            c += w[j];
        }
        *p = j as u32;
        pointer += step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(w: &[f64], u: f64) -> Vec<usize> {
        let mut parents = vec![0u32; w.len()];
        systematic(w, u, &mut parents);
        let mut c = vec![0; w.len()];
        for &p in &parents {
            c[p as usize] += 1;
        }
        assert!(parents.windows(2).all(|p| p[0] <= p[1]), "parents in order");
        c
    }

    #[test]
    fn copies_are_floor_or_ceil_of_n_w() {
        let w = [0.5, 0.25, 0.125, 0.0, 0.125];
        for u in [0.0, 0.3, 0.999] {
            let c = counts(&w, u);
            assert_eq!(c.iter().sum::<usize>(), 5);
            for (wi, ci) in w.iter().zip(&c) {
                let nw = 5.0 * wi;
                assert!(*ci as f64 >= nw.floor() && *ci as f64 <= nw.ceil(), "{w:?} {u} {c:?}");
            }
            assert_eq!(c[3], 0, "a zero weight is never copied");
        }
        assert_eq!(counts(&[0.0, 1.0, 0.0], 0.5), vec![0, 3, 0]);
        assert_eq!(counts(&[0.25; 4], 0.5), vec![1; 4]);
    }

    #[test]
    fn a_short_sum_gives_the_rest_to_the_last() {
        // The last pointer, 0.999999995, is past the sum 0.9999999.
        assert_eq!(counts(&[0.5, 0.499_999_9], 0.999_999_99), vec![1, 1]);
    }
}
