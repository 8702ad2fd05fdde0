//! Scenario files: a booster-state history and separation commands, from which `nosecap bag
//! make` ([`super::make()`]) writes an input bag (for tests, and for users with no
//! upstream simulation yet). TOML or YAML by extension; the commented example is
//! `config/scenarios/example.toml`.
//!
//! Times are seconds from the scenario start (bag time `start_time_s`). The booster state is
//! published at `booster_rate_hz` from 0 to `duration_s`, each field linear between the history
//! points and constant outside them; commands at their times; `/clock` at `clock_hz` (0: none).
//!
//! [`Scenario::expectations`] gives what a replay of the bag must produce, from the batch runner
//! [`crate::model::Case::run`] on the same inputs (the booster state latched at each command,
//! the case built by the engine's [`crate::engine::Engine::case_for`]), with the node's rule
//! that a command arriving while a separation runs is refused.

use super::bag_time::ReplayInput;
use crate::config::ConfigError;
use crate::engine::schedule::due_ns;
use crate::engine::{topics, EngineConfig};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::std_msgs::Header;
use serde::{Deserialize, Serialize};
use std::path::Path;

fn default_start() -> f64 {
    1_700_000_000.0
}
fn default_rate() -> f64 {
    100.0
}

/// Topic names of the input bag.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioTopics {
    pub booster_state: String,
    pub separation_command: String,
    pub clock: String,
}

impl Default for ScenarioTopics {
    fn default() -> Self {
        Self {
            booster_state: topics::BOOSTER_STATE.default_name(),
            separation_command: topics::SEPARATION_COMMAND.default_name(),
            clock: topics::CLOCK.default_name(),
        }
    }
}

/// One point of the booster-state history (SI; angles in rad, or in degrees with `_deg`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoosterPoint {
    /// s from the scenario start.
    pub t: f64,
    #[serde(default)]
    pub altitude: f64,
    pub dynamic_pressure: f64,
    pub angle_of_attack: Option<f64>,
    pub angle_of_attack_deg: Option<f64>,
    pub flight_path_angle: Option<f64>,
    pub flight_path_angle_deg: Option<f64>,
    pub pitch_rate: Option<f64>,
    pub pitch_rate_deg_s: Option<f64>,
    /// kg/m^3, 0 = from altitude.
    #[serde(default)]
    pub air_density: f64,
    /// m/s^2, 0 = from altitude.
    #[serde(default)]
    pub gravity: f64,
}

/// Repeat a command `count` times, `every_s` apart, ids counting up.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Repeat {
    pub count: u32,
    pub every_s: f64,
}

/// One separation command.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandPoint {
    /// s from the scenario start.
    pub t: f64,
    pub id: u32,
    /// m/s.
    pub delta_v: f64,
    #[serde(default)]
    pub free_flight: bool,
    /// s, 0 = the node's default.
    #[serde(default)]
    pub duration: f64,
    pub repeat: Option<Repeat>,
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    /// Bag time of t = 0, s since the epoch.
    #[serde(default = "default_start")]
    pub start_time_s: f64,
    /// End of the booster_state stream, s.
    pub duration_s: f64,
    /// Start of the booster_state stream, s (default 0).
    #[serde(default)]
    pub booster_start_s: f64,
    #[serde(default = "default_rate")]
    pub booster_rate_hz: f64,
    /// `/clock` rate, Hz (0: no `/clock`).
    #[serde(default)]
    pub clock_hz: f64,
    /// Header `frame_id` of the inputs.
    #[serde(default)]
    pub frame_id: String,
    #[serde(default)]
    pub topics: ScenarioTopics,
    pub booster: Vec<BoosterPoint>,
    #[serde(default, rename = "command")]
    pub commands: Vec<CommandPoint>,
}

