//! The console's screen: the mode always on top with the E-STOP button, the map in the middle,
//! manual thrust, tasks and health at the side. Commands leave through a [`CommandSink`] (the
//! signed zenoh link in `robotx-gs`, a recorder in tests), so the screen is tested without a
//! boat.
//!
//! Keys: Space is E-STOP; in manual mode W/S add or take 0.1 on both motors, A/D turn by 0.1,
//! X zeroes.

use crate::state::BoatState;
use egui::{Color32, RichText};
use egui_plot::{Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points, Polygon, Text};
use robotx_link::{CommandKind, ShoreMode};
use robotx_msgs::Colour;

/// Where the console's commands go.
pub trait CommandSink {
    /// Sends one command (thrust only for [`CommandKind::Thrust`]).
    fn send(&mut self, kind: CommandKind, thrust: (f32, f32));
}

/// Manual thrust goes out at 20 Hz, the heartbeat at 5 Hz otherwise.
const THRUST_PERIOD_S: f64 = 0.05;
const HEARTBEAT_PERIOD_S: f64 = 0.2;

/// The console.
pub struct Console<S: CommandSink> {
    /// What the boat sent.
    pub state: BoatState,
    /// Where commands go.
    pub sink: S,
    /// The mode the operator chose.
    pub mode: ShoreMode,
    /// Port and starboard thrust for manual mode, -1..1.
    pub thrust: (f32, f32),
    /// The operator pressed E-STOP and has not released it.
    pub estop_pressed: bool,
    /// The trail's drawing resolution, px: points closer than this to the last one drawn are
    /// skipped (0: every point is drawn).
    pub trail_px: f64,
    /// A log being replayed (then nothing is sent: the console only watches).
    pub replay: Option<crate::replay::Replay>,
    /// The console's UTC clock, ns: what topic rates and link latencies are measured on.
    pub clock: fn() -> i64,
    camera_tex: Option<(robotx_msgs::Stamp, egui::TextureHandle)>,
    last_frame_s: Option<f64>,
    next_send_s: f64,
}

