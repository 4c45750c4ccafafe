//! Outputs that cannot overwrite inputs: before any work, a command names the files it reads and
//! the files it will write, and [`check_distinct`] refuses an output that is also an input (a
//! report written over the results it reports on) or two outputs that are one file, after
//! resolving links and `..`, naming both flags.

use crate::util::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The file `path` names, as far as it can be resolved: the file itself when it exists, else its
/// folder resolved and its name joined (a file still to be written), else the path made absolute.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(real) = std::fs::canonicalize(path) {
        return real;
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(dir), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
    }
}

/// Refuses an output (flag, path) that names the same file as an input or as another output.
pub fn check_distinct(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<()> {
    let inputs: Vec<(&str, &Path, PathBuf)> =
        inputs.iter().map(|&(f, p)| (f, p, resolved(p))).collect();
    let mut written: Vec<(&str, &Path, PathBuf)> = Vec::new();
    for &(flag, path) in outputs {
        let real = resolved(path);
        let clash = inputs
            .iter()
            .map(|i| (i, "reads"))
            .chain(written.iter().map(|o| (o, "writes")))
            .find(|((_, _, other), _)| *other == real);
        if let Some(((other_flag, other_path, _), verb)) = clash {
            return Err(Error::invalid(
                flag,
                format!(
                    "{} is the file {other_flag} {verb} ({}): it would be overwritten; give another file",
                    path.display(),
                    other_path.display()
                ),
            ));
        }
        written.push((flag, path, real));
    }
    Ok(())
}

/// Before any work: every output given (flag, path) can be written
/// ([`check_writable`](crate::util::fsutil::check_writable)), and [`check_distinct`] holds for it
/// against the inputs given and the other outputs. A `None` is a flag not given.
pub fn check_outputs(
    inputs: &[(&str, Option<&Path>)],
    outputs: &[(&str, Option<&Path>)],
) -> Result<()> {
    let outputs = given(outputs);
    for (_, path) in &outputs {
        crate::util::fsutil::check_writable(path)?;
    }
    check_distinct(&given(inputs), &outputs)
}

/// The pairs whose path is given.
fn given<'a>(pairs: &[(&'a str, Option<&'a Path>)]) -> Vec<(&'a str, &'a Path)> {
    pairs
        .iter()
        .filter_map(|&(flag, path)| Some((flag, path?)))
        .collect()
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
        let ok = check_distinct(&[("--results", &results)], &[("--markdown", &report)]);
        assert!(ok.is_ok());
        for clash in [&results, &link, &dotted] {
            let error = check_distinct(&[("--results", &results)], &[("--markdown", clash)])
                .unwrap_err()
                .to_string();
            assert!(error.starts_with("--markdown: "), "{error}");
            assert!(error.contains("--results reads"), "{error}");
        }
        // Two outputs that are one file, neither written yet.
        let error = check_distinct(&[], &[("--json", &report), ("--markdown", &report)])
            .unwrap_err()
            .to_string();
        assert!(error.contains("--json writes"), "{error}");
    }
}
