//! Tracks: lidar features associated over time into objects with stable ids (the paper's 2.3).
//!
//! Each cycle's features are matched to the tracks in three steps:
//! 1. A feature keeps the track that last took its lidar id, when it is still within the gate:
//!    Algorithm 1's persistent list already holds most ids, so this is the common case.
//! 2. The rest are paired nearest first: every (track, feature) pair within `gate_m`, sorted by
//!    distance, taken greedily so each is used once. A feature that Algorithm 1 gave a new id
//!    (a far object that faded and came back, a cluster split and merged) finds its old track.
//! 3. A track unseen for `dormant_s` takes the nearest feature left within `reacquire_m`: a
//!    moored buoy the boat looked away from may have swung further than the gate.
//! 4. A feature left over starts a track.
//!
//! A matched track moves towards its feature by `smoothing` (`p += a (z - p)`): a buoy drifts
//! on its mooring, and the lidar's centroid jitters by a decimetre. Its last `history`
//! (smoothed) positions are kept for the obstacle manager's hull. A tentative track unseen for `expiry_s`
//! ends; a confirmed one (`confirm_hits`) lasts `confirmed_expiry_s`, so a buoy the boat
//! turned away from comes back under its id. A feature within `merge_m` (plus the object's
//! size) of a track starts no track of its own (a cluster split in two), and tracks that come
//! that close merge into the older.
//!
//! Colour votes (from `perception/colours`, on lidar ids) go to the track that last took that
//! id, weighted by their confidence; the decision is the heaviest colour, its confidence the
//! share of the weight it has.

use robotx_msgs::{Colour, ColourVotes, Feature, FeatureList, Point2, Stamp, TrackList};

/// Parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// Largest distance from a track to a feature it takes, m.
    pub gate_m: f64,
    /// A tentative track (under `confirm_hits`) unseen this long ends, s.
    pub expiry_s: f64,
    /// Detections that confirm a track.
    pub confirm_hits: u32,
    /// A confirmed track unseen this long ends, s: a moored buoy out of the lidar's reach
    /// for a while is still there, and must come back under its id.
    pub confirmed_expiry_s: f64,
    /// A track unseen this long is dormant, s: a feature may take it from further away.
    pub dormant_s: f64,
    /// How far a dormant track reaches for a feature no live track took, m (a moored buoy's
    /// swing).
    pub reacquire_m: f64,
    /// A feature this close to a track (plus the larger's size) starts no track (a
    /// cluster split in two), and two tracks this close merge into the older, m.
    pub merge_m: f64,
    /// Positions kept per track.
    pub history: usize,
    /// Weight of a new detection in the track's position, 0..=1.
    pub smoothing: f64,
}

impl Default for TrackerParams {
    /// A 2 m gate: buoys 2 m apart or more stay apart, and a buoy drifts well under 2 m
    /// between two lidar turns. Ten seconds' expiry, as Algorithm 1's.
    fn default() -> Self {
        Self {
            gate_m: 2.0,
            expiry_s: 10.0,
            confirm_hits: 10,
            confirmed_expiry_s: 600.0,
            dormant_s: 1.0,
            reacquire_m: 4.0,
            merge_m: 1.0,
            history: 20,
            smoothing: 0.5,
        }
    }
}

/// The colours a vote can carry (`Colour` without `Unknown`), in `Colour`'s order.
const COLOURS: [Colour; 7] =
    [Colour::Red, Colour::Green, Colour::Orange, Colour::Yellow, Colour::Blue, Colour::White, Colour::Black];

/// One tracked object.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Stable id.
    pub id: u32,
    /// Smoothed position, ENU m.
    pub position: [f64; 2],
    /// The last detection's size and heights (from its feature).
    pub feature: Feature,
    /// The lidar id it last took.
    pub lidar_id: u32,
    /// Detections.
    pub hits: u32,
    /// The largest horizontal size any of its detections had, m (the lidar sees less of an
    /// object from afar, or none of its width in a single ring).
    pub size: f64,
    /// First and last seen.
    pub first_seen: Stamp,
    /// Last seen.
    pub last_seen: Stamp,
    /// The last positions, oldest first (at most `history`).
    history: Vec<[f64; 2]>,
    /// Confidence-weighted votes per colour ([`COLOURS`]).
    votes: [f64; 7],
}

