//! The explorer binary the sweep runs: where it is, what it is, which flags
//! it takes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use sha2::{Digest, Sha256};

use crate::error::{io_err, Error, Result};
use crate::expand::hex16;

/// The explorer's file name.
pub const EXPLORER_NAME: &str = "simx-explore";

/// The explorer a sweep runs, and what identifies it.
#[derive(Debug, Clone)]
pub struct Explorer {
    /// Its absolute path.
    pub path: PathBuf,
    /// `sha256:` and 16 hex digits of the binary.
    pub sha256: String,
    /// The first line of `--version`, if the explorer answers it.
    pub version: Option<String>,
}

impl Explorer {
    /// Find the explorer: `given` if any, else `simx-explore` beside this
    /// program, else on `PATH`; then fingerprint it.
    pub fn locate(given: Option<&Path>) -> Result<Explorer> {
        let path = match given {
            Some(p) => resolve_given(p)?,
            None => beside_this_program()
                .or_else(|| on_path(EXPLORER_NAME))
                .ok_or_else(|| {
                    Error::Explorer(format!(
                        "no {EXPLORER_NAME} beside simx-sweep or on PATH: give --explore BIN \
                         (cargo build --release --bin {EXPLORER_NAME})"
                    ))
                })?,
        };
        let bytes = std::fs::read(&path).map_err(io_err(&path))?;
        let sha256 = format!("sha256:{}", hex16(&Sha256::digest(&bytes)));
        let version = first_line_of(&path, "--version");
        Ok(Explorer {
            path,
            sha256,
            version,
        })
    }

    /// The flags `--help` lists (`--name` words), or `None` if it lists none.
    pub fn known_flags(&self) -> Option<BTreeSet<String>> {
        let out = Command::new(&self.path)
            .arg("--help")
            .stdin(Stdio::null())
            .output()
            .ok()?;
        if !out.status.success() {
            return None;
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let flags = help_flags(&text);
        (!flags.is_empty()).then_some(flags)
    }

    /// Check that the explorer takes every flag in `names`; an explorer
    /// whose `--help` lists no flags is not checked.
    pub fn check_flags(&self, names: &[&str]) -> Result<()> {
        let Some(known) = self.known_flags() else {
            return Ok(());
        };
        let unknown: Vec<String> = names
            .iter()
            .filter(|n| !known.contains(**n))
            .map(|n| format!("--{n}"))
            .collect();
        if unknown.is_empty() {
            return Ok(());
        }
        Err(Error::Explorer(format!(
            "{} does not take {} (its --help lists {})",
            self.path.display(),
            unknown.join(", "),
            known
                .iter()
                .map(|k| format!("--{k}"))
                .collect::<Vec<_>>()
                .join(" ")
        )))
    }
}

/// Flag names in a help text: words `--name` (letters, digits, `-`, `_`).
pub fn help_flags(text: &str) -> BTreeSet<String> {
    let mut flags = BTreeSet::new();
    for word in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_')) {
        if let Some(name) = word.strip_prefix("--") {
            if name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphanumeric())
            {
                flags.insert(name.to_string());
            }
        }
    }
    flags
}

fn resolve_given(p: &Path) -> Result<PathBuf> {
    let found = if p.components().count() > 1 {
        Some(p.to_path_buf())
    } else {
        on_path(&p.to_string_lossy()).or_else(|| Some(p.to_path_buf()))
    };
    let path = found.unwrap_or_else(|| p.to_path_buf());
    std::fs::canonicalize(&path)
        .map_err(|e| Error::Explorer(format!("--explore {}: {e}", p.display())))
}

fn beside_this_program() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let candidate = exe.parent()?.join(EXPLORER_NAME);
    candidate.is_file().then_some(candidate)
}

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|c| c.is_file())
        .and_then(|c| std::fs::canonicalize(c).ok())
}

fn first_line_of(path: &Path, flag: &str) -> Option<String> {
    let out = Command::new(path)
        .arg(flag)
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .next()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(String::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn help_text_flags_are_found() {
        let flags = help_flags(
            "usage: x [--scene NAME|FILE] [--max-sim-time S]\n  --frontier thesis|grid  the \
             rule [thesis]\n  -h  help; not --, nor ---x",
        );
        let names: Vec<_> = flags.iter().map(String::as_str).collect();
        assert_eq!(names, ["frontier", "max-sim-time", "scene"]);
    }
}
