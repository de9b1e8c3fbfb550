//! `LunarLander`: Gymnasium's `reset` / `step` on the rapier world.
use serde::{Deserialize, Serialize};

use super::action::{Action, ActionSpace, Thrust};
use super::box2d_island::{BodyState, Island, Loads, RevoluteJoint, SETTLING_STEPS};
use super::config::LanderConfig;
use super::physics::{self, LanderKinematics, LanderWorld, MassProperties, LEG_SIGNS};
use super::rng::NumpyRng;
use super::scenario::Scenario;
use super::terrain::{Terrain, HELIPAD_Y};
use super::{
    SimError, FPS, H, INITIAL_RANDOM, LEG_AWAY, LEG_DOWN, LEG_SPRING_TORQUE, MAIN_ENGINE_POWER,
    MAIN_ENGINE_Y_LOCATION, MAX_EPISODE_STEPS, SCALE, SIDE_ENGINE_AWAY, SIDE_ENGINE_HEIGHT,
    SIDE_ENGINE_POWER, W,
};

/// Box2D's timeToSleep (0.5 s) in steps: 25 float32 additions of 0.02 reach 0.50000006.
const STEPS_TO_SLEEP: u32 = 25;

/// The 8 observation values, as Gymnasium returns them (float32, not clipped).
pub type Observation = [f32; 8];

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The lander came to rest (+100).
    Landed,
    /// Body contact or |x| ≥ 1 (−100).
    Crashed,
    /// 1000 agent steps without either.
    Truncated,
}

/// What `step` returns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    pub observation: Observation,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    /// Set on the last step of an episode.
    pub outcome: Option<Outcome>,
    /// The engine powers this step applied (after clipping and dead zones).
    pub thrust: Thrust,
}

/// Where the random draws of an episode come from.
#[derive(Clone, Debug)]
enum Draws {
    Rng,
    /// A recorded dispersion sequence (entry 0 is the reset step's).
    Recorded(Vec<[f64; 2]>),
}

/// The wind state: Gymnasium's two indices into its sine mixture.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wind {
    pub wind_idx: i64,
    pub torque_idx: i64,
}

fn wind_mix(idx: i64) -> f64 {
    let i = idx as f64;
    ((0.02 * i).sin() + (std::f64::consts::PI * 0.01 * i).sin()).tanh()
}

/// Physical state a person watching wants, beside the observation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LanderPose {
    /// Lander body origin in metres.
    pub position: [f64; 2],
    /// Centre-of-mass velocity in m/s.
    pub velocity: [f64; 2],
    /// Unwrapped angle in rad.
    pub angle: f64,
    pub angular_velocity: f64,
    pub legs_contact: [bool; 2],
}

pub struct LunarLander {
    config: LanderConfig,
    space: ActionSpace,
    rng: NumpyRng,
    draws: Draws,
    draw_index: usize,
    terrain: Terrain,
    world: LanderWorld,
    /// Box2D's own solve of the first steps (and of free flight in the exact profile), until
    /// it hands over to `world`.
    island: Option<Island>,
    wind: Option<Wind>,
    /// Unwrapped lander angle (rapier reports it wrapped to (−π, π]).
    angle: f64,
    leg_contact: [bool; 2],
    /// Whether each leg's motor holds it at its resting limit (see `step`).
    leg_held: [bool; 2],
    /// Which ground edges each leg touched after the last step (Box2D contact events).
    leg_edges: [Vec<bool>; 2],
    game_over: bool,
    prev_shaping: f64,
    steps: u32,
    rest_steps: u32,
    done: bool,
    observation: Observation,
}

impl LunarLander {
    /// A lander whose first episode is `reset(seed)`.
    pub fn new(config: LanderConfig, seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        let mut rng = NumpyRng::from_seed(seed);
        let episode = Self::draw_episode(&config, &mut rng);
        Ok(Self::start(config, rng, Draws::Rng, episode))
    }

    /// Gymnasium's `reset(seed=...)`; `None` continues the random stream.
    pub fn reset(&mut self, seed: Option<u64>) -> Observation {
        if let Some(seed) = seed {
            self.rng = NumpyRng::from_seed(seed);
        }
        let episode = Self::draw_episode(&self.config, &mut self.rng);
        *self = Self::start(self.config, self.rng.clone(), Draws::Rng, episode);
        self.observation
    }

