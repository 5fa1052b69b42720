//! Build script: the git commit of the checkout, for `erosim --version` (EROSIM_GIT_COMMIT;
//! "no git checkout" when built from a source archive or without git).

use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty());
    let dirty = Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty());
    let text = match commit {
        Some(c) if dirty => format!("commit {c}, with uncommitted changes"),
        Some(c) => format!("commit {c}"),
        None => "no git checkout".to_string(),
    };
    println!("cargo:rustc-env=EROSIM_GIT_COMMIT={text}");
    // Rebuilt when HEAD moves (a commit, a checkout) or the index changes.
    for path in [".git/HEAD", ".git/index", ".git/refs/heads"] {
        println!("cargo:rerun-if-changed={path}");
    }
}