/// What a replay must give for one command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectedCommand {
    pub id: u32,
    /// Bag time of the command, ns.
    pub t_ns: u64,
    pub accepted: bool,
    /// `cleared` or `contact` (accepted), else the refusal's detail.
    pub outcome: String,
    pub distin_m: Option<f64>,
    pub contact_distance_up_pack_m: Option<f64>,
    pub min_clearance_m: Option<f64>,
    pub final_elapsed_s: Option<f64>,
    pub final_x_m: Option<f64>,
    pub final_z_m: Option<f64>,
    pub final_theta_rad: Option<f64>,
}

fn err(path: &Path, msg: impl Into<String>) -> ConfigError {
    ConfigError::invalid(&path.display().to_string(), msg)
}

fn angle(
    path: &Path,
    what: &str,
    rad: Option<f64>,
    deg: Option<f64>,
    i: usize,
) -> Result<f64, ConfigError> {
    match (rad, deg) {
        (Some(_), Some(_)) => Err(err(
            path,
            format!("booster[{i}]: give `{what}` (rad) or `{what}_deg`, not both"),
        )),
        (Some(r), None) => Ok(r),
        (None, Some(d)) => Ok(d.to_radians()),
        (None, None) => Ok(0.0),
    }
}

fn ns(t_s: f64) -> u64 {
    (t_s * 1e9).round().max(0.0) as u64
}

fn stamp(t_ns: u64) -> Time {
    Time {
        sec: (t_ns / 1_000_000_000).min(i32::MAX as u64) as i32,
        nanosec: (t_ns % 1_000_000_000) as u32,
    }
}

/// A history point with its angles in rad.
#[derive(Debug, Clone, Copy)]
struct Resolved {
    t: f64,
    v: [f64; 7],
}

