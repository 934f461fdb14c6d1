//! Results files: one JSON line per finished run, appended.
//!
//! Each line is written by one `write` call on a file opened for appending
//! (`O_APPEND`), then `fsync`ed, so a run that was killed before its line
//! was written leaves nothing, and one killed in the middle of the write
//! leaves at most a last line without its newline: readers ignore such a
//! line, and the shard's next start cuts it off before appending.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{io_err, Error, Result};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The explorer wrote its summary (exit 0, or 3: `--max-sim-time` ran out).
    Ok,
    /// It did not: a bad option, a crash. Run again on the next start.
    Failed,
}

/// What the run was made with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Versions {
    /// `sha256:` and 16 hex digits of the explorer binary.
    pub explorer_sha256: String,
    /// The first line of `simx-explore --version`, if it has one.
    pub explorer: Option<String>,
    /// The summary's `scene_version`, else `sha256:…` of a scene file.
    pub scene: Option<String>,
    /// The summary's `record_version`, if it reports one.
    pub record_format: Option<serde_json::Value>,
}

/// One line of a results file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultLine {
    /// The run's id, the join key.
    pub id: String,
    /// The run's canonical index in its sweep.
    pub index: u64,
    /// The run's options by flag name.
    pub options: BTreeMap<String, serde_json::Value>,
    /// How it ended.
    pub status: Status,
    /// The explorer's exit code (`None`: killed by a signal).
    pub exit_code: Option<i32>,
    /// The explorer's `summary.json`, every field of it, when `Ok`.
    pub summary: Option<serde_json::Value>,
    /// What made it.
    pub versions: Versions,
    /// Why it failed: the end of the explorer's stderr.
    pub error: Option<String>,
    /// The machine it ran on.
    pub host: String,
    /// Wall-clock seconds from the explorer's start to its exit.
    pub wall_s: f64,
}

/// A results file opened for appending, locked against a second writer.
#[derive(Debug)]
pub struct ResultsFile {
    file: File,
    path: PathBuf,
}

impl ResultsFile {
    /// Open (or create) `path`, lock it, cut off a last line without its
    /// newline, and return the lines it already holds.
    pub fn open(path: &Path) -> Result<(ResultsFile, Vec<ResultLine>)> {
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io_err(path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(Error::Locked {
                    path: path.to_path_buf(),
                })
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(path)(e)),
        }
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut file, &mut bytes).map_err(io_err(path))?;
        let complete = complete_len(&bytes);
        if complete < bytes.len() {
            file.set_len(complete as u64).map_err(io_err(path))?;
            file.sync_all().map_err(io_err(path))?;
        }
        let lines = parse_lines(&bytes[..complete], path)?;
        Ok((
            ResultsFile {
                file,
                path: path.to_path_buf(),
            },
            lines,
        ))
    }

    /// Append one line, in one write, and wait until it is on disk.
    pub fn append(&mut self, line: &ResultLine) -> Result<()> {
        let mut text = serde_json::to_string(line).map_err(|e| Error::Results {
            path: self.path.clone(),
            line: 0,
            message: e.to_string(),
        })?;
        text.push('\n');
        self.file
            .write_all(text.as_bytes())
            .map_err(io_err(&self.path))?;
        self.file.sync_data().map_err(io_err(&self.path))
    }
}

/// The length of the part of `bytes` made of whole lines.
fn complete_len(bytes: &[u8]) -> usize {
    bytes
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |last| last + 1)
}

fn parse_lines(bytes: &[u8], path: &Path) -> Result<Vec<ResultLine>> {
    let text = std::str::from_utf8(bytes).map_err(|e| Error::Results {
        path: path.to_path_buf(),
        line: 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count(),
        message: "not UTF-8".into(),
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| Error::Results {
                path: path.to_path_buf(),
                line: i + 1,
                message: format!("not a result line: {e}"),
            })
        })
        .collect()
}

/// The complete lines of one results file, which another process may be
/// appending to (its unfinished last line is left out).
pub fn read_lines(path: &Path) -> Result<Vec<ResultLine>> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    parse_lines(&bytes[..complete_len(&bytes)], path)
}

/// The results files in `dir` (`results-*.jsonl`), sorted by name.
pub fn results_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io_err(dir))? {
        let path = entry.map_err(io_err(dir))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with("results-") && name.ends_with(".jsonl") {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn line(id: &str, status: Status) -> ResultLine {
        ResultLine {
            id: id.into(),
            index: 0,
            options: BTreeMap::new(),
            status,
            exit_code: Some(0),
            summary: Some(serde_json::json!({"coverage": 0.5})),
            versions: Versions {
                explorer_sha256: "sha256:00".into(),
                explorer: None,
                scene: None,
                record_format: None,
            },
            error: None,
            host: "h".into(),
            wall_s: 1.0,
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("simx-sweep-results-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("results-0-of-1.jsonl")
    }

    #[test]
    fn lines_append_and_read_back() {
        let path = temp("append");
        {
            let (mut f, old) = ResultsFile::open(&path).unwrap();
            assert!(old.is_empty());
            f.append(&line("a", Status::Ok)).unwrap();
            f.append(&line("b", Status::Failed)).unwrap();
        }
        let (_, lines) = ResultsFile::open(&path).unwrap();
        assert_eq!(
            lines,
            vec![line("a", Status::Ok), line("b", Status::Failed)]
        );
        assert_eq!(read_lines(&path).unwrap().len(), 2);
    }

    #[test]
    fn a_cut_last_line_is_ignored_then_cut_off() {
        let path = temp("cut");
        let whole = serde_json::to_string(&line("a", Status::Ok)).unwrap();
        let cut = &serde_json::to_string(&line("b", Status::Ok)).unwrap()[..40];
        std::fs::write(&path, format!("{whole}\n{cut}")).unwrap();
        // A reader while the writer is busy: one line.
        assert_eq!(read_lines(&path).unwrap().len(), 1);
        // The shard's next start: one line, and the file ends at its newline,
        // so the next line appended is not glued to the cut one.
        let (mut f, lines) = ResultsFile::open(&path).unwrap();
        assert_eq!(lines.len(), 1);
        f.append(&line("c", Status::Ok)).unwrap();
        let ids: Vec<_> = read_lines(&path)
            .unwrap()
            .into_iter()
            .map(|l| l.id)
            .collect();
        assert_eq!(ids, ["a", "c"]);
    }

    #[test]
    fn a_second_writer_is_refused() {
        let path = temp("lock");
        let (_first, _) = ResultsFile::open(&path).unwrap();
        let second = ResultsFile::open(&path).unwrap_err();
        assert!(matches!(second, Error::Locked { .. }), "{second}");
    }

    #[test]
    fn a_bad_complete_line_is_named() {
        let path = temp("bad");
        let whole = serde_json::to_string(&line("a", Status::Ok)).unwrap();
        std::fs::write(&path, format!("{whole}\nnot json\n")).unwrap();
        let e = read_lines(&path).unwrap_err().to_string();
        assert!(
            e.contains("results-0-of-1.jsonl:2: not a result line"),
            "{e}"
        );
    }
}
