//! Where a bag's messages are: a bag directory as `ros2 bag record` writes it
//! (`metadata.yaml` naming the storage plugin and its files), or one storage file
//! (MCAP or sqlite3, told apart by their magic bytes). Reads only `metadata.yaml`
//! and the first bytes of each file (bounded).

use std::io::Read;
use std::path::{Path, PathBuf};

use super::BagError;

/// Largest `metadata.yaml`, bytes.
pub const MAX_METADATA_BYTES: u64 = 1 << 20;
/// Most storage files of one bag.
pub const MAX_BAG_FILES: usize = 10_000;

/// The MCAP magic.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// The SQLite 3 header string.
const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";

/// A storage plugin of rosbag2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// `mcap` (the default since ROS 2 Iron).
    Mcap,
    /// `sqlite3` (`.db3`, the default up to Humble).
    Sqlite3,
}

impl Storage {
    /// The `storage_identifier` of metadata.yaml.
    pub fn identifier(self) -> &'static str {
        match self {
            Storage::Mcap => "mcap",
            Storage::Sqlite3 => "sqlite3",
        }
    }
}

/// The files of a bag, in order, with their storage.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagFiles {
    /// The storage of every file.
    pub storage: Storage,
    /// The files, in the order metadata.yaml lists them.
    pub files: Vec<PathBuf>,
}

fn problem(path: &Path, text: String) -> BagError {
    BagError::Storage(text).in_file(path)
}

/// The storage a file's first bytes announce (`None`: neither).
fn sniff(path: &Path) -> Result<Option<Storage>, BagError> {
    let mut head = [0u8; 16];
    let mut file =
        std::fs::File::open(path).map_err(|e| problem(path, format!("cannot open: {e}")))?;
    let mut n = 0;
    while n < head.len() {
        match file.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(problem(path, format!("cannot read: {e}"))),
        }
    }
    let head = &head[..n];
    Ok(if head.starts_with(MCAP_MAGIC) {
        Some(Storage::Mcap)
    } else if head.starts_with(SQLITE_MAGIC) {
        Some(Storage::Sqlite3)
    } else {
        None
    })
}

