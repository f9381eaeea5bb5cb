//! The driver against a fake GPS on a pseudo-terminal: real lines from `gps.log` (and the
//! compass's HDG from `n2kd-183-merrimac.log`), their time and date set to now as a receiver's
//! would be, written at 10 Hz; the driver reads the slave by path on its thread, the `gps`
//! node publishes under LockStep, and the receive latency is measured. Then the port vanishes
//! and comes back, and the driver reopens it.

use robotx_bus::LockStep;
use robotx_drivers::gnss::decode::compass_to_yaw;
use robotx_drivers::gnss::{Decoded, GnssConfig, GnssDriver, GpsNode, Malformed, ReceiveClock, UtcClock};
use robotx_msgs::{GpsFix, Heading, topic};
use serialport::{SerialPort, TTYPort};
use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;
use std::time::{Duration, Instant};

const EPOCHS: usize = 30;
const DAY_NS: i64 = 86_400_000_000_000;

fn data(name: &str) -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/nmea/").to_owned() + name)
        .unwrap()
}

/// gps.log cut into epochs (each from one GGA to the next).
fn epochs() -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = Vec::new();
    for l in data("gps.log").lines() {
        if l.starts_with("$GPGGA") || out.is_empty() {
            out.push(Vec::new());
        }
        out.last_mut().unwrap().push(l.trim_end().to_owned());
    }
    out
}

/// The line with its time (and RMC's date) set to `utc_ns`, checksum made again.
fn retime(line: &str, utc_ns: i64) -> String {
    let body = &line[1..line.rfind('*').unwrap()];
    let mut f: Vec<String> = body.split(',').map(str::to_owned).collect();
    let tod = utc_ns.rem_euclid(DAY_NS);
    let s = tod / 1_000_000_000;
    let hms = format!("{:02}{:02}{:02}.{:03}", s / 3600, s / 60 % 60, s % 60, tod % 1_000_000_000 / 1_000_000);
    if f[0].ends_with("GGA") || f[0].ends_with("RMC") {
        f[1] = hms;
    }
    if f[0].ends_with("RMC") {
        // Civil date from days since 1970 (Howard Hinnant's algorithm).
        let z = utc_ns.div_euclid(DAY_NS) + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z - era * 146_097;
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let d = doy - (153 * mp + 2) / 5 + 1;
        let m = if mp < 10 { mp + 3 } else { mp - 9 };
        let y = yoe + era * 400 + (m <= 2) as i64;
        f[9] = format!("{d:02}{m:02}{:02}", y % 100);
    }
    let body = f.join(",");
    let cs = body.bytes().fold(0u8, |c, b| c ^ b);
    format!("${body}*{cs:02X}\r\n")
}

/// Writes `n` epochs from `from` at 10 Hz, each stamped with the time it is sent (to 1 ms, as
/// receivers report), with merrimac's HDG after each GGA epoch and one line in ten with a
/// broken checksum. Returns the bad lines written.
fn fake_gps(master: &mut TTYPort, epochs: &[Vec<String>]) -> u64 {
    let hdg = data("n2kd-183-merrimac.log").lines().find(|l| l.starts_with("$24HDG")).unwrap().to_owned() + "\r\n";
    let mut bad = 0;
    let start = Instant::now();
    for (k, e) in epochs.iter().enumerate() {
        let due = start + Duration::from_millis(100 * k as u64);
        if let Some(w) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
        let now = UtcClock.now().0 / 1_000_000 * 1_000_000;
        let mut out = String::new();
        for (i, l) in e.iter().enumerate() {
            let mut l = retime(l, now);
            if (k * 7 + i) % 10 == 3 && !l.starts_with("$GPGGA") {
                // A bit error in a field the checksum covers.
                l = l.replacen(',', ";", 1);
                bad += 1;
            }
            out += &l;
        }
        out += &hdg;
        // Written in pieces, as a UART delivers it.
        for chunk in out.as_bytes().chunks(64) {
            master.write_all(chunk).unwrap();
        }
    }
    master.flush().unwrap();
    bad
}

fn config(port: &str) -> GnssConfig {
    GnssConfig { port: port.into(), baud: 19_200, ..GnssConfig::default() }
}

