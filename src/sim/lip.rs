//! The exact LIP world: within a step the CoM follows `p'' = (g/H)(p - f)` about the stance foot
//! `f`, solved in closed form; every `T` seconds the swing foot lands at the last commanded target
//! and the stance switches. The heading turns at a constant rate over each step by the commanded
//! heading change. Optional seeded disturbances make the world differ from the planner's model.

use crate::nav::geometry::{Geometry, Shape};
use crate::nav::plant::{Foot, Measurement, Plant, PlantEvent, Truth};
use serde::{Deserialize, Serialize};

/// Flow of one LIP axis for time `t` about the foot `f`: returns `(p(t), v(t))`.
pub fn lip_flow(p: f64, v: f64, f: f64, beta: f64, t: f64) -> (f64, f64) {
    let (c, s) = ((beta * t).cosh(), (beta * t).sinh());
    (f + (p - f) * c + v * s / beta, (p - f) * beta * s + v * c)
}

/// Ways the LIP world can differ from the planner's model. All default to off (zero).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Disturbances {
    /// Seed of the random stream (kicks, landing error, measurement noise).
    pub seed: u64,
    /// True CoM height of the plant; `None` means the planner's height (no mismatch).
    pub com_height: Option<f64>,
    /// Mean number of random velocity kicks per second (Bernoulli per sub-step).
    pub kick_rate: f64,
    /// Standard deviation of a kick, per horizontal axis (m/s).
    pub kick_sigma: f64,
    /// Standard deviation of the landing error of the swing foot, per axis (m).
    pub landing_sigma: f64,
    /// Measurement noise (standard deviations) on CoM position (m), velocity (m/s), heading (rad).
    pub noise_position: f64,
    /// Measurement noise (standard deviation) on CoM velocity, per horizontal axis (m/s).
    pub noise_velocity: f64,
    /// Measurement noise (standard deviation) on heading (rad).
    pub noise_heading: f64,
}

impl Default for Disturbances {
    fn default() -> Self {
        Disturbances {
            seed: 0,
            com_height: None,
            kick_rate: 0.0,
            kick_sigma: 0.0,
            landing_sigma: 0.0,
            noise_position: 0.0,
            noise_velocity: 0.0,
            noise_heading: 0.0,
        }
    }
}

impl Disturbances {
    /// The preset behind `--disturb`: a 5 % taller CoM than planned, about one kick of 0.1 m/s
    /// every five seconds, 2 cm landing error, and a little estimator noise.
    pub fn preset(seed: u64, planner_height: f64) -> Disturbances {
        Disturbances {
            seed,
            com_height: Some(planner_height * 1.05),
            kick_rate: 0.2,
            kick_sigma: 0.1,
            landing_sigma: 0.02,
            noise_position: 0.005,
            noise_velocity: 0.02,
            noise_heading: 0.005,
        }
    }

    /// Whether anything differs from the exact model.
    pub fn any(&self) -> bool {
        self.com_height.is_some()
            || (self.kick_rate > 0.0 && self.kick_sigma > 0.0)
            || self.landing_sigma > 0.0
            || self.noise_position > 0.0
            || self.noise_velocity > 0.0
            || self.noise_heading > 0.0
    }

    /// Refuse meaningless values, naming the field.
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("kick_rate", self.kick_rate),
            ("kick_sigma", self.kick_sigma),
            ("landing_sigma", self.landing_sigma),
            ("noise_position", self.noise_position),
            ("noise_velocity", self.noise_velocity),
            ("noise_heading", self.noise_heading),
        ];
        for (name, v) in fields {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("disturbance `{name}` must be a finite number >= 0, got {v}"));
            }
        }
        if let Some(h) = self.com_height {
            if !h.is_finite() || h <= 0.0 {
                return Err(format!("disturbance `com_height` must be a finite number > 0, got {h}"));
            }
        }
        Ok(())
    }
}

/// A small, fast, seedable random stream (SplitMix64) with Gaussian draws (Box–Muller), so runs
/// are reproducible bit for bit on every platform.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    spare: Option<f64>,
}

