//! NMEA 0183 framing: a byte stream cut into lines, and a line checked into a [`Sentence`]
//! (start character, `*hh` checksum, address field) before any field is read.
//!
//! A line ends at CR or LF (CRLF is one end; empty lines are skipped). A `$` or `!` inside a
//! line starts a new sentence: line noise that swallowed a terminator loses one sentence, not
//! two. The standard's limit is 82 characters including `$` and CRLF; receivers exceed it
//! (gpsd has seen 100), so lines up to [`MAX_LINE`] are taken and longer ones dropped whole.

/// The longest line taken, in bytes without the terminator (82 in the standard, plus the
/// tolerance gpsd and the `nmea` crate allow: its `SENTENCE_MAX_LEN` is 102 with CRLF).
pub const MAX_LINE: usize = 100;

/// Why a line was not taken. Every such line is counted under its reason; none is fatal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, thiserror::Error)]
pub enum Malformed {
    /// Longer than [`MAX_LINE`] before its end.
    #[error("line longer than {MAX_LINE} bytes")]
    TooLong,
    /// A byte that is not 7-bit ASCII, or a control character.
    #[error("non-ASCII or control byte")]
    NotAscii,
    /// Does not begin with `$` or `!` (garbage, or the tail of a sentence cut by a new one).
    #[error("no '$' or '!' at the start")]
    NoStart,
    /// A new `$`/`!` arrived before this sentence's end: it was cut short.
    #[error("cut short by the next sentence")]
    Truncated,
    /// No `*hh` checksum.
    #[error("no checksum")]
    NoChecksum,
    /// Something other than two hex digits after `*`.
    #[error("checksum field is not two hex digits")]
    BadChecksumField,
    /// The checksum does not match the sentence.
    #[error("checksum mismatch")]
    BadChecksum,
    /// The address field (talker + sentence type) is not 5 alphanumerics, nor `P` + maker.
    #[error("bad address field")]
    BadAddress,
    /// The checksum is right but the fields do not parse as the sentence type says.
    #[error("fields do not parse")]
    BadFields,
}

impl Malformed {
    /// Every reason, for reports.
    pub const ALL: [Malformed; 9] = [
        Malformed::TooLong,
        Malformed::NotAscii,
        Malformed::NoStart,
        Malformed::Truncated,
        Malformed::NoChecksum,
        Malformed::BadChecksumField,
        Malformed::BadChecksum,
        Malformed::BadAddress,
        Malformed::BadFields,
    ];

    /// A short name for counters and logs.
    pub fn name(self) -> &'static str {
        match self {
            Malformed::TooLong => "too_long",
            Malformed::NotAscii => "not_ascii",
            Malformed::NoStart => "no_start",
            Malformed::Truncated => "truncated",
            Malformed::NoChecksum => "no_checksum",
            Malformed::BadChecksumField => "bad_checksum_field",
            Malformed::BadChecksum => "bad_checksum",
            Malformed::BadAddress => "bad_address",
            Malformed::BadFields => "bad_fields",
        }
    }
}

/// Gets each finished line, or the reason a piece of the stream was dropped.
pub type LineSink<'a> = dyn FnMut(Result<&[u8], Malformed>) + 'a;

/// Cuts a byte stream into lines. Holds at most [`MAX_LINE`] bytes between calls, so a
/// sentence split over two serial reads is joined.
#[derive(Debug, Default)]
pub struct LineFramer {
    buf: Vec<u8>,
    overlong: bool,
}

impl LineFramer {
    /// An empty framer.
    pub fn new() -> Self {
        Self { buf: Vec::with_capacity(MAX_LINE), overlong: false }
    }

    /// Feeds `bytes`; `line` gets each finished line (without its terminator) or the reason
    /// a piece of the stream was dropped.
    pub fn push(&mut self, bytes: &[u8], line: &mut LineSink<'_>) {
        for &b in bytes {
            match b {
                b'\r' | b'\n' => self.end(line),
                b'$' | b'!' => {
                    if self.overlong {
                        line(Err(Malformed::TooLong));
                    } else if !self.buf.is_empty() {
                        line(Err(if matches!(self.buf[0], b'$' | b'!') {
                            Malformed::Truncated
                        } else {
                            Malformed::NoStart
                        }));
                    }
                    self.buf.clear();
                    self.overlong = false;
                    self.buf.push(b);
                }
                _ if self.overlong => {}
                _ if self.buf.len() == MAX_LINE => {
                    self.overlong = true;
                    self.buf.clear();
                }
                _ => self.buf.push(b),
            }
        }
    }

    /// Ends the stream: a last line without a terminator is taken (logs often end so).
    pub fn finish(&mut self, line: &mut LineSink<'_>) {
        self.end(line);
    }

    /// Drops a partial line (after the port was reopened: its bytes are lost).
    pub fn reset(&mut self) {
        self.buf.clear();
        self.overlong = false;
    }

    fn end(&mut self, line: &mut LineSink<'_>) {
        if self.overlong {
            line(Err(Malformed::TooLong));
        } else if !self.buf.is_empty() {
            line(Ok(&self.buf));
        }
        self.buf.clear();
        self.overlong = false;
    }
}

