//! The obstacle manager's support values and GJK gaps give parry's answers on the inputs the
//! `gjk` bench times (`benches/scenes/mod.rs`): the tracks' histories the tracker builds from a
//! grid of 200 buoys and from a moored field, and the gap queries the manager makes on them.

#[path = "../benches/scenes/mod.rs"]
mod scenes;

use scenes::*;

#[test]
fn support_values_and_gaps_agree_with_parry_on_the_benchmarked_inputs() {
    for (name, snaps) in scenes() {
        let (mut hulls, mut gaps, mut overlaps) = (0, 0, 0);
        for s in &snaps {
            let pc = to_parry(&s.clouds);
            let ph = parry_hulls(&pc);
            // Support values: ours from the positions, parry's from its hull.
            for (k, (ours, theirs)) in ours_support(&s.clouds).iter().zip(&ph).enumerate() {
                let Some(theirs) = theirs else { panic!("{name}: no parry hull for track {k}") };
                let theirs = theirs.support();
                for (a, b) in ours.iter().zip(theirs) {
                    assert!((a - b).abs() < 1e-9, "{name}: track {k}: {ours:?} against {theirs:?}");
                }
                hulls += 1;
            }
            // The gaps the manager asks for.
            let on_points = parry_gjk_gaps(&pc, &s.queries);
            for (q, (ours, theirs)) in ours_gaps(s).iter().zip(parry_gaps(&ph, &s.queries)).enumerate() {
                let (i, j, _) = s.queries[q];
                let theirs = theirs.unwrap_or_else(|| panic!("{name}: parry has no distance for {i}-{j}"));
                match ours {
                    Some(g) => {
                        assert!((g - theirs).abs() < 1e-6, "{name} {i}-{j}: {g} against parry's {theirs}");
                        assert!((g - on_points[q]).abs() < 1e-6, "{name} {i}-{j}: {g} against {}", on_points[q]);
                        gaps += 1;
                    }
                    None => assert!(theirs < 1e-9, "{name} {i}-{j}: no gap, parry {theirs}"),
                }
            }
            // Each pair moved together by its gap and 5 cm along the line between the centres:
            // mostly overlapping now. Both agree whether they are, and on the gap where not.
            for (&(i, j, _), g) in s.queries.iter().zip(ours_gaps(s)) {
                let Some(g) = g else { continue };
                let (ca, cb) = (centre(&s.clouds[i]), centre(&s.clouds[j]));
                let n = (ca[0] - cb[0]).hypot(ca[1] - cb[1]);
                let t = (g + 0.05) / n;
                let step = [(ca[0] - cb[0]) * t, (ca[1] - cb[1]) * t];
                let moved: Vec<[f64; 2]> = s.clouds[j].iter().map(|p| [p[0] + step[0], p[1] + step[1]]).collect();
                let ours = robotx_tracking::obstacle::gap(&s.clouds[i], &moved);
                let pair = to_parry(&[s.clouds[i].clone(), moved]);
                let (Some(a), Some(b)) = (ParryHull::new(&pair[0]), ParryHull::new(&pair[1])) else {
                    panic!("{name} {i}-{j}: no hull")
                };
                let (Some(hit), Some(dist)) = (a.intersects(&b), a.distance(&b)) else {
                    panic!("{name} {i}-{j}: parry cannot tell")
                };
                match ours {
                    None => {
                        assert!(hit, "{name} {i}-{j} moved: ours overlaps, parry's {dist} apart");
                        overlaps += 1;
                    }
                    Some(x) => {
                        assert!(!hit && (x - dist).abs() < 1e-6, "{name} {i}-{j} moved: {x} against {dist}, {hit}")
                    }
                }
            }
        }
        eprintln!("{name}: {hulls} hulls, {gaps} gaps, {overlaps} overlaps agree");
        // The scenes are what the bench times: many hulls and queries, not a handful.
        assert!(
            hulls >= 200 && gaps >= 100 && overlaps >= 50,
            "{name}: {hulls} hulls, {gaps} gaps, {overlaps} overlaps"
        );
    }
}

fn centre(c: &[[f64; 2]]) -> [f64; 2] {
    let n = c.len().max(1) as f64;
    let s = c.iter().fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
    [s[0] / n, s[1] / n]
}