impl Scenario {
    /// Load and check a scenario file (`.toml`, `.yaml` or `.yml`).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::config::read_text(path)?;
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let s: Scenario = match ext {
            "toml" => toml::from_str(&text)
                .map_err(|e| err(path, format!("not a valid scenario: {e}")))?,
            "yaml" | "yml" => serde_yaml_ng::from_str(&text)
                .map_err(|e| err(path, format!("not a valid scenario: {e}")))?,
            other => {
                return Err(err(
                    path,
                    format!("scenario files are .toml or .yaml, not `.{other}`"),
                ))
            }
        };
        s.check(path)?;
        Ok(s)
    }

    fn check(&self, path: &Path) -> Result<(), ConfigError> {
        let pos = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(
                    path,
                    format!("{what} = {v}: must be a positive number"),
                ))
            }
        };
        pos("duration_s", self.duration_s)?;
        pos("booster_rate_hz", self.booster_rate_hz)?;
        if !(self.booster_start_s.is_finite()
            && (0.0..=self.duration_s).contains(&self.booster_start_s))
        {
            return Err(err(
                path,
                format!(
                    "booster_start_s = {}: must lie within 0..duration_s",
                    self.booster_start_s
                ),
            ));
        }
        if !(self.start_time_s.is_finite() && (0.0..2.1e9).contains(&self.start_time_s)) {
            return Err(err(
                path,
                format!(
                    "start_time_s = {}: must lie within 0..2.1e9 s since the epoch",
                    self.start_time_s
                ),
            ));
        }
        if !(self.clock_hz.is_finite() && self.clock_hz >= 0.0) {
            return Err(err(
                path,
                format!(
                    "clock_hz = {}: must be 0 (no /clock) or positive",
                    self.clock_hz
                ),
            ));
        }
        if self.booster.is_empty() {
            return Err(err(path, "booster: give at least one history point"));
        }
        let n_booster = (self.duration_s * self.booster_rate_hz).floor();
        if n_booster > 1e8 {
            return Err(err(
                path,
                "duration_s * booster_rate_hz: more than 1e8 booster states",
            ));
        }
        for (i, w) in self.booster.windows(2).enumerate() {
            if w[1].t <= w[0].t {
                return Err(err(
                    path,
                    format!("booster[{}].t = {}: times must increase", i + 1, w[1].t),
                ));
            }
        }
        for (i, b) in self.booster.iter().enumerate() {
            if !b.t.is_finite() || b.t < 0.0 {
                return Err(err(
                    path,
                    format!("booster[{i}].t = {}: must be 0 or more", b.t),
                ));
            }
            angle(
                path,
                "angle_of_attack",
                b.angle_of_attack,
                b.angle_of_attack_deg,
                i,
            )?;
            angle(
                path,
                "flight_path_angle",
                b.flight_path_angle,
                b.flight_path_angle_deg,
                i,
            )?;
            if b.pitch_rate.is_some() && b.pitch_rate_deg_s.is_some() {
                return Err(err(
                    path,
                    format!(
                        "booster[{i}]: give `pitch_rate` (rad/s) or `pitch_rate_deg_s`, not both"
                    ),
                ));
            }
        }
        for (i, c) in self.commands.iter().enumerate() {
            if !c.t.is_finite() || c.t < 0.0 {
                return Err(err(
                    path,
                    format!("command[{i}].t = {}: must be 0 or more", c.t),
                ));
            }
            if let Some(r) = c.repeat {
                if r.count == 0 || !(r.every_s.is_finite() && r.every_s > 0.0) {
                    return Err(err(
                        path,
                        format!("command[{i}].repeat: count >= 1 and every_s > 0"),
                    ));
                }
                if u64::from(c.id) + u64::from(r.count) > u64::from(u32::MAX) {
                    return Err(err(path, format!("command[{i}].repeat: ids run past 2^32")));
                }
            }
        }
        Ok(())
    }

    fn resolved(&self) -> Vec<Resolved> {
        let p = Path::new("");
        self.booster
            .iter()
            .enumerate()
            .map(|(i, b)| Resolved {
                t: b.t,
                v: [
                    b.altitude,
                    b.dynamic_pressure,
                    angle(p, "", b.angle_of_attack, b.angle_of_attack_deg, i).unwrap_or(0.0),
                    angle(p, "", b.flight_path_angle, b.flight_path_angle_deg, i).unwrap_or(0.0),
                    b.pitch_rate
                        .or(b.pitch_rate_deg_s.map(f64::to_radians))
                        .unwrap_or(0.0),
                    b.air_density,
                    b.gravity,
                ],
            })
            .collect()
    }

    /// Every command with its repeats, in time order: (t s, command).
    pub fn commands(&self) -> Vec<(f64, SeparationCommand)> {
        let mut v = Vec::new();
        for c in &self.commands {
            let (count, every) = c.repeat.map_or((1, 0.0), |r| (r.count, r.every_s));
            for k in 0..count {
                v.push((
                    c.t + f64::from(k) * every,
                    SeparationCommand {
                        header: Header::default(),
                        id: c.id + k,
                        delta_v: c.delta_v,
                        free_flight: c.free_flight,
                        duration: c.duration,
                    },
                ));
            }
        }
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    }

    /// The booster state at scenario time `t` s (linear between history points).
    fn booster_at(points: &[Resolved], t: f64) -> [f64; 7] {
        let first = points[0];
        let last = points[points.len() - 1];
        if t <= first.t {
            return first.v;
        }
        if t >= last.t {
            return last.v;
        }
        let j = points.partition_point(|p| p.t <= t);
        let (a, b) = (points[j - 1], points[j]);
        let f = (t - a.t) / (b.t - a.t);
        std::array::from_fn(|i| a.v[i] + f * (b.v[i] - a.v[i]))
    }

    /// Call `f(bag time ns, message)` for every input message in time order (at equal times:
    /// `/clock`, then booster_state, then commands). Streams: memory does not grow with length.
    pub fn for_each_message<E>(
        &self,
        mut f: impl FnMut(u64, ReplayInput) -> Result<(), E>,
    ) -> Result<(), E> {
        let points = self.resolved();
        let t0 = ns(self.start_time_s);
        let commands = self.commands();
        let n_booster = ((self.duration_s - self.booster_start_s) * self.booster_rate_hz + 1e-9)
            .floor() as u64
            + 1;
        let n_clock = if self.clock_hz > 0.0 {
            (self.duration_s * self.clock_hz + 1e-9).floor() as u64 + 1
        } else {
            0
        };
        let (mut kb, mut kc, mut kk) = (0u64, 0u64, 0usize);
        let frame = self.frame_id.clone();
        loop {
            let tb =
                (kb < n_booster).then(|| self.booster_start_s + kb as f64 / self.booster_rate_hz);
            let tc = (kc < n_clock).then(|| kc as f64 / self.clock_hz);
            let tk = commands.get(kk).map(|c| c.0);
            let times = [tc, tb, tk];
            let Some((which, t)) = times
                .iter()
                .enumerate()
                .filter_map(|(i, t)| t.map(|t| (i, t)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            else {
                break;
            };
            let t_ns = t0 + ns(t);
            let header = Header {
                stamp: stamp(t_ns),
                frame_id: frame.clone(),
            };
            match which {
                0 => {
                    kc += 1;
                    f(t_ns, ReplayInput::Clock(Clock { clock: stamp(t_ns) }))?;
                }
                1 => {
                    kb += 1;
                    let v = Self::booster_at(&points, t);
                    f(
                        t_ns,
                        ReplayInput::Booster(BoosterState {
                            header,
                            altitude: v[0],
                            dynamic_pressure: v[1],
                            angle_of_attack: v[2],
                            flight_path_angle: v[3],
                            pitch_rate: v[4],
                            air_density: v[5],
                            gravity: v[6],
                        }),
                    )?;
                }
                _ => {
                    let mut c = commands[kk].1.clone();
                    kk += 1;
                    c.header = header;
                    f(t_ns, ReplayInput::Command(c))?;
                }
            }
        }
        Ok(())
    }

    /// What replaying this scenario's bag under `params` must give, command by command.
    pub fn expectations(&self, params: &EngineConfig) -> Vec<ExpectedCommand> {
        let engine = crate::engine::Engine::new();
        let mut latest: Option<BoosterState> = None;
        let mut busy_until: Option<u64> = None;
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        self.for_each_message(|t_ns, m| {
            match m {
                ReplayInput::Booster(b) => latest = Some(b),
                ReplayInput::Clock(_) => {}
                ReplayInput::Command(c) => {
                    if !seen.insert(c.id) {
                        return Ok(());
                    }
                    let refuse = |detail: String| ExpectedCommand {
                        id: c.id,
                        t_ns,
                        accepted: false,
                        outcome: detail,
                        distin_m: None,
                        contact_distance_up_pack_m: None,
                        min_clearance_m: None,
                        final_elapsed_s: None,
                        final_x_m: None,
                        final_z_m: None,
                        final_theta_rad: None,
                    };
                    if busy_until.is_some_and(|end| t_ns < end) {
                        out.push(refuse("busy".into()));
                        return Ok(());
                    }
                    let Some(b) = &latest else {
                        out.push(refuse("no booster_state".into()));
                        return Ok(());
                    };
                    let case = match engine.case_for(params, b, &c) {
                        Ok(case) => case,
                        Err(e) => {
                            out.push(refuse(e.to_string()));
                            return Ok(());
                        }
                    };
                    let steps = case.options.total_steps().unwrap_or(0);
                    let s = match case.run() {
                        Ok(s) => s,
                        Err(e) => {
                            out.push(refuse(e.to_string()));
                            return Ok(());
                        }
                    };
                    busy_until = Some(due_ns(t_ns, steps, case.options.step_s));
                    let f = &s.final_sample;
                    out.push(ExpectedCommand {
                        id: c.id,
                        t_ns,
                        accepted: true,
                        outcome: match s.outcome {
                            crate::model::Outcome::Cleared => "cleared".into(),
                            crate::model::Outcome::Contact => "contact".into(),
                        },
                        distin_m: s.crossing.map(|x| x.distance_up_pack_m),
                        contact_distance_up_pack_m: s.contact.map(|x| x.distance_up_pack_m),
                        min_clearance_m: Some(s.min_clearance_m),
                        final_elapsed_s: Some(f.elapsed_s),
                        final_x_m: Some(f.booster.x_m),
                        final_z_m: Some(f.booster.z_m),
                        final_theta_rad: Some(f.booster.theta_rad),
                    });
                }
            }
            Ok(())
        })
        .unwrap_or_else(|never: std::convert::Infallible| match never {});
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn toml_and_yaml_say_the_same() {
        let tmp = tempfile::tempdir().unwrap();
        let t = write(
            tmp.path(),
            "s.toml",
            "name = \"s\"\nduration_s = 0.1\nbooster_rate_hz = 20.0\n\
             [[booster]]\nt = 0.0\ndynamic_pressure = 100.0\nangle_of_attack_deg = 90.0\n\
             [[booster]]\nt = 0.1\ndynamic_pressure = 200.0\nangle_of_attack = 0.5\n\
             [[command]]\nt = 0.05\nid = 3\ndelta_v = 1.5\nrepeat = { count = 2, every_s = 0.01 }\n",
        );
        let y = write(
            tmp.path(),
            "s.yaml",
            "name: s\nduration_s: 0.1\nbooster_rate_hz: 20.0\nbooster:\n  - {t: 0.0, dynamic_pressure: 100.0, angle_of_attack_deg: 90.0}\n  - {t: 0.1, dynamic_pressure: 200.0, angle_of_attack: 0.5}\ncommand:\n  - {t: 0.05, id: 3, delta_v: 1.5, repeat: {count: 2, every_s: 0.01}}\n",
        );
        let a = Scenario::load(&t).unwrap();
        assert_eq!(a, Scenario::load(&y).unwrap());
        let mut seen = Vec::new();
        a.for_each_message(|t, m| {
            seen.push((t, m));
            Ok::<(), ()>(())
        })
        .unwrap();
        // 3 booster states (0, 0.05, 0.1 s) and commands 3 and 4 at 0.05 and 0.06 s.
        assert_eq!(seen.len(), 5);
        let ReplayInput::Booster(b) = &seen[1].1 else {
            panic!("{:?}", seen[1])
        };
        assert_eq!(b.dynamic_pressure, 150.0);
        assert!((b.angle_of_attack - (std::f64::consts::FRAC_PI_4 + 0.25)).abs() < 1e-12);
        assert!(matches!(&seen[2].1, ReplayInput::Command(c) if c.id == 3));
        assert!(matches!(&seen[3].1, ReplayInput::Command(c) if c.id == 4));
        assert_eq!(seen[3].0, 1_700_000_000_060_000_000);
    }

    #[test]
    fn bad_scenarios_name_the_field() {
        let tmp = tempfile::tempdir().unwrap();
        let base = "name = \"s\"\nduration_s = 1.0\n[[booster]]\nt = 0.0\ndynamic_pressure = 1.0\n";
        for (extra, want) in [
            (
                "angle_of_attack = 1.0\nangle_of_attack_deg = 2.0\n",
                "not both",
            ),
            ("speed = 3.0\n", "unknown field `speed`"),
            (
                "[[booster]]\nt = 0.0\ndynamic_pressure = 2.0\n",
                "times must increase",
            ),
            (
                "[[command]]\nt = -1.0\nid = 1\ndelta_v = 1.0\n",
                "command[0].t = -1",
            ),
        ] {
            let p = write(tmp.path(), "bad.toml", &format!("{base}{extra}"));
            let e = Scenario::load(&p).unwrap_err().to_string();
            assert!(e.contains("bad.toml") && e.contains(want), "{e}");
        }
        let p = write(tmp.path(), "s.txt", base);
        assert!(Scenario::load(&p)
            .unwrap_err()
            .to_string()
            .contains(".toml or .yaml"));
        let p = write(
            tmp.path(),
            "z.toml",
            &base.replace("duration_s = 1.0", "duration_s = 0.0"),
        );
        assert!(Scenario::load(&p)
            .unwrap_err()
            .to_string()
            .contains("duration_s = 0"));
    }
}
