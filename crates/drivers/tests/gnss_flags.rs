//! Stale, jump, latency and time-of-day handling on realistic sentence sequences: a 1 Hz
//! receiver sending GGA then RMC per epoch (the order of the sample gps.log), each line
//! arriving 80 ms after its fix time, on a UTC clock.

use robotx_drivers::gnss::{DecodeParams, Decoded, Gnss, GnssConfig, GnssCounts};
use robotx_msgs::{FixQuality, GpsFix, Heading, Stamp};

const DAY: i64 = 86_400_000_000_000;
/// 2026-12-25 00:00 UTC in ns.
const MIDNIGHT: i64 = 20_812 * DAY;
const LAT0: f64 = 36.802_0;
const LON0: f64 = -76.191_0;
const M_PER_DEG_LAT: f64 = 111_000.0;

fn line(body: &str) -> String {
    let cs = body.bytes().fold(0u8, |c, b| c ^ b);
    format!("${body}*{cs:02X}\r\n")
}

fn hms(t_ns: i64) -> String {
    let tod = t_ns.rem_euclid(DAY);
    let s = tod / 1_000_000_000;
    let cs = (tod % 1_000_000_000) / 10_000_000;
    format!("{:02}{:02}{:02}.{:02}", s / 3600, s / 60 % 60, s % 60, cs)
}

fn lat_lon(lat: f64, lon: f64) -> String {
    let f = |v: f64, w: usize| {
        let d = v.abs().trunc();
        format!("{:0w$}{:08.5}", d as u32, (v.abs() - d) * 60.0, w = w)
    };
    format!("{},{},{},{}", f(lat, 2), if lat >= 0.0 { "N" } else { "S" }, f(lon, 3), if lon >= 0.0 { "E" } else { "W" })
}

/// GGA and RMC of one epoch at UTC `t_ns`, `north`/`east` metres from the start, moving at
/// `sog` m/s on compass course `cog`.
fn epoch(t_ns: i64, north: f64, east: f64, sog: f64, cog: f64) -> String {
    let lat = LAT0 + north / M_PER_DEG_LAT;
    let lon = LON0 + east / (M_PER_DEG_LAT * LAT0.to_radians().cos());
    let ll = lat_lon(lat, lon);
    let gga = line(&format!("GPGGA,{},{ll},1,09,0.9,12.5,M,-35.2,M,,", hms(t_ns)));
    let rmc = line(&format!("GPRMC,{},A,{ll},{:.2},{:.1},251226,,,A", hms(t_ns), sog / (1852.0 / 3600.0), cog));
    gga + &rmc
}

/// Feeds `(bytes, received)` pieces; returns the fixes, headings and counts.
fn run(pieces: &[(String, i64)], params: DecodeParams) -> (Vec<GpsFix>, Vec<Heading>, GnssCounts) {
    let mut g = Gnss::new(params);
    let (mut fixes, mut headings) = (Vec::new(), Vec::new());
    for (bytes, r) in pieces {
        g.push(bytes.as_bytes(), &mut || Stamp(*r), &mut |d| match d {
            Decoded::Fix(f) => fixes.push(f),
            Decoded::Heading(h) => headings.push(h),
        });
    }
    (fixes, headings, g.counts().clone())
}

const T0: i64 = MIDNIGHT + 15 * 3600 * 1_000_000_000; // 15:00 UTC
const SEC: i64 = 1_000_000_000;
const LAG: i64 = 80_000_000;

#[test]
fn a_track_at_two_metres_a_second_has_no_flag_and_its_latency() {
    let pieces: Vec<_> =
        (0..20).map(|k| (epoch(T0 + k * SEC, 0.0, 2.0 * k as f64, 2.0, 90.0), T0 + k * SEC + LAG)).collect();
    let (fixes, _, c) = run(&pieces, DecodeParams::default());
    assert_eq!(fixes.len(), 20);
    assert_eq!((c.stale, c.jumps, c.date_mismatch), (0, 0, 0));
    for (k, f) in fixes.iter().enumerate() {
        assert_eq!(f.stamp, Stamp(T0 + k as i64 * SEC), "the fix's own time");
        assert!((f.receive_latency_s - 0.08).abs() < 1e-6, "{}", f.receive_latency_s);
        assert!(!f.stale && !f.jump);
        assert_eq!((f.quality, f.satellites, f.hdop), (FixQuality::Gps, 9, 0.9));
        assert!((f.alt_m - (12.5 - 35.2)).abs() < 1e-4, "ellipsoid height {}", f.alt_m);
        // Velocity from the previous epoch's RMC: none for the first fix.
        assert_eq!(f.velocity_valid, k > 0);
        if k > 0 {
            assert!(
                (f.sog_mps - 2.0).abs() < 0.01 && f.cog_rad.abs() < 1e-6,
                "east is yaw 0: {} {}",
                f.sog_mps,
                f.cog_rad
            );
        }
    }
}

