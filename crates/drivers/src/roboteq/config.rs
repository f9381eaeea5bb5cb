//! The driver's configuration: the port, the rates and timeouts, and how thrust maps to the
//! two channels. The boat file holds it as a table; every key has a default.

use robotx_config::{Checks, Config, Range};
use serde::Deserialize;
use std::time::Duration;

/// How the driver talks to the controller and maps thrust to its channels.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoboteqConfig {
    /// The serial device (default `/dev/ttyACM0`, the controller's USB port; a
    /// `/dev/serial/by-id/...` link survives re-enumeration).
    pub port: String,
    /// Baud rate (default 115200, the controller's; range [`Self::BAUD`]).
    pub baud: u32,
    /// Open the port exclusively (`TIOCEXCL` and `flock`), so a second driver cannot share it
    /// (default true).
    pub exclusive: bool,
    /// The controller's serial watchdog set at each open (`^RWD`), ms: with no `!` command for
    /// this long it stops the motors (default 500; range [`Self::WATCHDOG_MS`], and longer
    /// than two command periods).
    pub watchdog_ms: u16,
    /// How often the motor commands are written while they are fresh, Hz (default 20; range
    /// [`Self::COMMAND_HZ`]).
    pub command_hz: f64,
    /// How old the newest thrust command handed to the driver may be before it writes zero
    /// and stops refreshing the watchdog, s (default 0.5; range [`Self::COMMAND_TIMEOUT_S`]).
    pub command_timeout_s: f64,
    /// How often amps, volts and fault flags are asked for and telemetry sent, Hz (default
    /// 10; range [`Self::TELEMETRY_HZ`]).
    pub telemetry_hz: f64,
    /// The delay between attempts to reopen a lost port, s (default 0.5; range
    /// [`Self::RECONNECT_S`]).
    pub reconnect_s: f64,
    /// The controller's channel of the port (left) motor, 1 or 2 (default 1); the other is
    /// the starboard motor's.
    pub left_channel: u8,
    /// Largest command magnitude written, of the controller's 1000 (default 1000; range
    /// [`Self::MAX_COMMAND`]): thrust 1 maps to this.
    pub max_command: u16,
    /// Negate the port motor's command (a motor wired or mounted the other way; default
    /// false).
    pub invert_left: bool,
    /// Negate the starboard motor's command (default false).
    pub invert_right: bool,
    /// Commands smaller than this in magnitude are written as 0 (default 0, none; range
    /// [`Self::DEADBAND`], below `max_command`).
    pub deadband: u16,
    /// Largest rise of a channel's command magnitude per second, in command units (default 0:
    /// no limit; range [`Self::SLEW_PER_S`]). A fall toward zero, a reversal's way down to
    /// zero, and every stop are never limited.
    pub slew_per_s: u32,
}

impl Default for RoboteqConfig {
    fn default() -> Self {
        Self {
            port: "/dev/ttyACM0".into(),
            baud: 115_200,
            exclusive: true,
            watchdog_ms: 500,
            command_hz: 20.0,
            command_timeout_s: 0.5,
            telemetry_hz: 10.0,
            reconnect_s: 0.5,
            left_channel: 1,
            max_command: 1000,
            invert_left: false,
            invert_right: false,
            deadband: 0,
            slew_per_s: 0,
        }
    }
}

impl RoboteqConfig {
    /// Range of [`Self::baud`].
    pub const BAUD: Range = Range::new(1200.0, 921_600.0);
    /// Range of [`Self::watchdog_ms`] (0, which disables the watchdog, is refused).
    pub const WATCHDOG_MS: Range = Range::new(10.0, 65_000.0);
    /// Range of [`Self::command_hz`].
    pub const COMMAND_HZ: Range = Range::new(1.0, 200.0);
    /// Range of [`Self::command_timeout_s`].
    pub const COMMAND_TIMEOUT_S: Range = Range::new(0.01, 10.0);
    /// Range of [`Self::telemetry_hz`].
    pub const TELEMETRY_HZ: Range = Range::new(0.1, 100.0);
    /// Range of [`Self::reconnect_s`].
    pub const RECONNECT_S: Range = Range::new(0.01, 60.0);
    /// Range of [`Self::max_command`].
    pub const MAX_COMMAND: Range = Range::new(1.0, 1000.0);
    /// Range of [`Self::deadband`] (and below `max_command`).
    pub const DEADBAND: Range = Range::new(0.0, 999.0);
    /// Range of [`Self::slew_per_s`].
    pub const SLEW_PER_S: Range = Range::new(0.0, 1_000_000.0);

