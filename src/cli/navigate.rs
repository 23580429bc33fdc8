//! `lipmpc navigate`: closed-loop runs of the planners on scenario files or directories
//! (default: the built-in paper20 suite with all three planners).

use crate::cli::{exit_usage_error, warn_unknown};
use lipmpc::input::Field;
use lipmpc::nav::builtin;
use lipmpc::nav::faults::{Faults, Push};
use lipmpc::nav::planners::{self, PLANNERS};
use lipmpc::nav::run::NavScenario;
use lipmpc::nav::safe::SafeOptions;
use lipmpc::nav::suite::{self, Sim, SuiteConfig};
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::report::write::{tables, tables_text, write_runs, write_summary};
use lipmpc::sim::lip::Disturbances;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct NavigateArgs {
    /// Scenario files or directories of them (every `*.json`, sorted). Default: the built-in
    /// paper20 suite.
    pub inputs: Vec<PathBuf>,
    /// Planners to run, comma-separated or repeated: lip-mpc, lip-mpc-original, dd-mpc,
    /// lip-mpc-safe, or all (these four); and lip-mpc-ipopt (the modified LIP-MPC with IPOPT as
    /// its solver, builds with `--features ipopt`).
    /// Default: lip-mpc for given inputs, all for the built-in suite.
    #[arg(long, value_delimiter = ',')]
    pub planner: Vec<String>,
    /// World to simulate: `lip` (the exact LIP) or `mujoco` (the Digit-class robot in MuJoCo,
    /// builds with `--features mujoco`).
    #[arg(long, default_value = "lip")]
    pub sim: String,
    /// Output directory for results, pictures and report.html.
    #[arg(long, default_value = "navigate-out")]
    pub out: PathBuf,
    /// Runs in parallel (default: the number of CPUs).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Only this deterministic subset `i/n` of the runs (0 <= i < n); merge with `lipmpc report`.
    #[arg(long)]
    pub shard: Option<String>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Parameters file `{"robot": {...}, "mpc": {...}}` (missing fields take the defaults).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Add a suite `random` of this many maps in every direction (`Scenario::random`, seeds
    /// `--random-seed` on); with no inputs, only these.
    #[arg(long)]
    pub random: Option<usize>,
    /// First seed of `--random`.
    #[arg(long, default_value_t = 0)]
    pub random_seed: u64,
    /// Run every map turned by these angles (degrees, counter-clockwise, comma-separated) about
    /// the midpoint of its start and goal, each angle a suite of its own (`paper20-turned135`):
    /// the planners should walk each map the same way in every direction.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub turn: Vec<f64>,
    /// Turn on the disturbance preset: 5% taller CoM than planned, velocity kicks (0.2/s,
    /// 0.1 m/s), 2 cm landing error, estimator noise. The options below override single parts.
    #[arg(long)]
    pub disturb: bool,
    /// Base seed of the disturbances (each scenario derives its own).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// True CoM height of the simulated robot (m); the planner keeps its own.
    #[arg(long)]
    pub plant_com_height: Option<f64>,
    /// Velocity kicks per second.
    #[arg(long)]
    pub kick_rate: Option<f64>,
    /// Standard deviation of a kick per axis (m/s).
    #[arg(long)]
    pub kick_sigma: Option<f64>,
    /// Standard deviation of the landing error per axis (m).
    #[arg(long)]
    pub landing_error: Option<f64>,
    /// Measurement noise on CoM position (m).
    #[arg(long)]
    pub noise_position: Option<f64>,
    /// Measurement noise on CoM velocity (m/s).
    #[arg(long)]
    pub noise_velocity: Option<f64>,
    /// Measurement noise on heading (rad).
    #[arg(long)]
    pub noise_heading: Option<f64>,
    /// Fault: probability that a planner cycle is skipped (the plant keeps its last command).
    /// Seeded by --seed.
    #[arg(long, default_value_t = 0.0)]
    pub skip_probability: f64,
    /// Fault: these planner cycles (0-based, 20 Hz) are skipped, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub skip_cycles: Vec<usize>,
    /// Fault: probability that a cycle's solver is starved (gets --budget-iterations only, as
    /// if it hit its time limit; the LIP-MPC then falls back on its last feasible plan, shifted).
    #[arg(long, default_value_t = 0.0)]
    pub starve_probability: f64,
    /// Fault: these cycles' solvers are starved, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub starve_cycles: Vec<usize>,
    /// Solver iterations of a starved cycle.
    #[arg(long, default_value_t = 1)]
    pub budget_iterations: usize,
    /// Fault: the planner gets the CoM and heading estimate one cycle (50 ms) late.
    #[arg(long)]
    pub delay: bool,
    /// Fault (--sim mujoco): push the pelvis, `TIME:FX,FY[:DURATION]` (s, N, s; duration
    /// default 0.1), repeatable. An external disturbance applied on purpose.
    #[arg(long)]
    pub push: Vec<String>,
    #[command(flatten)]
    pub safe: SafeArgs,
}

/// Options of `lip-mpc-safe` (ignored by the other planners). Unset ones keep the defaults of
/// `lipmpc::nav::safe::SafeOptions`; `--safe-horizon 3 --guide off --soft-dcbf 0 --in-step 0
/// --safe-speed-margin 0 --safe-extra-margin 0` is the paper's `lip-mpc`.
#[derive(clap::Args, Debug, Default)]
pub struct SafeArgs {
    /// lip-mpc-safe: MPC horizon in steps [default: 3].
    #[arg(long)]
    pub safe_horizon: Option<usize>,
    /// lip-mpc-safe: global guide (grid A* around the inflated obstacles) supplying the
    /// intermediate goal, `on` or `off` [default: on].
    #[arg(long)]
    pub guide: Option<String>,
    /// lip-mpc-safe: clearance beyond the safety margin the guide's path keeps, m [default: 0.25].
    #[arg(long)]
    pub guide_clearance: Option<f64>,
    /// lip-mpc-safe: distance of the intermediate goal ahead along the guide's path, m [default: 1.5].
    #[arg(long)]
    pub guide_lookahead: Option<f64>,
    /// lip-mpc-safe: grid resolution of the guide, m [default: 0.1].
    #[arg(long)]
    pub guide_resolution: Option<f64>,
    /// lip-mpc-safe: near the goal, carry the intermediate goal on past it to the full
    /// look-ahead, `on` or `off` [default: on].
    #[arg(long)]
    pub guide_past_goal: Option<String>,
    /// lip-mpc-safe: where the guide's path leaves behind the robot, make it a walk forward the
    /// robot can follow (turning on circles of 1.25 vx_min T / Omega_max or wider), `on` or
    /// `off` [default: on].
    #[arg(long)]
    pub guide_turning: Option<String>,
    /// lip-mpc-safe: exact L1 penalty of elastic DCBF and in-step rows (1e4 is a good weight),
    /// 0 = hard rows [default: 0].
    #[arg(long)]
    pub soft_dcbf: Option<f64>,
    /// lip-mpc-safe: in-step CoM rows per obstacle and step, 0 = off [default: 2].
    #[arg(long)]
    pub in_step: Option<usize>,
    /// lip-mpc-safe: pad the shifted warm start of a new step with a walking-on step, `on` or
    /// `off` [default: on].
    #[arg(long)]
    pub pace_shift: Option<String>,
    /// lip-mpc-safe: follow the heading term's bearing continuously from x_0's, `on` or `off`
    /// [default: on] (for every planner: `continuous_bearing` in `--params`).
    #[arg(long)]
    pub safe_continuous_bearing: Option<String>,
    /// lip-mpc-safe: forward-speed margin of the planned states below vx_max, m/s [default: 0.05].
    #[arg(long)]
    pub safe_speed_margin: Option<f64>,
    /// lip-mpc-safe: added to the safety margin of the planner's obstacle rows (not the guide's
    /// or the judge's), m [default: 0.02].
    #[arg(long)]
    pub safe_extra_margin: Option<f64>,
}

impl SafeArgs {
    /// The options asked for, on top of the defaults; bad values name their flag.
    pub fn options(&self) -> Result<SafeOptions, String> {
        let mut o = SafeOptions::default();
        if let Some(h) = self.safe_horizon {
            if h == 0 || h > lipmpc::params::MAX_HORIZON {
                return Err(format!("--safe-horizon: must lie in 1..={}, got {h}", lipmpc::params::MAX_HORIZON));
            }
            o.horizon = h;
        }
        let on_off = |flag: &str, v: &Option<String>, slot: &mut bool| -> Result<(), String> {
            if let Some(v) = v {
                *slot = match v.as_str() {
                    "on" => true,
                    "off" => false,
                    other => return Err(format!("--{flag}: expected on or off, got `{other}`")),
                };
            }
            Ok(())
        };
        on_off("guide", &self.guide, &mut o.guide)?;
        on_off("pace-shift", &self.pace_shift, &mut o.pace_shift)?;
        on_off("safe-continuous-bearing", &self.safe_continuous_bearing, &mut o.continuous_bearing)?;
        on_off("guide-past-goal", &self.guide_past_goal, &mut o.guide_params.past_goal)?;
        on_off("guide-turning", &self.guide_turning, &mut o.guide_params.turning_start)?;
        let metres = |flag: &str, v: Option<f64>, slot: &mut f64, positive: bool| -> Result<(), String> {
            if let Some(v) = v {
                if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                    let what = if positive { "positive" } else { "non-negative" };
                    return Err(format!("--{flag}: must be finite and {what}, got {v}"));
                }
                *slot = v;
            }
            Ok(())
        };
        metres("guide-clearance", self.guide_clearance, &mut o.guide_params.clearance, false)?;
        metres("guide-lookahead", self.guide_lookahead, &mut o.guide_params.lookahead, true)?;
        metres("guide-resolution", self.guide_resolution, &mut o.guide_params.resolution, true)?;
        metres("soft-dcbf", self.soft_dcbf, &mut o.soft_dcbf, false)?;
        metres("safe-speed-margin", self.safe_speed_margin, &mut o.speed_margin, false)?;
        metres("safe-extra-margin", self.safe_extra_margin, &mut o.extra_margin, false)?;
        if let Some(n) = self.in_step {
            if n > lipmpc::params::MAX_IN_STEP_SAMPLES {
                return Err(format!("--in-step: at most {}, got {n}", lipmpc::params::MAX_IN_STEP_SAMPLES));
            }
            o.in_step_samples = n;
        }
        Ok(o)
    }

    /// The flags given, as one line for the report's notes (empty when none).
    fn describe(&self) -> String {
        let mut parts = Vec::new();
        let mut add = |flag: &str, v: Option<String>| {
            if let Some(v) = v {
                parts.push(format!("--{flag} {v}"));
            }
        };
        add("safe-horizon", self.safe_horizon.map(|v| v.to_string()));
        add("guide", self.guide.clone());
        add("guide-clearance", self.guide_clearance.map(|v| v.to_string()));
        add("guide-lookahead", self.guide_lookahead.map(|v| v.to_string()));
        add("guide-resolution", self.guide_resolution.map(|v| v.to_string()));
        add("guide-past-goal", self.guide_past_goal.clone());
        add("guide-turning", self.guide_turning.clone());
        add("soft-dcbf", self.soft_dcbf.map(|v| v.to_string()));
        add("in-step", self.in_step.map(|v| v.to_string()));
        add("pace-shift", self.pace_shift.clone());
        add("safe-continuous-bearing", self.safe_continuous_bearing.clone());
        add("safe-speed-margin", self.safe_speed_margin.map(|v| v.to_string()));
        add("safe-extra-margin", self.safe_extra_margin.map(|v| v.to_string()));
        parts.join(" ")
    }
}