#[test]
fn a_repeated_fix_time_and_a_late_fix_are_stale() {
    let mut pieces: Vec<_> =
        (0..10).map(|k| (epoch(T0 + k * SEC, 0.0, 2.0 * k as f64, 2.0, 90.0), T0 + k * SEC + LAG)).collect();
    // At 5 s the receiver sends 4 s again (it lost the solution and repeats the last fix).
    pieces[5] = (epoch(T0 + 4 * SEC, 0.0, 8.0, 2.0, 90.0), T0 + 5 * SEC + LAG);
    // At 8 s a fix arrives 3 s after its time (a buffered receiver catching up).
    pieces[8] = (epoch(T0 + 8 * SEC, 0.0, 16.0, 2.0, 90.0), T0 + 11 * SEC);
    let (fixes, _, c) = run(&pieces, DecodeParams::default());
    let stale: Vec<usize> = fixes.iter().enumerate().filter(|(_, f)| f.stale).map(|(i, _)| i).collect();
    assert_eq!(stale, vec![5, 8]);
    assert_eq!(c.stale, 2);
    assert!((fixes[5].receive_latency_s - 1.08).abs() < 1e-6);
    assert!((fixes[8].receive_latency_s - 3.0).abs() < 1e-6);
    assert!(fixes.iter().all(|f| !f.jump), "a repeat is no jump");
    // With a 5 s threshold the late one is not stale; the repeat still is.
    let (fixes, _, _) = run(&pieces, DecodeParams { stale_after_s: 5.0, ..Default::default() });
    assert_eq!(fixes.iter().filter(|f| f.stale).count(), 1);
    assert!(fixes[5].stale);
}

#[test]
fn a_fifty_metre_teleport_at_two_metres_a_second_is_a_jump() {
    // Noise of ±2 m on a 2 m/s track east; at 6 s one fix 50 m north (multipath), then back.
    let noise = [0.0, 1.5, -2.0, 0.7, 1.9, -1.2, 0.0, -0.4, 2.0, -1.8, 0.3, 1.1];
    let pieces: Vec<_> = (0..12)
        .map(|k| {
            let north = noise[k as usize] + if k == 6 { 50.0 } else { 0.0 };
            (epoch(T0 + k * SEC, north, 2.0 * k as f64 - noise[(k as usize + 3) % 12], 2.0, 90.0), T0 + k * SEC + LAG)
        })
        .collect();
    let (fixes, _, c) = run(&pieces, DecodeParams::default());
    let jumps: Vec<usize> = fixes.iter().enumerate().filter(|(_, f)| f.jump).map(|(i, _)| i).collect();
    // Out and back: the jumped fix is the next one's reference.
    assert_eq!(jumps, vec![6, 7]);
    assert_eq!(c.jumps, 2);
    assert!(fixes.iter().all(|f| !f.stale));
    // A margin larger than the teleport hides it; one smaller than the noise flags noise.
    let (fixes, _, _) = run(&pieces, DecodeParams { jump_margin_m: 60.0, ..Default::default() });
    assert!(fixes.iter().all(|f| !f.jump));
    let (fixes, _, _) = run(&pieces, DecodeParams { jump_margin_m: 0.5, ..Default::default() });
    assert!(fixes.iter().filter(|f| f.jump).count() > 2);
    // Without speed (GGA only), the plausible 10 m/s: 50 m in 1 s is still a jump.
    let gga_only: Vec<_> =
        pieces.iter().map(|(b, r)| (b.split_inclusive('\n').next().unwrap().to_string(), *r)).collect();
    let (fixes, _, _) = run(&gga_only, DecodeParams::default());
    assert!(fixes.iter().all(|f| !f.velocity_valid));
    assert_eq!(fixes.iter().enumerate().filter(|(_, f)| f.jump).map(|(i, _)| i).collect::<Vec<_>>(), vec![6, 7]);
}

