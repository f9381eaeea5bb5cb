//! The dock's pose from one scan's points: tracked from the previous fit, or acquired afresh
//! from many starts; and the checks before a fit is valid.
//!
//! Tracking refines the previous pose, held by it as a weak prior: points are placed in the
//! world with the navigation's pose, whose error wanders, so the dock moves in that frame and is
//! fitted again every scan. After `max_misses` scans without a valid fit the track is dropped.
//! Acquisition runs the solver's wide first stages from every start of [`super::start`] on a
//! subsample, refines the best distinct few on all the points, and takes the best only if no
//! distinct pose (more than 0.5 m or 3 degrees away) scores nearly as well: from afar only the
//! boards show, and the dock turned about them fits them as well. A pose that leaves bare boards
//! it faces (see [`super::score`]) is neither a candidate nor a valid track: the dock one bay
//! over fits a side view's low faces as well, but puts a board on open water.

use super::config::FitConfig;
use super::model::{DockModel, REACH_M};
use super::score::{Score, Scorer};
use super::solve::{Prior, Stage, refine};
use super::start::Starts;
use super::thin::{Thinning, thin};
use robotx_config::Config as _;
use robotx_msgs::{Pose2, Region, wrap_pi};

/// Most points in the subsample the starts are screened on.
const SCREEN_POINTS: usize = 160;
/// Distinct screened starts refined on all points.
const REFINED: usize = 8;
/// The tracking prior's weights: three points' worth at the centre, and at 5 m for the turn.
const PRIOR_K_T: f64 = 3.0;
const PRIOR_K_R: f64 = 75.0;
/// Poses that leave more than this share of the boards they face bare are not credible: the
/// boards stand above everything and are seen from anywhere the dock is fitted from.
const TALL_SEEN_MIN: f64 = 0.8;
/// Poses closer than these (at the dock's centre) are one.
const SAME_M: f64 = 0.5;
const SAME_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;

/// Which check a fit failed, or none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FitCheck {
    /// Every check passed.
    Valid,
    /// No docking area, or no sensor position.
    #[default]
    NoArea,
    /// No navigation pose within seconds of the scan (the node's check).
    NoPose,
    /// Too few points on the outline.
    TooFewPoints,
    /// The points lie too far from the outline.
    Rms,
    /// Too little of the outline has points on it.
    Outline,
    /// The dock would be outside the docking area.
    OutsideArea,
    /// Another pose fits nearly as well.
    Ambiguous,
    /// The pose leaves bare boards it faces (when acquired: every pose that fits does).
    Boards,
    /// Too many points close round the dock fit nothing (the dock turned the wrong way).
    Stray,
}

/// One scan's fit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DockFit {
    /// The dock frame in the world (best attempt, valid or not).
    pub pose: Pose2,
    /// True when every check passed.
    pub valid: bool,
    /// The check that failed ([`FitCheck::Valid`] if none).
    pub check: FitCheck,
    /// True when tracked from the previous fit, false when acquired afresh.
    pub tracked: bool,
    /// Inliers (thinned points within `inlier_m` of the outline).
    pub points: u32,
    /// Their rms distance to the outline, m.
    pub rms_m: f64,
    /// Length of outline with inliers on it, m.
    pub explained_m: f64,
    /// Acquisition: the best distinct other pose's score over this one's (0 when tracked or
    /// alone; infinite when this one leaves bare boards it faces).
    pub runner_up: f64,
    /// Thinned points near the docking area.
    pub candidates: u32,
}

/// The dock fitter: the model, the parameters, the track and the work buffers.
#[derive(Clone, Debug)]
pub struct DockFitter {
    model: DockModel,
    config: FitConfig,
    track: Option<Pose2>,
    misses: u32,
    scorer: Scorer,
    points: Vec<[f64; 3]>,
    screen: Vec<[f64; 3]>,
    keys: Vec<(u64, u32)>,
    faces: Vec<bool>,
    starter: Starts,
    starts: Vec<Pose2>,
    ranked: Vec<(f64, Pose2)>,
    seeds: Vec<Pose2>,
    refined: Vec<(f64, Pose2, Score)>,
}