    /// Starts an episode from explicit terrain, initial force, wind and (optionally) dispersion.
    pub fn from_scenario(config: LanderConfig, scenario: &Scenario) -> Result<Self, SimError> {
        config.validate()?;
        scenario.validate(&config)?;
        let terrain = Terrain::from_smooth_y(scenario.terrain_smooth_y)?;
        let rng = NumpyRng::from_seed(scenario.seed.unwrap_or(0));
        let draws = match &scenario.dispersion {
            Some(d) => Draws::Recorded(d.clone()),
            None => Draws::Rng,
        };
        let wind = scenario.wind.filter(|_| config.enable_wind);
        Ok(Self::start(
            config,
            rng,
            draws,
            (terrain, scenario.initial_force, wind),
        ))
    }

    fn draw_episode(
        config: &LanderConfig,
        rng: &mut NumpyRng,
    ) -> (Terrain, [f64; 2], Option<Wind>) {
        let terrain = Terrain::draw(rng);
        let fx = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let fy = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let wind = config.enable_wind.then(|| Wind {
            wind_idx: rng.integers(-9999, 9999),
            torque_idx: rng.integers(-9999, 9999),
        });
        (terrain, [fx, fy], wind)
    }

    fn start(
        config: LanderConfig,
        rng: NumpyRng,
        draws: Draws,
        (terrain, force, wind): (Terrain, [f64; 2], Option<Wind>),
    ) -> Self {
        let space = if config.continuous {
            ActionSpace::Continuous
        } else {
            ActionSpace::Discrete
        };
        // Gymnasium's reset ends with step(0): one physics step with the initial force (and
        // wind), no engine, two dispersion draws. Box2D's solve of it is reproduced by hand.
        let mut island = Island::new(
            initial_bodies(MassProperties::get()),
            &leg_joints_in_island_order(),
        );
        let mut wind_state = wind;
        let (wind_force, wind_torque) = next_wind(&config, &mut wind_state, [false; 2]);
        island.step(
            &Loads {
                gravity: config.gravity,
                force: [force[0] + wind_force, force[1]],
                torque: wind_torque,
            },
            1.0 / FPS,
        );
        let world = LanderWorld::new(config.gravity, &terrain, &island.bodies);
        let angle = island.bodies[0].a;
        let mut env = LunarLander {
            config,
            space,
            rng,
            draws,
            draw_index: 0,
            terrain,
            world,
            island: Some(island),
            wind: wind_state,
            angle,
            leg_contact: [false; 2],
            leg_held: [false; 2],
            leg_edges: [Vec::new(), Vec::new()],
            game_over: false,
            prev_shaping: 0.0,
            steps: 0,
            rest_steps: 0,
            done: false,
            observation: [0.0; 8],
        };
        env.draw_dispersion();
        let state = env.state();
        env.prev_shaping = shaping(&state);
        env.observation = state.map(|x| x as f32);
        env
    }

    pub fn config(&self) -> &LanderConfig {
        &self.config
    }

    pub fn action_space(&self) -> ActionSpace {
        self.space
    }

    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    pub fn observation(&self) -> Observation {
        self.observation
    }