fn faults(args: &NavigateArgs) -> Result<Faults, String> {
    let f = Faults {
        seed: args.seed,
        skip_probability: args.skip_probability,
        skip_cycles: args.skip_cycles.clone(),
        starve_probability: args.starve_probability,
        starve_cycles: args.starve_cycles.clone(),
        budget_iterations: args.budget_iterations,
        delay: args.delay,
        pushes: args.push.iter().map(|p| Push::parse(p)).collect::<Result<_, _>>()?,
    };
    f.validate()?;
    Ok(f)
}

fn load_params(path: &Option<PathBuf>) -> Result<(RobotParams, MpcParams), String> {
    let Some(p) = path else { return Ok((RobotParams::default(), MpcParams::default())) };
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    let v = lipmpc::input::parse_text(&text).map_err(|e| format!("{}: {e}", p.display()))?;
    let obj = lipmpc::input::object(&v, "").map_err(|e| format!("{}: {e}", p.display()))?;
    const FIELDS: &[Field] = &[Field { key: "robot", inner: RobotParams::FIELDS }, Field { key: "mpc", inner: MpcParams::FIELDS }];
    warn_unknown(&p.display().to_string(), &lipmpc::input::unknown_fields(&v, FIELDS));
    let robot = match obj.get("robot") {
        Some(r) => RobotParams::from_json(r, "robot").map_err(|e| format!("{}: {e}", p.display()))?,
        None => RobotParams::default(),
    };
    let mpc = match obj.get("mpc") {
        Some(m) => MpcParams::from_json(m, "mpc").map_err(|e| format!("{}: {e}", p.display()))?,
        None => MpcParams::default(),
    };
    Ok((robot, mpc))
}