/// The helm's combined objective as a polar heat map (the paper's fig. 11): course around,
/// speed outward, north up; dark for low utility, yellow for high; the chosen course and speed
/// as a white dot.
pub fn objective(ui: &mut egui::Ui, m: &robotx_msgs::HelmGridMeta, g: &[f32]) {
    let side = ui.available_width().min(260.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(side, side), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let (c, r_max) = (rect.center(), side * 0.5 - 2.0);
    let (lo, hi) = g.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let span = (hi - lo).max(1e-6);
    let (nc, ns) = (m.courses as usize, m.speeds as usize);
    // ENU yaw to screen: east is +x, north is up.
    let at = |yaw: f64, r: f32| c + egui::vec2(yaw.cos() as f32 * r, -(yaw.sin() as f32) * r);
    let mut mesh = egui::Mesh::default();
    let dyaw = std::f64::consts::TAU / nc as f64;
    for i in 0..nc {
        let (y0, y1) = ((i as f64 - 0.5) * dyaw, (i as f64 + 0.5) * dyaw);
        for j in 0..ns {
            let (r0, r1) = (r_max * j as f32 / ns as f32, r_max * (j + 1) as f32 / ns as f32);
            let u = ((g[i * ns + j] - lo) / span).clamp(0.0, 1.0);
            let col =
                Color32::from_rgb((40.0 + 215.0 * u) as u8, (20.0 + 200.0 * u * u) as u8, (90.0 * (1.0 - u)) as u8);
            let base = mesh.vertices.len() as u32;
            for p in [at(y0, r0), at(y1, r0), at(y1, r1), at(y0, r1)] {
                mesh.colored_vertex(p, col);
            }
            mesh.add_triangle(base, base + 1, base + 2);
            mesh.add_triangle(base, base + 2, base + 3);
        }
    }
    painter.add(egui::Shape::mesh(mesh));
    let best = at(m.best_course as f64 * dyaw, r_max * (m.best_speed as f32 + 0.5) / ns as f32);
    painter.circle_filled(best, 4.0, Color32::WHITE);
    painter.text(rect.center_top(), egui::Align2::CENTER_TOP, "N", egui::FontId::proportional(12.0), Color32::WHITE);
    ui.label(format!(
        "course {:.0} deg, speed {:.2} m/s, utility {:.0}..{:.0}",
        (90.0 - m.best_course as f64 * dyaw.to_degrees()).rem_euclid(360.0),
        m.speed_max as f64 * m.best_speed as f64 / (ns.max(2) - 1) as f64,
        lo,
        hi
    ));
}

/// The 95 % ellipse of a 2-D Gaussian at (`x`, `y`) with covariance `[xx, xy, yy]`: the
/// eigenvectors of the covariance scaled by `sqrt(5.991 * lambda)` (the chi-square 95 %
/// point for two degrees of freedom), 48 points, closed. Empty for a covariance that is not one.
pub fn ellipse95(x: f64, y: f64, cov: [f64; 3]) -> Vec<[f64; 2]> {
    let [a, b, d] = cov;
    if !(a.is_finite() && b.is_finite() && d.is_finite()) {
        return Vec::new();
    }
    let (m, q) = (0.5 * (a + d), (0.25 * (a - d).powi(2) + b * b).sqrt());
    let (l1, l2) = (m + q, m - q);
    if l2 < 0.0 || l1 <= 0.0 {
        return Vec::new();
    }
    let theta = 0.5 * (2.0 * b).atan2(a - d);
    let (r1, r2) = ((5.991 * l1).sqrt(), (5.991 * l2).sqrt());
    (0..=48)
        .map(|k| {
            let t = k as f64 / 48.0 * std::f64::consts::TAU;
            let (u, v) = (r1 * t.cos(), r2 * t.sin());
            [x + u * theta.cos() - v * theta.sin(), y + u * theta.sin() + v * theta.cos()]
        })
        .collect()
}

/// Every colour a track can have, in drawing order.
const COLOURS: [Colour; 8] = [
    Colour::Unknown,
    Colour::White,
    Colour::Black,
    Colour::Red,
    Colour::Green,
    Colour::Orange,
    Colour::Yellow,
    Colour::Blue,
];

/// The points of `trail` at least `min_m` from the last one kept, and the last point: the
/// polyline's shape at a resolution of `min_m`.
pub fn decimate(trail: impl IntoIterator<Item = [f64; 2]>, min_m: f64) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut pending = None;
    for p in trail {
        match out.last() {
            Some(q) if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) < min_m * min_m => pending = Some(p),
            _ => {
                out.push(p);
                pending = None;
            }
        }
    }
    out.extend(pending);
    out
}

/// A buoy colour on the map.
pub fn colour32(c: Colour) -> Color32 {
    match c {
        Colour::Red => Color32::from_rgb(220, 40, 40),
        Colour::Green => Color32::from_rgb(40, 180, 60),
        Colour::Orange => Color32::from_rgb(255, 140, 0),
        Colour::Yellow => Color32::from_rgb(230, 210, 0),
        Colour::Blue => Color32::from_rgb(40, 90, 230),
        Colour::White => Color32::from_rgb(240, 240, 240),
        Colour::Black => Color32::from_rgb(20, 20, 20),
        Colour::Unknown => Color32::GRAY,
    }
}

impl<S: CommandSink> Console<S> {
    /// A console sending to `sink`, in auto mode.
    pub fn new(sink: S) -> Self {
        Self {
            state: BoatState::default(),
            sink,
            mode: ShoreMode::Auto,
            thrust: (0.0, 0.0),
            estop_pressed: false,
            trail_px: 1.5,
            replay: None,
            clock: robotx_link::boat::utc_ns,
            camera_tex: None,
            last_frame_s: None,
            next_send_s: f64::NEG_INFINITY,
        }
    }

