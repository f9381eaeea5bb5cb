//! Property tests of the DAQ frame decoder, the DAQ assembler and the OCU line parser: arbitrary
//! bytes and mutations of valid input never panic, a corrupted frame is never accepted, and the
//! assembler restores any reordering, loss and repetition to the sample.
//!
//! `PROPTEST_CASES` sets the cases (256 by default; the README's run: 1,000,000).

use proptest::prelude::*;
use robotx_drivers::daq::wire::{FrameHeader, decode, encode};
use robotx_drivers::daq::{AssemblerParams, BlockAssembler};
use robotx_drivers::ocu::{parse, sentence};
use robotx_msgs::Stamp;

fn frame(first: u64, n: u16, ch: u16, seq: u32) -> (FrameHeader, Vec<i16>) {
    let h = FrameHeader {
        flags: 0,
        channels: ch,
        seq,
        sample_rate_hz: 250_000,
        first_sample: first,
        device_time_ns: 0,
        samples_per_channel: n,
    };
    let s = (0..n as u64 * ch as u64)
        .map(|i| ((first * ch as u64 + i).wrapping_mul(2_654_435_761) % 65_536) as u16 as i16)
        .collect();
    (h, s)
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(d in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = decode(&d);
    }

    #[test]
    fn a_mutated_frame_is_refused_or_is_exactly_a_valid_frame(
        n in 1u16..60, ch in 1u16..6, first in any::<u32>(),
        flips in proptest::collection::vec((any::<usize>(), 0u8..8), 1..4),
        cut in proptest::option::of(any::<usize>()),
    ) {
        let (h, s) = frame(first as u64, n, ch, 9);
        let mut d = Vec::new();
        prop_assert!(encode(&h, &s, &mut d));
        let good = d.clone();
        for (at, bit) in flips {
            let i = at % d.len();
            d[i] ^= 1 << bit;
        }
        if let Some(c) = cut {
            d.truncate(c % (d.len() + 1));
        }
        // Up to three flipped bits are within CRC-32's guaranteed detection (Hamming
        // distance 4 up to 91,607 bits): never accepted.
        prop_assert!(decode(&d).is_err() || d == good);
    }

    #[test]
    fn the_assembler_restores_any_shuffle_loss_and_repeat(
        ops in proptest::collection::vec((0u8..10, 0usize..4), 10..120),
        per_block in 50usize..400,
    ) {
        // A stream of frames of 37 samples on 2 channels; each op says what the wire does with
        // the next frame: most pass, some are lost, repeated or delayed a few places.
        let n = 37u16;
        let frames: Vec<_> = (0..ops.len()).map(|k| frame(k as u64 * n as u64, n, 2, k as u32)).collect();
        let mut wire: Vec<(usize, usize)> = Vec::new(); // (arrival slot, frame)
        let mut lost = std::collections::BTreeSet::new();
        for (k, (op, d)) in ops.iter().enumerate() {
            match op {
                0 => { lost.insert(k); }
                1 => { wire.push((2 * k, k)); wire.push((2 * k + 1, k)); }
                2 => wire.push((2 * (k + d) + 1, k)),
                _ => wire.push((2 * k, k)),
            }
        }
        wire.sort();
        let mut asm = BlockAssembler::new(AssemblerParams { samples_per_block: per_block, reorder_window: 8, ..Default::default() });
        let mut out: Vec<(u32, Vec<i16>)> = Vec::new();
        let mut sink = |m: &robotx_msgs::HydrophoneBlockMeta, s: &[i16]| out.push((m.gap_samples, s.to_vec()));
        let mut buf = Vec::new();
        for (_, k) in &wire {
            let (h, s) = &frames[*k];
            prop_assert!(encode(h, s, &mut buf));
            let f = decode(&buf).unwrap();
            asm.push(&f, Stamp::from_secs_f64(1.0), &mut sink);
        }
        asm.idle(&mut sink);
        // Every sample out is the stream's at its place; what is missing is counted as lost.
        let stream: Vec<i16> = frames.iter().flat_map(|(_, s)| s.iter().copied()).collect();
        let first = frames.iter().enumerate().find(|(k, _)| wire.first().is_some_and(|w| w.1 == *k)).map(|(k, _)| k).unwrap_or(0);
        let mut pos = first * n as usize;
        let (mut taken, mut gaps) = (0usize, 0u64);
        for (gap, s) in &out {
            pos += *gap as usize;
            gaps += *gap as u64;
            prop_assert!(s.len() <= per_block * 2);
            prop_assert_eq!(&stream[pos * 2..pos * 2 + s.len()], &s[..]);
            pos += s.len() / 2;
            taken += s.len() / 2;
        }
        let c = asm.counts();
        prop_assert_eq!(taken as u64, c.frames * n as u64);
        // The holes in the blocks are the holes counted, and no more than the frames not taken.
        prop_assert_eq!(gaps, c.lost_samples);
        prop_assert!(c.lost_samples <= (ops.len() as u64 - c.frames) * n as u64);
    }

    #[test]
    fn ocu_lines_never_panic_and_a_changed_line_is_refused(
        l in -1000i32..=1000, r in -1000i32..=1000, seq in any::<u32>(), estop in any::<bool>(),
        at in any::<usize>(), x in 1u8..=127, junk in "\\PC{0,90}",
    ) {
        let _ = parse(&junk);
        let line = sentence(&format!("RXOCU,{seq},{},M,{l},{r}", u8::from(estop)));
        prop_assert!(parse(&line).is_ok());
        let mut b = line.trim_end().as_bytes().to_vec();
        let i = 1 + at % (b.len() - 1);
        b[i] ^= x;
        if let Ok(s) = std::str::from_utf8(&b) {
            // One changed character: the XOR checksum catches it, or the frame breaks; a
            // checksum digit in the other case ("*3a" for "*3A") is the same message.
            match parse(s) {
                Err(_) => {}
                Ok(m) => prop_assert_eq!(Ok(m), parse(&line)),
            }
        }
    }
}
