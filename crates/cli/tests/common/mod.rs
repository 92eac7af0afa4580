//! What the command-line tests share.

use std::path::{Path, PathBuf};

/// An empty scratch folder `name` of the test group `group`, under cargo's test tmp folder.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}
