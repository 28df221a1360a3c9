//! Where the tests find the packaged FMUs: `$EHA_FMU_DIR`, else `target/fmu` of the workspace
//! (where `cargo run --release -p eha-packager` writes them). One copy for every test crate that
//! reads the archives, included with `#[path]`.

use std::path::{Path, PathBuf};

/// The path of `<model_identifier>.fmu`; panics with the command that builds it when it is absent.
pub fn fmu_path(model_identifier: &str) -> PathBuf {
    let dir = std::env::var_os("EHA_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target/fmu"));
    let path = dir.join(format!("{model_identifier}.fmu"));
    assert!(
        path.is_file(),
        "{} not found: package the FMUs first with `cargo run --release -p eha-packager` \
         (or point EHA_FMU_DIR at the folder that holds them)",
        path.display()
    );
    path
}

/// The workspace's root: the nearest folder above the including crate that holds `Cargo.lock`.
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|dir| dir.join("Cargo.lock").is_file())
        .expect("the test crate lies inside the workspace")
        .to_path_buf()
}