#[test]
fn fixes_across_midnight_keep_their_day() {
    let t = MIDNIGHT + DAY - SEC / 2; // 23:59:59.5 of the 25th
    let mk = |t: i64| line(&format!("GPGGA,{},{},1,09,0.9,12.5,M,-35.2,M,,", hms(t), lat_lon(LAT0, LON0)));
    // The second sentence is received 0.3 s after midnight, its fix time is 00:00:00.5.
    let pieces = vec![(mk(t), t + LAG), (mk(t + SEC), t + SEC + LAG), (mk(t + 2 * SEC), t + 2 * SEC + LAG)];
    let (fixes, _, c) = run(&pieces, DecodeParams::default());
    assert_eq!(fixes.iter().map(|f| f.stamp.0).collect::<Vec<_>>(), vec![t, t + SEC, t + 2 * SEC]);
    assert!(fixes.iter().all(|f| !f.stale && (f.receive_latency_s - 0.08).abs() < 1e-6));
    assert_eq!(c.stale, 0);
    // The last fix before midnight received just after it: the day before, not 24 h ahead.
    let (fixes, _, _) = run(&[(mk(t), MIDNIGHT + DAY + SEC / 4)], DecodeParams::default());
    assert_eq!(fixes[0].stamp, Stamp(t));
    assert!((fixes[0].receive_latency_s - 0.75).abs() < 1e-6);
}

#[test]
fn a_wrong_host_date_is_counted() {
    // RMC says 2026-12-25; the clock says a day later at the same time of day.
    let (_, _, c) = run(&[(epoch(T0, 0.0, 0.0, 1.0, 0.0), T0 + DAY + LAG)], DecodeParams::default());
    assert_eq!(c.date_mismatch, 1);
    let (_, _, c) = run(&[(epoch(T0, 0.0, 0.0, 1.0, 0.0), T0 + LAG)], DecodeParams::default());
    assert_eq!(c.date_mismatch, 0);
}

#[test]
fn headings_from_hdt_hdg_and_ths_are_true_enu_yaw() {
    let r = T0 + LAG;
    let text = [
        line("HEHDT,45.0,T"),
        line("HCHDG,100.0,2.0,W,12.0,E"), // 100 - 2 + 12 = 110 true
        line("GPTHS,270.0,A"),
        line("GPTHS,271.0,E"), // estimated: stale
        line("GPTHS,272.0,V"), // not valid: dropped
        line("GPTHS,,V"),
        line("HCHDG,100.0,,,,"), // no variation, no RMC: no true heading
        line("IIHDT,,T"),        // empty, as plaka.log's
    ]
    .concat();
    let (_, h, c) = run(&[(text, r)], DecodeParams::default());
    let deg: Vec<f64> = h.iter().map(|h| (90.0 - h.yaw.to_degrees()).rem_euclid(360.0)).collect();
    let want = [45.0, 110.0, 270.0, 271.0];
    assert_eq!(deg.len(), want.len(), "{deg:?}");
    for (a, b) in deg.iter().zip(want) {
        assert!((a - b).abs() < 1e-4, "{deg:?}");
    }
    assert!((h[0].yaw - 45f64.to_radians()).abs() < 1e-6, "NE is 45° from east, CCW");
    assert_eq!(h.iter().map(|h| h.stale).collect::<Vec<_>>(), vec![false, false, false, true]);
    assert!(h.iter().all(|h| h.stamp == Stamp(r) && h.receive_latency_s == 0.0 && !h.rate_valid));
    assert_eq!((c.no_data, c.no_variation, c.headings), (3, 1, 4));
    // After an RMC with variation 3° W, a bare HDG gets it.
    let text = line("GPRMC,150000.00,A,3648.12000,N,07611.46000,W,0.0,0.0,251226,3.0,W,A") + &line("HCHDG,100.0,,,,");
    let (_, h, _) = run(&[(text, r)], DecodeParams::default());
    assert_eq!(h.len(), 1);
    assert!(((90.0 - h[0].yaw.to_degrees()).rem_euclid(360.0) - 97.0).abs() < 1e-4);
}

#[test]
fn the_config_reads_from_toml_and_refuses_unknown_keys() {
    let c: GnssConfig = toml::from_str("port = \"/dev/ttyS3\"\nbaud = 38400\njump_margin_m = 5.0\n").unwrap();
    assert_eq!(c, GnssConfig { port: "/dev/ttyS3".into(), baud: 38_400, jump_margin_m: 5.0, ..GnssConfig::default() });
    assert_eq!(c.decode_params().jump_margin_m, 5.0);
    assert!(toml::from_str::<GnssConfig>("bad_key = 1\n").is_err());
    assert_eq!(toml::from_str::<GnssConfig>("").unwrap(), GnssConfig::default());
}