    /// The period of the motor command writes.
    pub fn command_period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.command_hz)
    }

    /// The period of the telemetry polls.
    pub fn telemetry_period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.telemetry_hz)
    }

    /// [`Self::command_timeout_s`] as a duration.
    pub fn command_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.command_timeout_s)
    }

    /// [`Self::reconnect_s`] as a duration.
    pub fn reconnect_delay(&self) -> Duration {
        Duration::from_secs_f64(self.reconnect_s)
    }
}

impl Config for RoboteqConfig {
    const NAME: &'static str = "roboteq config";

    fn check(&self, c: &mut Checks) {
        if self.port.is_empty() {
            c.refuse("port", "no serial device named");
        }
        c.range("baud", self.baud, Self::BAUD);
        c.range("watchdog_ms", self.watchdog_ms, Self::WATCHDOG_MS);
        c.range("command_hz", self.command_hz, Self::COMMAND_HZ);
        c.range("command_timeout_s", self.command_timeout_s, Self::COMMAND_TIMEOUT_S);
        c.range("telemetry_hz", self.telemetry_hz, Self::TELEMETRY_HZ);
        c.range("reconnect_s", self.reconnect_s, Self::RECONNECT_S);
        if self.left_channel != 1 && self.left_channel != 2 {
            c.refuse("left_channel", format!("{} is not a channel (1 or 2)", self.left_channel));
        }
        c.range("max_command", self.max_command, Self::MAX_COMMAND);
        c.range("deadband", self.deadband, Self::DEADBAND.at_most(f64::from(self.max_command) - 1.0));
        c.range("slew_per_s", self.slew_per_s, Self::SLEW_PER_S);
        if c.passed() {
            let period_ms = 1000.0 / self.command_hz;
            if f64::from(self.watchdog_ms) < 2.0 * period_ms {
                c.refuse(
                    "watchdog_ms",
                    format!("{} ms is shorter than two command periods ({period_ms:.0} ms each)", self.watchdog_ms),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_passes_and_a_file_changes_only_what_it_names() {
        RoboteqConfig::default().validate().unwrap();
        let c =
            RoboteqConfig::from_toml_str("port = \"/dev/ttyUSB3\"\nleft_channel = 2\ninvert_right = true\n").unwrap();
        assert_eq!(
            c,
            RoboteqConfig {
                port: "/dev/ttyUSB3".into(),
                left_channel: 2,
                invert_right: true,
                ..RoboteqConfig::default()
            }
        );
        assert_eq!((c.baud, c.watchdog_ms, c.telemetry_hz, c.command_timeout_s), (115_200, 500, 10.0, 0.5));
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused() {
        let e = RoboteqConfig::from_toml_str("watchdog = 500\n").unwrap_err().to_string();
        assert!(e.contains("unknown field"), "{e}");
        let e = RoboteqConfig::from_toml_str("left_channel = 3\n").unwrap_err().to_string();
        assert!(e.contains("left_channel"), "{e}");
        let e = RoboteqConfig::from_toml_str("watchdog_ms = 0\n").unwrap_err().to_string();
        assert!(e.contains("watchdog_ms"), "{e}");
        let e = RoboteqConfig::from_toml_str("watchdog_ms = 60\n").unwrap_err().to_string();
        assert!(e.contains("two command periods"), "{e}");
        let e = RoboteqConfig::from_toml_str("max_command = 400\ndeadband = 400\n").unwrap_err().to_string();
        assert!(e.contains("deadband"), "{e}");
        let e = RoboteqConfig::from_toml_str("max_command = 1001\n").unwrap_err().to_string();
        assert!(e.contains("max_command"), "{e}");
    }
}
