//! `simx-sweep merge DIR`: the results directory's runs, checked, written as
//! tables and plots under `DIR/merged/`.

use std::path::{Path, PathBuf};

use crate::error::{io_err, Result};
use crate::merge::Collected;
use crate::plot::write_plots;
use crate::session::SWEEP_COPY;
use crate::spec::Sweep;
use crate::table::{csv, markdown, runs_csv};

/// What a merge found and wrote.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// The runs and their lines.
    pub collected: Collected,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Merge the results in `dir` into `dir/merged/`. Missing or duplicated
/// runs are an error naming them, unless `partial` (then the tables hold
/// what there is, the first line of a duplicated run counting).
pub fn merge_dir(dir: &Path, partial: bool) -> Result<MergeReport> {
    let sweep = Sweep::load(&dir.join(SWEEP_COPY))?;
    let collected = Collected::read(&sweep, dir)?;
    if !partial {
        collected.check()?;
    }
    let groups = collected.configurations(&sweep);
    let out = dir.join("merged");
    std::fs::create_dir_all(&out).map_err(io_err(&out))?;
    let mut written = Vec::new();
    let mut write = |name: &str, text: String| -> Result<()> {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(io_err(&path))?;
        written.push(path);
        Ok(())
    };
    write("table.md", markdown(&sweep, &collected, &groups))?;
    write("table.csv", csv(&sweep, &collected, &groups))?;
    write("runs.csv", runs_csv(&sweep, &collected))?;
    write("failed.txt", failed_text(&collected))?;
    written.extend(write_plots(&sweep, &collected, &groups, &out)?);
    Ok(MergeReport { collected, written })
}

/// One paragraph per failed run: its id, options and the explorer's words.
fn failed_text(collected: &Collected) -> String {
    let mut s = String::new();
    for (id, line) in &collected.failed {
        let run = collected.runs.iter().find(|r| &r.id == id);
        let args = run.map(|r| r.args().join(" ")).unwrap_or_default();
        s += &format!(
            "{id} #{} (exit {}): simx-explore {args}\n{}\n\n",
            line.index,
            line.exit_code.map_or("none".into(), |c| c.to_string()),
            line.error.as_deref().unwrap_or("").trim()
        );
    }
    s
}