impl DockFitter {
    /// A fitter of `model` with validated parameters `config`.
    pub fn new(model: DockModel, config: FitConfig) -> Result<Self, crate::ConfigError> {
        config.validate()?;
        Ok(Self {
            scorer: Scorer::new(&model),
            model,
            config,
            track: None,
            misses: 0,
            points: Vec::new(),
            screen: Vec::new(),
            keys: Vec::new(),
            faces: Vec::new(),
            starter: Starts::default(),
            starts: Vec::new(),
            ranked: Vec::new(),
            seeds: Vec::new(),
            refined: Vec::new(),
        })
    }

    /// The model.
    pub fn model(&self) -> &DockModel {
        &self.model
    }

    /// The tracked pose, if any.
    pub fn track(&self) -> Option<Pose2> {
        self.track
    }

    /// Forgets the track: the next fit starts afresh.
    pub fn reset(&mut self) {
        self.track = None;
        self.misses = 0;
    }

    /// Fits the dock to one scan's `points` (world east and north, and height above the water,
    /// m), seen from `sensor` (world), within the docking `area` grown by `area_margin_m`.
    pub fn fit(&mut self, points: &[[f64; 3]], sensor: [f64; 2], area: &Region) -> DockFit {
        let c = self.config;
        let mut out = DockFit { pose: self.track.unwrap_or_default(), ..Default::default() };
        if area.is_empty() || !(sensor[0].is_finite() && sensor[1].is_finite()) {
            return out;
        }
        let thinning = Thinning {
            area_margin: c.area_margin_m,
            cell: c.thin_m,
            max: c.max_points as usize,
            height_margin: c.height_margin_m,
            tilt: c.tilt_margin_deg.to_radians().tan(),
        };
        thin(points, sensor, area, &thinning, &mut self.keys, &mut self.points);
        out.candidates = self.points.len() as u32;
        let (pose, score) = match self.track {
            Some(prev) => {
                out.tracked = true;
                self.refine_fine(prev, sensor, Some(&Prior { pose: prev, k_t: PRIOR_K_T, k_r: PRIOR_K_R }))
            }
            None => {
                let Some((pose, score, runner_up)) = self.acquire(sensor) else {
                    out.check = FitCheck::TooFewPoints;
                    return out;
                };
                out.runner_up = runner_up;
                (pose, score)
            }
        };
        out.pose = pose;
        out.points = score.inliers;
        out.rms_m = score.rms;
        out.explained_m = score.explained_m;
        out.check = self.check(&pose, &score, out.runner_up, area);
        out.valid = out.check == FitCheck::Valid;
        if out.valid {
            self.track = Some(pose);
            self.misses = 0;
        } else if self.track.is_some() {
            tracing::trace!(check = ?out.check, ?score, misses = self.misses, "tracked dock fit refused");
            self.misses += 1;
            if self.misses > c.max_misses {
                self.reset();
            }
        }
        out
    }

    /// The stages from a pose within about a metre: a moderate gate that still takes points on
    /// tops near a face, then the configured gate and interior.
    fn fine_stages(&self) -> [Stage; 2] {
        let c = &self.config;
        [
            Stage { gate: (3.0 * c.gate_m).max(0.8), interior: (3.0 * c.interior_m).max(0.5), iterations: 5 },
            Stage { gate: c.gate_m, interior: c.interior_m, iterations: 10 },
        ]
    }

    fn refine_fine(&mut self, start: Pose2, sensor: [f64; 2], prior: Option<&Prior>) -> (Pose2, Score) {
        let stages = self.fine_stages();
        let (model, points, huber) = (&self.model, &self.points, self.config.huber_m);
        let pose = refine(model, points, sensor, start, prior, &stages, huber, &mut self.faces);
        let c = &self.config;
        let score = self.scorer.score(&self.model, &self.points, sensor, &pose, c.inlier_m, c.interior_m);
        (pose, score)
    }

