//! Starting the stages. `vctp` runs itself (`std::env::current_exe()`) with the
//! stage's subcommand (`vctp costd …`, the same flags and code as the `costd`
//! program) as a separate OS process: the pipeline needs no other executable and
//! nothing is built at run time. One start-up sequence serves `vctp run`, `vctp
//! demo` and `vctp stress`: costd and plannerd, then wait until they have
//! subscribed, then the goal.

use super::supervisor::{StageSpec, Supervisor};
use crate::swap::{StageOverride, PREFIX_ENV};
use crate::LaunchError;
use costd::Method;
use ipc_types::transport::GoalPublisher;
use ipc_types::GoalRequest;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long the stages may take to come up and subscribe.
const START_TIMEOUT: Duration = Duration::from_secs(20);

/// The stages' log filter: `VCTP_LOG` if set, else `warn` (keeps the timeline readable).
pub fn stage_log() -> String {
    std::env::var(stage::LOG_ENV).unwrap_or_else(|_| "warn".into())
}

/// How to start each stage under one iceoryx2 prefix.
#[derive(Debug, Clone)]
pub struct Stages {
    exe: PathBuf,
    prefix: String,
    overrides: Vec<StageOverride>,
}

impl Stages {
    /// Stages run by this `vctp` executable under `prefix`.
    pub fn new(prefix: &str) -> Result<Self, LaunchError> {
        let exe = std::env::current_exe().map_err(LaunchError::CurrentExe)?;
        Ok(Self {
            exe,
            prefix: prefix.to_string(),
            overrides: Vec::new(),
        })
    }

    /// The same stages with these commands in place of the launcher's own
    /// (`vctp run --stage NAME=COMMAND`, [`crate::swap`]).
    pub fn with_overrides(mut self, overrides: &[StageOverride]) -> Self {
        self.overrides = overrides.to_vec();
        self
    }

    fn spec(&self, name: &str, extra: Vec<OsString>, may_finish: bool) -> StageSpec {
        let env = vec![(PREFIX_ENV.into(), (&self.prefix).into())];
        let own = self
            .overrides
            .iter()
            .find(|o| o.name == crate::swap::stage_name(name));
        if let Some((program, rest)) = own.and_then(|o| o.argv.split_first()) {
            let mut args = rest.to_vec();
            args.extend(["--prefix".into(), (&self.prefix).into()]);
            return StageSpec {
                name: name.into(),
                program: program.into(),
                args,
                may_finish,
                log: stage_log(),
                stdout: None,
                env,
                foreign: true,
            };
        }
        let mut args: Vec<OsString> = vec![name.into(), "--prefix".into(), (&self.prefix).into()];
        args.extend(extra);
        StageSpec {
            name: name.into(),
            program: self.exe.clone(),
            args,
            may_finish,
            log: stage_log(),
            stdout: None,
            env,
            foreign: false,
        }
    }

    /// `vctp costd --policy P --method M`.
    pub fn costd(&self, policy: &str, method: Method) -> StageSpec {
        let extra = vec![
            "--policy".into(),
            policy.into(),
            "--method".into(),
            method.name().into(),
        ];
        self.spec("costd", extra, false)
    }

    /// `vctp plannerd --policy P`.
    pub fn plannerd(&self, policy: &str) -> StageSpec {
        self.spec("plannerd", vec!["--policy".into(), policy.into()], false)
    }

    /// `vctp foxglove [--listen A] [--record F] --heading H` (the view stage).
    pub fn viewer(&self, v: &super::viewer::ViewerOptions) -> StageSpec {
        let mut extra: Vec<OsString> = vec!["--heading".into(), v.heading.bin().to_string().into()];
        if let Some(a) = v.listen {
            extra.extend(["--listen".into(), a.to_string().into()]);
        }
        if let Some(p) = &v.record {
            extra.extend(["--record".into(), p.as_os_str().to_owned()]);
        }
        self.spec("foxglove", extra, false)
    }

    /// `vctp replayer --map F --rate R --wait-subscribers N` (N: [`Stages::map_subscribers`];
    /// it finishes on its own),
    /// with `--sensor-range-m R` when `sensor_range_m` is set (increments wait for
    /// the vehicle, docs/design.md "Vehicle progress").
    pub fn replayer(&self, map: &Path, rate: f64, sensor_range_m: Option<f64>) -> StageSpec {
        self.replayer_for(map, rate, sensor_range_m, self.map_subscribers())
    }

