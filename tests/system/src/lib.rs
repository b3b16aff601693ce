#![doc = include_str!("../README.md")]

use std::path::{Path, PathBuf};

/// The folder of the node executables this test was built with: `target/<profile>/`, next
/// to the test's own `deps/` folder.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    exe.parent()
        .and_then(Path::parent)
        .expect("a test executable lives in target/<profile>/deps/")
        .to_path_buf()
}

/// The path of node executable `name`. Cargo builds a package's binaries for its
/// integration tests, and every node crate has some, so `cargo test --workspace` (what
/// `tests/run_all.sh` runs) builds every executable before any test starts. Run alone
/// (`cargo test -p system_tests`) the tests use whatever `target/` holds: build the
/// binaries first (`cargo build --bins`).
pub fn exe(name: &str) -> &'static str {
    let path = bin_dir().join(name);
    assert!(
        path.is_file(),
        "{} is not built: run `cargo test --workspace` (tests/run_all.sh) or `cargo build --bins` first",
        path.display()
    );
    let text = path
        .into_os_string()
        .into_string()
        .expect("a UTF-8 target path");
    Box::leak(text.into_boxed_str())
}
