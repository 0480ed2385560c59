//! `vibrobed info FILE --json` in the tests (shared by the test files that include it with
//! `#[path = "common/info.rs"] mod info;`).

use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// The JSON object of `vibrobed info FILE --json`; panics, naming the error, if the
/// command fails or prints anything else.
pub fn info_json(file: &Path) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .arg("info")
        .arg(file)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "vibrobed info {} failed: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert!(v.is_object(), "{text}");
    v
}