/// The scenarios, after a warning for each field they have that was not read.
fn read_warning(read: Vec<(NavScenario, Vec<lipmpc::input::UnknownField>)>) -> Vec<NavScenario> {
    read.into_iter()
        .map(|(s, unknown)| {
            warn_unknown(&format!("scenario {}", s.name), &unknown);
            s
        })
        .collect()
}

/// Most maps `--random` draws.
const MAX_RANDOM: usize = 100_000;

/// Scenario groups: each directory is a suite named after it; loose files form `files`;
/// `random` (count, first seed) adds the suite `random`. No input at all is the built-in paper20.
fn load_inputs(inputs: &[PathBuf], random: Option<(usize, u64)>) -> Result<Vec<(String, Vec<NavScenario>)>, String> {
    let drawn = match random {
        Some((n, _)) if n == 0 || n > MAX_RANDOM => return Err(format!("--random: {n} maps (expected 1 to {MAX_RANDOM})")),
        Some((n, seed)) => Some(("random".to_string(), (0..n as u64).map(|i| NavScenario::random(seed.wrapping_add(i))).collect())),
        None => None,
    };
    if inputs.is_empty() {
        return Ok(vec![match drawn {
            Some(g) => g,
            None => ("paper20".to_string(), builtin::paper20()?),
        }]);
    }
    let mut groups: Vec<(String, Vec<NavScenario>)> = Vec::new();
    let mut files = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let list = read_warning(NavScenario::read_dir(p)?);
            if list.is_empty() {
                return Err(format!("{}: no *.json scenario files", p.display()));
            }
            groups.push((dir_name(p), list));
        } else {
            files.extend(read_warning(vec![NavScenario::read(p)?]));
        }
    }
    if !files.is_empty() {
        groups.push(("files".to_string(), files));
    }
    groups.extend(drawn);
    for (g, list) in &groups {
        let mut names: Vec<&str> = list.iter().map(|s| s.name.as_str()).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("two scenarios named `{}` in {g}: names must be unique", w[0]));
        }
    }
    Ok(groups)
}