impl Rng {
    /// A stream started from `seed`; equal seeds give equal streams.
    pub fn new(seed: u64) -> Rng {
        Rng { state: seed ^ 0x9E37_79B9_7F4A_7C15, spare: None }
    }
    /// Next 64-bit output of SplitMix64.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal.
    pub fn gauss(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// Configuration of the LIP world.
#[derive(Clone, Debug)]
pub struct LipPlantConfig {
    /// Planner's (nominal) CoM height, used when no mismatch is set.
    pub com_height: f64,
    /// Gravitational acceleration g (m/s²).
    pub gravity: f64,
    /// Step time T (s): the swing foot lands and the stance switches every `step_duration`.
    pub step_duration: f64,
    /// The robot falls when the CoM gets this far (horizontally) from the stance foot.
    pub fall_distance: f64,
    /// Growth of the true obstacles for the LIP collision test (the spec's 0.2 m).
    pub collision_growth: f64,
    /// Ways the world differs from the planner's model.
    pub disturbances: Disturbances,
}

/// The exact LIP world.
pub struct LipPlant {
    beta: f64,
    step_duration: f64,
    fall_distance: f64,
    disturbances: Disturbances,
    rng: Rng,
    /// True obstacles grown by `collision_growth`.
    collision_shapes: Vec<Shape>,
    collision_growth: f64,
    time: f64,
    time_in_step: f64,
    com: [f64; 4],
    heading: f64,
    heading_rate: f64,
    stance: Foot,
    stance_position: [f64; 2],
    target: Option<([f64; 2], f64)>,
    fallen: bool,
    colliding: Vec<bool>,
}

impl LipPlant {
    /// At rest at `start` with `heading`, the right foot under the CoM as the first stance foot.
    pub fn new(cfg: &LipPlantConfig, start: [f64; 2], heading: f64, obstacles: &[Shape]) -> LipPlant {
        let h = cfg.disturbances.com_height.unwrap_or(cfg.com_height);
        LipPlant {
            beta: (cfg.gravity / h).sqrt(),
            step_duration: cfg.step_duration,
            fall_distance: cfg.fall_distance,
            disturbances: cfg.disturbances.clone(),
            rng: Rng::new(cfg.disturbances.seed),
            collision_shapes: obstacles.iter().map(|s| s.grown(cfg.collision_growth)).collect(),
            collision_growth: cfg.collision_growth,
            time: 0.0,
            time_in_step: 0.0,
            com: [start[0], 0.0, start[1], 0.0],
            heading,
            heading_rate: 0.0,
            stance: Foot::Right,
            stance_position: start,
            target: None,
            fallen: false,
            colliding: vec![false; obstacles.len()],
        }
    }

    /// Move within the current step for `dt` (no touchdown inside).
    fn flow(&mut self, dt: f64) {
        let [px, vx, py, vy] = self.com;
        let (px, vx) = lip_flow(px, vx, self.stance_position[0], self.beta, dt);
        let (py, vy) = lip_flow(py, vy, self.stance_position[1], self.beta, dt);
        self.com = [px, vx, py, vy];
        self.heading += self.heading_rate * dt;
        self.time += dt;
        self.time_in_step += dt;
    }

    /// End of step: the swing foot lands at the last target (plus landing error); without a
    /// target it lands under the CoM.
    fn touchdown(&mut self, events: &mut Vec<PlantEvent>) {
        let (mut landing, heading_change) = self.target.take().unwrap_or(([self.com[0], self.com[2]], 0.0));
        let sigma = self.disturbances.landing_sigma;
        if sigma > 0.0 {
            landing[0] += sigma * self.rng.gauss();
            landing[1] += sigma * self.rng.gauss();
        }
        self.stance = self.stance.other();
        self.stance_position = landing;
        self.heading_rate = heading_change / self.step_duration;
        self.time_in_step = 0.0;
        events.push(PlantEvent::Landed {
            time: self.time,
            foot: self.stance,
            position: landing,
            com: self.com,
            heading: self.heading,
            heading_change,
        });
    }

    fn kick(&mut self, dt: f64) {
        let d = &self.disturbances;
        if d.kick_rate > 0.0 && d.kick_sigma > 0.0 && self.rng.uniform() < d.kick_rate * dt {
            let s = d.kick_sigma;
            self.com[1] += s * self.rng.gauss();
            self.com[3] += s * self.rng.gauss();
        }
    }

    fn check(&mut self, events: &mut Vec<PlantEvent>) {
        if self.fallen {
            return;
        }
        let p = [self.com[0], self.com[2]];
        let reach = ((p[0] - self.stance_position[0]).powi(2) + (p[1] - self.stance_position[1]).powi(2)).sqrt();
        if !self.com.iter().all(|v| v.is_finite()) || reach > self.fall_distance {
            self.fallen = true;
            events.push(PlantEvent::Fell {
                time: self.time,
                reason: format!("CoM {reach:.2} m from the stance foot (limit {:.2} m)", self.fall_distance),
            });
        }
        for (j, s) in self.collision_shapes.iter().enumerate() {
            let inside = s.contains(p);
            if inside && !self.colliding[j] {
                events.push(PlantEvent::Collision { time: self.time, obstacle: j });
            }
            self.colliding[j] = inside;
        }
    }
}

impl Plant for LipPlant {
    fn time(&self) -> f64 {
        self.time
    }

    fn measure(&mut self) -> Measurement {
        let d = self.disturbances.clone();
        let mut com = self.com;
        let mut heading = self.heading;
        if d.noise_position > 0.0 {
            com[0] += d.noise_position * self.rng.gauss();
            com[2] += d.noise_position * self.rng.gauss();
        }
        if d.noise_velocity > 0.0 {
            com[1] += d.noise_velocity * self.rng.gauss();
            com[3] += d.noise_velocity * self.rng.gauss();
        }
        if d.noise_heading > 0.0 {
            heading += d.noise_heading * self.rng.gauss();
        }
        Measurement {
            com,
            heading,
            heading_rate: self.heading_rate,
            stance: self.stance,
            stance_position: self.stance_position,
            time_in_step: self.time_in_step,
        }
    }

    fn truth(&self) -> Truth {
        Truth { com: self.com, heading: self.heading }
    }

    fn command(&mut self, landing: [f64; 2], heading_change: f64) {
        self.target = Some((landing, heading_change));
    }

    fn advance(&mut self, dt: f64, events: &mut Vec<PlantEvent>) {
        // Touchdowns within 1e-9 s of the end of a step are taken at the end, so that a loop
        // ticking at T/n lands exactly every n ticks despite rounding.
        const EPS: f64 = 1e-9;
        let mut left = dt;
        while left > EPS {
            let to_end = self.step_duration - self.time_in_step;
            if to_end <= left + EPS {
                self.flow(to_end.max(0.0));
                left -= to_end;
                self.touchdown(events);
            } else {
                self.flow(left);
                left = 0.0;
            }
        }
        self.kick(dt);
        self.check(events);
    }

    fn obstacle_appears(&mut self, obstacle: &Shape) -> Result<(), String> {
        self.collision_shapes.push(obstacle.grown(self.collision_growth));
        self.colliding.push(false);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> LipPlantConfig {
        LipPlantConfig {
            com_height: 1.0,
            gravity: 9.81,
            step_duration: 0.4,
            fall_distance: 0.6,
            collision_growth: 0.2,
            disturbances: Disturbances::default(),
        }
    }

    #[test]
    fn flow_matches_step_to_step_matrices() {
        let beta = (9.81f64).sqrt();
        let (c, s) = ((beta * 0.4).cosh(), (beta * 0.4).sinh());
        let (p, v, f) = (0.3, 0.5, 0.1);
        let (p1, v1) = lip_flow(p, v, f, beta, 0.4);
        assert!((p1 - (c * p + s / beta * v + (1.0 - c) * f)).abs() < 1e-12);
        assert!((v1 - (beta * s * p + c * v - beta * s * f)).abs() < 1e-12);
        // composition: two half steps equal one step
        let (ph, vh) = lip_flow(p, v, f, beta, 0.2);
        let (p2, v2) = lip_flow(ph, vh, f, beta, 0.2);
        assert!((p2 - p1).abs() < 1e-12 && (v2 - v1).abs() < 1e-12);
    }

    #[test]
    fn rest_stays_at_rest_and_stance_alternates_every_step() {
        let mut plant = LipPlant::new(&cfg(), [1.0, 2.0], 0.3, &[]);
        let mut ev = Vec::new();
        for _ in 0..40 {
            plant.advance(0.01, &mut ev);
        }
        assert_eq!(ev.len(), 1, "one touchdown after 0.4 s: {ev:?}");
        assert!(matches!(ev[0], PlantEvent::Landed { foot: Foot::Left, .. }));
        assert_eq!(plant.truth().com, [1.0, 0.0, 2.0, 0.0]);
        plant.command([1.1, 2.0], 0.1);
        for _ in 0..40 {
            plant.advance(0.01, &mut ev);
        }
        match &ev[1] {
            PlantEvent::Landed { foot, position, heading_change, .. } => {
                assert_eq!(*foot, Foot::Right);
                assert_eq!(*position, [1.1, 2.0]);
                assert_eq!(*heading_change, 0.1);
            }
            e => panic!("expected a landing, got {e:?}"),
        }
        // heading turns linearly over the following step
        for _ in 0..20 {
            plant.advance(0.01, &mut ev);
        }
        assert!((plant.truth().heading - 0.35).abs() < 1e-9);
    }

    #[test]
    fn same_seed_same_noise() {
        let mut c = cfg();
        c.disturbances = Disturbances::preset(7, 1.0);
        let run = |c: &LipPlantConfig| {
            let mut plant = LipPlant::new(c, [0.0, 0.0], 0.0, &[]);
            let mut ev = Vec::new();
            let mut m = Vec::new();
            for i in 0..200 {
                plant.command([0.05 * (i / 40) as f64, 0.0], 0.0);
                plant.advance(0.01, &mut ev);
                m.push(plant.measure().com);
            }
            m
        };
        assert_eq!(run(&c), run(&c));
        let mut d = c.clone();
        d.disturbances.seed = 8;
        assert_ne!(run(&c), run(&d));
    }

    #[test]
    fn far_from_stance_is_a_fall() {
        let mut plant = LipPlant::new(&cfg(), [0.0, 0.0], 0.0, &[]);
        plant.com[1] = 2.0; // a hard shove
        let mut ev = Vec::new();
        for _ in 0..40 {
            plant.advance(0.01, &mut ev);
        }
        assert!(ev.iter().any(|e| matches!(e, PlantEvent::Fell { .. })), "{ev:?}");
    }
}
