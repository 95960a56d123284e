//! Starting the stages. `vctp` runs itself (`std::env::current_exe()`) with the
//! stage's subcommand (`vctp costd …`, the same flags and code as the `costd`
//! program) as a separate OS process: the pipeline needs no other executable and
//! nothing is built at run time. One start-up sequence serves `vctp run`, `vctp
//! demo` and `vctp stress`: costd and plannerd, then wait until they have
//! subscribed, then the goal.

use super::supervisor::{StageSpec, Supervisor};
use anyhow::{bail, Context, Result};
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
    std::env::var(ipc_types::stage::LOG_ENV).unwrap_or_else(|_| "warn".into())
}

/// How to start each stage under one iceoryx2 prefix.
#[derive(Debug, Clone)]
pub struct Stages {
    exe: PathBuf,
    prefix: String,
}

impl Stages {
    /// Stages run by this `vctp` executable under `prefix`.
    pub fn new(prefix: &str) -> Result<Self> {
        let exe = std::env::current_exe().context("cannot determine the path of vctp itself")?;
        Ok(Self {
            exe,
            prefix: prefix.to_string(),
        })
    }

    fn spec(&self, name: &str, extra: Vec<OsString>, may_finish: bool) -> StageSpec {
        let mut args: Vec<OsString> = vec![name.into(), "--prefix".into(), (&self.prefix).into()];
        args.extend(extra);
        StageSpec {
            name: name.into(),
            program: self.exe.clone(),
            args,
            may_finish,
            log: stage_log(),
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

    /// `vctp replayer --map F --rate R --wait-subscribers 2` (it finishes on its own).
    pub fn replayer(&self, map: &Path, rate: f64) -> StageSpec {
        let extra = vec![
            "--map".into(),
            map.as_os_str().to_owned(),
            "--rate".into(),
            rate.to_string().into(),
            "--wait-subscribers".into(),
            "2".into(),
        ];
        self.spec("replayer", extra, true)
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
            "2".into(),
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
        for (flag, value) in optional {
            if let Some(v) = value {
                extra.push(flag.into());
                extra.push(v);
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
    (policy, method): (&str, Method),
    goals: &mut GoalPublisher,
    goal: GoalRequest,
    ready: impl Fn() -> bool,
) -> Result<()> {
    sup.start(stages.costd(policy, method))?;
    sup.start(stages.plannerd(policy))?;
    let deadline = Instant::now() + START_TIMEOUT;
    while goals.subscriber_count() == 0 || !ready() {
        if Instant::now() > deadline {
            bail!(
                "costd and plannerd did not subscribe within {} s",
                START_TIMEOUT.as_secs()
            );
        }
        if let Some(e) = sup.poll().into_iter().next() {
            bail!("a stage failed while starting: {e}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    goals.send(goal)?;
    Ok(())
}
