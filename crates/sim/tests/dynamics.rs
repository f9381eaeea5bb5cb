//! The WAM-V dynamics against analytic balances and an independently integrated ODE.
//! Run with `--nocapture` to see the numbers.

use robotx_config::Config as _;
use robotx_msgs::Pose2;
use robotx_sim::{BoatWorld, Environment, VehicleParams, Wind};

fn calm() -> BoatWorld {
    BoatWorld::wamv(Environment::CALM).unwrap()
}

/// Positive root of `a u^2 + b u = c`.
fn root(a: f64, b: f64, c: f64) -> f64 {
    (-b + (b * b + 4.0 * a * c).sqrt()) / (2.0 * a)
}

fn rel(sim: f64, analytic: f64) -> f64 {
    (sim - analytic).abs() / analytic.abs()
}

#[test]
fn top_speed_matches_the_thrust_damping_balance() {
    let mut b = calm();
    let p = b.params().clone();
    let f = p.thrusters.curve.max_forward_n();
    for _ in 0..30 {
        b.set_command(1.0, 1.0);
        b.run_for(1.0);
    }
    let u = b.body_velocity().u;
    // 2F = Xu u + Xuu u^2 (the brief's balance) and the same with the air drag of calm air,
    // k u^2, which the boat also feels.
    let d = p.damping;
    let water_only = root(d.x_uu, d.x_u, 2.0 * f);
    let with_air = root(d.x_uu + p.wind.coeff_n_s2_per_m2, d.x_u, 2.0 * f);
    eprintln!("top speed: sim {u:.5} m/s, analytic {water_only:.5} (water only), {with_air:.5} (with air drag)");
    assert!(rel(u, water_only) < 0.05, "{u} vs {water_only}");
    assert!(rel(u, with_air) < 0.002, "{u} vs {with_air}");
    let pose = b.pose();
    assert!(pose.x > 30.0 && pose.y.abs() < 1e-3 && pose.yaw.abs() < 1e-6, "{pose:?}");
}

#[test]
fn acceleration_from_rest_follows_the_lagged_ode() {
    let mut b = calm();
    let p = b.params().clone();
    let (m, d, k) = (p.mass_kg, p.damping, p.wind.coeff_n_s2_per_m2);
    let (f, tau) = (p.thrusters.curve.max_forward_n(), p.thrusters.time_constant_s);
    // Reference: m du/dt = 2 F (1 - exp(-t / tau)) - Xu u - (Xuu + k) u^2, RK4 at 1 ms.
    let accel = |t: f64, u: f64| (2.0 * f * (1.0 - (-t / tau).exp()) - d.x_u * u - (d.x_uu + k) * u * u.abs()) / m;
    let (mut t, mut u, h) = (0.0, 0.0, 1e-3);
    let mut reference = vec![(0.0, 0.0)];
    for _ in 0..8000 {
        let k1 = accel(t, u);
        let k2 = accel(t + h / 2.0, u + h / 2.0 * k1);
        let k3 = accel(t + h / 2.0, u + h / 2.0 * k2);
        let k4 = accel(t + h, u + h * k3);
        u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
        reference.push((t, u));
    }
    b.set_command(1.0, 1.0);
    let mut worst: f64 = 0.0;
    for step in 1..=800 {
        if step % 50 == 0 {
            b.set_command(1.0, 1.0);
        }
        b.step();
        let (t_ref, u_ref) = reference[step * 10];
        assert!((t_ref - b.time_s()).abs() < 1e-9);
        let u_sim = b.body_velocity().u;
        if [20, 50, 100, 200, 400, 800].contains(&step) {
            eprintln!("t {:.2} s: sim {u_sim:.4} m/s, ODE {u_ref:.4} m/s", b.time_s());
        }
        if t_ref >= 0.2 {
            worst = worst.max(rel(u_sim, u_ref));
        }
    }
    // Acceleration once the lag has settled (t = 1 s, 5 tau), from central differences.
    let a_ref = (reference[1010].1 - reference[990].1) / 0.02;
    let a_formula = (2.0 * f * (1.0 - (-1.0_f64 / tau).exp())
        - d.x_u * reference[1000].1
        - (d.x_uu + k) * reference[1000].1.powi(2))
        / m;
    eprintln!("worst relative speed error from t = 0.2 s to 8 s: {worst:.5}; du/dt at 1 s {a_ref:.4} m/s^2");
    assert!((a_ref - a_formula).abs() < 1e-3);
    assert!(worst < 0.01, "{worst}");
    // Initial acceleration right after the lag: about 2F/m once the force is up, before damping.
    let mut b = calm();
    b.set_command(1.0, 1.0);
    b.run_for(0.1);
    let u0 = b.body_velocity().u;
    b.run_for(0.01);
    let a_sim = (b.body_velocity().u - u0) / 0.01;
    let (t1, u1) = (0.105, reference[105].1);
    let a_ode = accel(t1, u1);
    eprintln!("du/dt at 0.1 s: sim {a_sim:.4} m/s^2, ODE {a_ode:.4} m/s^2");
    assert!(rel(a_sim, a_ode) < 0.05, "{a_sim} vs {a_ode}");
}