/// A sentence whose start, checksum and address field are right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sentence<'a> {
    /// The whole line, `$` to checksum, as the `nmea` crate takes it.
    pub line: &'a str,
    /// Talker id: two characters (`GP`, `GN`, `HE`, `II`, `24`, ...), or `P` for proprietary.
    pub talker: &'a str,
    /// Sentence type: three letters (`GGA`), or the maker's code and type for proprietary ones.
    pub kind: &'a str,
    /// The fields after the address, before `*`, comma-separated.
    pub fields: &'a str,
}

impl<'a> Sentence<'a> {
    /// Checks a line (without terminator): ASCII, `$`/`!` start, `*hh` checksum equal to the
    /// XOR of the bytes between start and `*`, address field. Trailing blanks are allowed.
    pub fn parse(line: &'a [u8]) -> Result<Self, Malformed> {
        let line = trim_end(line);
        if line.iter().any(|&b| !(0x20..0x7f).contains(&b)) {
            return Err(Malformed::NotAscii);
        }
        let Some((&first, _)) = line.split_first() else { return Err(Malformed::NoStart) };
        if first != b'$' && first != b'!' {
            return Err(Malformed::NoStart);
        }
        let Some(star) = line.iter().rposition(|&b| b == b'*') else { return Err(Malformed::NoChecksum) };
        let hex = &line[star + 1..];
        let stated = match hex {
            [h, l] => match (hex_digit(*h), hex_digit(*l)) {
                (Some(h), Some(l)) => h << 4 | l,
                _ => return Err(Malformed::BadChecksumField),
            },
            _ => return Err(Malformed::BadChecksumField),
        };
        let body = &line[1..star];
        if checksum(body) != stated {
            return Err(Malformed::BadChecksum);
        }
        // ASCII was checked, so these are valid UTF-8.
        let text = std::str::from_utf8(line).map_err(|_| Malformed::NotAscii)?;
        let body = &text[1..star];
        let (address, fields) = body.split_once(',').ok_or(Malformed::BadAddress)?;
        if address.is_empty() || !address.bytes().all(|b| b.is_ascii_alphanumeric()) {
            return Err(Malformed::BadAddress);
        }
        let (talker, kind) = if address.len() >= 4 && address.starts_with('P') {
            ("P", &address[1..])
        } else if address.len() == 5 {
            address.split_at(2)
        } else {
            return Err(Malformed::BadAddress);
        };
        Ok(Sentence { line: text, talker, kind, fields })
    }
}

/// The NMEA checksum: XOR of the bytes between `$` and `*`.
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |c, b| c ^ b)
}

fn hex_digit(b: u8) -> Option<u8> {
    (b as char).to_digit(16).map(|d| d as u8)
}

fn trim_end(mut line: &[u8]) -> &[u8] {
    while let [rest @ .., b' ' | b'\t'] = line {
        line = rest;
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(bytes: &[u8]) -> Vec<Result<Vec<u8>, Malformed>> {
        let mut out = Vec::new();
        let mut f = LineFramer::new();
        f.push(bytes, &mut |l| out.push(l.map(|l| l.to_vec())));
        f.finish(&mut |l| out.push(l.map(|l| l.to_vec())));
        out
    }

    #[test]
    fn lines_are_cut_at_cr_lf_and_a_new_start() {
        let got = lines(b"$GPHDT,1.0,T*00\r\n\r\n$A,1\n$B$C\rfoo$D");
        let want: Vec<Result<Vec<u8>, Malformed>> = vec![
            Ok(b"$GPHDT,1.0,T*00".to_vec()),
            Ok(b"$A,1".to_vec()),
            Err(Malformed::Truncated),
            Ok(b"$C".to_vec()),
            Err(Malformed::NoStart),
            Ok(b"$D".to_vec()),
        ];
        assert_eq!(got, want);
        let long = [b'x'; MAX_LINE + 1];
        let mut s = b"$".to_vec();
        s.extend_from_slice(&long);
        s.extend_from_slice(b"\n$E\n");
        assert_eq!(lines(&s), vec![Err(Malformed::TooLong), Ok(b"$E".to_vec())]);
    }

    #[test]
    fn sentences_are_checked() {
        let s = Sentence::parse(b"$GPHDT,274.07,T*03").unwrap();
        assert_eq!((s.talker, s.kind, s.fields), ("GP", "HDT", "274.07,T"));
        assert_eq!(Sentence::parse(b"$24HDG,182.1,00.0,E,00.0,E*45").unwrap().talker, "24");
        assert_eq!(Sentence::parse(b"$GPHDT,274.07,T*04"), Err(Malformed::BadChecksum));
        assert_eq!(Sentence::parse(b"$GPHDT,274.07,T*0"), Err(Malformed::BadChecksumField));
        assert_eq!(Sentence::parse(b"$GPHDT,274.07,T"), Err(Malformed::NoChecksum));
        assert_eq!(Sentence::parse(b"GPHDT,274.07,T*03"), Err(Malformed::NoStart));
        assert_eq!(Sentence::parse(b"$GPHDT,274.\xb07,T*03"), Err(Malformed::NotAscii));
        let body = b"GPHD,1";
        let line = format!("${}*{:02X}", std::str::from_utf8(body).unwrap(), checksum(body));
        assert_eq!(Sentence::parse(line.as_bytes()), Err(Malformed::BadAddress));
    }
}
