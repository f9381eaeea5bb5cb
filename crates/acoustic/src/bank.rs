//! A bank of sliding DFTs over one channel: for each bin `b` of `w_b` radians per sample,
//! `S_b(n) = sum_{k = n-L+1..n} x(k) e^{-j w_b k}`, updated in O(1) per sample and bin by
//! `S_b(n) = S_b(n-1) + x(n) p_b(n) - x(n-L) p_b(n-L)`, `p_b(n) = e^{-j w_b n}` kept by the
//! recurrence `p_b(n+1) = p_b(n) e^{-j w_b}` (renormalised once a block). The bins are stored
//! as arrays of their real and imaginary parts, the inner loop runs across them, and only the
//! strongest power at each sample is kept: so it vectorises, a 31-bin search costs little more
//! than one frequency.

/// Lanes the arrays are padded to.
const LANES: usize = 8;

/// The bank's state.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bank {
    bins: usize,
    step_re: Vec<f64>,
    step_im: Vec<f64>,
    ph_re: Vec<f64>,
    ph_im: Vec<f64>,
    tail_re: Vec<f64>,
    tail_im: Vec<f64>,
    sum_re: Vec<f64>,
    sum_im: Vec<f64>,
    power: Vec<f64>,
}

impl Bank {
    /// Bins at `nu` cycles per sample each. A bank of several is padded to whole vectors with
    /// bins that have no step and stay at zero power.
    pub(crate) fn new(nu: &[f64]) -> Self {
        let padded = if nu.len() > 1 { nu.len().div_ceil(LANES) * LANES } else { nu.len() };
        let mut b = Self { bins: nu.len(), ..Self::default() };
        b.step_re = (0..padded).map(|i| nu.get(i).map_or(1.0, |v| (std::f64::consts::TAU * v).cos())).collect();
        b.step_im = (0..padded).map(|i| nu.get(i).map_or(0.0, |v| -(std::f64::consts::TAU * v).sin())).collect();
        for v in
            [&mut b.ph_re, &mut b.ph_im, &mut b.tail_re, &mut b.tail_im, &mut b.sum_re, &mut b.sum_im, &mut b.power]
        {
            v.resize(padded, 0.0);
        }
        b.reset();
        b
    }

    /// Back to sample 0: the sums empty, the phasors at 1.
    pub(crate) fn reset(&mut self) {
        self.ph_re.fill(1.0);
        self.tail_re.fill(1.0);
        for v in [&mut self.ph_im, &mut self.tail_im, &mut self.sum_re, &mut self.sum_im] {
            v.fill(0.0);
        }
    }

    /// Bins (without the padding).
    pub(crate) fn len(&self) -> usize {
        self.bins
    }

    /// Runs over `x[keep..keep + out.len()]`, absolute samples from `first`, windows of `l`:
    /// the strongest bin's power at each sample into `out`.
    pub(crate) fn run(&mut self, x: &[f64], keep: usize, first: u64, l: usize, out: &mut [f64]) {
        let Self { step_re, step_im, ph_re, ph_im, tail_re, tail_im, sum_re, sum_im, power, .. } = self;
        for (i, o) in out.iter_mut().enumerate() {
            let j = keep + i;
            let v = x[j];
            // The sample leaving the window, once there is one (`abs - L`, at `j - L`).
            let leaving = (first + i as u64 >= l as u64).then(|| x[j - l]);
            for (((sr, si), (pr, pi)), (s_re, s_im)) in sum_re
                .iter_mut()
                .zip(sum_im.iter_mut())
                .zip(ph_re.iter_mut().zip(ph_im.iter_mut()))
                .zip(step_re.iter().zip(step_im.iter()))
            {
                *sr += *pr * v;
                *si += *pi * v;
                let (a, b) = (*pr, *pi);
                *pr = a * s_re - b * s_im;
                *pi = a * s_im + b * s_re;
            }
            if let Some(old) = leaving {
                for (((sr, si), (tr, ti)), (s_re, s_im)) in sum_re
                    .iter_mut()
                    .zip(sum_im.iter_mut())
                    .zip(tail_re.iter_mut().zip(tail_im.iter_mut()))
                    .zip(step_re.iter().zip(step_im.iter()))
                {
                    *sr -= *tr * old;
                    *si -= *ti * old;
                    let (a, b) = (*tr, *ti);
                    *tr = a * s_re - b * s_im;
                    *ti = a * s_im + b * s_re;
                }
            }
            for ((p, sr), si) in power.iter_mut().zip(sum_re.iter()).zip(sum_im.iter()) {
                *p = sr * sr + si * si;
            }
            *o = power.iter().fold(0.0, |m: f64, &p| m.max(p));
        }
        // Keep the phasors on the unit circle.
        for (re, im) in ph_re.iter_mut().zip(ph_im.iter_mut()).chain(tail_re.iter_mut().zip(tail_im.iter_mut())) {
            let r = (*re * *re + *im * *im).sqrt();
            if r > 0.0 {
                *re /= r;
                *im /= r;
            }
        }
    }
}