#[test]
fn opposed_thrust_gives_the_analytic_steady_yaw_rate() {
    let mut b = calm();
    let p = b.params().clone();
    let curve = &p.thrusters.curve;
    let (fl, fr) = (curve.force_n(-1.0), curve.force_n(1.0));
    // N = -(y_l F_l + y_r F_r) = Nr r + Nrr r^2 (yaw is decoupled: diagonal damping, thrust moment
    // about the centre of mass depends on y only).
    let n = -(p.thrusters.left_m[1] * fl + p.thrusters.right_m[1] * fr);
    let r_analytic = root(p.damping.n_rr, p.damping.n_r, n);
    let mut sum = 0.0;
    for s in 0..20 {
        b.set_command(-1.0, 1.0);
        b.run_for(1.0);
        if s >= 10 {
            sum += b.yaw_rate();
        }
    }
    let r_sim = sum / 10.0;
    eprintln!(
        "opposed thrust (left -1, right +1): moment {n:.2} N m, yaw rate sim {r_sim:.5} rad/s, analytic {r_analytic:.5}; surge {:.3} m/s",
        b.body_velocity().u
    );
    assert!(rel(r_sim, r_analytic) < 0.05, "{r_sim} vs {r_analytic}");
    // The net surge force F_l + F_r = 150 N moves the boat forward while it turns.
    assert!(b.body_velocity().u > 0.3);

    // Sign: the port thruster alone pushing forward turns the boat clockwise.
    let mut b = calm();
    b.set_command(1.0, 0.0);
    b.run_for(0.9);
    assert!(b.yaw_rate() < -0.1 && b.pose().yaw < 0.0, "{}", b.yaw_rate());
    // And mirrored opposed thrust turns it the other way at the same rate.
    let mut b = calm();
    for _ in 0..10 {
        b.set_command(1.0, -1.0);
        b.run_for(1.0);
    }
    assert!(rel(-b.yaw_rate(), r_analytic) < 0.05, "{}", b.yaw_rate());
}

#[test]
fn command_timeout_zeroes_thrust_after_one_second() {
    let mut b = calm();
    assert_eq!(b.commanded_thrust_n(), [0.0, 0.0]);
    b.set_command(1.0, 0.5);
    b.run_for(0.99);
    assert_eq!(b.commanded_thrust_n(), [250.0, 125.0]);
    let applied = b.applied_thrust_n();
    assert!((applied[0] - 250.0).abs() < 2.0 && (applied[1] - 125.0).abs() < 1.0, "{applied:?}");
    b.run_for(0.01);
    assert_eq!(b.commanded_thrust_n(), [0.0, 0.0], "at {} s", b.time_s());
    // The lag lets the force die out as exp(-t / tau): 250 N * exp(-15) after 3 s.
    b.run_for(3.0);
    let applied = b.applied_thrust_n();
    assert!(applied[0].abs() < 0.01 && applied[1].abs() < 0.01, "{applied:?}");
    let u = b.body_velocity().u;
    b.run_for(5.0);
    assert!(b.body_velocity().u < u * 0.5, "coasting boat slows down");
    // A fresh command re-arms it; out-of-range commands are clamped, NaN is zero.
    b.set_command(f64::NAN, -7.0);
    b.step();
    assert_eq!(b.commanded_thrust_n(), [0.0, -100.0]);
}

