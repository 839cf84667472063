//! Where the shipped assets are found: the `assets/` folder next to the current directory when
//! the binary runs from a checkout, else the one beside the crate. Every lookup of a shipped
//! file goes through here, so the crate root is named in one place.

use std::path::{Path, PathBuf};

/// The crate's root folder, where `assets/` ships.
pub fn crate_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The shipped asset folder `sub` (e.g. `"scenarios"`): `assets/<sub>` when that is a folder
/// from the current directory, else `assets/<sub>` beside the crate.
pub fn dir(sub: &str) -> PathBuf {
    let local = Path::new("assets").join(sub);
    if local.is_dir() {
        return local;
    }
    crate_root().join("assets").join(sub)
}

/// A relative path as given when it exists from the current directory, else from the crate
/// root when it exists there; `None` when it exists in neither.
pub fn locate(path: &Path) -> Option<PathBuf> {
    if path.exists() {
        return Some(path.to_path_buf());
    }
    let beside = crate_root().join(path);
    beside.exists().then_some(beside)
}
