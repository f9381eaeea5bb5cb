//! Property tests of the packet decoders over arbitrary bytes and over mutations of the real
//! packets of the three sample captures: never a panic, and what is accepted is sane (a full
//! 1206-byte packet, columns inside the points, finite points within the model's range).
//!
//! `PROPTEST_CASES` sets the cases per property (default 2,000, so `cargo test` stays fast);
//! see the README for the million-case run.

mod common;

use common::*;
use proptest::prelude::*;
use robotx_drivers::pcap::PcapReader;
use robotx_drivers::velodyne::packet::{DATA_PACKET_LEN, MAX_COLUMNS_PER_PACKET, MAX_POINTS_PER_PACKET};
use robotx_drivers::velodyne::{
    DATA_PORT, DecoderConfig, FrameAssembler, FrameConfig, POSITION_PORT, PacketDecoder, PacketPoints, VelodyneModel,
    parse_position_packet,
};
use robotx_msgs::{LidarPoint, LidarScanMeta, Stamp};
use std::sync::OnceLock;

const MODELS: [VelodyneModel; 3] = [VelodyneModel::Vlp16, VelodyneModel::Vlp32c, VelodyneModel::Hdl32e];

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(2_000)
}

/// Payloads of one kind.
type Payloads = Vec<Vec<u8>>;

/// Every data and position payload of the three captures.
fn real() -> &'static (Payloads, Payloads) {
    static REAL: OnceLock<(Payloads, Payloads)> = OnceLock::new();
    REAL.get_or_init(|| {
        let (mut data, mut position) = (Vec::new(), Vec::new());
        for name in [VLP16, VLP32, HDL32] {
            let mut r = PcapReader::open(capture(name)).unwrap();
            while let Some(d) = r.next_udp().unwrap() {
                match d.dst.port() {
                    DATA_PORT => data.push(d.payload.to_vec()),
                    POSITION_PORT => position.push(d.payload.to_vec()),
                    _ => {}
                }
            }
        }
        assert_eq!((data.len(), position.len()), (84 + 91 + 876, 16 + 9 + 100));
        (data, position)
    })
}

/// A mutation: bytes overwritten, bit flips, then a cut or an extension.
#[derive(Clone, Debug)]
struct Mutation {
    writes: Vec<(usize, u8)>,
    flips: Vec<(usize, u8)>,
    resize: Option<usize>,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    (
        prop::collection::vec((any::<usize>(), any::<u8>()), 0..24),
        prop::collection::vec((any::<usize>(), 0u8..8), 0..8),
        prop_oneof![4 => Just(None), 1 => (0usize..1400).prop_map(Some)],
    )
        .prop_map(|(writes, flips, resize)| Mutation { writes, flips, resize })
}

fn apply(base: &[u8], m: &Mutation) -> Vec<u8> {
    let mut p = base.to_vec();
    if !p.is_empty() {
        for &(at, b) in &m.writes {
            let n = p.len();
            p[at % n] = b;
        }
        for &(at, bit) in &m.flips {
            let n = p.len();
            p[at % n] ^= 1 << bit;
        }
    }
    if let Some(len) = m.resize {
        p.resize(len, 0xA5);
    }
    p
}

/// Decodes `payload` as every model; checks what is accepted.
fn check_decode(payload: &[u8], out: &mut PacketPoints) {
    for model in MODELS {
        let decoder = PacketDecoder::new(DecoderConfig { model, ..DecoderConfig::default() });
        if decoder.decode(payload, out).is_ok() {
            assert_eq!(payload.len(), DATA_PACKET_LEN);
            let (points, columns) = (out.points(), out.columns());
            assert!(points.len() <= MAX_POINTS_PER_PACKET && columns.len() <= MAX_COLUMNS_PER_PACKET);
            let mut next = 0;
            for c in columns {
                assert!(c.start as usize == next && c.start <= c.end && c.end as usize <= points.len(), "{c:?}");
                assert!((0.0..36000.0).contains(&c.azimuth_cdeg), "{c:?}");
                next = c.end as usize;
            }
            assert_eq!(next, points.len());
            for p in points {
                let r = p.range();
                // 65535 units of 4 mm at most (VLP-32C), plus the VLP-16's vertical offsets.
                assert!(r.is_finite() && r <= 263.0, "{p:?}");
                assert!(p.time.is_finite() && (p.ring as usize) < model.spec().lasers, "{p:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..1400)) {
        let mut out = PacketPoints::new();
        check_decode(&bytes, &mut out);
        let _ = parse_position_packet(&bytes);
    }

    #[test]
    fn arbitrary_full_length_packets_never_panic(bytes in prop::collection::vec(any::<u8>(), DATA_PACKET_LEN)) {
        let mut out = PacketPoints::new();
        check_decode(&bytes, &mut out);
    }

    #[test]
    fn mutated_real_packets_never_panic(pick in any::<prop::sample::Index>(), m in mutation()) {
        let (data, position) = real();
        let mut out = PacketPoints::new();
        check_decode(&apply(&data[pick.index(data.len())], &m), &mut out);
        let _ = parse_position_packet(&apply(&position[pick.index(position.len())], &m));
    }

    /// A run of real packets, some mutated, through the assembler: counted, never a panic, and
    /// every rotation's count matches its points.
    #[test]
    fn mutated_streams_assemble_without_panic(
        start in any::<prop::sample::Index>(),
        muts in prop::collection::vec((0usize..64, mutation()), 0..6),
    ) {
        let (data, _) = real();
        let mut asm = FrameAssembler::new(FrameConfig::new(VelodyneModel::Hdl32e));
        let mut sink = |m: &LidarScanMeta, p: &[LidarPoint]| assert_eq!(m.points as usize, p.len());
        let first = start.index(data.len() - 64);
        for k in 0..64 {
            let base = &data[first + k];
            let p = match muts.iter().find(|(at, _)| *at == k) {
                Some((_, m)) => apply(base, m),
                None => base.clone(),
            };
            let _ = asm.push(&p, Stamp(1_000_000_000 + k as i64 * 552_960), &mut sink);
        }
        asm.flush(&mut sink);
        let s = asm.stats();
        prop_assert_eq!(s.packets, 64);
        prop_assert!(s.refused <= muts.len() as u64);
    }
}
