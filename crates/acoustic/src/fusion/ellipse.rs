//! The 95 % confidence ellipse of a 2-D Gaussian with covariance `[[a, b], [b, c]]`.
//!
//! Its axes are along the eigenvectors of the covariance, with semi-axes `sqrt(k lambda)`, where
//! `k = chi2_2(0.95) = -2 ln 0.05 = 5.991` (two degrees of freedom) and
//! `lambda = (a + c) / 2 +- sqrt(((a - c) / 2)^2 + b^2)`.

/// `chi2` quantile of 0.95 with two degrees of freedom, `-2 ln 0.05`.
pub const CHI2_2DOF_95: f64 = 5.991_464_547_107_979;

/// The larger eigenvalue of the covariance `[xx, xy, yy]`, m^2.
pub fn lambda_max(cov: [f64; 3]) -> f64 {
    let [a, b, c] = cov;
    0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt()
}

/// The semi-major axis of the 95 % ellipse, m.
pub fn semi_major_95(cov: [f64; 3]) -> f64 {
    (CHI2_2DOF_95 * lambda_max(cov).max(0.0)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_of_known_covariances() {
        assert!((CHI2_2DOF_95 + 2.0 * 0.05f64.ln()).abs() < 1e-12);
        assert!((lambda_max([4.0, 0.0, 1.0]) - 4.0).abs() < 1e-12);
        // Rotated by 45 deg: eigenvalues 3 and 1.
        assert!((lambda_max([2.0, 1.0, 2.0]) - 3.0).abs() < 1e-12);
        assert!((semi_major_95([1.0, 0.0, 1.0]) - CHI2_2DOF_95.sqrt()).abs() < 1e-12);
    }
}
