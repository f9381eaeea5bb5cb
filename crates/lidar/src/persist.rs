//! Step 4: the persistent cluster list `C_pcl = {C, K}` (section 2.1).
//!
//! For each new cluster, if its centroid `mu` is within `epsilon` of the centroid of a
//! persistent cluster, that one's lifetime `K` grows by one (up to `K_max`) and it takes the
//! new centroid; otherwise the cluster joins the list with `K = 1`. A persistent cluster not
//! seen in a scan loses `decay` from `K`, and is dropped at `K = 0` or when unseen for
//! `expiry`. One with `K > K_min` is an active object, a feature, with the id it was given when
//! it joined, and stays one while `K > 0` (so a far buoy that falls between beams now and then
//! stays a feature). A feature whose `K` decays to 0 goes dormant rather than away: it is no
//! feature, but a cluster within epsilon of it before `expiry` takes it up again, and once past
//! `K_min` it is the same feature with the same id (a buoy the rolling boat's beams sweep
//! across every few seconds keeps one id). An entry never a feature is dropped at `K = 0`.
//! Centroids are compared in the world frame, where a moored buoy stands still however the
//! boat moves and turns.

use robotx_msgs::Stamp;

/// A cluster of this scan in the world frame, as the list takes it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observation {
    /// Centroid, ENU m.
    pub position: [f64; 2],
    /// Centroid height above the water, m.
    pub z: f32,
    /// ENU box extent (east, north, up), m.
    pub extent: [f32; 3],
    /// Highest point above the water, m.
    pub height: f32,
    /// Raw points.
    pub points: u32,
    /// Mean intensity.
    pub mean_intensity: f32,
    /// When it was seen.
    pub stamp: Stamp,
}

/// One entry of the persistent cluster list.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Persistent {
    /// Stable id, given when it joined.
    pub id: u32,
    /// The latest observation.
    pub last: Observation,
    /// Lifetime `K`.
    pub lifetime: u32,
    /// A feature now: `K` passed `K_min` and has not decayed to 0 since.
    pub active: bool,
    /// Was a feature at some time (a dormant entry, `K = 0`, is kept until expiry).
    pub was_feature: bool,
    seen: bool,
}

/// Parameters of the list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PersistParams {
    /// Association distance `epsilon`, m.
    pub epsilon_m: f64,
    /// `K_min`.
    pub k_min: u32,
    /// Lifetime cap.
    pub k_max: u32,
    /// Lifetime lost per unseen scan.
    pub decay: u32,
    /// Dropped when unseen this long, s.
    pub expiry_s: f64,
    /// Most entries.
    pub max_entries: usize,
}

/// The persistent cluster list.
#[derive(Debug)]
pub struct PersistentList {
    params: PersistParams,
    entries: Vec<Persistent>,
    next_id: u32,
    /// The entries' (east, index) before this scan, sorted by east: the nearest-entry search
    /// looks only within `epsilon` in east.
    by_east: Vec<(f64, u32)>,
}

impl PersistentList {
    /// An empty list (its memory reserved for `max_entries`).
    pub fn new(params: PersistParams) -> Self {
        Self {
            params,
            entries: Vec::with_capacity(params.max_entries),
            next_id: 1,
            by_east: Vec::with_capacity(params.max_entries),
        }
    }

    /// Fuses one scan's clusters, seen at `now`.
    pub fn update(&mut self, observations: &[Observation], now: Stamp) {
        let eps2 = self.params.epsilon_m * self.params.epsilon_m;
        for e in &mut self.entries {
            e.seen = false;
        }
        self.by_east.clear();
        self.by_east.extend(self.entries.iter().enumerate().map(|(i, e)| (e.last.position[0], i as u32)));
        self.by_east.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let eps = self.params.epsilon_m;
        for o in observations {
            // The nearest entry within epsilon, the smallest index on a tie: those known before
            // this scan through the index, those it added (few once the scene is known) one by one.
            let from = self.by_east.partition_point(|&(x, _)| x < o.position[0] - eps);
            let mut nearest: Option<(usize, f64)> = None;
            for &(x, i) in &self.by_east[from..] {
                if x > o.position[0] + eps {
                    break;
                }
                let e = &self.entries[i as usize];
                let d2 = (x - o.position[0]).powi(2) + (e.last.position[1] - o.position[1]).powi(2);
                let better = match nearest {
                    None => true,
                    Some((j, best)) => d2 < best || (d2 == best && (i as usize) < j),
                };
                if d2 <= eps2 && better {
                    nearest = Some((i as usize, d2));
                }
            }
            for (i, e) in self.entries.iter().enumerate().skip(self.by_east.len()) {
                let d2 = (e.last.position[0] - o.position[0]).powi(2) + (e.last.position[1] - o.position[1]).powi(2);
                if d2 <= eps2 && nearest.is_none_or(|(_, best)| d2 < best) {
                    nearest = Some((i, d2));
                }
            }
            match nearest {
                // A second piece of an object already matched this scan: not a new object.
                Some((i, _)) if self.entries[i].seen => {}
                Some((i, _)) => {
                    let e = &mut self.entries[i];
                    e.last = *o;
                    e.lifetime = (e.lifetime + 1).min(self.params.k_max);
                    e.seen = true;
                }
                None if self.entries.len() < self.params.max_entries => {
                    self.entries.push(Persistent {
                        id: self.next_id,
                        last: *o,
                        lifetime: 1,
                        active: false,
                        was_feature: false,
                        seen: true,
                    });
                    self.next_id = self.next_id.wrapping_add(1).max(1);
                }
                None => {}
            }
        }
        let (decay, k_min, expiry) = (self.params.decay, self.params.k_min, self.params.expiry_s);
        for e in &mut self.entries {
            if !e.seen {
                e.lifetime = e.lifetime.saturating_sub(decay);
            }
            e.active = (e.active || e.lifetime > k_min) && e.lifetime > 0;
            e.was_feature |= e.active;
        }
        self.entries.retain(|e| (e.lifetime > 0 || e.was_feature) && now.secs_since(e.last.stamp) <= expiry);
    }

