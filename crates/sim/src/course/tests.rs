use super::*;

fn cat() -> Catalogue {
    Catalogue::robotx().unwrap()
}

#[test]
fn robotx2014_loads_and_validates_with_the_expected_counts() {
    let c = Course::robotx2014().unwrap();
    let t = &c.tasks;
    assert_eq!(c.name, "robotx2014");
    assert_eq!(t.navigation.gates.len(), 2);
    // Red to starboard, heading east.
    assert!(t.navigation.gates[0].heading_rad().abs() < 1e-9);
    assert_eq!(t.acoustic.pinger.frequency_hz, 37_000);
    assert_eq!(t.acoustic.buoys.len(), 4);
    assert_eq!(t.acoustic.closest_buoy().map(|i| t.acoustic.buoys[i].colour), Some(Some(Colour::Green)));
    assert_eq!(t.docking.placards.len(), 3);
    assert_eq!(cat().get(&t.docking.dock.kind).unwrap().dock.as_ref().unwrap().bays.len(), 3);
    assert_eq!(t.docking.target_bay(), Some(1));
    assert_eq!(t.light_buoy.sequence, vec![Colour::Red, Colour::Green, Colour::Blue]);
    assert_eq!(t.light_buoy.period_s(), 3.5);
    assert_eq!(t.light_buoy.colour_at(0.7), Some(Colour::Green));
    assert_eq!(t.light_buoy.colour_at(2.0), None);
    assert!(OBSTACLES.contains(&t.obstacles.buoys.len()));
    assert_eq!(t.obstacles.entry_gates.len(), 3);
    assert_eq!(c.objects[0].colour_in(&cat()), Colour::White);
    let on_disk = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/courses/robotx2014.toml");
    assert_eq!(Course::from_file(Path::new(on_disk), &cat(), WAMV_BEAM_M).unwrap(), c);
}

#[test]
fn random_courses_validate_and_are_deterministic() {
    let cat = cat();
    for seed in 0..200 {
        let c = Course::random(seed);
        assert_eq!(c.name, format!("random-{seed}"), "seed {seed} fell back to the default");
        c.validate(&cat, WAMV_BEAM_M).unwrap();
        assert!(OBSTACLES.contains(&c.tasks.obstacles.buoys.len()));
    }
    assert_eq!(Course::random(7), Course::random(7));
    assert_ne!(Course::random(7), Course::random(8));
}

/// The error for the embedded course with `from` replaced by `to`; `from` is on line `line`.
fn refused(from: &str, to: &str) -> String {
    assert!(ROBOTX2014_TOML.contains(from), "{from}");
    let text = ROBOTX2014_TOML.replacen(from, to, 1);
    Course::from_toml_str(&text, &cat(), WAMV_BEAM_M).unwrap_err().to_string()
}

fn line_of(s: &str) -> String {
    let i = ROBOTX2014_TOML.find(s).unwrap();
    format!("line {}", robotx_config::line_of(ROBOTX2014_TOML, i))
}

