//! Launcher faults (issues 13, 24): `kill -9` of `vctp run` leaves no stage process
//! and no file of its prefix, also while costd is busy with a large field (the
//! time until every stage is gone is printed; docs/reliability.md records it);
//! a prefix already in use is refused; a recording the replayer refuses ends the
//! run at once with a non-zero exit naming the stage; processes started by hand
//! with an explicit `--prefix` leave no file after a normal exit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::time::{Duration, Instant};
use terrain::recording::{read_recording, write_recording};
use terrain::scenario::Family;
use vctp_tests::pipeline::write_scenario;
use vctp_tests::{bin, unique_prefix, IpcCleanup, Proc, ProcBuilder, ScratchDir, Watchdog};

/// PIDs of the live (non-zombie) children of `parent`, from /proc.
fn children(parent: u32) -> Vec<u32> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in entries.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // pid (comm) state ppid …: the fields after the last ')'.
        let rest = stat.rsplit(')').next().unwrap_or("");
        let f: Vec<&str> = rest.split_whitespace().collect();
        if f.len() > 1 && f[1].parse::<u32>().ok() == Some(parent) && f[0] != "Z" {
            out.push(pid);
        }
    }
    out
}

fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => {
            let rest = stat.rsplit(')').next().unwrap_or("");
            rest.split_whitespace().next() != Some("Z")
        }
        Err(_) => false,
    }
}

/// Files named with `prefix` in /dev/shm and under /tmp/iceoryx2.
fn prefix_files(prefix: &str) -> Vec<String> {
    fn walk(dir: &Path, prefix: &str, depth: u32, out: &mut Vec<String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if e.file_name().to_string_lossy().starts_with(prefix) {
                out.push(p.display().to_string());
            }
            if depth > 0 && p.is_dir() {
                walk(&p, prefix, depth - 1, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new("/dev/shm"), prefix, 0, &mut out);
    walk(Path::new("/tmp/iceoryx2"), prefix, 3, &mut out);
    out
}

/// The tests of this file run one at a time: run in parallel, the duplicate-prefix
/// test's first pipeline was seen interrupted (SIGTERM-like stop of its launcher)
/// while the kill -9 test ran, a cross-test interaction not yet understood.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn run(map: &Path, prefix: &str, rate: &str) -> Proc {
    ProcBuilder::new("vctp run", bin("vctp"))
        .arg("run")
        .arg("--map")
        .arg(map.as_os_str())
        .args(["--prefix", prefix, "--rate", rate, "--timeout-s", "120"])
        .env("VCTP_LOG", "info")
        .spawn()
}

/// Waits until `vctp run` has sent its goal and started the replayer.
fn wait_started(p: &mut Proc) -> Vec<u32> {
    let end = Instant::now() + Duration::from_secs(60);
    while Instant::now() < end {
        let kids = children(p.pid());
        if kids.len() >= 3 {
            return kids;
        }
        assert!(p.is_running(), "vctp run ended early:\n{}", p.stderr_text());
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("the stages did not start:\n{}", p.stderr_text());
}

#[test]
fn kill_9_of_the_launcher_leaves_no_stage_and_no_file() {
    let _serial = serial();
    let _wd = Watchdog::new("launcher kill -9", Duration::from_secs(180));
    let prefix = unique_prefix("kill9");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let map = dir.join("hidden.mcap");
    write_scenario(Family::HiddenObject, 0, &map);
    // Slow replay: the pipeline is mid-run when the launcher is killed.
    let mut p = run(&map, &prefix, "0.05");
    let stages = wait_started(&mut p);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        !prefix_files(&prefix).is_empty(),
        "the run created no files"
    );
    p.kill9();
    let killed = Instant::now();
    let end = killed + Duration::from_secs(15);
    while stages.iter().any(|&s| alive(s)) && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(20));
    }
    let gone_after = killed.elapsed();
    let left: Vec<u32> = stages.iter().copied().filter(|&s| alive(s)).collect();
    assert!(left.is_empty(), "stages {left:?} outlived the launcher");
    // The stages removed their own resources and the dead launcher's node.
    let files = prefix_files(&prefix);
    eprintln!("stages gone {gone_after:?} after kill -9; files left: {files:?}");
    assert!(
        files.is_empty(),
        "left in /dev/shm or /tmp/iceoryx2: {files:?}"
    );
}

