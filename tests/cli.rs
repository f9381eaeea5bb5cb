//! The `robotx` binary end to end: record a live bus to MCAP, inspect it, replay it.

use robotx_bus::{Bus, BusConfig, CleanupGuard, wall_clock};
use robotx_msgs::{Heading, NavState, Pose2, topic};
use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn robotx() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robotx"))
}

#[test]
fn version_and_help_list_only_working_commands() {
    let out = robotx().arg("--version").output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("robotx "));
    let help = String::from_utf8_lossy(&robotx().arg("--help").output().unwrap().stdout).into_owned();
    for c in ["sim", "record", "replay", "info"] {
        assert!(help.contains(c), "{help}");
    }
}

#[test]
fn record_info_and_replay_a_live_run() {
    let cfg = BusConfig::unique();
    let _clean = CleanupGuard(cfg.clone());
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.mcap");
    let bus = Bus::new(&cfg, "test").unwrap();
    let mut nav_pub = bus.publisher::<topic::NavState>(false).unwrap();
    let mut hdg_pub = bus.publisher::<topic::Heading>(false).unwrap();

    let mut rec = robotx()
        .args(["--prefix", &cfg.prefix, "record", "--duration", "2.5", "--out"])
        .arg(&file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Publish only once the recorder has subscribed to every topic.
    let mut stderr = BufReader::new(rec.stderr.take().unwrap());
    let mut err = String::new();
    loop {
        let mut line = String::new();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "recorder exited early: {err}");
        err.push_str(&line);
        if line.contains("subscribed") {
            break;
        }
    }
    let t0 = Instant::now();
    let mut sent = 0u64;
    while t0.elapsed() < Duration::from_millis(1000) {
        let now = wall_clock();
        let nav = NavState {
            stamp: now,
            pose: Pose2 { x: sent as f64, y: 2.0, yaw: 0.5 },
            valid: true,
            ..Default::default()
        };
        nav_pub.send(now, &nav).unwrap();
        hdg_pub.send(now, &Heading { stamp: now, yaw: 0.5, ..Default::default() }).unwrap();
        sent += 1;
        std::thread::sleep(Duration::from_millis(10));
    }
    let status = rec.wait().unwrap();
    stderr.read_to_string(&mut err).unwrap();
    assert!(status.success(), "{err}");
    assert!(err.contains("recorded"), "{err}");

    let info = robotx().args(["info", "--json"]).arg(&file).output().unwrap();
    assert!(info.status.success());
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let count = |t: &str| {
        v["topics"].as_array().unwrap().iter().find(|x| x["topic"] == t).map(|x| x["messages"].as_u64().unwrap())
    };
    assert_eq!(count("nav/state"), Some(sent), "{v}");
    assert_eq!(count("nav/heading"), Some(sent));

    // The same log cut short and with bytes changed: `info` and `replay` read what is whole and
    // say the rest is not, or refuse with a message; never a panic (exit 101) or a signal.
    let bytes = std::fs::read(&file).unwrap();
    let dir2 = tempfile::tempdir().unwrap();
    for (k, (cut, flip)) in [
        (bytes.len() / 2, None),
        (bytes.len() - 3, None),
        (bytes.len(), Some(bytes.len() / 3)),
        (bytes.len(), Some(40)),
    ]
    .into_iter()
    .enumerate()
    {
        let mut b = bytes[..cut].to_vec();
        if let Some(at) = flip {
            b[at] ^= 0x5a;
        }
        let damaged = dir2.path().join(format!("damaged{k}.mcap"));
        std::fs::write(&damaged, &b).unwrap();
        for args in [vec!["info"], vec!["--prefix", cfg.prefix.as_str(), "replay", "--fast"]] {
            let out = robotx().args(&args).arg(&damaged).output().unwrap();
            let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
            let code = out.status.code();
            assert!(code.is_some() && code != Some(101), "{args:?} on damaged{k}: {:?}\n{stderr}", out.status);
            if args[0] == "info" {
                // Every message there (the damage was after the data), or it says so.
                let whole = format!("{}: {} messages\n", damaged.display(), v["messages"]);
                assert!(
                    stdout.starts_with(&whole)
                        || stdout.contains("(ends early)")
                        || (!out.status.success() && stderr.contains("Error")),
                    "info on damaged{k} says nothing of the damage: {stdout}{stderr}"
                );
            }
        }
    }

    // Replay only nav/state, four times as fast as recorded, to a subscriber.
    let mut sub = bus.subscriber::<topic::NavState>().unwrap();
    let mut hsub = bus.subscriber::<topic::Heading>().unwrap();
    let rep = robotx()
        .args(["--prefix", &cfg.prefix, "replay", "--rate", "4", "--topic", "nav/state"])
        .arg(&file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut xs = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) && (xs.len() as u64) < sent {
        sub.drain(|m| xs.push(m.pose.x)).unwrap();
        std::thread::sleep(Duration::from_micros(200));
    }
    let out = rep.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Every message arrives, in order.
    assert_eq!(xs, (0..sent).map(|k| k as f64).collect::<Vec<_>>());
    assert!(hsub.take().unwrap().is_none(), "heading was filtered out");
}