/// Each group turned by each of `degrees` ([`NavScenario::turned`]), named after its angle;
/// the groups as they are when none is given.
fn turn_groups(groups: Vec<(String, Vec<NavScenario>)>, degrees: &[f64]) -> Result<Vec<(String, Vec<NavScenario>)>, String> {
    if let Some(d) = degrees.iter().find(|d| !d.is_finite()) {
        return Err(format!("--turn: {d} is not a finite angle in degrees"));
    }
    if degrees.is_empty() {
        return Ok(groups);
    }
    Ok(groups
        .iter()
        .flat_map(|(g, list)| {
            degrees.iter().map(move |&d| (format!("{g}-turned{d}"), list.iter().map(|s| s.turned(d.to_radians())).collect()))
        })
        .collect())
}

fn dir_name(p: &Path) -> String {
    let canon = p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    canon.file_name().map_or("suite".into(), |n| n.to_string_lossy().into_owned())
}

fn planners_asked(args: &NavigateArgs) -> Result<Vec<String>, String> {
    let mut out: Vec<String> = Vec::new();
    let asked: Vec<String> = if args.planner.is_empty() {
        if args.inputs.is_empty() {
            vec!["all".into()]
        } else {
            vec!["lip-mpc".into()]
        }
    } else {
        args.planner.clone()
    };
    for p in asked {
        let p = p.trim().to_string();
        let names: Vec<String> = if p == "all" { PLANNERS.iter().map(|s| s.to_string()).collect() } else { vec![p] };
        for n in names {
            // (a name of EXTRA_PLANNERS that this build lacks is refused by `planners::make`)
            if !PLANNERS.contains(&n.as_str()) && !planners::EXTRA_PLANNERS.contains(&n.as_str()) {
                return Err(format!("--planner: unknown planner `{n}` (expected one of {}, or all)", PLANNERS.join(", ")));
            }
            if !out.contains(&n) {
                out.push(n);
            }
        }
    }
    Ok(out)
}

