//! The Roboteq serial protocol: the commands the driver sends, encoded, and the controller's
//! replies, parsed.
//!
//! Everything is ASCII and every command ends in a carriage return (`\r`). Commands that act
//! (`!` runtime commands, `^` configuration) are answered `+` when accepted and `-` when not;
//! queries (`?`) are answered `NAME=v1:v2:...`. With echo on (the controller's default) each
//! command comes back as typed before its answer; `^ECHOF 1` turns echo off. The manual's
//! units: `?A` is amps × 10 per channel (signed 16-bit), `?V` is internal and battery volts
//! × 10 and the 5 V output in millivolts, `?FF` is a bitmask (8-bit on older firmware, 16-bit
//! on newer).
//!
//! Parsing refuses anything that is not exactly one of those forms with a [`ProtocolError`];
//! it never panics and never allocates. Replies are cut into lines by a [`LineSplitter`]
//! (`\r` or `\n` ends a line; a line longer than [`MAX_LINE`] is refused whole).

use core::fmt;

/// The longest line accepted, bytes (without its terminator). The longest reply the driver
/// asks for, `V=65535:65535:65535`, is 19.
pub const MAX_LINE: usize = 64;

/// The largest motor command magnitude the controller takes (`!G` is -1000..1000).
pub const MAX_GO: i16 = 1000;

/// A motor channel of the dual-channel controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Channel 1.
    One,
    /// Channel 2.
    Two,
}

impl Channel {
    /// Both, in order.
    pub const BOTH: [Channel; 2] = [Channel::One, Channel::Two];

    /// The channel numbered `n` (1 or 2).
    pub fn from_number(n: u8) -> Option<Channel> {
        match n {
            1 => Some(Channel::One),
            2 => Some(Channel::Two),
            _ => None,
        }
    }

    /// Its number on the wire, 1 or 2.
    pub fn number(self) -> u8 {
        match self {
            Channel::One => 1,
            Channel::Two => 2,
        }
    }

    /// Its index in per-channel arrays, 0 or 1.
    pub fn index(self) -> usize {
        usize::from(self.number() - 1)
    }
}

/// A command or query the driver sends (and the fake controller understands).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Command {
    /// `!G cc nn`: the motor command of a channel, -1000..1000.
    Go {
        /// The channel.
        channel: Channel,
        /// -1000 (full reverse) .. 1000 (full forward).
        value: i16,
    },
    /// `!EX`: emergency stop (the motors stay off until [`Command::ReleaseStop`]).
    EmergencyStop,
    /// `!MG`: release the emergency stop.
    ReleaseStop,
    /// `!MS`: stop the motors.
    Stop,
    /// `?A`: motor amps of both channels.
    QueryAmps,
    /// `?V`: internal, battery and 5 V output voltages.
    QueryVolts,
    /// `?FF`: fault flags.
    QueryFaults,
    /// `^ECHOF n`: echo off (`true`, `^ECHOF 1`) or on (`false`, `^ECHOF 0`).
    EchoOff(bool),
    /// `^RWD ms`: the serial watchdog, ms (0 disables it; the manual's range is 0..65000).
    Watchdog(u16),
}

impl Command {
    /// `!G` for `channel` with `value` clamped to -1000..1000.
    pub fn go(channel: Channel, value: i16) -> Command {
        Command::Go { channel, value: value.clamp(-MAX_GO, MAX_GO) }
    }

    /// True for a `!` runtime command, the only kind that refreshes the controller's watchdog.
    pub fn is_runtime(&self) -> bool {
        matches!(self, Command::Go { .. } | Command::EmergencyStop | Command::ReleaseStop | Command::Stop)
    }

    /// Appends the command and its `\r` to `out`.
    pub fn encode_into(&self, out: &mut Vec<u8>) {
        use std::io::Write;
        // Writing to a Vec cannot fail.
        let _ = write!(out, "{self}\r");
    }

