//! The WAM-V as a rapier2d dynamic body in a world of its own ([`BoatWorld`]), stepped at a fixed
//! `dt` (default 0.01 s).
//!
//! Top view, no gravity. Frames as in `robotx-msgs`: world ENU (x east, y north), yaw from East,
//! counter-clockwise; body x forward, y to port. Each step:
//!
//! 1. Thrust: the commanded force of each thruster is `F_cmd = curve(command)`, or 0 once the last
//!    command is `command_timeout_s` old. The applied force follows it with a first-order lag,
//!    `dF/dt = (F_cmd - F) / tau`, solved exactly over the step: the step applies the lagged
//!    force's mean over the step, `F_cmd + (F - F_cmd) (1 - exp(-dt / tau)) tau / dt` (so the
//!    impulse is exact, not a step early), and ends at `F + (F_cmd - F) (1 - exp(-dt / tau))`.
//! 2. Body velocity relative to the water, `(u, v) = R(yaw)^T (V - V_current)`, yaw rate `r`.
//! 3. Body forces: `X = F_l + F_r - (x_u + x_uu |u|) u`, `Y = -(y_v + y_vv |v|) v`,
//!    `N = -(y_l F_l + y_r F_r) - (n_r + n_rr |r|) r` (a thruster at `(x_i, y_i)` pushing along
//!    body x gives the moment `x_i * 0 - y_i F_i`: the port one, `y > 0`, pushing forward turns the
//!    boat clockwise).
//! 4. World force `R(yaw) (X, Y)` plus air drag `coeff * w |w|` per world axis, `w = W - V`; rapier
//!    integrates `m dV/dt = F`, `Izz dr/dt = N` (symplectic Euler) over `dt`.
//!
//! Forces are computed from the state at the start of the step, so damping is explicit; at
//! dt = 0.01 s the fastest WAM-V mode (yaw, `(n_r + 2 n_rr |r|) / Izz` about 3 /s) is well resolved.
//! Rapier stores the state in `f32`; the accessors return `f64`.

use crate::environment::{Environment, EnvironmentError, WindState};
use crate::vehicle::{VehicleError, VehicleParams};
use rapier2d::prelude::{
    ColliderBuilder, ColliderHandle, IntegrationParameters, MassProperties, PhysicsWorld, RigidBodyBuilder,
    RigidBodyHandle, Rotation, Vector,
};
use robotx_msgs::{Pose2, wrap_pi};

/// Default fixed step, s.
pub const DEFAULT_DT_S: f64 = 0.01;

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BoatError {
    /// The vehicle parameters are invalid.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// The environment is invalid.
    #[error(transparent)]
    Environment(#[from] EnvironmentError),
    /// The step is not a finite positive number of seconds (or is too long to be meaningful).
    #[error("step dt is {0} s, allowed: finite, > 0 and <= 0.1")]
    Dt(f64),
    /// The initial pose is not finite.
    #[error("initial pose ({0}, {1}, {2}) is not finite")]
    Pose(f64, f64, f64),
}

/// Velocity in the body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyVelocity {
    /// Surge (forward), m/s.
    pub u: f64,
    /// Sway (to port), m/s.
    pub v: f64,
    /// Yaw rate, counter-clockwise, rad/s.
    pub r: f64,
}

/// The rapier world holding the WAM-V (and, through [`crate::world::SimWorld`], the course's
/// objects), its thrusters and its environment.
pub struct BoatWorld {
    params: VehicleParams,
    physics: PhysicsWorld,
    body: RigidBodyHandle,
    /// The pontoon colliders, port and starboard as in the vehicle file.
    hull: Vec<ColliderHandle>,
    dt: f64,
    steps: u64,
    wind: WindState,
    current: [f64; 2],
    /// Last command `[left, right]`, in [-1, 1].
    command: [f64; 2],
    /// Step count when the last command arrived; `None`: never.
    command_step: Option<u64>,
    /// Force each thruster applies now (after the lag), N.
    thrust_n: [f64; 2],
}