    /// Agent steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    pub fn is_done(&self) -> bool {
        self.done
    }

    pub fn wind(&self) -> Option<Wind> {
        self.wind
    }

    fn kinematics(&self) -> LanderKinematics {
        match &self.island {
            Some(island) => {
                let b = &island.bodies[0];
                LanderKinematics {
                    origin: b.origin(),
                    linvel: b.v,
                    angvel: b.w,
                }
            }
            None => self.world.lander(),
        }
    }

    pub fn pose(&self) -> LanderPose {
        let k = self.kinematics();
        LanderPose {
            position: k.origin,
            velocity: k.linvel,
            angle: self.angle,
            angular_velocity: k.angvel,
            legs_contact: self.leg_contact,
        }
    }

    fn draw_dispersion(&mut self) -> [f64; 2] {
        let d = match &self.draws {
            Draws::Rng => [
                self.rng.uniform(-1.0, 1.0) / SCALE,
                self.rng.uniform(-1.0, 1.0) / SCALE,
            ],
            // Past the end of a recording the stream continues from the scenario's seed.
            Draws::Recorded(d) => match d.get(self.draw_index) {
                Some(&pair) => pair,
                None => [
                    self.rng.uniform(-1.0, 1.0) / SCALE,
                    self.rng.uniform(-1.0, 1.0) / SCALE,
                ],
            },
        };
        self.draw_index += 1;
        d
    }

    /// The observation in float64, as Gymnasium computes it before the float32 cast.
    fn state(&self) -> [f64; 8] {
        let k = self.kinematics();
        [
            (k.origin[0] - W / 2.0) / (W / 2.0),
            (k.origin[1] - (HELIPAD_Y + LEG_DOWN / SCALE)) / (H / 2.0),
            k.linvel[0] * (W / 2.0) / FPS,
            k.linvel[1] * (H / 2.0) / FPS,
            self.angle,
            20.0 * k.angvel / FPS,
            self.leg_contact[0] as u8 as f64,
            self.leg_contact[1] as u8 as f64,
        ]
    }

    /// Gymnasium's `step(action)`. A bad action is refused before anything changes.
    pub fn step(&mut self, action: Action) -> Result<Step, SimError> {
        if self.done {
            return Err(SimError::EpisodeOver);
        }
        let thrust = action.thrust(self.space)?;
        let (wind_force, wind_torque) = next_wind(&self.config, &mut self.wind, self.leg_contact);
        let [d0, d1] = self.draw_dispersion();
        let k = self.kinematics();
        let tip = [self.angle.sin(), self.angle.cos()];
        let side = [-tip[1], tip[0]];
        let mut impulses = Vec::with_capacity(2);
        if thrust.main > 0.0 {
            let ox = tip[0] * (MAIN_ENGINE_Y_LOCATION / SCALE + 2.0 * d0) + side[0] * d1;
            let oy = -tip[1] * (MAIN_ENGINE_Y_LOCATION / SCALE + 2.0 * d0) - side[1] * d1;
            let p = MAIN_ENGINE_POWER * thrust.main;
            impulses.push(([k.origin[0] + ox, k.origin[1] + oy], [-ox * p, -oy * p]));
        }
        if thrust.side > 0.0 {
            let lateral = 3.0 * d1 + thrust.direction * SIDE_ENGINE_AWAY / SCALE;
            let ox = tip[0] * d0 + side[0] * lateral;
            let oy = -tip[1] * d0 - side[1] * lateral;
            // 17 where SIDE_ENGINE_HEIGHT is 14: Gymnasium's own quirk, kept.
            let at = [
                k.origin[0] + ox - tip[0] * 17.0 / SCALE,
                k.origin[1] + oy + tip[1] * SIDE_ENGINE_HEIGHT / SCALE,
            ];
            let p = SIDE_ENGINE_POWER * thrust.side;
            impulses.push((at, [-ox * p, -oy * p]));
        }
        // An impulse J at point p over one step is the force J/dt with torque (p − c) × J/dt.
        let c = match &self.island {
            Some(island) => island.bodies[0].c,
            None => self.world.lander_com_world(),
        };
        let mut force = [wind_force, 0.0];
        let mut torque = wind_torque;
        for (p, j) in impulses {
            force[0] += j[0] * FPS;
            force[1] += j[1] * FPS;
            torque += ((p[0] - c[0]) * j[1] - (p[1] - c[1]) * j[0]) * FPS;
        }
        if let Some(island) = &mut self.island {
            // Far above the terrain: no contacts.
            island.step(
                &Loads {
                    gravity: self.config.gravity,
                    force,
                    torque,
                },
                1.0 / FPS,
            );
            self.angle = island.bodies[0].a;
            if island.below_sleep_tolerance() {
                self.rest_steps += 1;
            } else {
                self.rest_steps = 0;
            }
            let keep = self.steps + 1 < SETTLING_STEPS
                || (self.config.profile.box2d_free_flight()
                    && no_contact_next_step(island, &self.terrain));
            if !keep {
                self.world.set_state(&island.bodies);
                self.island = None;
            }
        } else {
            for (k, &sign) in LEG_SIGNS.iter().enumerate() {
                // How far the leg is from its resting limit, positive away from it.
                let [lower, upper] = physics::leg_limits(sign);
                let angle = self.world.leg_angle(k);
                let away = if sign < 0.0 {
                    angle - lower
                } else {
                    upper - angle
                };
                // Box2D's limit holds from the step after the leg reaches it. It is one-sided
                // and unbounded, so a held leg under load stays held; the motor that stands in
                // for it gives a little, so it lets go only past the slop.
                let slack = if self.leg_held[k] {
                    physics::ANGULAR_SLOP
                } else {
                    0.0
                };
                self.leg_held[k] = away <= slack;
                self.world.set_leg_motor(k, self.leg_held[k]);
            }
            let before = self.world.lander_angle();
            self.world.step(force, torque);
            self.angle += wrap_angle(self.world.lander_angle() - before);
            self.update_contacts();
            if self.world.all_below_sleep_tolerance() {
                self.rest_steps += 1;
            } else {
                self.rest_steps = 0;
            }
        }
        self.steps += 1;

        let state = self.state();
        let shaping = shaping(&state);
        let mut reward = shaping - self.prev_shaping;
        self.prev_shaping = shaping;
        reward -= 0.30 * thrust.main;
        reward -= 0.03 * thrust.side;
        let mut outcome = None;
        if self.game_over || state[0].abs() >= 1.0 {
            outcome = Some(Outcome::Crashed);
            reward = -100.0;
        }
        if self.rest_steps >= STEPS_TO_SLEEP {
            outcome = Some(Outcome::Landed);
            reward = 100.0;
        }
        let terminated = outcome.is_some();
        let truncated = !terminated && self.steps >= MAX_EPISODE_STEPS;
        if truncated {
            outcome = Some(Outcome::Truncated);
        }
        self.done = terminated || truncated;
        self.observation = state.map(|x| x as f32);
        Ok(Step {
            observation: self.observation,
            reward,
            terminated,
            truncated,
            outcome,
            thrust,
        })
    }

    /// Box2D's contact listener: a leg's flag is set when it begins touching any ground edge
    /// and cleared when it stops touching any edge (so touching two edges and leaving one reads
    /// as no contact, Gymnasium's quirk). The lander body touching the ground ends the game.
    fn update_contacts(&mut self) {
        let now = self.world.leg_edge_contacts();
        for (k, edges) in now.iter().enumerate() {
            let before = &self.leg_edges[k];
            let was = |i: usize| before.get(i).copied().unwrap_or(false);
            if edges.iter().enumerate().any(|(i, &t)| t && !was(i)) {
                self.leg_contact[k] = true;
            }
            if edges.iter().enumerate().any(|(i, &t)| !t && was(i)) {
                self.leg_contact[k] = false;
            }
        }
        self.leg_edges = now;
        if self.world.lander_touches_ground() {
            self.game_over = true;
        }
    }
}