    /// The command parsed from one line (without its terminator), as the controller reads it
    /// and echoes it: a sigil (`!`, `?`, `^`), the name in capitals, then the arguments
    /// separated by spaces.
    pub fn parse(line: &[u8]) -> Result<Command, ProtocolError> {
        let text = ascii(line)?;
        let (sigil, rest) = match text.as_bytes().first() {
            Some(b'!' | b'?' | b'^') => (text.as_bytes()[0], &text[1..]),
            _ => return Err(ProtocolError::Unrecognised),
        };
        let name_len = rest.bytes().take_while(u8::is_ascii_uppercase).count();
        let (name, args) = rest.split_at(name_len);
        let mut args = args.split_ascii_whitespace();
        let mut next = || args.next();
        let cmd = match (sigil, name) {
            (b'!', "G") => {
                let channel = next().ok_or(ProtocolError::MissingArgument)?;
                let channel = int(channel, 1, 2)?;
                let value = int(next().ok_or(ProtocolError::MissingArgument)?, -1000, 1000)?;
                Command::Go {
                    channel: Channel::from_number(channel as u8).ok_or(ProtocolError::OutOfRange)?,
                    value: value as i16,
                }
            }
            (b'!', "EX") => Command::EmergencyStop,
            (b'!', "MG") => Command::ReleaseStop,
            (b'!', "MS") => Command::Stop,
            (b'?', "A") => Command::QueryAmps,
            (b'?', "V") => Command::QueryVolts,
            (b'?', "FF") => Command::QueryFaults,
            (b'^', "ECHOF") => Command::EchoOff(int(next().ok_or(ProtocolError::MissingArgument)?, 0, 1)? == 1),
            (b'^', "RWD") => Command::Watchdog(int(next().ok_or(ProtocolError::MissingArgument)?, 0, 65000)? as u16),
            _ => return Err(ProtocolError::UnknownCommand),
        };
        if next().is_some() {
            return Err(ProtocolError::ExtraArgument);
        }
        Ok(cmd)
    }
}

impl fmt::Display for Command {
    /// The command as sent, without the `\r`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Command::Go { channel, value } => write!(f, "!G {} {}", channel.number(), value),
            Command::EmergencyStop => f.write_str("!EX"),
            Command::ReleaseStop => f.write_str("!MG"),
            Command::Stop => f.write_str("!MS"),
            Command::QueryAmps => f.write_str("?A"),
            Command::QueryVolts => f.write_str("?V"),
            Command::QueryFaults => f.write_str("?FF"),
            Command::EchoOff(off) => write!(f, "^ECHOF {}", u8::from(off)),
            Command::Watchdog(ms) => write!(f, "^RWD {ms}"),
        }
    }
}

/// One line from the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reply {
    /// `+`: the command was accepted.
    Ack,
    /// `-`: the command was refused.
    Nack,
    /// `A=c1:c2`: motor amps × 10 per channel.
    Amps([i16; 2]),
    /// `V=internal:battery:5v`: internal and battery volts × 10, the 5 V output in mV.
    Volts {
        /// Internal (driver stage) volts × 10.
        internal_dv: u16,
        /// Battery volts × 10.
        battery_dv: u16,
        /// 5 V output, mV.
        five_v_mv: u16,
    },
    /// `FF=n`: the fault flags.
    Faults(u16),
    /// A command echoed back (echo on).
    Echo(Command),
}

impl Reply {
    /// Appends the reply and its `\r` to `out` (as the controller sends it).
    pub fn encode_into(&self, out: &mut Vec<u8>) {
        use std::io::Write;
        let _ = write!(out, "{self}\r");
    }
}

impl fmt::Display for Reply {
    /// The reply as sent, without the `\r`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Reply::Ack => f.write_str("+"),
            Reply::Nack => f.write_str("-"),
            Reply::Amps([a, b]) => write!(f, "A={a}:{b}"),
            Reply::Volts { internal_dv, battery_dv, five_v_mv } => {
                write!(f, "V={internal_dv}:{battery_dv}:{five_v_mv}")
            }
            Reply::Faults(n) => write!(f, "FF={n}"),
            Reply::Echo(c) => write!(f, "{c}"),
        }
    }
}

/// Why a line was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// No terminator within [`MAX_LINE`] bytes.
    #[error("line longer than {MAX_LINE} bytes")]
    TooLong,
    /// A byte outside printable ASCII.
    #[error("byte outside printable ASCII")]
    NotAscii,
    /// Not a reply the driver knows.
    #[error("unrecognised line")]
    Unrecognised,
    /// A command name the driver does not use.
    #[error("unknown command")]
    UnknownCommand,
    /// A field that is not a decimal integer.
    #[error("not a decimal integer")]
    BadNumber,
    /// A number outside its field's range.
    #[error("number out of range")]
    OutOfRange,
    /// Fewer fields than the reply has.
    #[error("too few fields")]
    MissingField,
    /// More fields than the reply has.
    #[error("too many fields")]
    ExtraField,
    /// A command without an argument it needs.
    #[error("missing argument")]
    MissingArgument,
    /// A command with more arguments than it takes.
    #[error("extra argument")]
    ExtraArgument,
}

