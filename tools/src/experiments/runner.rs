//! The shared study runner: runs a study's queries in parallel (rayon), shows a
//! progress bar on stderr, stores one JSON file per query under `DIR/queries/` (so
//! `--resume` skips what is done) and writes all rows as `DIR/results.csv`.

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where and how a study runs.
#[derive(Debug, Clone)]
pub(super) struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (0: rayon's default, one per core).
    pub jobs: usize,
    /// Skip queries whose JSON file already exists.
    pub resume: bool,
}

impl RunOptions {
    /// The per-query JSON directory.
    pub(super) fn queries_dir(&self) -> PathBuf {
        self.out.join("queries")
    }

    /// Creates the output directories.
    pub(super) fn prepare(&self) -> Result<()> {
        std::fs::create_dir_all(self.queries_dir())
            .with_context(|| format!("creating {}", self.queries_dir().display()))
    }

    /// Runs `f` inside a pool of `jobs` threads.
    pub(super) fn in_pool<T: Send>(&self, f: impl FnOnce() -> T + Send) -> Result<T> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.jobs)
            .build()
            .context("starting the worker threads")?;
        Ok(pool.install(f))
    }
}

/// A file name made of safe characters only.
fn file_name(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn record_path(opts: &RunOptions, id: &str) -> PathBuf {
    opts.queries_dir().join(format!("{}.json", file_name(id)))
}

fn read_record<R: DeserializeOwned>(path: &Path) -> Option<R> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

fn write_record<R: Serialize>(path: &Path, r: &R) -> Result<()> {
    let text = serde_json::to_string(r)?;
    // Write then rename, so an interrupted run never leaves a half file that
    // `--resume` would take for a finished query.
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Outcome of [`run_all`].
pub(super) struct Ran<R> {
    /// Every record, in query order.
    pub records: Vec<R>,
    /// How many were loaded from an earlier run (`--resume`).
    pub resumed: usize,
}

impl<R> Ran<R> {
    /// A study report's opening: `# TITLE` and "N queries (M loaded by --resume)",
    /// for the study to continue on the same line with its own description.
    pub(super) fn heading(&self, title: &str) -> String {
        format!(
            "# {title}\n\n{} queries ({} loaded by --resume)",
            self.records.len(),
            self.resumed
        )
    }
}

/// Runs `work` for every item (ids from `id`), in parallel, storing each record as
/// JSON; with `--resume`, items whose record already parses are loaded instead.
pub(super) fn run_all<Q, R>(
    opts: &RunOptions,
    label: &str,
    items: &[Q],
    id: impl Fn(&Q) -> String + Sync,
    work: impl Fn(&Q) -> Result<R> + Sync,
) -> Result<Ran<R>>
where
    Q: Sync,
    R: Serialize + DeserializeOwned + Send,
{
    opts.prepare()?;
    let mut seen = std::collections::HashSet::new();
    for q in items {
        if !seen.insert(id(q)) {
            bail!("internal: duplicate query id `{}`", id(q));
        }
    }
    let bar = ProgressBar::new(items.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} {elapsed_precise} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    let resumed = std::sync::atomic::AtomicUsize::new(0);
    let out: Vec<Result<R>> = opts.in_pool(|| {
        items
            .par_iter()
            .map(|q| {
                let path = record_path(opts, &id(q));
                if opts.resume {
                    if let Some(r) = read_record::<R>(&path) {
                        resumed.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        bar.inc(1);
                        return Ok(r);
                    }
                }
                let r = work(q).with_context(|| format!("query {}", id(q)))?;
                write_record(&path, &r)?;
                bar.inc(1);
                Ok(r)
            })
            .collect()
    })?;
    bar.finish_and_clear();
    let records = out.into_iter().collect::<Result<Vec<_>>>()?;
    Ok(Ran {
        records,
        resumed: resumed.into_inner(),
    })
}

/// CSV field: quoted when needed.
fn csv_field(v: &serde_json::Value) -> String {
    let s = match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// Writes rows (serialised as flat JSON objects) as CSV; the header is the union of
/// the keys in first-seen order.
pub(super) fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let values: Vec<serde_json::Map<String, serde_json::Value>> = rows
        .iter()
        .map(|r| match serde_json::to_value(r) {
            Ok(serde_json::Value::Object(m)) => Ok(m),
            Ok(_) => bail!("internal: a CSV row is not an object"),
            Err(e) => Err(e.into()),
        })
        .collect::<Result<_>>()?;
    let mut header: Vec<String> = Vec::new();
    for m in &values {
        for k in m.keys() {
            if !header.contains(k) {
                header.push(k.clone());
            }
        }
    }
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    writeln!(w, "{}", header.join(","))?;
    for m in &values {
        let line: Vec<String> = header
            .iter()
            .map(|k| m.get(k).map_or_else(String::new, csv_field))
            .collect();
        writeln!(w, "{}", line.join(","))?;
    }
    w.flush()?;
    Ok(())
}

/// Writes a text file, naming it in the error.
pub(super) fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
