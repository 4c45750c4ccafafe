//! `simgrasp check`: every scene file named (or every `*.ron` of a folder named) loaded and
//! checked as a run would, plus the warnings of [`simgrasp::runs::check`]; one line per scene and
//! per warning. Exit 2 when any scene fails to load (every scene is still checked), 0 otherwise,
//! warnings or not.

use anyhow::Result;
use simgrasp::runs::flags::CheckFlags;
use std::path::PathBuf;

/// The scene files the arguments name, folders expanded (sorted), in argument order.
fn scene_files(args: &CheckFlags) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in &args.scenes {
        if path.is_dir() {
            files.extend(simgrasp::scene::scene_files(path)?);
        } else {
            files.push(path.clone());
        }
    }
    Ok(files)
}

/// `simgrasp check`: an error (exit 2) when some scene failed to load, after checking them all.
pub fn run(args: CheckFlags) -> Result<()> {
    let files = scene_files(&args)?;
    let mut failed = Vec::new();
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
    println!(
        "{} scene(s) checked: {} failed to load, {} warning(s)",
        files.len(),
        failed.len(),
        warned
    );
    match failed.into_iter().next() {
        None => Ok(()),
        Some(first) if files.len() == 1 => Err(first.into()),
        Some(first) => {
            Err(anyhow::Error::new(first)
                .context("a scene failed its check (the first error above)"))
        }
    }
}