#[test]
fn malformed_courses_are_refused_naming_the_field_and_line() {
    // Unknown colour (a parse error).
    let s = "colour = \"white\", position_m = [108.0";
    let m = refused(s, "colour = \"purple\", position_m = [108.0");
    assert!(m.contains("colour") && m.contains("purple") && m.contains(&line_of(s)), "{m}");
    // Colour the kind does not come in.
    let m = refused(s, "colour = \"blue\", position_m = [108.0");
    assert!(m.contains("tasks.acoustic.buoys[2].colour") && m.contains(&line_of(s)), "{m}");
    // Unknown kind.
    let s = "kind = \"surmark_46104\"";
    let m = refused(s, "kind = \"surmark_99\"");
    assert!(m.contains("objects[0].kind") && m.contains("unknown kind") && m.contains(&line_of(s)), "{m}");
    // Unknown field.
    let s = "time_limit_s = 300.0\nbuoy";
    let m = refused(s, "time_limit_s = 300.0\ntime_limit_min = 5.0\nbuoy");
    let next = format!("line {}", robotx_config::line_of(ROBOTX2014_TOML, ROBOTX2014_TOML.find(s).unwrap()) + 1);
    assert!(m.contains("time_limit_min") && m.contains(&next), "{m}");
    // Overlapping objects.
    let s = "position_m = [58.0, -51.0]";
    let m = refused(s, "position_m = [58.3, -60.0]");
    assert!(m.contains("overlaps") && m.contains(&line_of(s)), "{m}");
    // A narrow gate.
    let s = "position_m = [55.0, 8.0]";
    let m = refused(s, "position_m = [55.0, 0.0]");
    assert!(m.contains("tasks.navigation.gates[1]") && m.contains("narrower") && m.contains(&line_of(s)), "{m}");
    // Repeated light colour.
    let s = "sequence = [\"red\", \"green\", \"blue\"]";
    let m = refused(s, "sequence = [\"red\", \"green\", \"green\"]");
    assert!(m.contains("tasks.light_buoy.sequence") && m.contains("twice") && m.contains(&line_of(s)), "{m}");
    // Bad pinger frequencies: off the step, out of range.
    let s = "frequency_hz = 37000";
    for bad in ["frequency_hz = 37250", "frequency_hz = 45000"] {
        let m = refused(s, bad);
        assert!(m.contains("tasks.acoustic.pinger.frequency_hz") && m.contains(&line_of(s)), "{m}");
    }
    // Outside the boundary.
    let s = "position_m = [-5.0, 12.0]";
    let m = refused(s, "position_m = [-25.0, 12.0]");
    assert!(m.contains("objects[0].position_m") && m.contains("outside") && m.contains(&line_of(s)), "{m}");
    // A bay that does not exist.
    let s = "{ bay = 2, symbol = \"cross\" }";
    let m = refused(s, "{ bay = 3, symbol = \"cross\" }");
    assert!(
        m.contains("tasks.docking.placards[2].bay") && m.contains("does not exist") && m.contains(&line_of(s)),
        "{m}"
    );
    // Unknown symbol; both yaws.
    let m = refused("target = \"circle\"", "target = \"square\"");
    assert!(m.contains("target") && m.contains("square") && m.contains(&line_of("target = \"circle\"")), "{m}");
    let m = refused("yaw_deg = 0.0 }", "yaw_deg = 0.0, yaw_rad = 0.0 }");
    assert!(m.contains("not both"), "{m}");
    // Too few obstacles; a clockwise boundary.
    let s = "    { kind = \"polyform_a3\", colour = \"black\", position_m = [50.0, -64.0] },\n";
    let text = ROBOTX2014_TOML.replacen(s, "", 1);
    let text =
        text.replacen("    { kind = \"polyform_a5\", colour = \"black\", position_m = [50.0, -55.0] },\n", "", 1);
    let text =
        text.replacen("    { kind = \"round_buoy\", colour = \"orange\", position_m = [50.0, -46.0] },\n", "", 1);
    let text =
        text.replacen("    { kind = \"polyform_a7\", colour = \"black\", position_m = [50.0, -37.0] },\n", "", 1);
    let text = text.replacen("    { kind = \"round_buoy\", colour = \"black\", position_m = [58.0, -60.0] },\n", "", 1);
    let text =
        text.replacen("    { kind = \"polyform_a3\", colour = \"black\", position_m = [58.0, -51.0] },\n", "", 1);
    let m = Course::from_toml_str(&text, &cat(), WAMV_BEAM_M).unwrap_err().to_string();
    assert!(m.contains("tasks.obstacles.buoys") && m.contains("15..=30"), "{m}");
    let s = "[[-20.0, -80.0], [190.0, -80.0], [190.0, 70.0], [-20.0, 70.0]]";
    let m = refused(s, "[[-20.0, -80.0], [-20.0, 70.0], [190.0, 70.0], [190.0, -80.0]]");
    assert!(m.contains("boundary_m") && m.contains("counter-clockwise") && m.contains(&line_of(s)), "{m}");
    // A wider boat does not fit the gates.
    let m = Course::from_toml_str(ROBOTX2014_TOML, &cat(), 6.0).unwrap_err().to_string();
    assert!(m.contains("narrower") || m.contains("wide"), "{m}");
    // Garbage never panics.
    for text in ["", "name = 3", "[tasks]\nnavigation = 1", "\u{feff}ñ = \"\"\n[[["] {
        assert!(Course::from_toml_str(text, &cat(), WAMV_BEAM_M).is_err());
    }
}

#[test]
fn a_blocked_field_is_refused() {
    let mut c = Course::robotx2014().unwrap();
    // A wall of buoys across the field at x = 62, 3.5 m apart.
    let wall: Vec<Placed> =
        (0..11).map(|i| Placed::new("polyform_a5", Colour::Black, [62.0, -67.0 + 3.5 * i as f64])).collect();
    c.tasks.obstacles.buoys.retain(|b| (b.position_m[0] - 62.0).abs() > 5.0);
    c.tasks.obstacles.buoys.extend(wall);
    let m = c.validate(&cat(), WAMV_BEAM_M).unwrap_err().to_string();
    assert!(m.contains("tasks.obstacles.buoys") && m.contains("passable"), "{m}");
}