impl Track {
    /// The last positions, oldest first.
    pub fn history(&self) -> &[[f64; 2]] {
        &self.history
    }

    /// The decided colour and its confidence (the share of the vote weight it has); `Unknown`
    /// and 0 before any vote.
    pub fn colour(&self) -> (Colour, f32) {
        let total: f64 = self.votes.iter().sum();
        let (i, w) = self.votes.iter().enumerate().fold((0, 0.0), |b, (i, &w)| if w > b.1 { (i, w) } else { b });
        if total <= 0.0 { (Colour::Unknown, 0.0) } else { (COLOURS[i], (w / total) as f32) }
    }

    /// The colour votes' total weight.
    pub fn vote_weight(&self) -> f64 {
        self.votes.iter().sum()
    }
}

/// The tracker and its buffers (kept between cycles: an update allocates only for a new
/// track's history).
#[derive(Clone, Debug, Default)]
pub struct Tracker {
    params: TrackerParams,
    tracks: Vec<Track>,
    next_id: u32,
    /// Per feature of the cycle, the track it went to.
    taken_by: Vec<Option<usize>>,
    track_used: Vec<bool>,
    pairs: Vec<(f64, usize, usize)>,
    ended: Vec<u32>,
    /// `(lidar id, track)` sorted, rebuilt after every update: step 1 and the colour votes.
    by_lidar: Vec<(u32, usize)>,
    /// `(x, track)` sorted: the range queries of steps 2 and 3, spawning and merging.
    by_x: Vec<(f64, usize)>,
    /// Per track, the track it merged into (itself when it did not).
    merged_into: Vec<usize>,
    /// The output order of [`Tracker::to_msg`].
    order: Vec<usize>,
}

/// The entries of `by_x` (sorted by x) whose x is within `reach` of `x`.
fn near_x(by_x: &[(f64, usize)], x: f64, reach: f64) -> impl Iterator<Item = usize> + '_ {
    let lo = by_x.partition_point(|e| e.0 < x - reach);
    by_x[lo..].iter().take_while(move |e| e.0 <= x + reach).map(|e| e.1)
}

impl Tracker {
    /// A tracker with `params`.
    pub fn new(params: TrackerParams) -> Self {
        Self { params, next_id: 1, ..Self::default() }
    }

    /// The tracks.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The ids of the tracks the last update ended.
    pub fn ended(&self) -> &[u32] {
        &self.ended
    }