/// Whether no collider of the island can come within both contact skins of the ground during
/// the next step (with a margin for what engines and wind can add in one step).
fn no_contact_next_step(island: &Island, terrain: &Terrain) -> bool {
    const SKINS: f64 = 0.02;
    const MARGIN: f64 = 0.05;
    const REACH: f64 = 1.0; // no point of the lander or a leg is farther from its centre
    let mut clearance = f64::INFINITY;
    let mut speed: f64 = 0.0;
    let [hx, hy] = physics::leg_half_extents();
    for (i, b) in island.bodies.iter().enumerate() {
        let (s, c) = b.a.sin_cos();
        let local: Vec<[f64; 2]> = if i == 0 {
            physics::lander_vertices()
        } else {
            vec![[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]
        };
        let o = b.origin();
        let world: Vec<[f64; 2]> = local
            .iter()
            .map(|p| [o[0] + c * p[0] - s * p[1], o[1] + s * p[0] + c * p[1]])
            .collect();
        clearance = clearance.min(terrain.distance_to_polygon(&world));
        speed = speed.max((b.v[0] * b.v[0] + b.v[1] * b.v[1]).sqrt() + b.w.abs() * REACH);
    }
    clearance > SKINS + MARGIN + 2.0 * speed / FPS
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    a - two_pi * (a / two_pi).round()
}

fn shaping(s: &[f64; 8]) -> f64 {
    -100.0 * (s[0] * s[0] + s[1] * s[1]).sqrt()
        - 100.0 * (s[2] * s[2] + s[3] * s[3]).sqrt()
        - 100.0 * s[4].abs()
        + 10.0 * s[6]
        + 10.0 * s[7]
}

/// Wind force and turbulence torque for this step (zero when off or a leg touches), advancing
/// the indices as Gymnasium does.
fn next_wind(config: &LanderConfig, wind: &mut Option<Wind>, legs: [bool; 2]) -> (f64, f64) {
    match wind {
        Some(w) if !(legs[0] || legs[1]) => {
            let force = wind_mix(w.wind_idx) * config.wind_power;
            w.wind_idx += 1;
            let torque = wind_mix(w.torque_idx) * config.turbulence_power;
            w.torque_idx += 1;
            (force, torque)
        }
        _ => (0.0, 0.0),
    }
}

/// The three bodies as Gymnasium creates them, before the reset step: `[lander, legs[0], legs[1]]`.
fn initial_bodies(mass: &MassProperties) -> [BodyState; 3] {
    let lander = BodyState {
        c: [W / 2.0 + mass.lander_com[0], H + mass.lander_com[1]],
        a: 0.0,
        v: [0.0; 2],
        w: 0.0,
        inv_mass: 1.0 / mass.lander_mass,
        inv_i: 1.0 / mass.lander_inertia,
        local_center: mass.lander_com,
    };
    let leg = |sign: f64| BodyState {
        c: [W / 2.0 - sign * LEG_AWAY / SCALE, H],
        a: sign * 0.05,
        v: [0.0; 2],
        w: 0.0,
        inv_mass: 1.0 / mass.leg_mass,
        inv_i: 1.0 / mass.leg_inertia,
        local_center: [0.0; 2],
    };
    [lander, leg(LEG_SIGNS[0]), leg(LEG_SIGNS[1])]
}

/// Box2D builds islands from the most recently created body and joint first, so the joint of
/// `legs[1]` is solved before that of `legs[0]`.
fn leg_joints_in_island_order() -> [RevoluteJoint; 2] {
    let joint = |k: usize| {
        let sign = LEG_SIGNS[k];
        let [lower, upper] = physics::leg_limits(sign);
        RevoluteJoint {
            leg: k + 1,
            local_anchor_a: [0.0, 0.0],
            local_anchor_b: physics::leg_anchor(sign),
            reference_angle: sign * 0.05,
            lower,
            upper,
            motor_speed: 0.3 * sign,
            max_motor_torque: LEG_SPRING_TORQUE,
        }
    };
    [joint(1), joint(0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_episode_bit_for_bit() {
        let run = || {
            let mut env = LunarLander::new(LanderConfig::default(), 3).unwrap();
            let mut out = vec![env.observation()];
            for i in 0..200 {
                match env.step(Action::Discrete(i % 4)) {
                    Ok(s) => out.push(s.observation),
                    Err(_) => break,
                }
            }
            out
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn bad_action_changes_nothing() {
        let mut env = LunarLander::new(LanderConfig::default(), 1).unwrap();
        let before = env.observation();
        assert_eq!(
            env.step(Action::Discrete(7)),
            Err(SimError::DiscreteActionOutOfRange(7))
        );
        assert_eq!(env.steps(), 0);
        assert_eq!(env.observation(), before);
        assert!(env.step(Action::Discrete(0)).is_ok());
    }

    #[test]
    fn stepping_after_the_end_is_an_error() {
        let mut env = LunarLander::new(LanderConfig::default(), 0).unwrap();
        while !env.is_done() {
            env.step(Action::Discrete(0)).unwrap();
        }
        assert_eq!(env.step(Action::Discrete(0)), Err(SimError::EpisodeOver));
        env.reset(None);
        assert!(env.step(Action::Discrete(0)).is_ok());
    }

    #[test]
    fn wrap_angle_keeps_small_differences() {
        assert!((wrap_angle(0.1) - 0.1).abs() < 1e-15);
        let d = wrap_angle(-3.1 - 3.1);
        assert!((d - (2.0 * std::f64::consts::PI - 6.2)).abs() < 1e-12);
    }
}
