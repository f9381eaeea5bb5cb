//! [`Course::random`]: the 2014 layout with every position jittered and every answer (colours,
//! symbols, sequence, frequency) drawn at random, from a `ChaCha8Rng` seeded by the caller, so a
//! seed names a course. Candidates are validated; a rejected one is redrawn from the same stream.

use super::{
    AcousticTask, Announcement, Area, BayPlacard, ColourGate, Course, DockingTask, FieldAreas, LightTask, LightTiming,
    NavGate, NavigationTask, ObstacleTask, Pinger, Placed, Pose, Tasks, WAMV_BEAM_M, WorldFlat, dist,
};
use crate::catalogue::Catalogue;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotx_msgs::{Colour, GeoOrigin, Shape};

const TRIES: usize = 200;

impl Course {
    /// A random valid course for `seed` (deterministic), checked against the embedded catalogue
    /// and the WAM-V's beam. Falls back to the embedded 2014 course should no candidate pass
    /// (never seen; the generator is built to pass).
    pub fn random(seed: u64) -> Course {
        let Ok(cat) = Catalogue::robotx() else { return fallback() };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..TRIES {
            let c = candidate(&mut rng, seed, &cat);
            if c.validate(&cat, WAMV_BEAM_M).is_ok() {
                return c;
            }
        }
        fallback()
    }
}

fn fallback() -> Course {
    Course::parse(super::ROBOTX2014_TOML).unwrap_or_else(|_| unreachable_course())
}

/// Only reachable if the embedded file stopped parsing, which its tests forbid.
fn unreachable_course() -> Course {
    Course {
        faults: Vec::new(),
        name: String::new(),
        origin: GeoOrigin::default(),
        start: Pose::default(),
        boundary_m: Vec::new(),
        objects: Vec::new(),
        announcement: Announcement {
            run_time_s: 0.0,
            navigation: Area { area: Vec::new() },
            acoustic: Area { area: Vec::new() },
            docking: Area { area: Vec::new() },
            light_buoy: Area { area: Vec::new() },
            obstacles: FieldAreas { area: Vec::new(), entry_area: Vec::new(), exit_area: Vec::new() },
        },
        tasks: Tasks {
            navigation: NavigationTask { time_limit_s: 0.0, gates: Vec::new() },
            acoustic: AcousticTask {
                time_limit_s: 0.0,
                pinger: Pinger { position_m: [0.0; 2], depth_m: 0.0, frequency_hz: 0 },
                buoys: Vec::new(),
            },
            docking: DockingTask {
                time_limit_s: 0.0,
                dock: Placed::new("dock", Colour::White, [0.0; 2]),
                placards: Vec::new(),
                target: Shape::Circle,
            },
            light_buoy: LightTask {
                time_limit_s: 0.0,
                buoy: Placed::new("light_buoy", Colour::Black, [0.0; 2]),
                sequence: Vec::new(),
                timing: LightTiming::Robotx2014,
            },
            obstacles: ObstacleTask {
                time_limit_s: 0.0,
                entry_colour: Colour::Red,
                exit_colour: Colour::Red,
                entry_gates: Vec::new(),
                exit_gates: Vec::new(),
                buoys: Vec::new(),
            },
        },
    }
}

fn jitter(rng: &mut ChaCha8Rng, p: [f64; 2], by: f64) -> [f64; 2] {
    [p[0] + rng.random_range(-by..=by), p[1] + rng.random_range(-by..=by)]
}

fn along(p: [f64; 2], heading: f64, fwd: f64, left: f64) -> [f64; 2] {
    let (s, c) = heading.sin_cos();
    [p[0] + c * fwd - s * left, p[1] + s * fwd + c * left]
}

/// The judges' map of a set of points: their bounding box grown by 5-12 m on each side (drawn
/// per side, so the box's centre tells nothing), kept 1 m inside the course's boundary box.
fn area_around(rng: &mut ChaCha8Rng, pts: &[[f64; 2]], grow: [f64; 2], bounds: ([f64; 2], [f64; 2])) -> Area {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    for k in 0..2 {
        lo[k] = (lo[k] - rng.random_range(grow[0]..=grow[1])).max(bounds.0[k] + 1.0);
        hi[k] = (hi[k] + rng.random_range(grow[0]..=grow[1])).min(bounds.1[k] - 1.0);
    }
    let r = |v: f64| (v * 2.0).round() / 2.0;
    Area { area: vec![[r(lo[0]), r(lo[1])], [r(hi[0]), r(lo[1])], [r(hi[0]), r(hi[1])], [r(lo[0]), r(hi[1])]] }
}