    /// The best pose from every start, its score, and the runner-up's score over its own.
    fn acquire(&mut self, sensor: [f64; 2]) -> Option<(Pose2, Score, f64)> {
        if self.points.len() < self.config.min_points as usize {
            return None;
        }
        let stride = self.points.len().div_ceil(SCREEN_POINTS);
        self.screen.clear();
        self.screen.extend(self.points.iter().step_by(stride));
        self.starts.clear();
        self.starter.hypotheses(&self.model, &self.points, &mut self.starts);
        let wide = [
            Stage { gate: REACH_M, interior: f64::INFINITY, iterations: 3 },
            Stage { gate: 1.0, interior: 0.6, iterations: 3 },
        ];
        self.ranked.clear();
        for &start in &self.starts {
            let p = refine(&self.model, &self.screen, sensor, start, None, &wide, 0.2, &mut self.faces);
            let s = self.scorer.score(&self.model, &self.screen, sensor, &p, 0.4, 0.3);
            self.ranked.push((s.score, p));
        }
        self.ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
        let (mut refined, mut seeds) = (std::mem::take(&mut self.refined), std::mem::take(&mut self.seeds));
        refined.clear();
        seeds.clear();
        for k in 0..self.ranked.len() {
            let p = self.ranked[k].1;
            if seeds.len() == REFINED {
                break;
            }
            if seeds.iter().all(|q| !self.same(q, &p)) {
                seeds.push(p);
            }
        }
        for &p in &seeds {
            let (pose, score) = self.refine_fine(p, sensor, None);
            refined.push((score.score, pose, score));
        }
        refined.sort_by(|a, b| b.0.total_cmp(&a.0));
        let bare = refined.first().map(|r| (r.1, r.2));
        refined.retain(|r| r.2.tall_seen >= TALL_SEEN_MIN);
        let out = match refined.first() {
            Some(&(best_score, best, score)) => {
                let runner = refined.iter().skip(1).find(|r| !self.same(&r.1, &best)).map_or(0.0, |r| r.0);
                Some((best, score, if best_score > 0.0 { runner / best_score } else { 1.0 }))
            }
            // Nothing credible: the best fit, refused for its bare boards.
            None => bare.map(|(p, s)| (p, s, f64::INFINITY)),
        };
        (self.refined, self.seeds) = (refined, seeds);
        out
    }

    /// True when two poses put the dock's centre within `SAME_M` and its yaw within `SAME_RAD`.
    fn same(&self, a: &Pose2, b: &Pose2) -> bool {
        let (pa, pb) = (a.to_world(self.model.centre()), b.to_world(self.model.centre()));
        (pa[0] - pb[0]).hypot(pa[1] - pb[1]) < SAME_M && wrap_pi(a.yaw - b.yaw).abs() < SAME_RAD
    }

    fn check(&self, pose: &Pose2, s: &Score, runner_up: f64, area: &Region) -> FitCheck {
        let c = &self.config;
        if s.inliers < c.min_points {
            FitCheck::TooFewPoints
        } else if s.rms > c.max_rms_m {
            FitCheck::Rms
        } else if s.explained_m < c.min_explained_m {
            FitCheck::Outline
        } else if f64::from(s.stray) > c.max_stray_share * f64::from(s.inliers + s.stray) {
            FitCheck::Stray
        } else if area.distance(pose.to_world(self.model.centre())) > c.inside_area_m {
            FitCheck::OutsideArea
        } else if runner_up.is_infinite() || s.tall_seen < TALL_SEEN_MIN {
            FitCheck::Boards
        } else if runner_up >= c.unique_ratio {
            FitCheck::Ambiguous
        } else {
            FitCheck::Valid
        }
    }
}