fn listing(dir: &Path) -> String {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .take(50)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// Locates the storage files of the bag at `path` (a bag directory or one file).
pub fn locate(path: &Path) -> Result<BagFiles, BagError> {
    let meta = std::fs::metadata(path).map_err(|e| problem(path, format!("cannot open: {e}")))?;
    if meta.is_dir() {
        return locate_dir(path);
    }
    if !meta.is_file() {
        return Err(problem(
            path,
            "not a regular file or a bag directory".into(),
        ));
    }
    match sniff(path)? {
        Some(storage) => Ok(BagFiles {
            storage,
            files: vec![path.to_path_buf()],
        }),
        None => Err(problem(
            path,
            "neither an MCAP file nor a sqlite3 (.db3) file, nor a bag directory".into(),
        )),
    }
}

fn locate_dir(dir: &Path) -> Result<BagFiles, BagError> {
    let meta_path = dir.join("metadata.yaml");
    if !meta_path.exists() {
        // A directory holding one storage file and no metadata (copied by hand).
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| problem(dir, format!("cannot list: {e}")))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap" || x == "db3"))
            .take(3)
            .collect();
        found.sort();
        return match found.as_slice() {
            [one] => locate(one).map_err(|e| e.in_file(dir)),
            [] => Err(problem(
                dir,
                format!(
                    "not a ROS 2 bag directory: no metadata.yaml and no .mcap or .db3 file (files: {})",
                    listing(dir)
                ),
            )),
            _ => Err(problem(
                dir,
                "no metadata.yaml and several .mcap/.db3 files: give one file, or restore metadata.yaml"
                    .into(),
            )),
        };
    }
    let text = read_metadata(&meta_path)?;
    let m = parse_metadata(&text).map_err(|e| problem(&meta_path, e))?;
    let storage = match m.storage_identifier.as_deref() {
        Some("mcap") => Storage::Mcap,
        Some("sqlite3") => Storage::Sqlite3,
        Some(other) => {
            return Err(problem(
                &meta_path,
                format!("storage_identifier {other:?} is not supported (mcap or sqlite3)"),
            ))
        }
        None => {
            return Err(problem(
                &meta_path,
                "no storage_identifier (a rosbag2 metadata.yaml names mcap or sqlite3)".into(),
            ))
        }
    };
    if let Some(mode) = m.compression_mode.as_deref().filter(|s| !s.is_empty()) {
        return Err(problem(
            &meta_path,
            format!(
                "compression_mode {mode:?} ({}): compressed bags are not supported; decompress \
                 it first (ros2 bag convert)",
                m.compression_format.as_deref().unwrap_or("?")
            ),
        ));
    }
    if m.relative_file_paths.is_empty() {
        return Err(problem(
            &meta_path,
            "relative_file_paths lists no file".into(),
        ));
    }
    if m.relative_file_paths.len() > MAX_BAG_FILES {
        return Err(problem(
            &meta_path,
            format!(
                "relative_file_paths lists {} files, more than {MAX_BAG_FILES}",
                m.relative_file_paths.len()
            ),
        ));
    }
    let mut files = Vec::new();
    for rel in &m.relative_file_paths {
        let direct = dir.join(rel);
        // Older rosbag2 wrote the paths with the bag directory's name in front.
        let by_name = Path::new(rel).file_name().map(|n| dir.join(n));
        let file = if direct.is_file() {
            direct
        } else if let Some(p) = by_name.filter(|p| p.is_file()) {
            p
        } else {
            return Err(problem(
                dir,
                format!(
                    "metadata.yaml says storage {} in {rel:?}, but there is no such file (files \
                     in the directory: {})",
                    storage.identifier(),
                    listing(dir)
                ),
            ));
        };
        match sniff(&file)? {
            Some(s) if s == storage => {}
            Some(s) => {
                return Err(problem(
                    &file,
                    format!(
                        "metadata.yaml says storage {}, but the file is {}",
                        storage.identifier(),
                        s.identifier()
                    ),
                ))
            }
            None => {
                return Err(problem(
                    &file,
                    format!(
                    "metadata.yaml says storage {}, but the file is not one (wrong magic bytes)",
                    storage.identifier()
                ),
                ))
            }
        }
        files.push(file);
    }
    Ok(BagFiles { storage, files })
}

fn read_metadata(path: &Path) -> Result<String, BagError> {
    let file = std::fs::File::open(path).map_err(|e| problem(path, format!("cannot open: {e}")))?;
    let mut text = String::new();
    file.take(MAX_METADATA_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| problem(path, format!("cannot read as UTF-8 text: {e}")))?;
    if text.len() as u64 > MAX_METADATA_BYTES {
        return Err(problem(
            path,
            format!("larger than {MAX_METADATA_BYTES} bytes"),
        ));
    }
    Ok(text)
}

/// The keys of `metadata.yaml` the reader needs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Metadata {
    /// `storage_identifier`.
    pub storage_identifier: Option<String>,
    /// `relative_file_paths`.
    pub relative_file_paths: Vec<String>,
    /// `compression_mode` (empty: none).
    pub compression_mode: Option<String>,
    /// `compression_format`.
    pub compression_format: Option<String>,
}

fn scalar(v: &str) -> String {
    let v = v.trim();
    let unquoted = if v.len() >= 2
        && ((v.starts_with('"') && v.ends_with('"')) || (v.starts_with('\'') && v.ends_with('\'')))
    {
        &v[1..v.len() - 1]
    } else {
        // A plain scalar ends at a comment.
        v.split(" #").next().unwrap_or(v).trim()
    };
    unquoted.to_string()
}

