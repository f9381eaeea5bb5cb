//! One frame of the console's main screen with a busy picture: 500 features (250 tracks with
//! ids, 250 lidar features), a 100,000-point trail and 20 obstacle hulls of 24 vertices, at
//! 1280x800. A frame is egui's layout and drawing of the screen plus the tessellation into
//! triangles: the CPU's share; the GPU's upload and draw are not in it.
//! `cargo bench -p robotx-groundstation --bench frame`.

use criterion::{Criterion, criterion_group, criterion_main};
use robotx_groundstation::{CommandSink, Console};
use robotx_link::CommandKind;
use robotx_msgs::{Colour, Feature, NavState, Obstacle, Point2, Pose2, Track};
use std::hint::black_box;

struct Nowhere;

impl CommandSink for Nowhere {
    fn send(&mut self, _: CommandKind, _: (f32, f32)) {}
}

/// The busy picture.
fn busy_console() -> Console<Nowhere> {
    let mut c = Console::new(Nowhere);
    let s = &mut c.state;
    let colours = [Colour::Red, Colour::Green, Colour::White, Colour::Black, Colour::Orange, Colour::Unknown];
    for k in 0..250u32 {
        let (x, y) = ((k % 25) as f64 * 6.0, (k / 25) as f64 * 6.0 - 30.0);
        let _ = s.tracks.tracks.push(Track {
            id: k,
            position: Point2 { x, y },
            colour: colours[k as usize % colours.len()],
            ..Default::default()
        });
        let _ = s.features.features.push(Feature {
            id: k,
            position: Point2 { x: x + 1.0, y: y - 1.0 },
            ..Default::default()
        });
    }
    for h in 0..20u32 {
        let (cx, cy) = ((h % 5) as f64 * 30.0, (h / 5) as f64 * 25.0 - 40.0);
        let mut o = Obstacle { id: h, colour: Colour::Black, ..Default::default() };
        for v in 0..24 {
            let a = v as f64 / 24.0 * std::f64::consts::TAU;
            let _ = o.polygon.push(Point2 { x: cx + 3.0 * a.cos(), y: cy + 3.0 * a.sin() });
        }
        let _ = s.obstacles.obstacles.push(o);
    }
    for k in 0..100_000 {
        let t = k as f64 * 0.01;
        s.push_trail([60.0 * (t * 0.05).cos() + 0.01 * t, 40.0 * (t * 0.07).sin()]);
    }
    s.nav = Some(NavState { pose: Pose2 { x: 10.0, y: 5.0, yaw: 0.3 }, valid: true, ..Default::default() });
    c
}

fn frame(cr: &mut Criterion) {
    // Side by side: the trail drawn point by point, and at the screen's resolution (1.5 px).
    for (label, trail_px) in [("trail point by point", 0.0), ("trail at 1.5 px", 1.5)] {
        let ctx = egui::Context::default();
        let mut console = busy_console();
        console.trail_px = trail_px;
        let raw = |t: f64| egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1280.0, 800.0))),
            time: Some(t),
            ..Default::default()
        };
        // Warm the fonts and the plot's memory.
        let mut t = 0.0;
        for _ in 0..3 {
            t += 0.016;
            let out = ctx.run_ui(raw(t), |ui| console.ui(ui));
            let _ = ctx.tessellate(out.shapes, out.pixels_per_point);
        }
        let out = ctx.run_ui(raw(t + 0.016), |ui| console.ui(ui));
        let meshes = ctx.tessellate(out.shapes, out.pixels_per_point);
        let vertices: usize = meshes
            .iter()
            .map(|m| match &m.primitive {
                egui::epaint::Primitive::Mesh(m) => m.vertices.len(),
                _ => 0,
            })
            .sum();
        eprintln!("{label}: one frame, {} meshes, {vertices} vertices", meshes.len());
        cr.bench_function(&format!("console frame, 500 features, 100k trail, 20 hulls: {label}"), |b| {
            b.iter(|| {
                t += 0.016;
                let out = ctx.run_ui(raw(t), |ui| console.ui(ui));
                black_box(ctx.tessellate(out.shapes, out.pixels_per_point))
            })
        });
    }
}

criterion_group!(benches, frame);
criterion_main!(benches);