/// Kills `p` with SIGKILL and waits (at most 5 s, the watchdog of the check) until
/// every pid of `stages` is gone; prints when each went. Returns the slowest time.
fn kill_and_time_stages(p: &mut Proc, stages: &[u32]) -> Duration {
    let names: Vec<String> = stages
        .iter()
        .map(|s| {
            let cmd = std::fs::read(format!("/proc/{s}/cmdline")).unwrap_or_default();
            let words: Vec<String> = cmd
                .split(|&b| b == 0)
                .map(|w| String::from_utf8_lossy(w).into_owned())
                .collect();
            words.get(1).cloned().unwrap_or_default()
        })
        .collect();
    p.kill9();
    let killed = Instant::now();
    let end = killed + Duration::from_secs(5);
    let mut gone: Vec<Option<Duration>> = vec![None; stages.len()];
    while gone.iter().any(Option::is_none) && Instant::now() < end {
        for (i, &s) in stages.iter().enumerate() {
            if gone[i].is_none() && !alive(s) {
                gone[i] = Some(killed.elapsed());
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let report: Vec<String> = names
        .iter()
        .zip(&gone)
        .map(|(n, g)| format!("{n}: {g:?}"))
        .collect();
    eprintln!(
        "after kill -9 of the launcher, stages gone: {}",
        report.join(", ")
    );
    let left: Vec<&String> = names
        .iter()
        .zip(&gone)
        .filter(|(_, g)| g.is_none())
        .map(|(n, _)| n)
        .collect();
    assert!(
        left.is_empty(),
        "stages {left:?} outlived the launcher by 5 s"
    );
    gone.into_iter().flatten().max().unwrap_or_default()
}

#[test]
fn kill_9_of_the_launcher_while_costd_is_busy_takes_every_stage_promptly() {
    let _serial = serial();
    let _wd = Watchdog::new("launcher kill -9, busy costd", Duration::from_secs(180));
    let prefix = unique_prefix("kill9busy");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let map = dir.join("rough.mcap");
    // 80 m at 0.2 m: 1.28 M pairs per increment, each a full rebuild (≈ 0.5 s in
    // costd's debug build), so a kill lands while costd computes.
    let mut scen = ProcBuilder::new("vctp scenario", bin("vctp"))
        .args(["scenario", "rough", "--size-m", "80", "--resolution", "0.2"])
        .args(["--seed", "3", "--out"])
        .arg(map.as_os_str())
        .spawn();
    scen.expect_success(Duration::from_secs(120));
    let mut p = run(&map, &prefix, "2");
    let stages = wait_started(&mut p);
    std::thread::sleep(Duration::from_millis(2500));
    let slowest = kill_and_time_stages(&mut p, &stages);
    eprintln!("slowest stage gone {slowest:?} after kill -9");
    let end = Instant::now() + Duration::from_secs(5);
    while !prefix_files(&prefix).is_empty() && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(20));
    }
    let files = prefix_files(&prefix);
    assert!(
        files.is_empty(),
        "left in /dev/shm or /tmp/iceoryx2: {files:?}"
    );
}

/// SIGINT, then waits for a clean exit (code 0).
fn interrupt(p: &mut Proc) {
    let pid = iceoryx2_bb_posix::process::ProcessId::new(p.pid() as _);
    let _ = iceoryx2_bb_posix::process::Process::from_pid(pid)
        .send_signal(iceoryx2_bb_posix::signal::Signal::Interrupt);
    let status = p.wait_timeout(Duration::from_secs(20)).expect("no exit");
    assert!(
        status.success(),
        "{}: {status}\n{}",
        p.name(),
        p.stderr_text()
    );
}

#[test]
fn processes_started_by_hand_with_a_prefix_leave_no_file() {
    let _serial = serial();
    let _wd = Watchdog::new("explicit prefix, no file", Duration::from_secs(180));
    let prefix = unique_prefix("byhand");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let map = dir.join("cross.mcap");
    write_scenario(Family::CrossSlope, 0, &map);
    // Stages by hand, stopped one after the other and both at once.
    let (mut costd, mut plannerd) = vctp_tests::pipeline::start_daemons(&prefix, &[]);
    std::thread::sleep(Duration::from_millis(500));
    assert!(!prefix_files(&prefix).is_empty(), "no files were created");
    interrupt(&mut costd);
    interrupt(&mut plannerd);
    assert_eq!(
        prefix_files(&prefix),
        Vec::<String>::new(),
        "stages by hand"
    );
    // The clients: a goal nobody answers, a watch that times out.
    let mut goal = ProcBuilder::new("vctp goal", bin("vctp"))
        .args([
            "goal", "--prefix", &prefix, "--start", "1,1,0", "--goal", "5,5",
        ])
        .args(["--timeout-s", "0.5"])
        .spawn();
    let _ = goal
        .wait_timeout(Duration::from_secs(30))
        .expect("goal hung");
    assert_eq!(prefix_files(&prefix), Vec::<String>::new(), "vctp goal");
    let mut watch = ProcBuilder::new("vctp watch", bin("vctp"))
        .args(["watch", "--prefix", &prefix, "--timeout-s", "0.5"])
        .spawn();
    watch.expect_success(Duration::from_secs(30));
    assert_eq!(prefix_files(&prefix), Vec::<String>::new(), "vctp watch");
    // A whole run under the explicit prefix.
    let mut p = run(&map, &prefix, "0");
    p.expect_success(Duration::from_secs(120));
    assert_eq!(
        prefix_files(&prefix),
        Vec::<String>::new(),
        "vctp run --prefix"
    );
}

#[test]
fn a_prefix_in_use_is_refused() {
    let _serial = serial();
    let _wd = Watchdog::new("duplicate prefix", Duration::from_secs(180));
    let prefix = unique_prefix("dupprefix");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let map = dir.join("cross.mcap");
    write_scenario(Family::CrossSlope, 0, &map);
    let mut first = run(&map, &prefix, "0.05");
    wait_started(&mut first);
    let mut second = run(&map, &prefix, "0");
    let status = second
        .wait_timeout(Duration::from_secs(30))
        .expect("the second run did not end");
    let err = second.stderr_text();
    assert!(!status.success(), "the second run joined the first:\n{err}");
    assert!(err.contains("in use"), "{err}");
    assert!(first.is_running(), "the first run was disturbed");
    first.terminate(Duration::from_secs(10));
}

#[test]
fn a_recording_the_replayer_refuses_ends_the_run() {
    let _serial = serial();
    let _wd = Watchdog::new("refused recording", Duration::from_secs(120));
    let prefix = unique_prefix("refused");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let good = dir.join("good.mcap");
    write_scenario(Family::CrossSlope, 0, &good);
    let mut rec = read_recording(&good).unwrap();
    // Decodes (the launcher's read accepts it) but the map refuses it (the
    // replayer validates by replay before publishing).
    let last = rec.increments.len() - 1;
    let cell = &mut rec.increments[last].cells[0];
    cell.flags |= ipc_types::cell_flags::SURFACE_OBSERVED;
    cell.surface = 1;
    cell.confidence = 2.0;
    let bad = dir.join("bad.mcap");
    write_recording(&bad, &rec).unwrap();
    let t = Instant::now();
    let mut p = run(&bad, &prefix, "0");
    let status = p
        .wait_timeout(Duration::from_secs(60))
        .expect("vctp run did not end");
    let took = t.elapsed();
    let err = p.stderr_text();
    eprintln!("vctp run on a refused recording ended after {took:?}");
    assert!(!status.success(), "{err}");
    assert_ne!(status.code(), Some(101), "{err}");
    assert!(err.contains("replayer"), "{err}");
    assert!(
        err.contains("confidence"),
        "the last log line is missing: {err}"
    );
}

/// A replayer killed with SIGKILL mid-run is restarted by `vctp run` with
/// `--resume` (docs/reliability.md §4): it publishes the map as of the last
/// increment it had published and plays on; the run ends as usual and leaves no
/// file of its prefix, the progress file in /dev/shm included.
#[test]
fn a_killed_replayer_is_restarted_and_resumes_after_its_last_increment() {
    let _serial = serial();
    let _wd = Watchdog::new("replayer resume", Duration::from_secs(240));
    let prefix = unique_prefix("resume");
    let _cleanup = IpcCleanup::new(&prefix);
    let dir = ScratchDir::new(&prefix);
    let map = dir.join("hidden.mcap");
    // 18 increments over 1.7 s, played at a tenth of the speed.
    write_scenario(Family::HiddenObject, 0, &map);
    let mut p = run(&map, &prefix, "0.1");
    let stages = wait_started(&mut p);
    let replayer = stages
        .iter()
        .copied()
        .find(|s| {
            let cmd = std::fs::read(format!("/proc/{s}/cmdline")).unwrap_or_default();
            String::from_utf8_lossy(&cmd).contains("replayer")
        })
        .expect("no replayer among the stages");
    let progress = Path::new("/dev/shm").join(format!("{prefix}source.progress"));
    let end = Instant::now() + Duration::from_secs(60);
    let published = loop {
        let k = std::fs::read_to_string(&progress)
            .ok()
            .and_then(|t| t.trim().parse::<usize>().ok());
        match k {
            Some(k) if k >= 3 => break k,
            _ => {}
        }
        assert!(p.is_running(), "vctp run ended early:\n{}", p.stderr_text());
        assert!(Instant::now() < end, "no progress written to {progress:?}");
        std::thread::sleep(Duration::from_millis(20));
    };
    let killed = std::process::Command::new("sh")
        .args(["-c", &format!("kill -9 {replayer}")])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = p
        .wait_timeout(Duration::from_secs(180))
        .expect("vctp run did not end");
    let err = p.stderr_text();
    let out = p.all_lines(Duration::from_secs(2)).join("\n");
    assert!(status.success(), "{out}\n{err}");
    assert!(
        out.contains("restarted (restart 1)"),
        "no restart reported after increment {published}:\n{out}"
    );
    assert!(
        err.contains("resumed"),
        "the replayer did not resume:\n{err}"
    );
    assert!(!progress.exists(), "the progress file was left");
    let files = prefix_files(&prefix);
    assert!(files.is_empty(), "left: {files:?}");
}