fn disturbances(args: &NavigateArgs, planner_height: f64) -> Result<Disturbances, String> {
    let mut d = if args.disturb { Disturbances::preset(args.seed, planner_height) } else { Disturbances { seed: args.seed, ..Disturbances::default() } };
    if let Some(h) = args.plant_com_height {
        d.com_height = Some(h);
    }
    let set = |slot: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *slot = v;
        }
    };
    set(&mut d.kick_rate, args.kick_rate);
    set(&mut d.kick_sigma, args.kick_sigma);
    set(&mut d.landing_sigma, args.landing_error);
    set(&mut d.noise_position, args.noise_position);
    set(&mut d.noise_velocity, args.noise_velocity);
    set(&mut d.noise_heading, args.noise_heading);
    d.validate()?;
    Ok(d)
}

/// A one-line progress bar on stderr.
fn draw_progress(done: usize, total: usize, start: Instant) {
    let width = 30;
    let filled = done * width / total.max(1);
    let mut e = std::io::stderr().lock();
    let _ = write!(
        e,
        "\r[{}{}] {done}/{total} runs, {:.1} s",
        "#".repeat(filled),
        " ".repeat(width - filled),
        start.elapsed().as_secs_f64()
    );
    if done == total {
        let _ = writeln!(e);
    }
    let _ = e.flush();
}