    /// One cycle's features, stamped `list.stamp`. Non-finite positions are skipped.
    pub fn update(&mut self, list: &FeatureList) {
        let now = list.stamp;
        let feats = list.features.as_slice();
        let gate2 = self.params.gate_m * self.params.gate_m;
        self.taken_by.clear();
        self.taken_by.resize(feats.len(), None);
        self.track_used.clear();
        self.track_used.resize(self.tracks.len(), false);
        let finite = |f: &Feature| f.position.x.is_finite() && f.position.y.is_finite();
        let d2 =
            |t: &Track, f: &Feature| (t.position[0] - f.position.x).powi(2) + (t.position[1] - f.position.y).powi(2);
        // 1. The track that last took this lidar id, within the gate (the most recently seen
        // first, should two tracks hold it).
        for (fi, f) in feats.iter().enumerate() {
            if !finite(f) {
                continue;
            }
            let lo = self.by_lidar.partition_point(|e| e.0 < f.id);
            for &(_, ti) in self.by_lidar[lo..].iter().take_while(|e| e.0 == f.id) {
                if !self.track_used[ti] && d2(&self.tracks[ti], f) <= gate2 {
                    self.taken_by[fi] = Some(ti);
                    self.track_used[ti] = true;
                    break;
                }
            }
        }
        self.by_x.clear();
        self.by_x.extend(self.tracks.iter().enumerate().map(|(i, t)| (t.position[0], i)));
        self.by_x.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        // 2. Nearest first among the rest.
        self.pairs.clear();
        for (fi, f) in feats.iter().enumerate() {
            if self.taken_by[fi].is_some() || !finite(f) {
                continue;
            }
            for ti in near_x(&self.by_x, f.position.x, self.params.gate_m) {
                let d = d2(&self.tracks[ti], f);
                if !self.track_used[ti] && d <= gate2 {
                    self.pairs.push((d, ti, fi));
                }
            }
        }
        assign_nearest_first(&mut self.pairs, &mut self.track_used, &mut self.taken_by);
        // 3. A track unseen for a while (the boat looked away) may have swung further on its
        // mooring than the gate: a feature left over takes the nearest such track within
        // `reacquire_m`, before it could start a second track for the same buoy.
        let (re2, dormant) = (self.params.reacquire_m.powi(2), (self.params.dormant_s * 1e9) as i64);
        self.pairs.clear();
        for (fi, f) in feats.iter().enumerate() {
            if self.taken_by[fi].is_some() || !finite(f) {
                continue;
            }
            for ti in near_x(&self.by_x, f.position.x, self.params.reacquire_m) {
                let t = &self.tracks[ti];
                let d = d2(t, f);
                if !self.track_used[ti] && d <= re2 && now.nanos().saturating_sub(t.last_seen.nanos()) >= dormant {
                    self.pairs.push((d, ti, fi));
                }
            }
        }
        assign_nearest_first(&mut self.pairs, &mut self.track_used, &mut self.taken_by);
        // Matched tracks move.
        let (a, cap) = (self.params.smoothing, self.params.history.max(1));
        for (f, ti) in feats.iter().zip(&self.taken_by) {
            let Some(ti) = *ti else { continue };
            let t = &mut self.tracks[ti];
            let z = [f.position.x, f.position.y];
            t.position = [t.position[0] + a * (z[0] - t.position[0]), t.position[1] + a * (z[1] - t.position[1])];
            t.feature = *f;
            t.lidar_id = f.id;
            t.hits += 1;
            t.size = t.size.max(f.extent[0].max(f.extent[1]) as f64);
            t.last_seen = now;
            if t.history.len() >= cap {
                t.history.remove(0);
            }
            // The smoothed position: the hull follows the drift, not the centroid's jitter.
            t.history.push(t.position);
        }
        // The rest of the features start tracks, unless within `merge_m` of a track (the
        // larger size added: a large object's clusters split further apart), the ones started
        // this cycle included.
        self.by_x.clear();
        self.by_x.extend(self.tracks.iter().enumerate().map(|(i, t)| (t.position[0], i)));
        self.by_x.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let largest =
            self.tracks.iter().map(|t| t.feature.extent[0].max(t.feature.extent[1]) as f64).fold(0.0, f64::max);
        let existing = self.tracks.len();
        for (f, ti) in feats.iter().zip(&self.taken_by) {
            if ti.is_some() || !finite(f) {
                continue;
            }
            let z = [f.position.x, f.position.y];
            let merge_m = self.params.merge_m;
            let close = |t: &Track| {
                let half = 0.5 * t.feature.extent[0].max(t.feature.extent[1]).max(f.extent[0]).max(f.extent[1]) as f64;
                (t.position[0] - z[0]).hypot(t.position[1] - z[1]) < merge_m + half
            };
            let reach = merge_m + 0.5 * largest.max(f.extent[0].max(f.extent[1]) as f64);
            if near_x(&self.by_x, z[0], reach).any(|i| close(&self.tracks[i]))
                || self.tracks[existing..].iter().any(close)
            {
                continue;
            }
            let id = self.next_id;
            self.next_id = self.next_id.wrapping_add(1).max(1);
            let mut history = Vec::with_capacity(cap);
            history.push(z);
            self.tracks.push(Track {
                id,
                position: z,
                feature: *f,
                lidar_id: f.id,
                hits: 1,
                size: f.extent[0].max(f.extent[1]) as f64,
                first_seen: now,
                last_seen: now,
                history,
                votes: [0.0; 7],
            });
        }
        self.merge();
        // Expiry.
        let (limit, confirmed) = ((self.params.expiry_s * 1e9) as i64, (self.params.confirmed_expiry_s * 1e9) as i64);
        let confirm = self.params.confirm_hits;
        let ended = &mut self.ended;
        self.tracks.retain(|t| {
            let age = now.nanos().saturating_sub(t.last_seen.nanos());
            let keep = age <= if t.hits >= confirm { confirmed } else { limit };
            if !keep {
                ended.push(t.id);
            }
            keep
        });
        self.by_lidar.clear();
        self.by_lidar.extend(self.tracks.iter().enumerate().map(|(i, t)| (t.lidar_id, i)));
        let tracks = &self.tracks;
        self.by_lidar.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(tracks[b.1].last_seen.cmp(&tracks[a.1].last_seen)));
    }

    /// Merges: of two tracks within `merge_m` (plus the larger's size), the younger ends and
    /// its hits, size and votes go to the older. Pairs are taken nearest first; a track that
    /// has merged passes on to the one it merged into. Ended ids go to `ended`.
    fn merge(&mut self) {
        self.ended.clear();
        let largest = self.tracks.iter().map(|t| t.size).fold(0.0, f64::max);
        let reach = self.params.merge_m + largest;
        self.by_x.clear();
        self.by_x.extend(self.tracks.iter().enumerate().map(|(i, t)| (t.position[0], i)));
        self.by_x.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        self.pairs.clear();
        for (k, &(xi, i)) in self.by_x.iter().enumerate() {
            for &(_, j) in self.by_x[k + 1..].iter().take_while(|e| e.0 - xi <= reach) {
                let (a, b) = (&self.tracks[i], &self.tracks[j]);
                let r = self.params.merge_m + a.size.max(b.size);
                let d2 = (a.position[0] - b.position[0]).powi(2) + (a.position[1] - b.position[1]).powi(2);
                if d2 < r * r {
                    self.pairs.push((d2, i, j));
                }
            }
        }
        if self.pairs.is_empty() {
            return;
        }
        self.pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        self.merged_into.clear();
        self.merged_into.extend(0..self.tracks.len());
        let root = |m: &[usize], mut i: usize| {
            while m[i] != i {
                i = m[i];
            }
            i
        };
        for &(_, i, j) in &self.pairs {
            let (i, j) = (root(&self.merged_into, i), root(&self.merged_into, j));
            if i == j {
                continue;
            }
            let key = |t: &Track| (t.first_seen, t.id);
            let (old, young) = if key(&self.tracks[i]) < key(&self.tracks[j]) { (i, j) } else { (j, i) };
            self.merged_into[young] = old;
            let y = &self.tracks[young];
            let (id, hits, size, votes, last_seen, lidar_id) = (y.id, y.hits, y.size, y.votes, y.last_seen, y.lidar_id);
            let o = &mut self.tracks[old];
            o.hits += hits;
            o.size = o.size.max(size);
            for (v, w) in o.votes.iter_mut().zip(votes) {
                *v += w;
            }
            if last_seen > o.last_seen {
                o.last_seen = last_seen;
                o.lidar_id = lidar_id;
            }
            self.ended.push(id);
        }
        let mut k = 0;
        let m = &self.merged_into;
        self.tracks.retain(|_| {
            k += 1;
            m[k - 1] == k - 1
        });
    }

    /// One frame's colour votes: each to the track that last took its lidar id.
    pub fn on_colours(&mut self, votes: &ColourVotes) {
        for v in votes.votes.iter() {
            let Some(k) = COLOURS.iter().position(|&c| c == v.colour) else { continue };
            if !(v.confidence.is_finite() && v.confidence > 0.0) {
                continue;
            }
            let lo = self.by_lidar.partition_point(|e| e.0 < v.feature_id);
            if let Some(&(id, ti)) = self.by_lidar.get(lo)
                && id == v.feature_id
            {
                self.tracks[ti].votes[k] += v.confidence.min(1.0) as f64;
            }
        }
    }

    /// The tracks as `tracking/features`: id, smoothed position, hits, the colour decision, the
    /// last sighting's size. At most the list's capacity, the most seen first.
    pub fn to_msg(&mut self, stamp: Stamp, out: &mut TrackList) {
        out.stamp = stamp;
        out.tracks.clear();
        self.order.clear();
        self.order.extend(0..self.tracks.len());
        let tracks = &self.tracks;
        self.order.sort_unstable_by(|&a, &b| tracks[b].hits.cmp(&tracks[a].hits).then(tracks[a].id.cmp(&tracks[b].id)));
        for t in self.order.iter().map(|&i| &tracks[i]) {
            let (colour, colour_confidence) = t.colour();
            let f = &t.feature;
            let m = robotx_msgs::Track {
                id: t.id,
                feature_id: f.id,
                stamp: t.last_seen,
                position: Point2 { x: t.position[0], y: t.position[1] },
                z: f.z,
                extent: f.extent,
                height: f.height,
                hits: t.hits,
                colour,
                colour_confidence,
                confidence: f.confidence,
            };
            if out.tracks.push(m).is_err() {
                break;
            }
        }
    }
}

