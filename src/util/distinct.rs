//! Outputs that cannot overwrite inputs: before any work, a command names what it reads and what
//! it will write, flag by flag ([`PathPlan`]), and the plan refuses (exit 2, naming both flags),
//! after resolving links and `..`:
//! - an output file that is an input file, or another output;
//! - an output file inside a folder the command reads (`--scenes`, `--dataset`, `--model`,
//!   `--objects`): it could overwrite a file read there (a scene, a mesh, a checkpoint), or be read
//!   as one by the next run (a report named like a label file in a dataset);
//! - an output folder the command fills with files of its own choosing (`synth --out`,
//!   `objects --out`) that is an input, or holds one (at any depth).
//!
//! Each command's flags give their plan (`runs::flags::*::paths`); the command checks it first.

use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The file `path` names, as far as it can be resolved: the file itself when it exists; a link
/// whose target does not exist yet, that target resolved; else its folder resolved and its name
/// joined (a file still to be written); else the path made absolute.
fn resolved(path: &Path) -> PathBuf {
    resolved_within(path, 0)
}

fn resolved_within(path: &Path, links: usize) -> PathBuf {
    if let Ok(real) = std::fs::canonicalize(path) {
        return real;
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    // A dangling link: writing through it creates its target (at most 40 links deep, as Linux).
    if let Ok(target) = std::fs::read_link(path)
        && links < 40
    {
        return resolved_within(&dir.join(target), links + 1);
    }
    match (std::fs::canonicalize(dir), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
    }
}

/// What a command reads and writes, flag by flag (see the module docs).
#[derive(Debug, Default, Clone)]
pub struct PathPlan {
    /// Files and folders read: (flag, path as given, resolved).
    reads: Vec<(String, PathBuf, PathBuf)>,
    /// Files written.
    writes: Vec<(String, PathBuf, PathBuf)>,
    /// Those of `writes` whose folder the command makes when it is missing (not checked for
    /// writability first).
    makes_folder: Vec<PathBuf>,
    /// Folders filled with files of the command's choosing.
    fills: Vec<(String, PathBuf, PathBuf)>,
}

impl PathPlan {
    /// `flag` reads `path` (a file, or a folder whose files it may read), when given.
    pub fn reads(&mut self, flag: &str, path: Option<&Path>) -> &mut Self {
        if let Some(p) = path {
            self.reads
                .push((flag.to_string(), p.to_path_buf(), resolved(p)));
        }
        self
    }

    /// `flag` reads every one of `paths`.
    pub fn reads_all<'p>(
        &mut self,
        flag: &str,
        paths: impl IntoIterator<Item = &'p Path>,
    ) -> &mut Self {
        for p in paths {
            self.reads(flag, Some(p));
        }
        self
    }

    /// `flag` writes the file `path`, when given.
    pub fn writes(&mut self, flag: &str, path: Option<&Path>) -> &mut Self {
        if let Some(p) = path {
            self.writes
                .push((flag.to_string(), p.to_path_buf(), resolved(p)));
        }
        self
    }

    /// `flag` writes the file `path`, making its folder when it is missing.
    pub fn writes_making_folder(&mut self, flag: &str, path: &Path) -> &mut Self {
        self.makes_folder.push(path.to_path_buf());
        self.writes(flag, Some(path))
    }

    /// `flag` fills the folder `dir` with files of its own choosing, when given.
    pub fn fills(&mut self, flag: &str, dir: Option<&Path>) -> &mut Self {
        if let Some(p) = dir {
            self.fills
                .push((flag.to_string(), p.to_path_buf(), resolved(p)));
        }
        self
    }

    /// [`PathPlan::check_distinct`], after checking that every output file can be written.
    pub fn check(&self) -> Result<()> {
        for (_, path, _) in &self.writes {
            if !self.makes_folder.contains(path) {
                crate::util::fsutil::check_writable(path)?;
            }
        }
        self.check_distinct()
    }

    /// The rules of the module docs, first failure first.
    pub fn check_distinct(&self) -> Result<()> {
        let refuse = |flag: &str, message: String| Err(Error::invalid(flag, message));
        for (k, (flag, path, real)) in self.writes.iter().enumerate() {
            for (other_flag, other_path, other) in &self.reads {
                if other_flag == flag && other == real {
                    continue;
                }
                if other == real {
                    return refuse(
                        flag,
                        format!(
                            "{} is the file {other_flag} reads ({}): it would be overwritten; give another file",
                            path.display(),
                            other_path.display()
                        ),
                    );
                }
                if real.starts_with(other) && other.is_dir() {
                    return refuse(
                        flag,
                        format!(
                            "{} is inside {}, the folder {other_flag} reads: it could overwrite a file read there, or be read as one next time; give a file outside it",
                            path.display(),
                            other_path.display()
                        ),
                    );
                }
            }
            if let Some((other_flag, other_path, _)) =
                self.writes[..k].iter().find(|(_, _, r)| r == real)
            {
                return refuse(
                    flag,
                    format!(
                        "{} is the file {other_flag} writes ({}): it would be overwritten; give another file",
                        path.display(),
                        other_path.display()
                    ),
                );
            }
            if let Some((other_flag, other_path, _)) = self.fills.iter().find(|(_, _, r)| r == real)
            {
                return refuse(
                    flag,
                    format!(
                        "{} is the folder {other_flag} fills ({}); give another file",
                        path.display(),
                        other_path.display()
                    ),
                );
            }
        }
        // A file read and written under one flag is the command's own (a results file it
        // resumes), not an input: a folder filled beside it writes names of its own.
        let own = |(f, _, r): &&(String, PathBuf, PathBuf)| {
            self.writes.iter().any(|(wf, _, wr)| wf == f && wr == r)
        };
        for (k, (flag, path, real)) in self.fills.iter().enumerate() {
            let held = (self.reads.iter().filter(|r| !own(r)))
                .chain(&self.fills[..k])
                .find(|(_, _, r)| r.starts_with(real));
            if let Some((other_flag, other_path, _)) = held {
                return refuse(
                    flag,
                    format!(
                        "{} is or holds {}, which {other_flag} names: the files written there could overwrite it; give a folder of its own",
                        path.display(),
                        other_path.display()
                    ),
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_over_an_input_or_another_output_is_refused_through_links_and_dots() {
        let dir = tempfile::tempdir().unwrap();
        let results = dir.path().join("r.jsonl");
        std::fs::write(&results, "{}\n").unwrap();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let link = dir.path().join("link.jsonl");
        std::os::unix::fs::symlink(&results, &link).unwrap();
        let dotted = sub.join("../r.jsonl");
        let report = dir.path().join("report.md");
        let plan = |outputs: &[(&str, &Path)]| {
            let mut plan = PathPlan::default();
            plan.reads("--results", Some(&results));
            for &(flag, path) in outputs {
                plan.writes(flag, Some(path));
            }
            plan.check_distinct()
        };
        assert!(plan(&[("--markdown", &report)]).is_ok());
        for clash in [&results, &link, &dotted] {
            let error = plan(&[("--markdown", clash)]).unwrap_err().to_string();
            assert!(error.starts_with("--markdown: "), "{error}");
            assert!(error.contains("--results reads"), "{error}");
        }
        // Two outputs that are one file, neither written yet.
        let error = plan(&[("--json", &report), ("--markdown", &report)])
            .unwrap_err()
            .to_string();
        assert!(error.contains("--json writes"), "{error}");
    }

    /// A results file the command resumes (read and written under one flag) is not an input a
    /// filled folder beside it must keep clear of; a file read under another flag is.
    #[test]
    fn a_folder_filled_beside_the_commands_own_results_is_fine() {
        let dir = tempfile::tempdir().unwrap();
        let results = dir.path().join("r.jsonl");
        let mut plan = PathPlan::default();
        plan.reads("--results", Some(&results))
            .writes("--results", Some(&results))
            .fills("--videos", Some(dir.path()));
        assert!(plan.check_distinct().is_ok());
        plan.reads("--baseline", Some(&dir.path().join("b.json")));
        let error = plan.check_distinct().unwrap_err().to_string();
        assert!(
            error.starts_with("--videos: ") && error.contains("--baseline"),
            "{error}"
        );
    }
}