    /// The mode as the operator must see it: E-STOP over everything.
    pub fn mode_text(&self) -> &'static str {
        if self.estop_pressed || self.state.estopped() {
            "E-STOP"
        } else {
            match self.mode {
                ShoreMode::Auto => "AUTO",
                ShoreMode::Manual => "MANUAL",
            }
        }
    }

    fn estop(&mut self) {
        self.estop_pressed = true;
        self.sink.send(CommandKind::EStop, (0.0, 0.0));
    }

    fn set_mode(&mut self, m: ShoreMode) {
        if m != self.mode {
            self.mode = m;
            self.thrust = (0.0, 0.0);
            // The new mode's traffic starts now, not at the old schedule's next slot.
            self.next_send_s = f64::NEG_INFINITY;
            self.sink.send(if m == ShoreMode::Manual { CommandKind::Manual } else { CommandKind::Auto }, (0.0, 0.0));
        }
    }

    /// Draws the screen and sends what is due at `ui`'s input time.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        let dt = now - self.last_frame_s.unwrap_or(now);
        self.last_frame_s = Some(now);
        if let Some(r) = &mut self.replay {
            // A replay only watches: the timeline at the bottom, no command goes anywhere.
            r.advance(dt, &mut self.state);
            egui::Panel::bottom("timeline").show(ui, |ui| r.ui(ui, &mut self.state));
            egui::Panel::bottom("camera").resizable(true).default_size(240.0).show(ui, |ui| self.camera(ui));
            egui::Panel::right("side").default_size(280.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side(ui));
            });
            egui::CentralPanel::default().show(ui, |ui| self.map(ui));
            ui.request_repaint_after(std::time::Duration::from_secs_f64(THRUST_PERIOD_S));
            return;
        }
        self.keys(ui);
        egui::Panel::top("mode").show(ui, |ui| self.top_bar(ui));
        egui::Panel::bottom("camera").resizable(true).default_size(240.0).show(ui, |ui| self.camera(ui));
        egui::Panel::right("side").default_size(280.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.side(ui));
        });
        egui::CentralPanel::default().show(ui, |ui| self.map(ui));
        // The link's traffic: thrust at 20 Hz in manual mode, a heartbeat at 5 Hz otherwise.
        let period = if self.mode == ShoreMode::Manual { THRUST_PERIOD_S } else { HEARTBEAT_PERIOD_S };
        // Due on a fixed schedule (not "a period after the last frame"), so frames that do not
        // fall on the period do not slow the rate; a long stall restarts the schedule.
        if now >= self.next_send_s {
            self.next_send_s = if now - self.next_send_s > period { now + period } else { self.next_send_s + period };
            match self.mode {
                ShoreMode::Manual if !self.estop_pressed => self.sink.send(CommandKind::Thrust, self.thrust),
                _ => self.sink.send(CommandKind::Heartbeat, (0.0, 0.0)),
            }
        }
        ui.request_repaint_after(std::time::Duration::from_secs_f64(THRUST_PERIOD_S));
    }

    fn keys(&mut self, ui: &egui::Ui) {
        use egui::Key;
        let pressed = |k| ui.input(|i| i.key_pressed(k));
        if pressed(Key::Space) {
            self.estop();
        }
        if self.mode == ShoreMode::Manual {
            let (mut l, mut r) = self.thrust;
            if pressed(Key::W) {
                (l, r) = (l + 0.1, r + 0.1);
            }
            if pressed(Key::S) {
                (l, r) = (l - 0.1, r - 0.1);
            }
            if pressed(Key::A) {
                (l, r) = (l - 0.1, r + 0.1);
            }
            if pressed(Key::D) {
                (l, r) = (l + 0.1, r - 0.1);
            }
            if pressed(Key::X) {
                (l, r) = (0.0, 0.0);
            }
            self.thrust = (l.clamp(-1.0, 1.0), r.clamp(-1.0, 1.0));
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let text = self.mode_text();
            let colour = match text {
                "E-STOP" => Color32::from_rgb(220, 30, 30),
                "MANUAL" => Color32::from_rgb(230, 160, 0),
                _ => Color32::from_rgb(40, 170, 70),
            };
            ui.label(RichText::new(text).size(28.0).strong().color(colour));
            ui.separator();
            let stop = egui::Button::new(RichText::new("E-STOP").size(22.0).strong().color(Color32::WHITE))
                .fill(Color32::from_rgb(200, 0, 0))
                .min_size(egui::vec2(120.0, 40.0));
            if ui.add(stop).clicked() {
                self.estop();
            }
            if ui.add_enabled(self.estop_pressed, egui::Button::new("Release")).clicked() {
                self.estop_pressed = false;
                self.sink.send(CommandKind::Release, (0.0, 0.0));
            }
            ui.separator();
            let mut m = self.mode;
            ui.selectable_value(&mut m, ShoreMode::Auto, "Auto");
            ui.selectable_value(&mut m, ShoreMode::Manual, "Manual");
            self.set_mode(m);
            ui.separator();
            let s = &self.state;
            if let Some(b) = &s.briefing {
                ui.label(format!("course {}", b.course.as_str()));
            }
            match &s.nav {
                Some(n) => ui.label(format!(
                    "x {:.1} y {:.1} m, heading {:.0} deg, {:.2} m/s",
                    n.pose.x,
                    n.pose.y,
                    90.0 - n.pose.yaw.to_degrees(),
                    n.speed()
                )),
                None => ui.label("no navigation yet"),
            };
            ui.label(format!("{} messages, {} not drawn, {} refused", s.messages, s.ignored, s.refused));
        });
    }

    fn side(&mut self, ui: &mut egui::Ui) {
        ui.heading("Manual thrust");
        let manual = self.mode == ShoreMode::Manual;
        ui.add_enabled(manual, egui::Slider::new(&mut self.thrust.0, -1.0..=1.0).text("port"));
        ui.add_enabled(manual, egui::Slider::new(&mut self.thrust.1, -1.0..=1.0).text("starboard"));
        if ui.add_enabled(manual, egui::Button::new("Zero")).clicked() {
            self.thrust = (0.0, 0.0);
        }
        if let Some(t) = self.state.thrust {
            ui.label(format!("motors: {:+.2} / {:+.2} ({:?})", t.left, t.right, t.source));
        }
        if let Some((m, g)) = &self.state.helm_grid {
            ui.separator();
            ui.heading("Helm objective");
            objective(ui, m, g);
        }
        ui.separator();
        ui.heading("Tasks");
        for (name, t) in &self.state.tasks {
            ui.label(format!("{name}: {:?} {:.0} % {}", t.state, t.progress * 100.0, t.detail.as_str()));
        }
        ui.label(format!("{} reports", self.state.reports.len()));
        ui.separator();
        ui.heading("Health");
        // Per node: its tick's p99, drops, deadline misses, inputs gone silent, and the age of
        // the data behind its output (for the e-stop chain: scan-to-thrust).
        egui::Grid::new("health").striped(true).show(ui, |ui| {
            for h in ["node", "ticks", "p99 ms", "drops", "misses", "silent", "restarts", "age p99 ms"] {
                ui.strong(h);
            }
            ui.end_row();
            for (name, h) in &self.state.health {
                ui.label(name);
                ui.label(h.ticks.to_string());
                ui.label(format!("{:.2}", h.tick_p99_ns as f64 * 1e-6));
                ui.label(h.dropped.to_string());
                ui.label(h.deadline_misses.to_string());
                ui.label(h.input_timeouts.to_string());
                ui.label(h.restarts.to_string());
                ui.label(if h.ages > 0 { format!("{:.1}", h.age_p99_ns as f64 * 1e-6) } else { "-".into() });
                ui.end_row();
            }
        });
        if !self.state.events.is_empty() {
            ui.separator();
            ui.heading("Supervisor");
            for e in self.state.events.iter().rev() {
                let text = format!(
                    "{:.1} s {} {:?}{}",
                    e.stamp.0 as f64 * 1e-9,
                    e.node.as_str(),
                    e.kind,
                    if e.detail.as_str().is_empty() { String::new() } else { format!(": {}", e.detail.as_str()) }
                );
                let bad = matches!(
                    e.kind,
                    robotx_msgs::NodeEventKind::Panicked
                        | robotx_msgs::NodeEventKind::GaveUp
                        | robotx_msgs::NodeEventKind::Stalled
                );
                ui.colored_label(if bad { Color32::from_rgb(230, 90, 60) } else { Color32::LIGHT_GRAY }, text);
            }
        }
        if !self.state.link.is_empty() {
            ui.separator();
            ui.heading("Link");
            let now = (self.clock)();
            egui::Grid::new("link").striped(true).show(ui, |ui| {
                for h in ["topic", "Hz", "latency ms", "max ms", "count"] {
                    ui.strong(h);
                }
                ui.end_row();
                for (name, l) in &self.state.link {
                    ui.label(name);
                    ui.label(format!("{:.1}", l.rate_hz(now)));
                    match l.latency_s() {
                        Some((p50, max)) => {
                            ui.label(format!("{:.1}", p50 * 1e3));
                            ui.label(format!("{:.1}", max * 1e3));
                        }
                        None => {
                            ui.label("-");
                            ui.label("-");
                        }
                    }
                    ui.label(l.count.to_string());
                    ui.end_row();
                }
            });
        }
    }

    /// The newest camera frame that crossed, with what the detectors found in that very frame
    /// (matched by stamp): placard boxes with their symbol, colour votes at the projected
    /// buoy; the light buoy's sequence beside it.
    fn camera(&mut self, ui: &mut egui::Ui) {
        // The panel's height, taken before the row (a row's own height is one line).
        let h = (ui.available_height() - 24.0).max(60.0);
        ui.horizontal(|ui| {
            ui.vertical(|ui| {
                let Some((m, px)) = &self.state.camera else {
                    ui.label("no camera frame yet");
                    return;
                };
                let tex = match &self.camera_tex {
                    Some((stamp, t)) if *stamp == m.stamp => t.clone(),
                    _ => {
                        let img = egui::ColorImage::from_rgb([m.width as usize, m.height as usize], px);
                        let t = ui.ctx().load_texture("camera", img, egui::TextureOptions::LINEAR);
                        self.camera_tex = Some((m.stamp, t.clone()));
                        t
                    }
                };
                let w = h * m.width as f32 / m.height.max(1) as f32;
                let r = ui.add(egui::Image::new(&tex).fit_to_exact_size(egui::vec2(w, h))).rect;
                let k = r.width() / m.width.max(1) as f32;
                let painter = ui.painter_at(r);
                let (placards, colours) = self.state.frame_detections();
                let mut found = Vec::new();
                for d in placards.iter().flat_map(|p| p.detections.iter()) {
                    let [x, y, bw, bh] = d.bbox.map(|v| v as f32 * k);
                    let b = egui::Rect::from_min_size(r.min + egui::vec2(x, y), egui::vec2(bw, bh));
                    painter.rect_stroke(b, 0.0, egui::Stroke::new(2.0, Color32::YELLOW), egui::StrokeKind::Outside);
                    let label = format!("{:?} {:.2}", d.shape, d.confidence);
                    painter.text(
                        b.left_top(),
                        egui::Align2::LEFT_BOTTOM,
                        &label,
                        egui::FontId::proportional(12.0),
                        Color32::YELLOW,
                    );
                    found.push(label);
                }
                let votes = colours.map_or(0, |c| c.votes.len());
                for v in colours.iter().flat_map(|c| c.votes.iter()) {
                    let at = r.min + egui::vec2(v.u * k, v.v * k);
                    painter.circle_stroke(at, 8.0, egui::Stroke::new(2.0, colour32(v.colour)));
                    painter.text(
                        at + egui::vec2(9.0, -9.0),
                        egui::Align2::LEFT_BOTTOM,
                        v.feature_id.to_string(),
                        egui::FontId::proportional(11.0),
                        colour32(v.colour),
                    );
                }
                ui.label(format!(
                    "frame {} ({}x{}): {} placards{}{}, {votes} colour votes",
                    m.seq,
                    m.width,
                    m.height,
                    found.len(),
                    if found.is_empty() { "" } else { ": " },
                    found.join(", ")
                ));
            });
            ui.vertical(|ui| {
                ui.strong("Light buoy");
                match &self.state.light {
                    Some(l) => {
                        ui.label(format!(
                            "{:?} {:?} {:?}{} ({:.2})",
                            l.colours[0],
                            l.colours[1],
                            l.colours[2],
                            if l.complete { ", complete" } else { "" },
                            l.confidence
                        ));
                    }
                    None => {
                        ui.label("no sequence yet");
                    }
                }
            });
        });
    }

    fn map(&mut self, ui: &mut egui::Ui) {
        let (s, trail_px) = (&self.state, self.trail_px);
        Plot::new("map").data_aspect(1.0).show(ui, |p| {
            // The course boundary, closed.
            if let Some(b) = s.briefing.as_ref().filter(|b| b.boundary.len() >= 3) {
                let mut ring: Vec<[f64; 2]> = b.boundary.iter().map(|q| [q.x, q.y]).collect();
                ring.push(ring[0]);
                p.line(
                    Line::new("boundary", PlotPoints::from(ring)).color(Color32::from_rgb(200, 200, 120)).width(1.5),
                );
            }
            if !s.trail.is_empty() {
                // Points closer than `trail_px` (a pixel and a half) draw nothing new: a
                // 100,000-point trail becomes what the screen can show at this zoom.
                let px_per_m = p.transform().dpos_dvalue_x().abs();
                let pts = decimate(s.trail.iter().copied(), trail_px / px_per_m.max(1e-9));
                p.line(Line::new("trail", PlotPoints::from(pts)).color(Color32::from_rgb(90, 140, 255)));
            }
            for o in s.obstacles.obstacles.iter() {
                let pts: Vec<[f64; 2]> = o.polygon.iter().map(|q| [q.x, q.y]).collect();
                if pts.len() >= 3 {
                    p.polygon(
                        Polygon::new(format!("hull {}", o.id), PlotPoints::from(pts))
                            .fill_color(colour32(o.colour).gamma_multiply(0.25))
                            .stroke(egui::Stroke::new(1.0, colour32(o.colour))),
                    );
                }
            }
            for g in s.gates.gates.iter() {
                let pts = vec![[g.left.x, g.left.y], [g.right.x, g.right.y]];
                p.line(Line::new(format!("gate {}", g.id), PlotPoints::from(pts)).color(Color32::WHITE).width(2.0));
            }
            // The lidar's raw features, faint; the tracks over them, one series a colour (a
            // series per buoy would make hundreds of plot items), each with its id.
            if !s.features.features.is_empty() {
                let pts: Vec<[f64; 2]> = s.features.features.iter().map(|f| [f.position.x, f.position.y]).collect();
                p.points(Points::new("lidar features", PlotPoints::from(pts)).radius(1.5).color(Color32::DARK_GRAY));
            }
            for c in COLOURS {
                let pts: Vec<[f64; 2]> =
                    s.tracks.tracks.iter().filter(|t| t.colour == c).map(|t| [t.position.x, t.position.y]).collect();
                if !pts.is_empty() {
                    p.points(
                        Points::new(format!("{c:?}"), PlotPoints::from(pts))
                            .radius(4.0)
                            .shape(MarkerShape::Circle)
                            .color(colour32(c)),
                    );
                }
            }
            for t in s.tracks.tracks.iter() {
                p.text(
                    Text::new("ids", PlotPoint::new(t.position.x + 1.5, t.position.y + 1.5), t.id.to_string())
                        .color(Color32::LIGHT_GRAY),
                );
            }
            // Bearing lines: 60 m from where the boat heard each ping, fading with age.
            for (k, b) in s.bearings.iter().enumerate() {
                let (x, y) = (b.vehicle.x, b.vehicle.y);
                let end = [x + 60.0 * b.azimuth.cos(), y + 60.0 * b.azimuth.sin()];
                let alpha = 0.2 + 0.8 * (k + 1) as f32 / s.bearings.len() as f32;
                p.line(
                    Line::new("bearings", PlotPoints::from(vec![[x, y], end]))
                        .color(Color32::from_rgb(255, 0, 255).gamma_multiply(alpha))
                        .width(1.0),
                );
            }
            // The particles under the ellipse: the belief's own shape.
            if let Some(c) = s.particles.as_ref().filter(|c| !c.particles.is_empty()) {
                let pts: Vec<[f64; 2]> = c.particles.iter().map(|q| [q.x, q.y]).collect();
                p.points(
                    Points::new("pinger particles", PlotPoints::from(pts))
                        .radius(1.0)
                        .color(Color32::from_rgb(255, 120, 255).gamma_multiply(0.6)),
                );
            }
            // The helm's order: the waypoints from the boat on, or the point it holds or faces.
            if let Some(c) = &s.command {
                use robotx_msgs::HelmGoal;
                let wps: Vec<[f64; 2]> = c.waypoints.iter().map(|q| [q.x, q.y]).collect();
                if !wps.is_empty() && matches!(c.goal, HelmGoal::Waypoints | HelmGoal::Dock) {
                    p.line(
                        Line::new("waypoints", PlotPoints::from(wps.clone()))
                            .color(Color32::from_rgb(0, 230, 120))
                            .style(egui_plot::LineStyle::dashed_loose()),
                    );
                    p.points(
                        Points::new("waypoints", PlotPoints::from(wps))
                            .radius(3.5)
                            .shape(MarkerShape::Cross)
                            .color(Color32::from_rgb(0, 230, 120)),
                    );
                }
                if matches!(c.goal, HelmGoal::StationKeep | HelmGoal::Observe | HelmGoal::Dock | HelmGoal::Undock)
                    && c.point.x.is_finite()
                    && c.point.y.is_finite()
                {
                    p.points(
                        Points::new("helm point", PlotPoints::from(vec![[c.point.x, c.point.y]]))
                            .radius(6.0)
                            .shape(MarkerShape::Asterisk)
                            .color(Color32::from_rgb(0, 230, 120)),
                    );
                }
                if c.goal == HelmGoal::GatePass {
                    let g = vec![[c.gate_left.x, c.gate_left.y], [c.gate_right.x, c.gate_right.y]];
                    p.line(
                        Line::new("helm gate", PlotPoints::from(g)).color(Color32::from_rgb(0, 230, 120)).width(3.0),
                    );
                }
            }
            if let Some(e) = &s.pinger {
                let ring = ellipse95(e.position.x, e.position.y, e.covariance);
                if !ring.is_empty() {
                    p.line(Line::new("pinger 95 %", PlotPoints::from(ring)).color(Color32::from_rgb(255, 0, 255)));
                }
                p.points(
                    Points::new("pinger", PlotPoints::from(vec![[e.position.x, e.position.y]]))
                        .radius(6.0)
                        .shape(MarkerShape::Diamond)
                        .color(Color32::from_rgb(255, 0, 255)),
                );
            }
            if let Some(d) = s.dock.filter(|d| d.valid) {
                let pts: Vec<[f64; 2]> = d.bays.iter().map(|q| [q.x, q.y]).collect();
                p.points(
                    Points::new("dock bays", PlotPoints::from(pts))
                        .shape(MarkerShape::Square)
                        .radius(5.0)
                        .color(Color32::from_rgb(0, 200, 200)),
                );
                let (c, sn) = (d.pose.yaw.cos(), d.pose.yaw.sin());
                let at = |f: f64, l: f64| [d.pose.x + f * c - l * sn, d.pose.y + f * sn + l * c];
                let outline = vec![at(-2.0, -8.0), at(2.0, -8.0), at(2.0, 8.0), at(-2.0, 8.0), at(-2.0, -8.0)];
                p.line(Line::new("dock", PlotPoints::from(outline)).color(Color32::from_rgb(0, 200, 200)));
            }
            if let Some(n) = &s.nav {
                // The boat: a 5 m triangle along its heading.
                let (c, sn) = (n.pose.yaw.cos(), n.pose.yaw.sin());
                let at = |f: f64, l: f64| [n.pose.x + f * c - l * sn, n.pose.y + f * sn + l * c];
                let hull = vec![at(3.0, 0.0), at(-2.0, 1.2), at(-2.0, -1.2)];
                p.polygon(
                    Polygon::new("boat", PlotPoints::from(hull))
                        .fill_color(Color32::from_rgb(255, 220, 0))
                        .stroke(egui::Stroke::new(1.5, Color32::BLACK)),
                );
            }
        });
    }
}