#[test]
fn bad_arguments_and_files_fail_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"nope").unwrap();
    let out = robotx().arg("info").arg(&junk).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not an MCAP file"));
    let out = robotx().args(["--prefix", "bad prefix!", "record", "--duration", "1"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bus prefix"));
    let out = robotx().args(["replay", "--topic", "no/such"]).arg(&junk).output().unwrap();
    assert!(!out.status.success());
    // A campaign's helm parameters are checked before any course runs, the field named.
    let helm = dir.path().join("helm.toml");
    std::fs::write(&helm, "[domain]\nspeed_max = -1.0\n").unwrap();
    let out = robotx().args(["campaign", "--seeds", "0..1", "--helm-config"]).arg(&helm).output().unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("domain.speed_max"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sim_runs_a_random_course_and_writes_the_scorecard() {
    let dir = tempfile::tempdir().unwrap();
    let card = dir.path().join("card.json");
    let out =
        robotx().args(["sim", "--random-course", "3", "--duration", "20", "--scorecard"]).arg(&card).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("random-3") && stdout.contains("navigation"), "{stdout}");
    // Piped, the log is plain text: its lines, and no colour codes in them.
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(log.lines().any(|l| l.contains(" INFO ")), "{log}");
    assert!(!log.contains('\x1b'), "colour codes in a piped log: {log}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&card).unwrap()).unwrap();
    let tasks: Vec<&str> = v["tasks"].as_array().unwrap().iter().map(|t| t["task"].as_str().unwrap()).collect();
    assert_eq!(tasks, ["navigation", "acoustic", "docking", "light_buoy", "obstacles"]);
    assert_eq!(v["max_total"], 101.0);
    // 20 s in, the mission has the boat through the first navigation gate and nothing else:
    // the total is that gate's points, and the tasks not yet begun score nothing.
    let score = |k: usize| v["tasks"][k]["score"].as_f64().unwrap();
    assert!(score(0) > 0.0, "{v}");
    assert!((1..5).all(|k| score(k) == 0.0), "{v}");
    assert_eq!(v["total"].as_f64().unwrap(), score(0));
}

#[test]
fn sim_refuses_a_malformed_course_naming_the_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let good = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/courses/robotx2014.toml")).unwrap();
    std::fs::write(&bad, good.replacen("colour = \"red\"", "colour = \"purple\"", 1)).unwrap();
    let out = robotx().args(["sim", "--duration", "1", "--course"]).arg(&bad).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line ") && err.contains("colour"), "{err}");
}

#[test]
fn sim_refuses_a_bad_acoustic_config_and_reports_bearings_with_a_good_one() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("acoustic.toml");
    let good = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/acoustic/acoustic.toml")).unwrap();
    std::fs::write(&bad, good.replacen("sound_speed_m_s = 1534.0", "sound_speed_m_s = 343.0", 1)).unwrap();
    let out = robotx().args(["sim", "--duration", "1", "--acoustic-config"]).arg(&bad).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sound_speed_m_s"), "{err}");
    // The file as shipped, the band searched: robotx2014's 37 kHz pinger is heard.
    let out = robotx()
        .args(["sim", "--duration", "7", "--acoustic-config"])
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/data/acoustic/acoustic.toml"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    // A ping every 2 s.
    let bearings: u32 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("acoustics: ")?.split_whitespace().next()?.parse().ok())
        .unwrap_or(0);
    assert!(bearings >= 3, "{stdout}");
}
