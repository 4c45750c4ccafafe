//! `simgrasp check`: every scene file named (or every `*.ron` of a folder named) loaded and
//! checked as a run would, plus the warnings of [`simgrasp::runs::check`]; one line per scene and
//! per warning. Exit 2 when any scene fails to load (every scene is still checked), 0 otherwise,
//! warnings or not.

use anyhow::Result;
use simgrasp::runs::flags::CheckFlags;
use std::path::PathBuf;

/// The scene files the arguments name, folders expanded (sorted), in argument order; and the
/// folders that hold none (each printed, and failed, but the other arguments still checked).
fn scene_files(args: &CheckFlags) -> (Vec<PathBuf>, Vec<simgrasp::Error>) {
    let (mut files, mut failed) = (Vec::new(), Vec::new());
    for path in &args.scenes {
        if !path.is_dir() {
            files.push(path.clone());
            continue;
        }
        match simgrasp::scene::scene_files(path) {
            Ok(found) => files.extend(found),
            Err(error) => {
                println!("error   {error}");
                failed.push(error);
            }
        }
    }
    (files, failed)
}

/// `simgrasp check`: an error (exit 2) when some scene failed to load, after checking them all.
pub fn run(args: CheckFlags) -> Result<()> {
    let (files, mut failed) = scene_files(&args);
    // One scene, or one empty folder: its error is the error.
    let (empty_folders, checked) = (failed.len(), files.len() + failed.len());
    let mut warned = 0;
    let mut names = Vec::new();
    for file in &files {
        match simgrasp::runs::check::check_scene_file(file) {
            Ok(check) => {
                names.push((check.name.clone(), file.clone()));
                let views: Vec<&str> = check.views.iter().map(|v| v.as_str()).collect();
                println!(
                    "ok      {} (views: {}; gripper `{}`)",
                    file.display(),
                    views.join(", "),
                    check.gripper
                );
                for warning in &check.warnings {
                    println!("warning {}: {warning}", file.display());
                }
                warned += check.warnings.len();
            }
            Err(error) => {
                println!("error   {error}");
                failed.push(error);
            }
        }
    }
    let named: Vec<(&str, &std::path::Path)> = (names.iter())
        .map(|(n, p)| (n.as_str(), p.as_path()))
        .collect();
    if let Err(error) = simgrasp::scene::check_unique_names(&named) {
        println!("error   {error}");
        failed.push(error);
    }
    let empty = match empty_folders {
        0 => String::new(),
        n => format!("; {n} folder(s) without a scene"),
    };
    println!(
        "{} scene(s) checked: {} failed to load, {warned} warning(s){empty}",
        files.len(),
        failed.len() - empty_folders,
    );
    match failed.into_iter().next() {
        None => Ok(()),
        Some(first) if checked == 1 => Err(first.into()),
        Some(first) => {
            Err(anyhow::Error::new(first).context("a check failed (the first error above)"))
        }
    }
}