fn wait(what: &str, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while !done() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_fake_gps_on_a_pty_reaches_nav_fix_and_nav_heading_with_its_latency() {
    let (mut master, slave) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = slave.name().unwrap();
    let driver = GnssDriver::start(&config(&path), UtcClock).unwrap();
    wait("the port to open", || driver.counts().opens == 1);
    let all = epochs();
    let sent = &all[..EPOCHS];
    let bad = fake_gps(&mut master, sent);
    let lines: u64 = sent.iter().map(|e| e.len() as u64 + 1).sum();
    wait("every line", || driver.counts().lines == lines);
    let c = driver.counts();
    assert_eq!(c.malformed.get(&Malformed::BadChecksum).copied(), Some(bad), "{:?}", c.malformed);
    assert_eq!((c.malformed_total(), c.of("GGA"), c.of("HDG"), c.opens), (bad, EPOCHS as u64, EPOCHS as u64, 1));

    // The node publishes under LockStep what the thread decoded.
    let mut ls = LockStep::new();
    ls.add(GpsNode::new(driver)).unwrap();
    let fixes: Rc<RefCell<Vec<GpsFix>>> = Default::default();
    let headings: Rc<RefCell<Vec<Heading>>> = Default::default();
    let f = fixes.clone();
    ls.tap::<topic::Fix>(move |_, m| f.borrow_mut().push(*m)).unwrap();
    let h = headings.clone();
    ls.tap::<topic::Heading>(move |_, m| h.borrow_mut().push(*m)).unwrap();
    ls.run_for(Duration::from_millis(200));
    let (fixes, headings) = (fixes.borrow(), headings.borrow());
    drop(master);
    drop(slave);

    assert_eq!(fixes.len(), EPOCHS, "one fix per GGA");
    assert_eq!(headings.len(), EPOCHS, "one heading per HDG");
    // Positions as in the log (5222.3215 N 00454.5778 E first).
    assert!(
        (fixes[0].lat_deg - (52.0 + 22.3215 / 60.0)).abs() < 1e-9
            && (fixes[0].lon_deg - (4.0 + 54.5778 / 60.0)).abs() < 1e-9
    );
    for h in headings.iter() {
        assert!((h.yaw - compass_to_yaw(182.1)).abs() < 1e-5, "{}", h.yaw);
    }
    let mut lat: Vec<f32> = fixes.iter().map(|f| f.receive_latency_s).collect();
    lat.sort_by(f32::total_cmp);
    eprintln!(
        "pty receive latency over {} fixes: min {:.2} ms, median {:.2} ms, max {:.2} ms",
        lat.len(),
        lat[0] * 1e3,
        lat[lat.len() / 2] * 1e3,
        lat[lat.len() - 1] * 1e3
    );
    // From the fix's time (when the line was written, to 1 ms) to its last byte's read: not
    // negative, and well under a second even on a loaded machine.
    assert!(lat[0] >= 0.0 && lat[lat.len() - 1] < 1.0, "{lat:?}");
    assert!(fixes.iter().all(|f| !f.stale && !f.jump), "fresh and continuous");
    // Fix times increase 100 ms a step (the fake's pace), on the UTC clock.
    for w in fixes.windows(2) {
        let dt = w[1].stamp.secs_since(w[0].stamp);
        assert!((0.05..0.5).contains(&dt), "{dt}");
    }
    assert!(fixes.iter().skip(1).all(|f| f.velocity_valid), "RMC's speed");
}

#[test]
fn the_bad_lines_are_counted_and_the_port_is_reopened_when_it_comes_back() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("gnss-reopen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("gps");
    let _ = std::fs::remove_file(&link);
    let (mut master, slave) = TTYPort::pair().unwrap();
    std::os::unix::fs::symlink(slave.name().unwrap(), &link).unwrap();
    let driver = GnssDriver::start(&config(link.to_str().unwrap()), UtcClock).unwrap();
    wait("the port to open", || driver.counts().opens == 1);
    let all = epochs();
    let mut bad = fake_gps(&mut master, &all[..5]);
    let mut got = Vec::new();
    wait("5 fixes", || {
        while let Some(d) = driver.try_recv() {
            got.push(d);
        }
        got.iter().filter(|d| matches!(d, Decoded::Fix(_))).count() == 5
    });
    // Keep the master open until the reader has every line (the epoch's tail follows its GGA).
    let first: u64 = all[..5].iter().map(|e| e.len() as u64 + 1).sum();
    wait("the first 5 epochs' lines", || driver.counts().lines == first);
    // The adapter is pulled: both ends close; the driver sees the error and retries.
    drop(master);
    drop(slave);
    wait("the port error", || driver.counts().port_errors >= 1);
    // It comes back under the same name.
    let (mut master, slave) = TTYPort::pair().unwrap();
    std::fs::remove_file(&link).unwrap();
    std::os::unix::fs::symlink(slave.name().unwrap(), &link).unwrap();
    wait("the port to reopen", || driver.counts().opens == 2);
    bad += fake_gps(&mut master, &all[5..10]);
    wait("5 more fixes", || {
        while let Some(d) = driver.try_recv() {
            got.push(d);
        }
        got.iter().filter(|d| matches!(d, Decoded::Fix(_))).count() == 10
    });
    let lines: u64 = all[..10].iter().map(|e| e.len() as u64 + 1).sum();
    wait("every line counted", || driver.counts().lines == lines);
    let c = driver.counts();
    drop(driver);
    drop(master);
    drop(slave);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(bad > 0);
    assert_eq!(c.malformed.get(&Malformed::BadChecksum).copied().unwrap_or(0), bad, "{:?}", c.malformed);
    assert_eq!(c.malformed_total(), bad);
    assert_eq!((c.fixes, c.of("GGA"), c.of("HDG")), (10, 10, 10));
    assert_eq!(c.opens, 2);
}

#[test]
fn a_port_that_is_not_there_is_retried_and_bad_settings_are_refused() {
    let d = GnssDriver::start(&config("/dev/robotx-no-such-gps"), UtcClock).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(d.counts().opens, 0);
    assert!(d.try_recv().is_none());
    drop(d);
    assert!(GnssDriver::start(&GnssConfig { baud: 0, ..config("/dev/x") }, UtcClock).is_err());
    assert!(GnssDriver::start(&GnssConfig { stale_after_s: f64::NAN, ..config("/dev/x") }, UtcClock).is_err());
}
