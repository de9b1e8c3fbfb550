//! `LunarLander`: Gymnasium's `reset` / `step` on the rapier world.
use serde::{Deserialize, Serialize};

use super::action::{Action, ActionSpace, Thrust};
use super::backend::Backend;
use super::box2d::world::World;
use super::box2d::{lanes, STEPS_TO_SLEEP};
use super::config::LanderConfig;
use super::engines::{self, Attitude, Loads};
use super::physics::LanderKinematics;
use super::rng::NumpyRng;
use super::scenario::Scenario;
use super::terrain::{Terrain, HELIPAD_Y};
use super::wind::next_wind;
pub use super::wind::Wind;
use super::{SimError, FPS, H, INITIAL_RANDOM, LEG_DOWN, MAX_EPISODE_STEPS, SCALE, W};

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
    backend: Backend,
    wind: Option<Wind>,
    /// Unwrapped lander angle (rapier reports it wrapped to (−π, π]).
    angle: f64,
    prev_shaping: f64,
    steps: u32,
    rest_steps: u32,
    /// Box2D put the island to sleep (the lander landed), which zeroes its velocities.
    asleep: bool,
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
        // wind), no engine, two dispersion draws.
        let mut wind_state = wind;
        let (wind_force, wind_torque) = next_wind(&config, &mut wind_state, [false; 2]);
        let backend = Backend::after_reset_step(
            &Loads {
                gravity: config.gravity,
                forces: vec![glam::DVec2::from(force), glam::DVec2::new(wind_force, 0.0)],
                torque: wind_torque,
                impulses: Vec::new(),
            },
            &terrain,
        );
        let mut env = LunarLander {
            config,
            space,
            rng,
            draws,
            draw_index: 0,
            terrain,
            angle: backend.initial_angle(),
            backend,
            wind: wind_state,
            prev_shaping: 0.0,
            steps: 0,
            rest_steps: 0,
            asleep: false,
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

    /// What a picture of the lander shows now, in metres (`scene.rs`).
    pub fn scene(&self) -> super::scene::Scene {
        let k = self.kinematics();
        super::scene::Scene::new(
            &self.terrain,
            (k.origin, self.angle),
            self.backend.leg_poses(),
            self.backend.leg_contact(),
        )
    }

    pub fn pose(&self) -> LanderPose {
        let k = self.kinematics();
        LanderPose {
            position: k.origin.to_array(),
            velocity: k.linvel.to_array(),
            angle: self.angle,
            angular_velocity: k.angvel,
            legs_contact: self.backend.leg_contact(),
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

    /// The lander's origin and velocities; `b2Body::SetAwake(false)` zeroes the velocities of
    /// a body put to sleep.
    fn kinematics(&self) -> LanderKinematics {
        let k = self.backend.kinematics();
        if self.asleep {
            LanderKinematics {
                linvel: glam::DVec2::ZERO,
                angvel: 0.0,
                ..k
            }
        } else {
            k
        }
    }

    /// The observation in float64, as Gymnasium computes it before the float32 cast.
    fn state(&self) -> [f64; 8] {
        let k = self.kinematics();
        let legs = self.backend.leg_contact();
        [
            (k.origin.x - W / 2.0) / (W / 2.0),
            (k.origin.y - (HELIPAD_Y + LEG_DOWN / SCALE)) / (H / 2.0),
            k.linvel.x * (W / 2.0) / FPS,
            k.linvel.y * (H / 2.0) / FPS,
            self.angle,
            20.0 * k.angvel / FPS,
            legs[0] as u8 as f64,
            legs[1] as u8 as f64,
        ]
    }

    /// Gymnasium's `step(action)`. A bad action is refused before anything changes.
    pub fn step(&mut self, action: Action) -> Result<Step, SimError> {
        let begun = self.begin_step(action)?;
        if let Some(world) = self.backend.box2d_world() {
            world.solve_velocity();
        }
        Ok(self.finish_step(begun))
    }

    /// `step` for many landers at once, each one's result the same as its own `step`'s:
    /// their Box2D velocity iterations, most of a step's time, run side by side
    /// ([`super::box2d::lanes`]).
    pub fn step_many<'a>(
        steps: impl IntoIterator<Item = (&'a mut LunarLander, Action)>,
    ) -> Vec<Result<Step, SimError>> {
        let mut begun: Vec<_> = steps
            .into_iter()
            .map(|(env, action)| {
                let begun = env.begin_step(action);
                (env, begun)
            })
            .collect();
        let mut worlds: Vec<&mut World> = begun
            .iter_mut()
            .filter(|(_, b)| b.is_ok())
            .filter_map(|(env, _)| env.backend.box2d_world())
            .collect();
        lanes::solve_velocity(&mut worlds);
        begun
            .into_iter()
            .map(|(env, begun)| begun.map(|b| env.finish_step(b)))
            .collect()
    }

    /// A step up to its physics' velocity iterations.
    fn begin_step(&mut self, action: Action) -> Result<BegunStep, SimError> {
        if self.done {
            return Err(SimError::EpisodeOver);
        }
        let thrust = action.thrust(self.space)?;
        let wind = next_wind(&self.config, &mut self.wind, self.backend.leg_contact());
        let dispersion = self.draw_dispersion();
        let attitude = Attitude {
            origin: self.kinematics().origin,
            angle: self.angle,
        };
        let loads = engines::loads(&thrust, &attitude, dispersion, wind, self.config.gravity);
        self.backend.begin_step(&loads);
        Ok(BegunStep { thrust, loads })
    }

    /// The rest of a begun step: the physics after its velocity iterations, the reward,
    /// the outcome.
    fn finish_step(&mut self, BegunStep { thrust, loads }: BegunStep) -> Step {
        let settling = self.backend.finish_step(
            &loads,
            &mut self.angle,
            self.steps,
            &self.config,
            &self.terrain,
        );
        self.rest_steps = if settling.below_sleep_tolerance {
            self.rest_steps + 1
        } else {
            0
        };
        self.steps += 1;
        // Box2D's island sleeps once every body has been slow for 0.5 s, at a step whose
        // position iterations converged.
        self.asleep = self.rest_steps >= STEPS_TO_SLEEP && settling.position_solved;

        let state = self.state();
        let shaping = shaping(&state);
        let mut reward = shaping - self.prev_shaping;
        self.prev_shaping = shaping;
        reward -= 0.30 * thrust.main;
        reward -= 0.03 * thrust.side;
        let mut outcome = None;
        if self.backend.body_contact() || state[0].abs() >= 1.0 {
            outcome = Some(Outcome::Crashed);
            reward = -100.0;
        }
        if self.asleep {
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
        Step {
            observation: self.observation,
            reward,
            terminated,
            truncated,
            outcome,
            thrust,
        }
    }
}

/// What a begun step's end needs.
struct BegunStep {
    thrust: Thrust,
    loads: Loads,
}

fn shaping(s: &[f64; 8]) -> f64 {
    -100.0 * (s[0] * s[0] + s[1] * s[1]).sqrt()
        - 100.0 * (s[2] * s[2] + s[3] * s[3]).sqrt()
        - 100.0 * s[4].abs()
        + 10.0 * s[6]
        + 10.0 * s[7]
}

#[cfg(test)]
mod tests {
    use super::super::config::PhysicsProfile;
    use super::super::heuristic::heuristic;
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

    /// Box2D zeroes the velocities of an island it puts to sleep, and Gymnasium's last
    /// observation of a landing is taken after that.
    #[test]
    fn a_landed_lander_reports_zero_velocities() {
        let mut env = LunarLander::new(LanderConfig::default(), 0).unwrap();
        let last = loop {
            let step = env.step(heuristic(&env.observation(), false)).unwrap();
            if step.terminated || step.truncated {
                break step;
            }
        };
        assert_eq!(last.outcome, Some(Outcome::Landed));
        let o = last.observation;
        assert_eq!([o[2], o[3], o[5]], [0.0; 3]);
        assert_eq!(env.pose().velocity, [0.0; 2]);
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

    /// `step_many` must be each lander's own `step` to the bit: its velocity iterations run
    /// in SIMD lanes. Three batches of lanes (8, 8, 5), the heuristic (landings: contacts,
    /// sleep) and fixed action sequences (crashes), both action spaces, wind, a rapier
    /// lander and a bad action among them.
    #[test]
    fn stepping_many_together_is_stepping_each_alone() {
        let configs = |i: u64| LanderConfig {
            continuous: i % 3 == 1,
            enable_wind: i % 5 == 2,
            profile: if i == 20 {
                PhysicsProfile::Rapier
            } else {
                PhysicsProfile::Box2d
            },
            ..Default::default()
        };
        let make = || -> Vec<LunarLander> {
            (0..21)
                .map(|i| LunarLander::new(configs(i), 100 + i).unwrap())
                .collect()
        };
        let (mut alone, mut together) = (make(), make());
        let action = |i: usize, env: &LunarLander, round: usize| {
            if i == 4 && round == 7 {
                return Action::Discrete(9);
            }
            let continuous = env.config.continuous;
            if i.is_multiple_of(2) {
                return heuristic(&env.observation(), continuous);
            }
            let k = (round * 7 + i * 3) % 11;
            if continuous {
                Action::Continuous([k as f64 / 5.0 - 1.0, 1.0 - k as f64 / 6.0])
            } else {
                Action::Discrete(k as i64 % 4)
            }
        };
        let mut landed = 0;
        for round in 0..1500 {
            let actions: Vec<Action> = alone
                .iter()
                .enumerate()
                .map(|(i, env)| action(i, env, round))
                .collect();
            let one_by_one: Vec<_> = alone
                .iter_mut()
                .zip(&actions)
                .map(|(env, &a)| env.step(a))
                .collect();
            let batched = LunarLander::step_many(together.iter_mut().zip(actions.iter().copied()));
            assert_eq!(
                format!("{one_by_one:?}"),
                format!("{batched:?}"),
                "round {round}"
            );
            for (a, b) in alone.iter_mut().zip(&mut together) {
                if a.is_done() {
                    landed += a.asleep as u32;
                    a.reset(None);
                    b.reset(None);
                }
            }
        }
        assert!(landed > 20, "{landed} landings");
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
}