/// Reads the block-style YAML subset rosbag2 (yaml-cpp) and `rosbags` write:
/// the `storage_identifier`, `compression_*` scalars and the `relative_file_paths`
/// list (block items `- name` or a flow list `[a, b]`) directly under
/// `rosbag2_bagfile_information`.
pub fn parse_metadata(text: &str) -> Result<Metadata, String> {
    let mut m = Metadata::default();
    let lines: Vec<&str> = text.lines().collect();
    if !lines
        .iter()
        .any(|l| l.trim_end() == "rosbag2_bagfile_information:")
    {
        return Err("not a rosbag2 metadata file (no rosbag2_bagfile_information)".into());
    }
    // The indentation of the top-level keys of rosbag2_bagfile_information.
    let indent_of = |l: &str| l.len() - l.trim_start().len();
    let key_indent = lines
        .iter()
        .skip_while(|l| l.trim_end() != "rosbag2_bagfile_information:")
        .skip(1)
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| indent_of(l))
        .unwrap_or(2);
    let mut k = 0;
    while k < lines.len() {
        let line = lines[k];
        k += 1;
        if indent_of(line) != key_indent {
            continue;
        }
        let Some((key, value)) = line.trim().split_once(':') else {
            continue;
        };
        match key {
            "storage_identifier" => m.storage_identifier = Some(scalar(value)),
            "compression_mode" => m.compression_mode = Some(scalar(value)),
            "compression_format" => m.compression_format = Some(scalar(value)),
            "relative_file_paths" => {
                let v = value.trim();
                if v.starts_with('[') {
                    let inner = v
                        .strip_prefix('[')
                        .and_then(|s| s.strip_suffix(']'))
                        .ok_or("relative_file_paths: a flow list must close on its line")?;
                    m.relative_file_paths = inner
                        .split(',')
                        .map(scalar)
                        .filter(|s| !s.is_empty())
                        .collect();
                    continue;
                }
                while k < lines.len() {
                    let item = lines[k];
                    let t = item.trim_start();
                    if t.is_empty() {
                        k += 1;
                        continue;
                    }
                    if indent_of(item) < key_indent || !t.starts_with("- ") && t != "-" {
                        break;
                    }
                    m.relative_file_paths.push(scalar(&t[1..]));
                    k += 1;
                }
            }
            _ => {}
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn both_writers_styles() {
        // rosbags: list items at the key's indentation.
        let a = "rosbag2_bagfile_information:\n  compression_format: ''\n  compression_mode: ''\n  \
                 files:\n  - duration:\n      nanoseconds: 0\n    path: a.mcap\n  \
                 relative_file_paths:\n  - a.mcap\n  ros_distro: rosbags\n  storage_identifier: mcap\n";
        let m = parse_metadata(a).unwrap();
        assert_eq!(m.storage_identifier.as_deref(), Some("mcap"));
        assert_eq!(m.relative_file_paths, vec!["a.mcap".to_string()]);
        assert_eq!(m.compression_mode.as_deref(), Some(""));
        // ros2 bag (yaml-cpp): items indented below the key, quoted scalars.
        let b = "rosbag2_bagfile_information:\n  version: 4\n  storage_identifier: sqlite3\n  \
                 relative_file_paths:\n    - 1_0.db3\n    - \"1_1.db3\"\n  duration:\n    nanoseconds: 7\n  \
                 compression_format: \"\"\n  compression_mode: \"\"\n";
        let m = parse_metadata(b).unwrap();
        assert_eq!(m.storage_identifier.as_deref(), Some("sqlite3"));
        assert_eq!(m.relative_file_paths, vec!["1_0.db3", "1_1.db3"]);
        let c = "rosbag2_bagfile_information:\n  relative_file_paths: [x.mcap, 'y.mcap']\n";
        assert_eq!(
            parse_metadata(c).unwrap().relative_file_paths,
            vec!["x.mcap", "y.mcap"]
        );
        assert!(parse_metadata("hello: 1\n").is_err());
    }
}
