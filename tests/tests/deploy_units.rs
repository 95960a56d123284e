//! The shipped systemd units (deploy/systemd, docs/deploy.md §3): `systemd-analyze
//! verify` accepts them (skipped, saying so, where systemd-analyze is missing), and
//! each unit's command line, with the shipped environment file's values, starts
//! its stage (it is still running after 1.5 s and stops cleanly on SIGTERM).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use vctp_tests::{bin, unique_prefix, IpcCleanup, ProcBuilder, ScratchDir};

const STAGES: [&str; 3] = ["mapper", "costd", "plannerd"];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap()
}

fn units() -> PathBuf {
    repo().join("deploy/systemd")
}

/// `KEY=VALUE` lines of the environment file.
fn environment(repo: &Path) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(units().join("pipeline.env")).unwrap();
    let mut env: BTreeMap<String, String> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (k, v) = l.split_once('=').expect("KEY=VALUE");
            (k.to_string(), v.to_string())
        })
        .collect();
    // The vehicle's files, from the repository instead of /etc/vctp.
    env.insert(
        "VCTP_VEHICLE".into(),
        repo.join("config/vehicle.toml").display().to_string(),
    );
    env.insert(
        "VCTP_SURFACES".into(),
        repo.join("config/surfaces.toml").display().to_string(),
    );
    env
}

/// The words of a unit's `ExecStart=` with `${VAR}` replaced from `env`.
fn exec_start(unit: &str, env: &BTreeMap<String, String>) -> Vec<String> {
    let text = std::fs::read_to_string(units().join(unit)).unwrap();
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("ExecStart="))
        .unwrap_or_else(|| panic!("{unit} has no ExecStart"));
    line.split_whitespace()
        .map(|w| {
            let mut w = w.to_string();
            for (k, v) in env {
                w = w.replace(&format!("${{{k}}}"), v);
            }
            assert!(!w.contains("${"), "{unit}: {w} is not in pipeline.env");
            w
        })
        .collect()
}

#[test]
fn systemd_accepts_the_shipped_units() {
    if Command::new("systemd-analyze")
        .arg("--version")
        .output()
        .is_err()
    {
        println!("skipped: systemd-analyze is not installed");
        return;
    }
    let dir = ScratchDir::new(&unique_prefix("units"));
    let exe = bin("vctp").display().to_string();
    let env_file = units().join("pipeline.env").display().to_string();
    let mut files = Vec::new();
    for e in std::fs::read_dir(units()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !(name.ends_with(".service") || name.ends_with(".target")) {
            continue;
        }
        // The binary and the environment file where this checkout has them.
        let text = std::fs::read_to_string(&p)
            .unwrap()
            .replace("/usr/local/bin/vctp", &exe)
            .replace("/etc/vctp/pipeline.env", &env_file);
        let out = dir.join(&name);
        std::fs::write(&out, text).unwrap();
        files.push(out);
    }
    assert_eq!(files.len(), 4, "{files:?}");
    let out = Command::new("systemd-analyze")
        .arg("verify")
        .args(&files)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Warnings (e.g. an unknown setting, ignored) fail too.
    let complaints: Vec<&str> = stderr
        .lines()
        .filter(|l| {
            files
                .iter()
                .any(|f| l.contains(&*f.file_name().unwrap().to_string_lossy()))
        })
        .collect();
    assert!(out.status.success() && complaints.is_empty(), "{stderr}");
}

#[test]
fn each_units_command_line_starts_its_stage() {
    let repo = repo();
    let mut env = environment(&repo);
    let prefix = unique_prefix("unitcmd");
    let _ipc = IpcCleanup::new(&prefix);
    env.insert("VCTP_PREFIX".into(), prefix.clone());
    for stage in STAGES {
        let words = exec_start(&format!("vctp-{stage}.service"), &env);
        assert_eq!(words[0], "/usr/local/bin/vctp");
        assert_eq!(words[1], stage);
        let mut p = ProcBuilder::new(&format!("unit {stage}"), bin("vctp"))
            .args(words[1..].iter().cloned())
            .env("VCTP_LOG", "info")
            .spawn();
        assert!(
            p.wait_timeout(Duration::from_millis(1500)).is_none(),
            "vctp-{stage}.service's command exited: {}",
            p.stderr_text()
        );
        let status = p.terminate(Duration::from_secs(5)).expect("stopped");
        assert!(
            status.success(),
            "{stage} did not stop cleanly: {}",
            p.stderr_text()
        );
    }
}
