//! `vctp run --stage NAME='COMMAND …'`: a program of one's own in place of one of
//! the launcher's stages (docs/deploy.md "Swapping a stage"). The command is split
//! as a POSIX shell would split words (quotes and backslashes, no expansion), run
//! with `--prefix P` appended and the stage environment ([`PREFIX_ENV`], `VCTP_LOG`,
//! the parent watch), and supervised like the stage it replaces.

use std::ffi::OsString;

/// The stages a command can replace (`viewer` is the Foxglove view stage).
pub const STAGE_NAMES: [&str; 6] = [
    "replayer",
    "mapper",
    "costd",
    "plannerd",
    "sim-vehicle",
    "viewer",
];

/// The environment variable every stage is started with: the run's iceoryx2
/// prefix (the same string as the `--prefix` argument).
pub const PREFIX_ENV: &str = "VCTP_PREFIX";

/// One `--stage NAME=COMMAND`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StageOverride {
    /// The stage replaced, one of [`STAGE_NAMES`].
    pub name: String,
    /// The program and its arguments.
    pub argv: Vec<OsString>,
}

/// The name of a stage as `--stage` spells it (the view stage runs as `foxglove`).
pub fn stage_name(spec_name: &str) -> &str {
    match spec_name {
        "foxglove" => "viewer",
        n => n,
    }
}

/// Parses `NAME=COMMAND …` (clap value parser of `--stage`).
pub fn parse_stage_override(s: &str) -> Result<StageOverride, String> {
    let Some((name, command)) = s.split_once('=') else {
        return Err(format!(
            "--stage `{s}` must be NAME=COMMAND (NAME one of {})",
            STAGE_NAMES.join(", ")
        ));
    };
    let name = name.trim();
    if !STAGE_NAMES.contains(&name) {
        return Err(format!(
            "--stage: no stage is called `{name}` (one of {})",
            STAGE_NAMES.join(", ")
        ));
    }
    let words = shlex::split(command)
        .ok_or_else(|| format!("--stage {name}: unbalanced quotes in `{command}`"))?;
    if words.is_empty() {
        return Err(format!("--stage {name}: the command is empty"));
    }
    Ok(StageOverride {
        name: name.to_string(),
        argv: words.into_iter().map(OsString::from).collect(),
    })
}

/// Refuses two commands for one stage, and a command for a stage this run does
/// not start (`running`: the names of the stages it starts).
pub fn check_overrides(overrides: &[StageOverride], running: &[&str]) -> Result<(), String> {
    for (k, o) in overrides.iter().enumerate() {
        if overrides[..k].iter().any(|p| p.name == o.name) {
            return Err(format!("--stage {} is given twice", o.name));
        }
        if !running.contains(&o.name.as_str()) {
            return Err(format!(
                "--stage {}: this run starts no {} (it starts {})",
                o.name,
                o.name,
                running.join(", ")
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn commands_split_like_a_shell_and_bad_ones_are_named() {
        let o = parse_stage_override("costd=python3 -u 'my costd.py' --k \"a b\"").unwrap();
        assert_eq!(o.name, "costd");
        assert_eq!(o.argv, ["python3", "-u", "my costd.py", "--k", "a b"]);
        let o = parse_stage_override("plannerd=./p --x=1=2").unwrap();
        assert_eq!(o.argv, ["./p", "--x=1=2"]);
        assert!(parse_stage_override("costd")
            .unwrap_err()
            .contains("NAME=COMMAND"));
        assert!(parse_stage_override("planner=x")
            .unwrap_err()
            .contains("no stage"));
        assert!(parse_stage_override("costd=")
            .unwrap_err()
            .contains("empty"));
        assert!(parse_stage_override("costd='x")
            .unwrap_err()
            .contains("quotes"));
    }

    #[test]
    fn a_stage_is_replaced_once_and_only_when_it_runs() {
        let c = parse_stage_override("costd=x").unwrap();
        let m = parse_stage_override("mapper=y").unwrap();
        let run = ["costd", "plannerd", "replayer"];
        assert!(check_overrides(std::slice::from_ref(&c), &run).is_ok());
        assert!(check_overrides(&[c.clone(), c.clone()], &run)
            .unwrap_err()
            .contains("twice"));
        assert!(check_overrides(&[m], &run)
            .unwrap_err()
            .contains("starts no mapper"));
        assert_eq!(stage_name("foxglove"), "viewer");
    }
}
