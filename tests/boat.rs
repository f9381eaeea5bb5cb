//! `robotx run --config BOAT --check` against fake devices through the real drivers: a GPS
//! and an OCU on pseudo-terminals, the fake Roboteq on a third, the DAQ and the Velodyne on
//! loopback UDP. Every device is reported ok with what it gave, and no motor moved; a missing
//! device fails the check by name; a malformed boat file is refused with its line and field.

use robotx_drivers::daq::wire::{FrameHeader, encode};
use robotx_drivers::ocu::sentence;
use robotx_drivers::roboteq::FakeRoboteq;
use serialport::SerialPort;
use std::io::Write;
use std::net::UdpSocket;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

fn robotx(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_robotx")).args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

/// A port free on loopback now.
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

#[test]
fn check_opens_every_device_and_moves_no_motor() {
    let dir = tempfile::tempdir().unwrap();
    let fake = FakeRoboteq::start(dir.path().join("roboteq")).unwrap();
    let (mut gps, gps_slave) = serialport::TTYPort::pair().unwrap();
    let (mut ocu, ocu_slave) = serialport::TTYPort::pair().unwrap();
    let (daq_port, velo_port) = (free_port(), free_port());
    // The bench camera: a directory holding VRX's 64x64 placard texture.
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    let placard = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/vrx/vrx_gz/models/placard_2022/materials/textures/Placard.png"
    );
    std::fs::copy(placard, frames.join("0000.png")).unwrap();
    let boat = format!(
        "name = \"test boat\"\n\
         [gnss]\nport = \"{}\"\nbaud = 19200\n\
         [roboteq]\nport = \"{}\"\n\
         [velodyne]\nmodel = \"hdl32e\"\nbind = \"127.0.0.1\"\ndata_port = {velo_port}\nposition_port = {}\n\
         [daq]\nbind = \"127.0.0.1:{daq_port}\"\n\
         [ocu]\nport = \"{}\"\n\
         [camera]\nfiles = \"{}\"\nwidth = 64\nheight = 64\n",
        gps_slave.name().unwrap(),
        fake.port_name(),
        free_port(),
        ocu_slave.name().unwrap(),
        frames.display()
    );
    let file = dir.path().join("boat.toml");
    std::fs::write(&file, boat).unwrap();

    // The devices talk for as long as the check listens.
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let log = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/nmea/gps.log")).unwrap();
    // The HDL-32E capture's data packets, sent in turn, and a stranger's zeros between them.
    let mut pcap = robotx_drivers::pcap::PcapReader::open(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/lidar/hdl32_example.pcap"
    ))
    .unwrap();
    let mut packets = Vec::new();
    while let Some(d) = pcap.next_udp().unwrap() {
        if d.payload.len() == 1206 {
            packets.push(d.payload.to_vec());
        }
    }
    assert!(packets.len() > 100);
    let talker = std::thread::spawn(move || {
        let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut lines = log.lines().filter(|l| l.starts_with('$')).cycle();
        let (mut buf, mut k) = (Vec::new(), 0u32);
        let samples = vec![0i16; 4 * 100];
        while !s.load(Ordering::Relaxed) {
            for _ in 0..5 {
                let l = lines.next().unwrap_or_default();
                let _ = gps.write_all(format!("{l}\r\n").as_bytes());
            }
            let _ = ocu.write_all(sentence(&format!("RXOCU,{k},0,M,0,0")).as_bytes());
            let h = FrameHeader {
                flags: 0,
                channels: 4,
                seq: k,
                sample_rate_hz: 250_000,
                first_sample: k as u64 * 100,
                device_time_ns: 0,
                samples_per_channel: 100,
            };
            assert!(encode(&h, &samples, &mut buf));
            let _ = udp.send_to(&buf, ("127.0.0.1", daq_port));
            let _ = udp.send_to(&packets[k as usize % packets.len()], ("127.0.0.1", velo_port));
            let _ = udp.send_to(&[0u8; 1206], ("127.0.0.1", velo_port));
            k += 1;
            std::thread::sleep(Duration::from_millis(50));
        }
        drop((gps, ocu));
    });
    let (ok, out) = robotx(&["run", "--config", file.to_str().unwrap(), "--check", "--check-wait", "2"]);
    stop.store(true, Ordering::Relaxed);
    talker.join().unwrap();
    assert!(ok, "{out}");
    for d in ["gnss", "roboteq", "velodyne", "daq", "ocu", "camera"] {
        let line = out.lines().find(|l| l.starts_with(d)).unwrap_or_else(|| panic!("no {d} line: {out}"));
        assert!(line.contains(" ok "), "{line}");
    }
    assert!(out.contains("all 6 devices ok"), "{out}");
    assert!(out.contains("1 PNG files, the first 64x64"), "{out}");
    // The zeros are not Velodyne packets: half the lidar's datagrams decode.
    let velo = out.lines().find(|l| l.starts_with("velodyne")).unwrap();
    let nums: Vec<u64> = velo.split([' ', ',']).filter_map(|w| w.parse().ok()).collect();
    assert!(nums.len() >= 2 && nums[0] + 1 >= 2 * nums[1] && nums[0] <= 2 * nums[1] + 1 && nums[1] > 0, "{velo}");
    assert!(out.contains("battery 24.6 V"), "the fake's battery, read by ?V: {out}");
    // Nothing moved, and the controller never got a release or a non-zero command.
    assert!(fake.history().iter().all(|h| h.output == [0, 0]), "{:?}", fake.history());
    let got: Vec<String> = fake.received().into_iter().map(|r| r.line).collect();
    assert!(got.iter().any(|l| l.starts_with("^RWD")), "{got:?}");
    assert!(!got.iter().any(|l| l == "!MG" || (l.starts_with("!G") && !l.ends_with(" 0"))), "{got:?}");
    drop(gps_slave);
    drop(ocu_slave);
}

#[test]
fn a_missing_device_fails_the_check_and_a_bad_file_is_refused_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("boat.toml");
    std::fs::write(&file, "name = \"b\"\n[gnss]\nport = \"/dev/robotx-no-such-gps\"\nbaud = 19200\n").unwrap();
    let (ok, out) = robotx(&["run", "--config", file.to_str().unwrap(), "--check", "--check-wait", "1"]);
    assert!(!ok && out.contains("gnss") && out.contains("FAIL") && out.contains("1 of 1 devices failed"), "{out}");

    std::fs::write(&file, "name = \"b\"\n[roboteq]\nport = \"/dev/x\"\nwatchdog_ms = 5\n").unwrap();
    let (ok, out) = robotx(&["run", "--config", file.to_str().unwrap(), "--check"]);
    assert!(!ok && out.contains("line 4") && out.contains("roboteq.watchdog_ms"), "{out}");
    // The shipped boat file reads.
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/data/boats/wamv.toml");
    let (_, out) = robotx(&["run", "--config", shipped, "--check", "--check-wait", "0.2"]);
    assert!(out.contains("boat WAM-V") && out.contains("6 devices failed"), "no WAM-V hardware here: {out}");
}
