//! Running the `mograph` binary (only for the tests of the `cli` feature, which builds it).

use std::process::Command;

/// Runs `mograph args…`: exit code, stdout, stderr.
pub fn mograph(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mograph"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}
