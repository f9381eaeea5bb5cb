//! Replay of an MCAP log (`robotx sim --record`, `robotx run --record`): the console's picture
//! at any moment of the run, with a timeline to scrub, play/pause and a speed. The log's messages
//! are the link's bytes (the same JSON), so the picture is built by the same [`BoatState`].
//!
//! Scrubbing forward applies the messages up to the new time; scrubbing back rebuilds from the
//! start (a few hundred thousand messages decode in well under a second; of the camera frames
//! passed, only the newest is decoded).

use crate::state::BoatState;
use robotx_bus::log::Log;

/// Replay speeds offered.
pub const SPEEDS: [f64; 7] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0];

/// A log being replayed.
pub struct Replay {
    /// (log time since the first message ns, topic, bytes), in time order.
    messages: Vec<(u64, String, Vec<u8>)>,
    /// Messages applied to the state.
    applied: usize,
    /// The time shown, ns since the first message.
    pub cursor_ns: u64,
    /// Playing (else paused).
    pub playing: bool,
    /// Speed, x real time.
    pub speed: f64,
    /// Why the log ended early, if it did (a recorder killed mid-run).
    pub truncated: Option<String>,
}

impl Replay {
    /// The replay of `log`, at its start, paused.
    pub fn new(log: Log) -> Self {
        let t0 = log.messages.iter().map(|m| m.log_time).min().unwrap_or(0);
        let mut messages: Vec<(u64, String, Vec<u8>)> =
            log.messages.into_iter().map(|m| (m.log_time - t0, m.topic, m.data)).collect();
        messages.sort_by_key(|m| m.0);
        Self { messages, applied: 0, cursor_ns: 0, playing: false, speed: 1.0, truncated: log.truncated }
    }

    /// The log's length, ns.
    pub fn duration_ns(&self) -> u64 {
        self.messages.last().map_or(0, |m| m.0)
    }

    /// Messages in the log.
    pub fn len(&self) -> usize {
        self.messages.len()
    }

    /// True for a log without messages.
    pub fn is_empty(&self) -> bool {
        self.messages.is_empty()
    }

    /// Moves to `t_ns` (clamped to the log) and brings `state` there.
    pub fn seek(&mut self, t_ns: u64, state: &mut BoatState) {
        let t = t_ns.min(self.duration_ns());
        if t < self.cursor_ns {
            *state = BoatState::default();
            self.applied = 0;
        }
        // Camera frames are megabytes each and only the newest is shown: of those passed,
        // only the last is decoded.
        let mut frame = None;
        while let Some((at, topic, bytes)) = self.messages.get(self.applied) {
            if *at > t {
                break;
            }
            if topic == "sensors/camera" {
                frame = Some(bytes);
            } else {
                state.apply(topic, bytes);
            }
            self.applied += 1;
        }
        if let Some(b) = frame {
            state.apply("sensors/camera", b);
        }
        self.cursor_ns = t;
    }

    /// Advances by `dt_s` of the screen's time when playing; stops at the end.
    /// Paused, it only brings `state` to the cursor (the first frame shows the log's start).
    pub fn advance(&mut self, dt_s: f64, state: &mut BoatState) {
        if !self.playing {
            self.seek(self.cursor_ns, state);
            return;
        }
        let step = (dt_s.max(0.0) * self.speed * 1e9) as u64;
        let t = self.cursor_ns.saturating_add(step);
        self.seek(t, state);
        if self.cursor_ns >= self.duration_ns() {
            self.playing = false;
        }
    }

    /// The timeline: play/pause, the time to scrub, the speed.
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut BoatState) {
        ui.horizontal(|ui| {
            if ui.button(if self.playing { "Pause" } else { "Play" }).clicked() {
                self.playing = !self.playing;
            }
            let total = self.duration_ns() as f64 * 1e-9;
            let mut t = self.cursor_ns as f64 * 1e-9;
            let r = ui.add(egui::Slider::new(&mut t, 0.0..=total.max(1e-3)).text("s"));
            if r.changed() {
                self.seek((t * 1e9) as u64, state);
            }
            egui::ComboBox::from_label("speed").selected_text(format!("{}x", self.speed)).show_ui(ui, |ui| {
                for s in SPEEDS {
                    ui.selectable_value(&mut self.speed, s, format!("{s}x"));
                }
            });
            ui.label(format!("{} messages", self.messages.len()));
            if let Some(why) = &self.truncated {
                ui.colored_label(egui::Color32::YELLOW, format!("log cut short: {why}"));
            }
        });
    }
}