impl BoatWorld {
    /// A boat at rest at `pose` in `env`, stepped every `dt` seconds.
    pub fn new(params: VehicleParams, env: Environment, dt: f64, pose: Pose2) -> Result<Self, BoatError> {
        params.validate()?;
        env.validate()?;
        if !(dt.is_finite() && dt > 0.0 && dt <= 0.1) {
            return Err(BoatError::Dt(dt));
        }
        if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite()) {
            return Err(BoatError::Pose(pose.x, pose.y, pose.yaw));
        }
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        // One solver iteration: contacts here are a hull touching a buoy or the dock (detected, scored
        // and resolved softly), not stacks, and the solver is most of a step's cost.
        physics.integration_parameters =
            IntegrationParameters { dt: dt as f32, num_solver_iterations: 1, ..IntegrationParameters::default() };
        // Mass and inertia come from the file, not from collider areas: the colliders get density 0.
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(pose.x as f32, pose.y as f32))
            .rotation(pose.yaw as f32)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                params.mass_kg as f32,
                params.izz_kg_m2 as f32,
            ))
            .can_sleep(false);
        let body = physics.insert_body(body);
        let mut hull = Vec::with_capacity(params.hull.pontoons.len());
        for p in &params.hull.pontoons {
            let half = (p.length_m / 2.0 - p.radius_m).max(0.0);
            let c = ColliderBuilder::capsule_x(half as f32, p.radius_m as f32)
                .translation(Vector::new(0.0, p.y_m as f32))
                .density(0.0);
            hull.push(physics.colliders.insert_with_parent(c, body, &mut physics.bodies));
        }
        Ok(Self {
            params,
            physics,
            body,
            hull,
            dt,
            steps: 0,
            wind: WindState::new(&env),
            current: env.current_m_s,
            command: [0.0; 2],
            command_step: None,
            thrust_n: [0.0; 2],
        })
    }

    /// The embedded WAM-V at the origin, heading east, in `env`, at the default step.
    pub fn wamv(env: Environment) -> Result<Self, BoatError> {
        Self::new(VehicleParams::wamv()?, env, DEFAULT_DT_S, Pose2::default())
    }

    /// A new thrust command, each side in [-1, 1] (clamped; NaN counts as 0). It holds until the
    /// next one, or for `command_timeout_s`.
    pub fn set_command(&mut self, left: f64, right: f64) {
        let c = |v: f64| if v.is_nan() { 0.0 } else { v.clamp(-1.0, 1.0) };
        self.command = [c(left), c(right)];
        self.command_step = Some(self.steps);
    }

    /// Advances the world by one step of `dt`.
    pub fn step(&mut self) {
        self.begin_step();
        self.finish_step();
    }

    /// First half of a step: advances the thrust lag and the wind and sets the boat's force and
    /// moment for the step (items 1 to 4 of the module doc). Other bodies in [`Self::physics_mut`]
    /// get theirs between this and [`Self::finish_step`].
    pub(crate) fn begin_step(&mut self) {
        let p = &self.params;
        // 1. Thrust with timeout and lag.
        let target = self.commanded_thrust_n();
        let tau = p.thrusters.time_constant_s;
        let (alpha, mean_of_decay) = if tau > 0.0 {
            let alpha = 1.0 - (-self.dt / tau).exp();
            (alpha, alpha * tau / self.dt)
        } else {
            (1.0, 0.0)
        };
        let mut step_thrust = [0.0; 2];
        for ((f, t), mean) in self.thrust_n.iter_mut().zip(target).zip(&mut step_thrust) {
            *mean = t + (*f - t) * mean_of_decay;
            *f += (t - *f) * alpha;
        }
        self.wind.advance(self.dt);

        // 2. State relative to the water.
        let pose = self.pose();
        let vel = self.world_velocity();
        let r = self.yaw_rate();
        let (s, c) = pose.yaw.sin_cos();
        let (wx, wy) = (vel[0] - self.current[0], vel[1] - self.current[1]);
        let (u, v) = (c * wx + s * wy, -s * wx + c * wy);

        // 3. Body-frame forces and moment.
        let d = &p.damping;
        let [fl, fr] = step_thrust;
        let (yl, yr) = (p.thrusters.left_m[1], p.thrusters.right_m[1]);
        let x = fl + fr - (d.x_u + d.x_uu * u.abs()) * u;
        let y = -(d.y_v + d.y_vv * v.abs()) * v;
        let n = -(yl * fl + yr * fr) - (d.n_r + d.n_rr * r.abs()) * r;

        // 4. World frame, plus air drag on the wind relative to the boat.
        let w = self.wind.velocity_m_s();
        let k = p.wind.coeff_n_s2_per_m2;
        let (ax, ay) = (w[0] - vel[0], w[1] - vel[1]);
        let fx = c * x - s * y + k * ax * ax.abs();
        let fy = s * x + c * y + k * ay * ay.abs();

        if let Some(rb) = self.physics.bodies.get_mut(self.body) {
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(Vector::new(fx as f32, fy as f32), true);
            rb.add_torque(n as f32, true);
        }
    }

    /// Second half of a step: rapier integrates every body over `dt`.
    pub(crate) fn finish_step(&mut self) {
        self.physics.step();
        self.steps += 1;
    }

    /// The rapier world (boat, and whatever else was added to it).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }

    /// The rapier world, to add bodies to it (see [`crate::world`]).
    pub fn physics_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.physics
    }

    /// The boat's rigid body.
    pub fn body_handle(&self) -> RigidBodyHandle {
        self.body
    }

    /// The hull's colliders, one per pontoon.
    pub fn hull_colliders(&self) -> &[ColliderHandle] {
        &self.hull
    }

    /// The water velocity over ground, ENU `[east, north]`, m/s.
    pub fn current_m_s(&self) -> [f64; 2] {
        self.current
    }

    /// Steps for `seconds` (rounded to whole steps).
    pub fn run_for(&mut self, seconds: f64) {
        let n = (seconds / self.dt).round();
        if n.is_finite() && n > 0.0 {
            for _ in 0..n as u64 {
                self.step();
            }
        }
    }

    /// Teleports the boat to `pose`, keeping its velocity (for tests and course setup).
    pub fn set_pose(&mut self, pose: Pose2) {
        if let Some(rb) = self.physics.bodies.get_mut(self.body) {
            rb.set_translation(Vector::new(pose.x as f32, pose.y as f32), true);
            rb.set_rotation(Rotation::new(pose.yaw as f32), true);
        }
    }

    /// Simulated time since the start, s (`steps * dt`).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// The step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The vehicle.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Ground truth: pose in the world.
    pub fn pose(&self) -> Pose2 {
        match self.physics.bodies.get(self.body) {
            Some(rb) => {
                let t = rb.translation();
                Pose2 { x: t.x as f64, y: t.y as f64, yaw: wrap_pi(rb.rotation().angle() as f64) }
            }
            None => Pose2::default(),
        }
    }

    /// Ground truth: velocity over ground, ENU `[east, north]`, m/s.
    pub fn world_velocity(&self) -> [f64; 2] {
        self.physics.bodies.get(self.body).map_or([0.0; 2], |rb| {
            let v = rb.linvel();
            [v.x as f64, v.y as f64]
        })
    }

    /// Ground truth: yaw rate, counter-clockwise, rad/s.
    pub fn yaw_rate(&self) -> f64 {
        self.physics.bodies.get(self.body).map_or(0.0, |rb| rb.angvel() as f64)
    }

    /// Ground truth: velocity over ground in the body frame.
    pub fn body_velocity(&self) -> BodyVelocity {
        self.body_velocity_of(self.world_velocity())
    }

    /// Ground truth: velocity through the water (what damping and a log speed see) in the body frame.
    pub fn body_velocity_through_water(&self) -> BodyVelocity {
        let v = self.world_velocity();
        self.body_velocity_of([v[0] - self.current[0], v[1] - self.current[1]])
    }

    fn body_velocity_of(&self, v: [f64; 2]) -> BodyVelocity {
        let (s, c) = self.pose().yaw.sin_cos();
        BodyVelocity { u: c * v[0] + s * v[1], v: -s * v[0] + c * v[1], r: self.yaw_rate() }
    }

    /// Force each thruster applies now, after the lag, `[left, right]`, N.
    pub fn applied_thrust_n(&self) -> [f64; 2] {
        self.thrust_n
    }

    /// Force each thruster is commanded to now, `[left, right]`, N: the curve of the last command,
    /// or zero once it is `command_timeout_s` old (or if none came yet).
    pub fn commanded_thrust_n(&self) -> [f64; 2] {
        let t = &self.params.thrusters;
        match self.command_step {
            Some(k) if ((self.steps - k) as f64) * self.dt < t.command_timeout_s => {
                [t.curve.force_n(self.command[0]), t.curve.force_n(self.command[1])]
            }
            _ => [0.0; 2],
        }
    }

    /// The wind over ground now, ENU `[east, north]`, m/s.
    pub fn wind_velocity(&self) -> [f64; 2] {
        self.wind.velocity_m_s()
    }
}