/// The reply in `line` (without its terminator).
pub fn parse_reply(line: &[u8]) -> Result<Reply, ProtocolError> {
    let text = ascii(line)?;
    match text {
        "+" => return Ok(Reply::Ack),
        "-" => return Ok(Reply::Nack),
        _ => {}
    }
    if matches!(text.as_bytes().first(), Some(b'!' | b'?' | b'^')) {
        return Command::parse(line).map(Reply::Echo);
    }
    let Some((key, values)) = text.split_once('=') else { return Err(ProtocolError::Unrecognised) };
    match key {
        "A" => {
            let [a, b] = fields::<2>(values)?;
            let amp = |s| int(s, i16::MIN.into(), i16::MAX.into()).map(|v| v as i16);
            Ok(Reply::Amps([amp(a)?, amp(b)?]))
        }
        "V" => {
            let [i, b, v5] = fields::<3>(values)?;
            let volt = |s| int(s, 0, u16::MAX.into()).map(|v| v as u16);
            Ok(Reply::Volts { internal_dv: volt(i)?, battery_dv: volt(b)?, five_v_mv: volt(v5)? })
        }
        "FF" => {
            let [n] = fields::<1>(values)?;
            Ok(Reply::Faults(int(n, 0, u16::MAX.into())? as u16))
        }
        _ => Err(ProtocolError::Unrecognised),
    }
}

/// Cuts a byte stream into lines: `\r` or `\n` ends one, empty lines are skipped, and a line
/// longer than [`MAX_LINE`] is refused once (with [`ProtocolError::TooLong`]) and skipped to
/// its end. Holds at most [`MAX_LINE`] bytes.
#[derive(Clone, Debug)]
pub struct LineSplitter {
    buf: [u8; MAX_LINE],
    len: usize,
    /// Inside a line already refused as too long.
    overflow: bool,
}

impl Default for LineSplitter {
    fn default() -> Self {
        Self::new()
    }
}

impl LineSplitter {
    /// An empty splitter.
    pub const fn new() -> Self {
        Self { buf: [0; MAX_LINE], len: 0, overflow: false }
    }

    /// Feeds `bytes`, calling `f` with each complete line (or the refusal of an overlong one).
    pub fn push(&mut self, bytes: &[u8], mut f: impl FnMut(Result<&[u8], ProtocolError>)) {
        for &b in bytes {
            if b == b'\r' || b == b'\n' {
                if !self.overflow && self.len > 0 {
                    f(Ok(&self.buf[..self.len]));
                }
                self.len = 0;
                self.overflow = false;
            } else if self.overflow {
                // Skipping the rest of an overlong line.
            } else if self.len == MAX_LINE {
                self.overflow = true;
                self.len = 0;
                f(Err(ProtocolError::TooLong));
            } else {
                self.buf[self.len] = b;
                self.len += 1;
            }
        }
    }

    /// Forgets a partial line (after the port was reopened).
    pub fn clear(&mut self) {
        self.len = 0;
        self.overflow = false;
    }
}

/// `line` as text if it is all printable ASCII.
fn ascii(line: &[u8]) -> Result<&str, ProtocolError> {
    if line.is_empty() {
        return Err(ProtocolError::Unrecognised);
    }
    if !line.iter().all(|b| (0x20..0x7f).contains(b)) {
        return Err(ProtocolError::NotAscii);
    }
    core::str::from_utf8(line).map_err(|_| ProtocolError::NotAscii)
}

/// Exactly `N` `:`-separated fields.
fn fields<const N: usize>(s: &str) -> Result<[&str; N], ProtocolError> {
    let mut out = [""; N];
    let mut it = s.split(':');
    for slot in &mut out {
        *slot = it.next().ok_or(ProtocolError::MissingField)?;
    }
    if it.next().is_some() {
        return Err(ProtocolError::ExtraField);
    }
    Ok(out)
}