    /// How many subscribers of `vctp/map/increments` a map source waits for:
    /// costd and plannerd, or only costd when plannerd is a foreign command (a
    /// plannerd need not subscribe to increments, docs/deploy.md §2).
    fn map_subscribers(&self) -> u32 {
        if self.overrides.iter().any(|o| o.name == "plannerd") {
            1
        } else {
            2
        }
    }

    /// [`Stages::replayer`] waiting for `subscribers` increment subscribers
    /// (`vctp conform costd`: the candidate alone).
    pub fn replayer_for(
        &self,
        map: &Path,
        rate: f64,
        sensor_range_m: Option<f64>,
        subscribers: u32,
    ) -> StageSpec {
        let mut extra: Vec<OsString> = vec![
            "--map".into(),
            map.as_os_str().to_owned(),
            "--rate".into(),
            rate.to_string().into(),
            "--wait-subscribers".into(),
            subscribers.to_string().into(),
        ];
        if let Some(r) = sensor_range_m {
            extra.push(format!("--sensor-range-m={r}").into());
        }
        self.spec("replayer", extra, true)
    }

    /// `vctp sim-vehicle --start X,Y,PSI_DEG --time-scale S` (runs until stopped).
    pub fn sim_vehicle(&self, start: (f64, f64, f64), time_scale: f64) -> StageSpec {
        let extra = vec![
            format!("--start={},{},{}", start.0, start.1, start.2).into(),
            format!("--time-scale={time_scale}").into(),
        ];
        self.spec("sim-vehicle", extra, false)
    }

    /// `vctp mapper --points --grid X0,Y0,W,H --resolution R`: the live map source
    /// (runs until stopped).
    pub fn live_mapper(&self, live: &super::pipeline::LiveInput) -> StageSpec {
        let [x0, y0, w, h] = live.grid;
        let extra: Vec<OsString> = vec![
            "--points".into(),
            format!("--grid={x0},{y0},{w},{h}").into(),
            format!("--resolution={}", live.resolution_m).into(),
        ];
        self.spec("mapper", extra, false)
    }

    /// `vctp mapper --bag B --topic T … --rate R --wait-subscribers 2`: the bag's
    /// map source, in place of the replayer (it finishes on its own too).
    pub fn mapper(&self, bag: &mapper::daemon::MapperConfig, rate: f64) -> StageSpec {
        let mut extra: Vec<OsString> = vec![
            "--bag".into(),
            bag.bag.as_os_str().to_owned(),
            "--topic".into(),
            (&bag.topic).into(),
            "--resolution".into(),
            bag.fuse.resolution_m.to_string().into(),
            "--rate".into(),
            rate.to_string().into(),
            "--wait-subscribers".into(),
            self.map_subscribers().to_string().into(),
        ];
        let optional = [
            ("--frame", bag.frame.as_ref().map(OsString::from)),
            (
                "--config",
                bag.bag_config.as_ref().map(|p| p.as_os_str().to_owned()),
            ),
            (
                "--surfaces",
                bag.surfaces.as_ref().map(|p| p.as_os_str().to_owned()),
            ),
        ];
        // The hygiene flags, so the mapper fuses exactly what the launcher did.
        let h = &bag.fuse.hygiene;
        let hygiene = [
            ("--min-range", h.min_range_m.map(|m| m.to_string().into())),
            ("--max-range", h.max_range_m.map(|m| m.to_string().into())),
            (
                "--crop",
                h.crop
                    .map(|c| format!("{},{},{},{}", c.x0_m, c.y0_m, c.width_m, c.height_m).into()),
            ),
            (
                "--start-fill",
                bag.fuse
                    .fusion
                    .start_fill
                    .map(|f| format!("{},{}", f.x_m, f.y_m).into()),
            ),
            (
                "--self-box",
                bag.self_box.as_ref().map(|p| p.as_os_str().to_owned()),
            ),
            (
                "--tf-tolerance",
                (bag.tf_tolerance_ns > 0)
                    .then(|| (bag.tf_tolerance_ns as f64 * 1e-9).to_string().into()),
            ),
            // The support model, explicitly (the body band as a number, so the
            // mapper needs no vehicle file).
            (
                "--support",
                Some(
                    if bag.fuse.fusion.surface.is_some() {
                        "surface"
                    } else {
                        "cell"
                    }
                    .into(),
                ),
            ),
            (
                "--fill-edge",
                bag.fuse
                    .fusion
                    .surface
                    .map(|s| s.max_edge_m.to_string().into()),
            ),
            (
                "--body-band",
                bag.fuse
                    .fusion
                    .surface
                    .map(|s| s.body_band_m.to_string().into()),
            ),
        ];
        for (flag, value) in optional.into_iter().chain(hygiene) {
            if let Some(v) = value {
                extra.push(format!("{flag}=").into());
                if let Some(last) = extra.last_mut() {
                    last.push(&v);
                }
            }
        }
        self.spec("mapper", extra, true)
    }
}

