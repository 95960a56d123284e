//! Locating the workspace binaries built by `cargo build --workspace --bins`.

use std::path::PathBuf;

/// The profile directory holding the built binaries (`target/<profile>/`).
///
/// `VCTP_BIN_DIR` overrides it. Otherwise it is derived from the running test
/// executable, which Cargo places in `target/<profile>/deps/`.
pub fn bin_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("VCTP_BIN_DIR") {
        return PathBuf::from(dir);
    }
    let exe = std::env::current_exe().expect("the test executable's path is unknown");
    let mut dir = exe
        .parent()
        .expect("the test executable has no parent directory")
        .to_path_buf();
    if dir.file_name().is_some_and(|n| n == "deps") {
        dir.pop();
    }
    dir
}

/// The path of workspace binary `name` (`vctp`, `replayer`, `costd`, `plannerd`).
///
/// # Panics
/// When the binary has not been built, with the command that builds it.
pub fn bin(name: &str) -> PathBuf {
    let path = bin_dir().join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.is_file(),
        "binary `{name}` not found at {}: build the binaries first with \
         `cargo build --workspace --bins` (the README's test command does this)",
        path.display()
    );
    path
}
