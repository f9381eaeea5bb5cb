//! Hull contacts, debounced as VRX does: touching the same object again within `debounce_s` of
//! the last step it was touched is the same contact.

/// One contact between the hull and a course object.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Simulated time of the first step of the contact, s.
    pub time_s: f64,
    /// The object's index in [`super::SimWorld::objects`] (equal to its index in
    /// `Course::placed()` for course objects).
    pub object: usize,
    /// Its catalogue kind.
    pub kind: String,
    /// The object's ENU position at that step, m.
    pub position: [f64; 2],
}

/// Per-object debounce state.
#[derive(Clone, Debug, Default)]
pub(crate) struct Debouncer {
    /// Last step time each object was touched, s.
    last_s: Vec<Option<f64>>,
    /// Contacts counted per object.
    counts: Vec<u32>,
}

impl Debouncer {
    pub(crate) fn new(objects: usize) -> Self {
        Self { last_s: vec![None; objects], counts: vec![0; objects] }
    }

    /// The object `i` is touched at `t`: is it a new contact? Counts it if so.
    pub(crate) fn touch(&mut self, i: usize, t: f64, debounce_s: f64) -> bool {
        let (Some(last), Some(count)) = (self.last_s.get_mut(i), self.counts.get_mut(i)) else { return false };
        let new = last.is_none_or(|l| t - l > debounce_s);
        *last = Some(t);
        if new {
            *count += 1;
        }
        new
    }

    pub(crate) fn last_s(&self, i: usize) -> Option<f64> {
        self.last_s.get(i).copied().flatten()
    }

    pub(crate) fn counts(&self) -> &[u32] {
        &self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touches_within_the_window_are_one_contact() {
        let mut d = Debouncer::new(2);
        assert!(d.touch(0, 1.0, 3.0));
        assert!(!d.touch(0, 1.01, 3.0));
        assert!(!d.touch(0, 3.9, 3.0)); // a bump 2.9 s after the last touch
        assert!(!d.touch(0, 6.8, 3.0)); // and another
        assert!(d.touch(0, 9.9, 3.0)); // 3.1 s after: a new one
        assert!(d.touch(1, 9.9, 3.0));
        assert!(!d.touch(5, 9.9, 3.0));
        assert_eq!(d.counts(), &[2, 1]);
    }
}
