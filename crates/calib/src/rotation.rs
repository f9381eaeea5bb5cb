//! Rotations of the body and sensor frames: one convention for the whole stack.
//!
//! Frames are right-handed, x forward, y left (port), z up. An attitude (roll, pitch, yaw) is
//! applied as `R = Rz(yaw) * Ry(pitch) * Rx(roll)`: it takes vectors of the rotated frame into the
//! parent frame. Pitch is right-handed about y (to port), so positive pitch tips the x axis
//! down: `Ry(p) * [1, 0, 0] = [cos p, 0, -sin p]`.

/// A 3x3 rotation matrix, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rot3(pub [[f64; 3]; 3]);

impl Rot3 {
    /// The identity.
    pub const IDENTITY: Rot3 = Rot3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);

    /// `Rz(yaw) * Ry(pitch) * Rx(roll)`, rad.
    pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Self {
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        Rot3([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ])
    }

    /// A rotation about z by `yaw`, rad.
    pub fn from_yaw(yaw: f64) -> Self {
        Self::from_rpy(0.0, 0.0, yaw)
    }

    /// `self * v`.
    #[inline]
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.0;
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }

    /// `self^T * v` (the inverse rotation).
    #[inline]
    pub fn apply_inverse(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.0;
        [
            m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
        ]
    }

    /// `self * other`.
    pub fn mul(&self, other: &Rot3) -> Rot3 {
        let (a, b) = (&self.0, &other.0);
        let mut out = [[0.0; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            }
        }
        Rot3(out)
    }

    /// The transpose (the inverse).
    pub fn transpose(&self) -> Rot3 {
        let m = &self.0;
        Rot3([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
}

/// A rigid transform: `p_parent = rotation * p_child + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iso3 {
    /// Rotation child -> parent.
    pub rotation: Rot3,
    /// The child origin in the parent frame, m.
    pub translation: [f64; 3],
}

impl Iso3 {
    /// The identity.
    pub const IDENTITY: Iso3 = Iso3 { rotation: Rot3::IDENTITY, translation: [0.0; 3] };

    /// A point of the child frame in the parent frame.
    #[inline]
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation.apply(p);
        [r[0] + self.translation[0], r[1] + self.translation[1], r[2] + self.translation[2]]
    }

    /// A point of the parent frame in the child frame.
    #[inline]
    pub fn apply_inverse(&self, p: [f64; 3]) -> [f64; 3] {
        let t = &self.translation;
        self.rotation.apply_inverse([p[0] - t[0], p[1] - t[1], p[2] - t[2]])
    }

    /// `self * other`: first `other` (grandchild -> child), then `self` (child -> parent).
    pub fn compose(&self, other: &Iso3) -> Iso3 {
        Iso3 { rotation: self.rotation.mul(&other.rotation), translation: self.apply(other.translation) }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Iso3 {
        let rt = self.rotation.transpose();
        let t = rt.apply(self.translation);
        Iso3 { rotation: rt, translation: [-t[0], -t[1], -t[2]] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn positive_pitch_tips_the_nose_down() {
        let r = Rot3::from_rpy(0.0, 0.1, 0.0);
        let v = r.apply([1.0, 0.0, 0.0]);
        assert!(v[2] < 0.0 && (v[0] - 0.1f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn positive_yaw_turns_left_and_roll_lifts_port() {
        let v = Rot3::from_yaw(std::f64::consts::FRAC_PI_2).apply([1.0, 0.0, 0.0]);
        assert!(close(v, [0.0, 1.0, 0.0]));
        // Roll right-handed about x: the port (y) axis goes up.
        let w = Rot3::from_rpy(0.1, 0.0, 0.0).apply([0.0, 1.0, 0.0]);
        assert!(w[2] > 0.0);
    }

    #[test]
    fn inverse_and_compose_round_trip() {
        let a = Iso3 { rotation: Rot3::from_rpy(0.1, -0.2, 1.3), translation: [1.0, 2.0, 3.0] };
        let b = Iso3 { rotation: Rot3::from_rpy(-0.3, 0.05, -2.0), translation: [-0.5, 0.25, 1.0] };
        let p = [0.3, -0.7, 2.2];
        assert!(close(a.apply_inverse(a.apply(p)), p));
        assert!(close(a.inverse().apply(a.apply(p)), p));
        assert!(close(a.compose(&b).apply(p), a.apply(b.apply(p))));
    }
}