    /// Every entry, features or not.
    pub fn entries(&self) -> &[Persistent] {
        &self.entries
    }

    /// The features: entries past `K_min`.
    pub fn features(&self) -> impl Iterator<Item = &Persistent> {
        self.entries.iter().filter(|e| e.active)
    }

    /// Forgets everything (ids keep counting up).
    pub fn clear(&mut self) {
        self.entries.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> PersistParams {
        PersistParams { epsilon_m: 1.5, k_min: 2, k_max: 5, decay: 1, expiry_s: 3.0, max_entries: 8 }
    }

    fn obs(x: f64, y: f64, t: f64) -> Observation {
        Observation { position: [x, y], stamp: Stamp::from_secs_f64(t), points: 3, ..Default::default() }
    }

    #[test]
    fn lifetime_grows_past_k_min_then_decays_and_expires() {
        let mut l = PersistentList::new(params());
        for k in 0..3 {
            let t = k as f64 * 0.1;
            // It wobbles by 0.3 m: within epsilon, the same object.
            l.update(&[obs(10.0 + 0.3 * (k % 2) as f64, 5.0, t)], Stamp::from_secs_f64(t));
            assert_eq!(l.entries().len(), 1);
            assert_eq!(l.entries()[0].lifetime, k + 1);
            assert_eq!(l.features().count(), usize::from(k == 2), "K = {} vs K_min = 2", k + 1);
        }
        let id = l.entries()[0].id;
        for k in 3..10 {
            let t = k as f64 * 0.1;
            l.update(&[obs(10.0, 5.0, t)], Stamp::from_secs_f64(t));
        }
        assert_eq!(l.entries()[0].lifetime, 5, "capped at K_max");
        // Unseen: it decays one a scan, stays a feature with its id, then goes dormant.
        for k in 10..14 {
            let t = k as f64 * 0.1;
            l.update(&[], Stamp::from_secs_f64(t));
            assert_eq!(l.entries()[0].lifetime, 5 - (k - 9));
            assert_eq!(l.features().next().map(|e| e.id), Some(id));
        }
        l.update(&[], Stamp::from_secs_f64(1.4));
        assert_eq!(l.features().count(), 0);
        assert_eq!((l.entries().len(), l.entries()[0].lifetime), (1, 0), "dormant");
        // Seen again before expiry: the same id, a feature again once past K_min.
        for k in 0..3 {
            let t = 2.0 + k as f64 * 0.1;
            l.update(&[obs(10.2, 5.0, t)], Stamp::from_secs_f64(t));
            assert_eq!(l.features().next().map(|e| e.id), if k == 2 { Some(id) } else { None });
        }
        assert_eq!(l.entries().len(), 1);
        // Unseen past expiry: gone.
        for k in 0..40 {
            l.update(&[], Stamp::from_secs_f64(2.3 + k as f64 * 0.1));
        }
        assert!(l.entries().is_empty());
    }

    #[test]
    fn far_apart_clusters_are_new_entries_and_one_seen_once_goes() {
        let mut l = PersistentList::new(params());
        l.update(&[obs(0.0, 0.0, 0.0), obs(2.0, 0.0, 0.0), obs(0.5, 0.0, 0.0)], Stamp(0));
        // The third is within epsilon of the first, already matched: a piece of it.
        assert_eq!(l.entries().len(), 2);
        let ids: Vec<u32> = l.entries().iter().map(|e| e.id).collect();
        assert_eq!(ids, [1, 2]);
        l.update(&[obs(0.1, 0.0, 0.1)], Stamp::from_secs_f64(0.1));
        assert_eq!(l.entries().len(), 1, "the unseen K = 1 entry decays to 0");
        assert_eq!((l.entries()[0].id, l.entries()[0].lifetime), (1, 2));
    }

    #[test]
    fn expiry_drops_a_long_lived_entry_unseen_too_long() {
        let p = PersistParams { k_max: 1000, expiry_s: 0.25, ..params() };
        let mut l = PersistentList::new(p);
        for k in 0..50 {
            l.update(&[obs(0.0, 0.0, k as f64 * 0.1)], Stamp::from_secs_f64(k as f64 * 0.1));
        }
        // Last seen at 4.9 s: kept 0.2 s later, gone 0.3 s later although K is still large.
        l.update(&[], Stamp::from_secs_f64(5.0));
        l.update(&[], Stamp::from_secs_f64(5.1));
        assert_eq!(l.entries().len(), 1);
        l.update(&[], Stamp::from_secs_f64(5.2));
        assert!(l.entries().is_empty());
    }
}