#[test]
fn malformed_vehicle_file_is_refused_naming_the_field() {
    let good = robotx_sim::vehicle::WAMV_TOML;
    let cases = [
        ("izz_kg_m2 = 446.0", "izz_kg_m2 = 446.0\nizz = 1.0", "izz"),
        ("mass_kg = 180.0", "mass_kg = -1.0", "mass_kg"),
        ("[-1.0, -100.0],", "[-1.0, 50.0],", "thrusters.curve[1]"),
    ];
    for (from, to, field) in cases {
        let text = good.replacen(from, to, 1);
        let e = VehicleParams::from_toml_str(&text).unwrap_err().to_string();
        eprintln!("refused: {e}");
        assert!(e.contains(field), "{e}");
    }
}

fn windy_run(seed: u64) -> (Vec<Pose2>, [f64; 2]) {
    let env = Environment {
        wind: Wind { mean_speed_m_s: 6.0, toward_rad: 2.0, gust_sigma_m_s: 2.0, gust_tau_s: 2.0 },
        current_m_s: [0.2, -0.1],
        seed,
    };
    let mut b = BoatWorld::new(VehicleParams::wamv().unwrap(), env, 0.01, Pose2 { x: 1.0, y: 2.0, yaw: 0.3 }).unwrap();
    let mut poses = Vec::new();
    for s in 0..40 {
        b.set_command(0.8, if s % 10 < 5 { 0.2 } else { 1.0 });
        b.run_for(1.0);
        poses.push(b.pose());
    }
    (poses, b.world_velocity())
}

#[test]
fn same_seed_same_poses_bit_for_bit() {
    let (a, va) = windy_run(42);
    let (b, vb) = windy_run(42);
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(&b) {
        assert_eq!((p.x.to_bits(), p.y.to_bits(), p.yaw.to_bits()), (q.x.to_bits(), q.y.to_bits(), q.yaw.to_bits()));
    }
    assert_eq!(va.map(f64::to_bits), vb.map(f64::to_bits));
    let (c, _) = windy_run(43);
    assert_ne!(a.last(), c.last(), "another seed gives other gusts");
}

#[test]
fn steady_wind_and_current_drift_the_idle_boat() {
    // Wind 8 m/s toward east on an idle boat heading east: k (W - u)^2 = Xu u + Xuu u^2.
    let env = Environment { wind: Wind { mean_speed_m_s: 8.0, ..Wind::CALM }, ..Environment::CALM };
    let mut b = BoatWorld::wamv(env).unwrap();
    b.run_for(20.0);
    let p = b.params();
    let (k, d) = (p.wind.coeff_n_s2_per_m2, p.damping);
    // k (8 - u)^2 = Xu u + Xuu u^2  =>  (Xuu - k) u^2 + (Xu + 16 k) u - 64 k = 0.
    let u_analytic = root(d.x_uu - k, d.x_u + 16.0 * k, 64.0 * k);
    let u = b.body_velocity().u;
    eprintln!("wind drift: sim {u:.5} m/s, analytic {u_analytic:.5}");
    assert!(rel(u, u_analytic) < 0.01, "{u} vs {u_analytic}");

    // An idle boat in a current ends up moving with the water (no wind).
    let env = Environment { current_m_s: [0.0, 0.5], ..Environment::CALM };
    let mut b = BoatWorld::wamv(env).unwrap();
    b.run_for(30.0);
    let v = b.world_velocity();
    let through_water = b.body_velocity_through_water();
    eprintln!("current drift: {v:?} m/s over ground, through water {through_water:?}");
    assert!((v[1] - 0.5).abs() < 0.01 && v[0].abs() < 1e-6, "{v:?}");
    assert!(through_water.u.abs() < 0.01 && through_water.v.abs() < 0.01);
}