#[test]
fn a_false_map_is_refused_naming_the_area_and_line() {
    // The light buoy outside its area.
    let s = "light_buoy = { area = [[95.0, -25.0], [125.0, -25.0], [125.0, 5.0], [95.0, 5.0]] }";
    let m = refused(s, "light_buoy = { area = [[95.0, -5.0], [125.0, -5.0], [125.0, 5.0], [95.0, 25.0]] }");
    assert!(m.contains("announcement.light_buoy.area") && m.contains(&line_of(s)), "{m}");
    // An object 1 m from the edge is too close: the map must not be a tight box.
    let m = refused(s, "light_buoy = { area = [[95.0, -25.0], [125.0, -25.0], [125.0, -9.0], [95.0, -9.0]] }");
    assert!(m.contains("announcement.light_buoy.area") && m.contains("to spare"), "{m}");
    // Clockwise corners; too narrow.
    let m = refused(s, "light_buoy = { area = [[95.0, -25.0], [95.0, 5.0], [125.0, 5.0], [125.0, -25.0]] }");
    assert!(m.contains("convex polygon, counter-clockwise"), "{m}");
    let m = refused(s, "light_buoy = { area = [[105.0, -25.0], [115.0, -25.0], [115.0, 5.0], [105.0, 5.0]] }");
    assert!(m.contains("wide"), "{m}");
    // The dock's far corners count, not only its origin.
    let s = "docking = { area = [[140.0, -20.0], [186.0, -20.0], [186.0, 22.0], [140.0, 22.0]] }";
    let m = refused(s, "docking = { area = [[140.0, -20.0], [168.0, -20.0], [168.0, 22.0], [140.0, 22.0]] }");
    assert!(m.contains("announcement.docking.area"), "{m}");
    // An entry area that reaches the exit gates would leave the two rows apart by colour alone.
    let s = "entry_area = [[30.0, -74.0], [47.0, -74.0], [47.0, -26.0], [30.0, -26.0]]";
    let m = refused(s, "entry_area = [[30.0, -74.0], [95.0, -74.0], [95.0, -26.0], [30.0, -26.0]]");
    assert!(m.contains("announcement.obstacles.entry_area") && m.contains("other side"), "{m}");
    // A run shorter than a task's limit; no announcement at all.
    let m = refused("run_time_s = 1800.0", "run_time_s = 100.0");
    assert!(m.contains("announcement.run_time_s") && m.contains(&line_of("run_time_s = 1800.0")), "{m}");
    let i = ROBOTX2014_TOML.find("[announcement]").unwrap();
    let j = ROBOTX2014_TOML.find("# Objects that belong to no task.").unwrap();
    let text = format!("{}{}", &ROBOTX2014_TOML[..i], &ROBOTX2014_TOML[j..]);
    let m = Course::from_toml_str(&text, &cat(), WAMV_BEAM_M).unwrap_err().to_string();
    assert!(m.contains("announcement"), "{m}");
}

#[test]
fn the_briefing_tells_the_areas_and_the_rules_and_nothing_of_the_objects() {
    use robotx_msgs::TaskId;
    let c = Course::robotx2014().unwrap();
    let b = c.briefing(10.0);
    assert_eq!(b.tasks.len(), 5);
    assert_eq!(b.pinger_hz, 37_000.0);
    assert_eq!((b.dock_symbol, b.dock_dwell_s), (Shape::Circle, 10.0));
    assert_eq!((b.entry_colour, b.exit_colour), (Colour::Green, Colour::Red));
    assert_eq!(b.boundary.len(), 4);
    let nav = b.task(TaskId::Navigation).unwrap();
    assert!(nav.area.contains([25.0, 0.0]) && nav.time_limit_s == 300.0);
    assert!(b.task(TaskId::Docking).unwrap().area.contains([160.0, 0.0]));
    // Move every object (not the areas) and the briefing is the same.
    let mut moved = c.clone();
    moved.tasks.acoustic.pinger.position_m[0] += 4.0;
    moved.tasks.docking.dock.position_m[1] += 2.0;
    moved.tasks.light_buoy.buoy.position_m[0] -= 3.0;
    for g in &mut moved.tasks.navigation.gates {
        g.red.position_m[0] += 1.0;
    }
    assert_eq!(moved.briefing(10.0), b);
    // Random courses announce areas that validate, and they are not centred on the objects.
    for seed in 0..20 {
        let r = Course::random(seed);
        let b = r.briefing(10.0);
        let a = b.task(TaskId::LightBuoy).unwrap().area.centroid();
        let p = r.tasks.light_buoy.buoy.position_m;
        assert!(b.task(TaskId::LightBuoy).unwrap().area.contains(p));
        if seed < 3 {
            assert!((a[0] - p[0]).hypot(a[1] - p[1]) > 0.1, "seed {seed}: area centred on the buoy");
        }
    }
}