pub fn run(args: NavigateArgs) -> Result<(), String> {
    // Everything up to the first run checks the input files and the options: a refusal exits
    // with code 2 before any run, as for `solve`; errors while running or writing return (1).
    let refuse = |e: String| -> ! { exit_usage_error(&e) };
    let sim = match args.sim.as_str() {
        "lip" => Sim::Lip,
        "mujoco" if cfg!(feature = "mujoco") => Sim::Mujoco,
        "mujoco" => refuse("--sim mujoco: this lipmpc was built without MuJoCo (rebuild with `--features mujoco`)".into()),
        other => refuse(format!("--sim: unknown world `{other}` (expected lip or mujoco)")),
    };
    let (robot, mpc) = load_params(&args.params).unwrap_or_else(|e| refuse(e));
    let groups = load_inputs(&args.inputs, args.random.map(|n| (n, args.random_seed)))
        .and_then(|g| turn_groups(g, &args.turn))
        .unwrap_or_else(|e| refuse(e));
    let planners = planners_asked(&args).unwrap_or_else(|e| refuse(e));
    let safe = args.safe.options().unwrap_or_else(|e| refuse(e));
    for p in &planners {
        planners::make(p, &robot, &mpc, &safe).unwrap_or_else(|e| refuse(format!("planner {p}: {e}")));
    }
    let mut cfg = SuiteConfig::new(robot, mpc);
    cfg.safe = safe;
    cfg.sim = sim;
    cfg.disturbances = disturbances(&args, robot.com_height).unwrap_or_else(|e| refuse(e));
    if sim == Sim::Mujoco && cfg.disturbances.any() {
        refuse("--disturb and the disturbance options apply to --sim lip only".into());
    }
    cfg.faults = faults(&args).unwrap_or_else(|e| refuse(e));
    for (_, list) in &groups {
        for s in list {
            suite::world_supports(sim, s, &cfg.faults).unwrap_or_else(|e| refuse(e));
        }
    }
    let mut jobs = suite::jobs(&groups, &planners);
    let total_all = jobs.len();
    if let Some(s) = &args.shard {
        let (i, n) = suite::parse_shard(s).unwrap_or_else(|e| refuse(e));
        jobs = suite::shard(jobs, i, n);
    }
    let threads = match args.jobs {
        Some(0) => refuse("--jobs must be at least 1".into()),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let show = !args.quiet && jobs.len() > 1 && std::io::stdout().is_terminal() && std::io::stderr().is_terminal();
    let start = Instant::now();
    let progress = |done: usize, total: usize| {
        if show {
            draw_progress(done, total, start);
        }
    };
    if show {
        draw_progress(0, jobs.len(), start);
    }
    let results = suite::run_all(&jobs, &cfg, threads, &progress);
    let wall = start.elapsed().as_secs_f64();
    let mut stdout = std::io::stdout().lock();
    for r in &results {
        let line = serde_json::to_string(&r.metrics).map_err(|e| format!("serialising metrics: {e}"))?;
        writeln!(stdout, "{line}").map_err(|e| format!("stdout: {e}"))?;
    }
    let t = tables(&results, &planners);
    if results.len() > 1 {
        writeln!(stdout, "\n{}", tables_text(&t)).map_err(|e| format!("stdout: {e}"))?;
    }
    let d = &cfg.disturbances;
    let mut notes = vec![
        format!("{} runs{} in {wall:.1} s wall time on {threads} threads; world: {}.", results.len(),
            if jobs.len() < total_all { format!(" (shard {} of {total_all})", args.shard.as_deref().unwrap_or("")) } else { String::new() },
            args.sim),
        format!("Planners: {}.", planners.join(", ")),
    ];
    let flags = args.safe.describe();
    if !flags.is_empty() && planners.iter().any(|p| p == "lip-mpc-safe") {
        notes.push(format!("lip-mpc-safe options: {flags}."));
    }
    notes.push(if sim == Sim::Mujoco {
        "World: the Digit-class robot in MuJoCo under the 1 kHz task-space controller; falls and collisions (any robot-obstacle contact) from the physics.".to_string()
    } else if d.any() {
        format!("Disturbances (seed {}): plant CoM height {}, kicks {}/s of {} m/s, landing error {} m, noise {} m / {} m/s / {} rad.",
            d.seed, d.com_height.map_or(format!("{} (as planned)", robot.com_height), |h| format!("{h}")),
            d.kick_rate, d.kick_sigma, d.landing_sigma, d.noise_position, d.noise_velocity, d.noise_heading)
    } else {
        "No disturbances: the plant is the planner's exact LIP.".to_string()
    });
    if cfg.faults.any() || groups.iter().any(|(_, l)| l.iter().any(|s| !s.appear.is_empty())) {
        let total = |f: fn(&lipmpc::nav::faults::FaultCounts) -> usize| results.iter().map(|r| f(&r.metrics.faults)).sum::<usize>();
        notes.push(format!(
            "{} Over all runs: {} fallback cycles (last feasible plan, shifted), {} starved, {} skipped, {} delayed cycles, {} pushes, {} obstacles appeared.",
            cfg.faults.describe(),
            total(|c| c.fallback_cycles),
            total(|c| c.starved_cycles),
            total(|c| c.skipped_cycles),
            total(|c| c.delayed_cycles),
            total(|c| c.pushes),
            total(|c| c.appeared_obstacles)
        ));
        writeln!(stdout, "\n{}", notes.last().expect("just pushed")).map_err(|e| format!("stdout: {e}"))?;
    }
    write_runs(&args.out, &results, mpc.safety_margin, mpc.vx)?;
    write_summary(&args.out, &results, &planners, &notes, mpc.safety_margin, mpc.vx)?;
    if !args.quiet {
        eprintln!("lipmpc: {} runs in {wall:.1} s; report: {}", results.len(), args.out.join("report.html").display());
    }
    Ok(())
}