/// Pairs `(distance^2, track, feature)` taken nearest first, each track and feature once.
fn assign_nearest_first(pairs: &mut [(f64, usize, usize)], track_used: &mut [bool], taken_by: &mut [Option<usize>]) {
    pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    for &(_, ti, fi) in pairs.iter() {
        if !track_used[ti] && taken_by[fi].is_none() {
            track_used[ti] = true;
            taken_by[fi] = Some(ti);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotx_msgs::ColourVote;

    fn list(stamp_s: f64, feats: &[(u32, f64, f64)]) -> FeatureList {
        let mut l = FeatureList { stamp: Stamp::from_secs_f64(stamp_s), ..Default::default() };
        for &(id, x, y) in feats {
            let f = Feature { id, position: Point2 { x, y }, stamp: l.stamp, ..Default::default() };
            l.features.push(f).unwrap();
        }
        l
    }

    /// SplitMix64 normals.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn normal(&mut self) -> f64 {
            let u = self.uniform().max(1e-300);
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
        }
    }

    #[test]
    fn drifting_buoys_keep_their_ids_when_the_lidar_renumbers_them() {
        // 12 buoys 2.5 m or more apart, drifting 0.5 m on their moorings, seen with 0.1 m
        // jitter; every 7 cycles the lidar gives every feature a new id.
        let mut rng = Rng(5);
        let anchors: Vec<[f64; 2]> = (0..12).map(|i| [(i % 4) as f64 * 2.6, (i / 4) as f64 * 2.5]).collect();
        let mut tr = Tracker::new(TrackerParams::default());
        let mut ids: Vec<Option<u32>> = vec![None; anchors.len()];
        for k in 0..600 {
            let t = k as f64 * 0.1;
            let feats: Vec<(u32, f64, f64)> = anchors
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let drift = 0.5 * (0.05 * t + i as f64).sin();
                    (1000 * (k / 7) as u32 + i as u32, a[0] + drift + 0.1 * rng.normal(), a[1] + 0.1 * rng.normal())
                })
                .collect();
            tr.update(&list(t, &feats));
            assert_eq!(tr.tracks().len(), anchors.len(), "cycle {k}");
            for (i, a) in anchors.iter().enumerate() {
                let near = tr
                    .tracks()
                    .iter()
                    .min_by(|p, q| {
                        let d = |t: &Track| (t.position[0] - a[0]).hypot(t.position[1] - a[1]);
                        d(p).total_cmp(&d(q))
                    })
                    .unwrap();
                match ids[i] {
                    None => ids[i] = Some(near.id),
                    Some(id) => assert_eq!(id, near.id, "buoy {i} switched ids at cycle {k}"),
                }
            }
        }
    }

    #[test]
    fn colour_votes_decide_by_weight_and_unseen_tracks_expire() {
        let mut tr = Tracker::new(TrackerParams { expiry_s: 2.0, ..TrackerParams::default() });
        tr.update(&list(0.0, &[(7, 10.0, 0.0), (8, 20.0, 0.0)]));
        let vote = |id, colour, confidence| ColourVote { feature_id: id, colour, confidence, u: 0.0, v: 0.0 };
        let mut v = ColourVotes::default();
        for vv in [
            vote(7, Colour::Red, 0.9),
            vote(7, Colour::Red, 0.8),
            vote(7, Colour::Orange, 0.6),
            vote(8, Colour::Unknown, 1.0),
        ] {
            v.votes.push(vv).unwrap();
        }
        tr.on_colours(&v);
        let t7 = tr.tracks().iter().find(|t| t.lidar_id == 7).unwrap();
        let (c, conf) = t7.colour();
        assert_eq!(c, Colour::Red);
        assert!((conf - 1.7 / 2.3).abs() < 1e-6, "{conf}");
        assert_eq!(tr.tracks().iter().find(|t| t.lidar_id == 8).unwrap().colour(), (Colour::Unknown, 0.0));
        // Only the first is seen from now on; the second ends after 2 s.
        for k in 1..=30 {
            tr.update(&list(k as f64 * 0.1, &[(7, 10.0, 0.0)]));
        }
        assert_eq!(tr.tracks().len(), 1);
        let mut ended = Vec::new();
        let mut tr2 = Tracker::new(TrackerParams { expiry_s: 2.0, ..TrackerParams::default() });
        tr2.update(&list(0.0, &[(8, 20.0, 0.0)]));
        tr2.update(&list(2.5, &[]));
        ended.extend_from_slice(tr2.ended());
        assert_eq!(ended, [1]);
        // The message: the decision, the smoothed position, the most seen first.
        let mut out = TrackList::default();
        tr.to_msg(Stamp::from_secs_f64(3.0), &mut out);
        assert_eq!(out.tracks.len(), 1);
        let t = out.tracks.as_slice()[0];
        assert_eq!((t.colour, t.hits, t.feature_id), (Colour::Red, 31, 7));
    }

    #[test]
    fn two_features_never_take_one_track_and_nan_is_skipped() {
        let mut tr = Tracker::new(TrackerParams::default());
        tr.update(&list(0.0, &[(1, 0.0, 0.0)]));
        // The buoy and a new object 1.5 m away: the nearer keeps the track, the other is new.
        tr.update(&list(0.1, &[(5, 1.5, 0.0), (6, 0.2, 0.0), (9, f64::NAN, 0.0)]));
        assert_eq!(tr.tracks().len(), 2);
        let first = tr.tracks().iter().find(|t| t.id == 1).unwrap();
        assert_eq!(first.lidar_id, 6);
        assert!(tr.tracks().iter().all(|t| t.position[0].is_finite()));
        // A split cluster, 0.6 m from the taken track, starts nothing; a second track that
        // comes within a metre of the first merges into it.
        tr.update(&list(0.2, &[(6, 0.2, 0.0), (7, 0.8, 0.0), (5, 1.5, 0.0)]));
        assert_eq!(tr.tracks().len(), 2);
        tr.update(&list(0.3, &[(6, 0.2, 0.0), (5, 0.9, 0.0)]));
        tr.update(&list(0.4, &[(6, 0.2, 0.0), (5, 0.5, 0.0)]));
        assert_eq!(tr.tracks().len(), 1, "{:?}", tr.tracks());
        assert_eq!(tr.tracks()[0].id, 1);
        assert_eq!(tr.ended(), [2]);
    }
}