/// Starts costd and plannerd under `sup`, waits until plannerd has subscribed to
/// goals and `ready()` holds (a stage failing meanwhile ends the wait with an
/// error), then sends `goal`: it is out before any increment, so the route stream
/// depends only on the map input (determinism).
pub fn start_daemons_and_send_goal(
    sup: &mut Supervisor,
    stages: &Stages,
    (policy, method, config): (&str, Method, &crate::pipeline::StageConfig),
    goals: &mut GoalPublisher,
    goal: GoalRequest,
    ready: impl Fn() -> bool,
) -> Result<(), LaunchError> {
    let (mut costd, mut plannerd) = (stages.costd(policy, method), stages.plannerd(policy));
    costd.push_args(config.flags());
    plannerd.push_args(config.flags());
    plannerd.push_args(config.limits.flags());
    let specs = (costd, plannerd);
    start_specs_and_send_goal(sup, specs, goals, goal, ready).map(|_| ())
}

/// [`start_daemons_and_send_goal`] with the two stage specs given (extra flags,
/// captured stdout: `vctp stress`); returns the process ids of costd and plannerd.
pub fn start_specs_and_send_goal(
    sup: &mut Supervisor,
    (costd, plannerd): (StageSpec, StageSpec),
    goals: &mut GoalPublisher,
    goal: GoalRequest,
    ready: impl Fn() -> bool,
) -> Result<(u32, u32), LaunchError> {
    let costd_pid = sup.start(costd)?;
    let plannerd_pid = sup.start(plannerd)?;
    let deadline = Instant::now() + START_TIMEOUT;
    while goals.subscriber_count() == 0 || !ready() {
        if Instant::now() > deadline {
            return Err(LaunchError::NotSubscribed(START_TIMEOUT.as_secs()));
        }
        if let Some(e) = sup.poll().into_iter().next() {
            return Err(LaunchError::StageFailed(e.to_string()));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    goals.send(goal)?;
    Ok((costd_pid, plannerd_pid))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::swap::parse_stage_override;

    #[test]
    fn a_foreign_command_runs_as_written_with_the_prefix_and_nothing_else() {
        let o = parse_stage_override("costd=python3 my_costd.py --fast").unwrap();
        let stages = Stages::new("p_").unwrap().with_overrides(&[o]);
        let mut c = stages.costd("A", Method::Vctp);
        assert!(c.foreign);
        assert_eq!(c.program, PathBuf::from("python3"));
        assert_eq!(c.args, ["my_costd.py", "--fast", "--prefix", "p_"]);
        c.push_args(["--vehicle".into(), "v.toml".into()]);
        assert_eq!(c.args.len(), 4, "nothing is added to a foreign command");
        assert!(c.env.contains(&(PREFIX_ENV.into(), "p_".into())));
        // The other stages are still vctp's own, with the prefix in their
        // environment too.
        let mut p = stages.plannerd("A");
        assert!(!p.foreign);
        assert_eq!(p.args[..3], ["plannerd", "--prefix", "p_"]);
        p.push_args(["--vehicle".into(), "v.toml".into()]);
        assert_eq!(p.args.last().unwrap(), "v.toml");
        assert!(p.env.contains(&(PREFIX_ENV.into(), "p_".into())));
        // The view stage is replaced under its `--stage` name.
        let v = parse_stage_override("viewer=./view").unwrap();
        let view =
            Stages::new("p_")
                .unwrap()
                .with_overrides(&[v])
                .viewer(&crate::viewer::ViewerOptions {
                    listen: None,
                    record: None,
                    heading: terrain::Heading::new(0),
                });
        assert_eq!(view.program, PathBuf::from("./view"));
    }
}
