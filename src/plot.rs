//! `robotx sim --plot F.png`: one picture of a run, what a person looks at before any log. The
//! course as the judges laid it (objects as rings in their colours, the announced areas, the
//! boundary), the boat's true track coloured by the task it was in, what the stack found (the
//! tracker's features filled in their decided colours, the gates it paired, the pinger's
//! estimate with its 95 % ellipse beside the true pinger, the fitted dock and the bay docked
//! in) and every contact.

use crate::run::RunReport;
use anyhow::{Context as _, Result, anyhow};
use plotters::prelude::*;
use plotters::style::FontStyle;
use robotx_msgs::{Colour, TaskId};
use robotx_sim::{Catalogue, Course, Flat};
use std::path::Path;

/// The font the labels are drawn in (DejaVu Sans, licence beside it in `data/fonts`).
const FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");

fn paint(c: Colour) -> RGBColor {
    match c {
        Colour::Red => RGBColor(210, 30, 30),
        Colour::Green => RGBColor(20, 150, 60),
        Colour::Orange => RGBColor(250, 130, 20),
        Colour::Yellow => RGBColor(230, 200, 0),
        Colour::Blue => RGBColor(30, 80, 220),
        Colour::White => RGBColor(235, 235, 235),
        Colour::Black => RGBColor(20, 20, 20),
        Colour::Unknown => RGBColor(150, 150, 150),
    }
}

fn task_paint(t: TaskId) -> RGBColor {
    match t {
        TaskId::None => RGBColor(120, 120, 120),
        TaskId::Navigation => RGBColor(0, 150, 200),
        TaskId::Acoustic => RGBColor(150, 60, 200),
        TaskId::Docking => RGBColor(220, 120, 0),
        TaskId::LightBuoy => RGBColor(200, 0, 120),
        TaskId::Obstacles => RGBColor(0, 160, 100),
    }
}

fn task_name(t: TaskId) -> &'static str {
    match t {
        TaskId::None => "between tasks",
        TaskId::Navigation => "navigation",
        TaskId::Acoustic => "acoustic",
        TaskId::Docking => "docking",
        TaskId::LightBuoy => "light buoy",
        TaskId::Obstacles => "obstacles",
    }
}