fn candidate(rng: &mut ChaCha8Rng, seed: u64, cat: &Catalogue) -> Course {
    // Task 1: two gates 10-20 m wide, 30 m apart, red to starboard.
    let heading = rng.random_range(-0.3..=0.3);
    let c1 = jitter(rng, [25.0, 0.0], 3.0);
    let c2 = along(c1, heading, 30.0, rng.random_range(-4.0..=4.0));
    let gates: Vec<NavGate> = [c1, c2]
        .iter()
        .map(|&c| {
            let half = rng.random_range(5.0..=10.0);
            NavGate {
                red: Placed::new("marker_buoy", Colour::Red, along(c, heading, 0.0, -half)),
                green: Placed::new("marker_buoy", Colour::Green, along(c, heading, 0.0, half)),
            }
        })
        .collect();

    // Task 2: one buoy 2-5 m from the pinger, the others 8-14 m, a quarter turn apart.
    let pc = jitter(rng, [100.0, 45.0], 5.0);
    let mut colours = [Colour::Red, Colour::Green, Colour::White, Colour::Black];
    colours.shuffle(rng);
    let a0 = rng.random_range(0.0..std::f64::consts::TAU);
    let buoys: Vec<Placed> = colours
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            let r = if i == 0 { rng.random_range(2.0..=5.0) } else { rng.random_range(8.0..=14.0) };
            let a = a0 + i as f64 * std::f64::consts::FRAC_PI_2 + rng.random_range(-0.3..=0.3);
            Placed::new("marker_buoy", c, [pc[0] + r * a.cos(), pc[1] + r * a.sin()])
        })
        .collect();
    let frequency_hz = 25_000 + 500 * rng.random_range(0..=30u32);
    let pinger = Pinger { position_m: pc, depth_m: rng.random_range(1.0..=4.0), frequency_hz };

    // Task 3: the dock, placards shuffled over the bays.
    let mut symbols = [Shape::Circle, Shape::Triangle, Shape::Cross];
    symbols.shuffle(rng);
    let target = symbols[rng.random_range(0..3)];
    let dock = Placed {
        yaw_rad: rng.random_range(-0.3..=0.3),
        ..Placed::new("dock", Colour::White, jitter(rng, [160.0, 0.0], 4.0))
    };
    let placards = symbols.iter().enumerate().map(|(bay, &symbol)| BayPlacard { bay, symbol }).collect();

    // Task 4: three of four colours, none twice in a row.
    let leds = [Colour::Red, Colour::Green, Colour::Blue, Colour::Yellow];
    let mut sequence = vec![leds[rng.random_range(0..4)]];
    while sequence.len() < 3 {
        let c = leds[rng.random_range(0..4)];
        if sequence.last() != Some(&c) {
            sequence.push(c);
        }
    }
    let light = LightTask {
        time_limit_s: 300.0,
        buoy: Placed {
            yaw_rad: rng.random_range(-3.1..=3.1),
            ..Placed::new("light_buoy", Colour::Black, jitter(rng, [110.0, -10.0], 5.0))
        },
        sequence,
        timing: if rng.random_bool(0.5) { LightTiming::Robotx2014 } else { LightTiming::Vrx },
    };

    // Task 5: three entry and three exit gates 8 m apart (heading +x), 15-30 obstacles between.
    let o = jitter(rng, [40.0, -70.0], 3.0);
    let gate_row = |rng: &mut ChaCha8Rng, x: f64| {
        let mut cs = [Colour::Red, Colour::Green, Colour::Blue];
        cs.shuffle(rng);
        cs.iter()
            .enumerate()
            .map(|(k, &c)| {
                let y = o[1] + 4.0 + 12.0 * k as f64;
                ColourGate {
                    left: Placed::new("polyform_a5", c, [x, y + 8.0]),
                    right: Placed::new("polyform_a5", c, [x, y]),
                }
            })
            .collect::<Vec<_>>()
    };
    let entry_gates = gate_row(rng, o[0]);
    let exit_gates = gate_row(rng, o[0] + 50.0);
    let pick = |rng: &mut ChaCha8Rng| [Colour::Red, Colour::Green, Colour::Blue][rng.random_range(0..3)];
    let (entry_colour, exit_colour) = (pick(rng), pick(rng));
    let n = rng.random_range(15..=30usize);
    let kinds = [
        ("polyform_a3", Colour::Black),
        ("polyform_a5", Colour::Black),
        ("polyform_a7", Colour::Black),
        ("round_buoy", Colour::Orange),
        ("round_buoy", Colour::Black),
    ];
    let mut obstacles: Vec<Placed> = Vec::new();
    for _ in 0..n * 50 {
        if obstacles.len() == n {
            break;
        }
        let p = [o[0] + rng.random_range(6.0..=44.0), o[1] + rng.random_range(4.0..=36.0)];
        if obstacles.iter().all(|q| dist(q.position_m, p) >= 5.0) {
            let (k, c) = kinds[rng.random_range(0..kinds.len())];
            obstacles.push(Placed::new(k, c, p));
        }
    }

    let bounds = ([-20.0, -80.0], [190.0, 70.0]);
    let positions = |v: &[&Placed]| v.iter().map(|p| p.position_m).collect::<Vec<_>>();
    let nav_pts: Vec<[f64; 2]> = gates.iter().flat_map(|g| [g.red.position_m, g.green.position_m]).collect();
    let mut acoustic_pts = positions(&buoys.iter().collect::<Vec<_>>());
    acoustic_pts.push(pinger.position_m);
    let mut dock_pts = vec![dock.position_m];
    if let Some(k) = cat.get(&dock.kind) {
        dock_pts.extend(k.footprint.iter().flat_map(|f| WorldFlat::place(f, &dock).corners()));
    }
    let entry_pts: Vec<[f64; 2]> = entry_gates.iter().flat_map(|g| [g.left.position_m, g.right.position_m]).collect();
    let exit_pts: Vec<[f64; 2]> = exit_gates.iter().flat_map(|g| [g.left.position_m, g.right.position_m]).collect();
    let mut field_pts = positions(&obstacles.iter().collect::<Vec<_>>());
    field_pts.extend(&entry_pts);
    field_pts.extend(&exit_pts);
    let announcement = Announcement {
        run_time_s: 1800.0,
        navigation: area_around(rng, &nav_pts, [5.0, 12.0], bounds),
        acoustic: area_around(rng, &acoustic_pts, [5.0, 12.0], bounds),
        docking: area_around(rng, &dock_pts, [5.0, 12.0], bounds),
        light_buoy: area_around(rng, &[light.buoy.position_m], [8.0, 15.0], bounds),
        obstacles: FieldAreas {
            area: area_around(rng, &field_pts, [5.0, 10.0], bounds).area,
            // The gate rows are 50 m apart: 7.5-10 m either side of a row keeps the other out.
            entry_area: area_around(rng, &entry_pts, [7.5, 10.0], bounds).area,
            exit_area: area_around(rng, &exit_pts, [7.5, 10.0], bounds).area,
        },
    };
    Course {
        announcement,
        faults: Vec::new(),
        name: format!("random-{seed}"),
        origin: GeoOrigin { lat_deg: -33.724223, lon_deg: 150.679736, alt_m: 0.0 },
        start: Pose { x_m: 0.0, y_m: 0.0, yaw_rad: heading },
        boundary_m: vec![[-20.0, -80.0], [190.0, -80.0], [190.0, 70.0], [-20.0, 70.0]],
        objects: vec![Placed::new("surmark_46104", Colour::White, jitter(rng, [-5.0, 12.0], 3.0))],
        tasks: Tasks {
            navigation: NavigationTask { time_limit_s: 300.0, gates },
            acoustic: AcousticTask { time_limit_s: 600.0, pinger, buoys },
            docking: DockingTask { time_limit_s: 600.0, dock, placards, target },
            light_buoy: light,
            obstacles: ObstacleTask {
                time_limit_s: 600.0,
                entry_colour,
                exit_colour,
                entry_gates,
                exit_gates,
                buoys: obstacles,
            },
        },
    }
}