/// A decimal integer in `lo..=hi`: an optional `-`, then 1 to 6 digits (no `+`, no spaces).
fn int(s: &str, lo: i32, hi: i32) -> Result<i32, ProtocolError> {
    let digits = s.strip_prefix('-').unwrap_or(s);
    if digits.is_empty() || digits.len() > 6 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return Err(ProtocolError::BadNumber);
    }
    let mut v: i32 = 0;
    for b in digits.bytes() {
        v = v * 10 + i32::from(b - b'0');
    }
    if s.starts_with('-') {
        v = -v;
    }
    if (lo..=hi).contains(&v) { Ok(v) } else { Err(ProtocolError::OutOfRange) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(bytes: &[u8]) -> Vec<Result<Vec<u8>, ProtocolError>> {
        let mut s = LineSplitter::new();
        let mut out = Vec::new();
        s.push(bytes, |l| out.push(l.map(<[u8]>::to_vec)));
        out
    }

    #[test]
    fn commands_encode_as_the_manual_writes_them() {
        let mut b = Vec::new();
        for c in [
            Command::go(Channel::One, 500),
            Command::go(Channel::Two, -2000),
            Command::EmergencyStop,
            Command::ReleaseStop,
            Command::Stop,
            Command::QueryAmps,
            Command::QueryVolts,
            Command::QueryFaults,
            Command::EchoOff(true),
            Command::Watchdog(500),
        ] {
            c.encode_into(&mut b);
        }
        assert_eq!(b, b"!G 1 500\r!G 2 -1000\r!EX\r!MG\r!MS\r?A\r?V\r?FF\r^ECHOF 1\r^RWD 500\r");
    }

    #[test]
    fn replies_parse_and_refuse() {
        assert_eq!(parse_reply(b"+"), Ok(Reply::Ack));
        assert_eq!(parse_reply(b"-"), Ok(Reply::Nack));
        assert_eq!(parse_reply(b"A=100:-200"), Ok(Reply::Amps([100, -200])));
        assert_eq!(
            parse_reply(b"V=135:246:4730"),
            Ok(Reply::Volts { internal_dv: 135, battery_dv: 246, five_v_mv: 4730 })
        );
        assert_eq!(parse_reply(b"FF=16"), Ok(Reply::Faults(16)));
        assert_eq!(parse_reply(b"!G 2 -35"), Ok(Reply::Echo(Command::go(Channel::Two, -35))));
        assert_eq!(parse_reply(b"^ECHOF 1"), Ok(Reply::Echo(Command::EchoOff(true))));
        assert_eq!(parse_reply(b"A=100"), Err(ProtocolError::MissingField));
        assert_eq!(parse_reply(b"A=1:2:3"), Err(ProtocolError::ExtraField));
        assert_eq!(parse_reply(b"A=1x:2"), Err(ProtocolError::BadNumber));
        assert_eq!(parse_reply(b"A=40000:2"), Err(ProtocolError::OutOfRange));
        assert_eq!(parse_reply(b"A=:2"), Err(ProtocolError::BadNumber));
        assert_eq!(parse_reply(b"A=+1:2"), Err(ProtocolError::BadNumber));
        assert_eq!(parse_reply(b"V=-1:2:3"), Err(ProtocolError::OutOfRange));
        assert_eq!(parse_reply(b"FF=1:2"), Err(ProtocolError::ExtraField));
        assert_eq!(parse_reply(b"FF="), Err(ProtocolError::BadNumber));
        assert_eq!(parse_reply(b"Q=5"), Err(ProtocolError::Unrecognised));
        assert_eq!(parse_reply(b"+-"), Err(ProtocolError::Unrecognised));
        assert_eq!(parse_reply(b"A=1\x002"), Err(ProtocolError::NotAscii));
        assert_eq!(parse_reply(b"!G 3 5"), Err(ProtocolError::OutOfRange));
        assert_eq!(parse_reply(b"!G 1"), Err(ProtocolError::MissingArgument));
        assert_eq!(parse_reply(b"!G 1 2 3"), Err(ProtocolError::ExtraArgument));
        assert_eq!(parse_reply(b"!ZZ"), Err(ProtocolError::UnknownCommand));
        assert_eq!(parse_reply(b""), Err(ProtocolError::Unrecognised));
    }

    #[test]
    fn lines_are_cut_on_cr_or_lf_and_overlong_ones_refused_once() {
        assert_eq!(lines(b"+\rA=1:2\r\n\r-\n"), vec![Ok(b"+".to_vec()), Ok(b"A=1:2".to_vec()), Ok(b"-".to_vec())]);
        let mut long = vec![b'x'; MAX_LINE + 30];
        long.extend_from_slice(b"\r+\r");
        assert_eq!(lines(&long), vec![Err(ProtocolError::TooLong), Ok(b"+".to_vec())]);
        let exact = [b'y'; MAX_LINE];
        let mut s = LineSplitter::new();
        let mut n = 0;
        s.push(&exact, |_| n += 1);
        s.push(b"\r", |l| assert_eq!(l.unwrap().len(), MAX_LINE));
        assert_eq!(n, 0);
    }
}