/// Draws `report`'s run of `course` into a PNG at `path`.
pub fn draw(course: &Course, report: &RunReport, path: &Path) -> Result<()> {
    // Registering twice (a second plot in one process) is harmless.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let catalogue = Catalogue::robotx()?;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &course.boundary_m {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let (w_px, h_px) = (1680u32, 1260u32);
    // Equal scale on both axes, the course centred.
    let (span_x, span_y) = (hi[0] - lo[0] + 20.0, hi[1] - lo[1] + 20.0);
    let scale = (f64::from(w_px - 120) / span_x).min(f64::from(h_px - 140) / span_y);
    let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let (hx, hy) = (0.5 * f64::from(w_px - 120) / scale, 0.5 * f64::from(h_px - 140) / scale);
    let root = BitMapBackend::new(path, (w_px, h_px)).into_drawing_area();
    root.fill(&RGBColor(214, 230, 240)).map_err(|e| anyhow!("{e}"))?;
    let score = &report.scorecard;
    let title = format!(
        "{}: {:.0} of {:.0} points, {} contact(s), {:.0} s",
        report.course,
        score.total,
        score.max_total,
        report.contacts.len(),
        report.simulated_s
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 30))
        .margin(20)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((cx - hx)..(cx + hx), (cy - hy)..(cy + hy))
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("east, m")
        .y_desc("north, m")
        .light_line_style(RGBColor(200, 215, 225))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let e = |r: Result<(), plotters::drawing::DrawingAreaErrorKind<_>>| r.map_err(|e| anyhow!("{e}"));
    let closed = |pts: &[[f64; 2]]| {
        let mut v: Vec<(f64, f64)> = pts.iter().map(|p| (p[0], p[1])).collect();
        if let Some(&f) = v.first() {
            v.push(f);
        }
        v
    };
    // The boundary and the announced areas.
    e(chart
        .draw_series(std::iter::once(PathElement::new(closed(&course.boundary_m), BLACK.stroke_width(2))))
        .map(|_| ()))?;
    let a = &course.announcement;
    for (task, area) in [
        (TaskId::Navigation, &a.navigation.area),
        (TaskId::Acoustic, &a.acoustic.area),
        (TaskId::Docking, &a.docking.area),
        (TaskId::LightBuoy, &a.light_buoy.area),
        (TaskId::Obstacles, &a.obstacles.area),
    ] {
        let c = task_paint(task);
        e(chart.draw_series(std::iter::once(PathElement::new(closed(area), c.mix(0.6).stroke_width(1)))).map(|_| ()))?;
        if let Some(p) = area.iter().max_by(|a, b| (a[1] - a[0]).total_cmp(&(b[1] - b[0]))) {
            e(chart
                .draw_series(std::iter::once(Text::new(
                    task_name(task),
                    (p[0] + 1.0, p[1] - 1.0),
                    ("sans-serif", 16).into_font().color(&c),
                )))
                .map(|_| ()))?;
        }
    }
    // The course's objects as the judges placed them: rings in their colours, the dock's parts.
    for (_, p) in course.placed() {
        let Some(k) = catalogue.get(&p.kind) else { continue };
        let colour = paint(p.colour_in(&catalogue));
        for f in &k.footprint {
            match *f {
                Flat::Circle { radius_m, .. } => {
                    let r = ((radius_m * scale).round() as i32).max(4);
                    e(chart
                        .draw_series(std::iter::once(Circle::new(
                            (p.position_m[0], p.position_m[1]),
                            r,
                            colour.stroke_width(2),
                        )))
                        .map(|_| ()))?;
                }
                Flat::Rect { size_m, .. } => {
                    let (s, c) = p.yaw_rad.sin_cos();
                    let at = f.centre();
                    let centre = [p.position_m[0] + c * at[0] - s * at[1], p.position_m[1] + s * at[0] + c * at[1]];
                    let corners: Vec<[f64; 2]> = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]
                        .iter()
                        .map(|[u, v]| {
                            let (lx, ly) = (u * size_m[0] / 2.0, v * size_m[1] / 2.0);
                            [centre[0] + c * lx - s * ly, centre[1] + s * lx + c * ly]
                        })
                        .collect();
                    let poly: Vec<(f64, f64)> = corners.iter().map(|q| (q[0], q[1])).collect();
                    e(chart
                        .draw_series(std::iter::once(Polygon::new(poly, RGBColor(190, 190, 190).filled())))
                        .map(|_| ()))?;
                }
            }
        }
    }
    let pinger = course.tasks.acoustic.pinger.position_m;
    e(chart
        .draw_series(std::iter::once(Cross::new((pinger[0], pinger[1]), 8, RGBColor(120, 0, 160).stroke_width(3))))
        .map(|_| ()))?;
    // The boat's track, coloured by task.
    for w in report.track.windows(2) {
        let c = task_paint(w[0].task);
        let seg = vec![(w[0].position[0], w[0].position[1]), (w[1].position[0], w[1].position[1])];
        e(chart.draw_series(std::iter::once(PathElement::new(seg, c.stroke_width(3)))).map(|_| ()))?;
    }
    // What the stack found.
    for g in &report.gates {
        let seg = vec![(g.left.x, g.left.y), (g.right.x, g.right.y)];
        let c = paint(g.left_colour);
        e(chart.draw_series(std::iter::once(PathElement::new(seg, c.mix(0.8).stroke_width(2)))).map(|_| ()))?;
    }
    for f in &report.tracks {
        let c = paint(f.colour);
        let at = (f.position.x, f.position.y);
        e(chart.draw_series(std::iter::once(Circle::new(at, 4, c.filled()))).map(|_| ()))?;
        e(chart.draw_series(std::iter::once(Circle::new(at, 4, BLACK.stroke_width(1)))).map(|_| ()))?;
    }
    if let Some(p) = report.pinger {
        let [xx, xy, yy] = p.covariance;
        // The 95 % ellipse: the covariance's eigenvectors scaled by sqrt(5.991 lambda).
        let tr = 0.5 * (xx + yy);
        let d = (0.25 * (xx - yy).powi(2) + xy * xy).sqrt();
        let (l1, l2) = ((tr + d).max(0.0), (tr - d).max(0.0));
        let ang = 0.5 * (2.0 * xy).atan2(xx - yy);
        let (a1, a2) = ((5.991 * l1).sqrt(), (5.991 * l2).sqrt());
        let ring: Vec<(f64, f64)> = (0..=48)
            .map(|k| {
                let t = k as f64 * std::f64::consts::TAU / 48.0;
                let (u, v) = (a1 * t.cos(), a2 * t.sin());
                (p.position.x + u * ang.cos() - v * ang.sin(), p.position.y + u * ang.sin() + v * ang.cos())
            })
            .collect();
        let c = task_paint(TaskId::Acoustic);
        e(chart.draw_series(std::iter::once(PathElement::new(ring, c.stroke_width(2)))).map(|_| ()))?;
        e(chart.draw_series(std::iter::once(Circle::new((p.position.x, p.position.y), 5, c.filled()))).map(|_| ()))?;
    }
    if let Some(d) = report.dock {
        let docked = report.reports.iter().find(|r| r.task == TaskId::Docking).map(|r| r.bay);
        for (b, q) in d.bays.iter().enumerate() {
            let (s, c) = d.pose.yaw.sin_cos();
            let corners: Vec<(f64, f64)> = [[3.0, 2.0], [-3.0, 2.0], [-3.0, -2.0], [3.0, -2.0], [3.0, 2.0]]
                .iter()
                .map(|[u, v]| (q.x + c * u - s * v, q.y + s * u + c * v))
                .collect();
            let colour = if docked == Some(b as i32) { RGBColor(0, 170, 0) } else { RGBColor(220, 120, 0) };
            e(chart.draw_series(std::iter::once(PathElement::new(corners, colour.stroke_width(2)))).map(|_| ()))?;
        }
    }
    for c in &report.contacts {
        e(chart
            .draw_series(std::iter::once(Cross::new((c.position.x, c.position.y), 10, RED.stroke_width(4))))
            .map(|_| ()))?;
    }
    // Legend: the track's colours, and the score per task.
    let legend =
        [TaskId::Navigation, TaskId::Acoustic, TaskId::Docking, TaskId::LightBuoy, TaskId::Obstacles, TaskId::None];
    for (i, t) in legend.iter().enumerate() {
        let y = 70 + 26 * i as i32;
        let line = score
            .task(*t)
            .map_or(task_name(*t).to_owned(), |s| format!("{}: {:.0}/{:.0}", task_name(*t), s.score, s.max));
        e(root.draw(&Rectangle::new([(w_px as i32 - 330, y), (w_px as i32 - 300, y + 14)], task_paint(*t).filled())))?;
        e(root.draw(&Text::new(line, (w_px as i32 - 290, y - 2), ("sans-serif", 18))))?;
    }
    let notes = [
        "rings: the course's objects; dots: the tracker's features in their decided colours",
        "lines between buoys: gates paired; purple x: the pinger, purple ring: its 95 % ellipse",
        "orange boxes: the fitted dock's bays, green: the one docked in; red x: a contact",
    ];
    for (i, n) in notes.iter().enumerate() {
        e(root.draw(&Text::new(*n, (90, h_px as i32 - 80 + 20 * i as i32), ("sans-serif", 16))))?;
    }
    root.present().with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
