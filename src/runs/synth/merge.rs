//! `simgrasp merge --synth OUT DIR...`: the folders of a sharded synth run (`synth --shard I/N`)
//! joined into the one set an unsharded run writes, byte for byte: every image's files,
//! `synth.json` (without the shard), `synth.jsonl` (by id) and `z.txt`.
//!
//! Refused, naming the folder or file, before anything is written: a folder that is not a synth
//! shard, shards of different runs (seed, candidates, view, library, content), a shard given twice
//! or missing, a shard that is not finished (its missing images named: rerun it, it resumes), an
//! image with a file missing, and an `OUT` that already holds files.

use super::run::write_index;
use super::settings::{SynthConfig, SynthRecord, read_manifest, read_settings};
use crate::runs::shard::Shard;
use crate::util::error::{Error, Result};
use crate::util::fsutil::{create_dir_all, write_atomic, write_json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a merge wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SynthMerge {
    /// Shards joined.
    pub shards: usize,
    /// Images in the merged set.
    pub images: usize,
    /// Files copied (all images' files).
    pub files: usize,
}

/// One shard folder, read and checked.
struct ShardFolder {
    dir: PathBuf,
    shard: Shard,
    records: Vec<SynthRecord>,
}

/// Joins the shard folders `dirs` into `out` (see the module docs).
pub fn merge_synth(out: &Path, dirs: &[PathBuf]) -> Result<SynthMerge> {
    let mut whole: Option<(PathBuf, SynthConfig)> = None;
    let mut folders: Vec<ShardFolder> = Vec::new();
    for dir in dirs {
        let (settings_path, unsharded, folder) = read_shard(dir)?;
        let shard = folder.shard;
        match &whole {
            None => whole = Some((settings_path.clone(), unsharded)),
            Some((first, expected)) if *expected != unsharded => {
                return Err(Error::dataset(
                    &settings_path,
                    format!(
                        "belongs to another run than {} (seed, candidates, view, scene library, images or content hash differ)",
                        first.display()
                    ),
                ));
            }
            Some(_) => {}
        }
        if let Some(other) = folders.iter().find(|f| f.shard == shard) {
            return Err(Error::dataset(
                dir,
                format!("holds shard {shard}, as {} does", other.dir.display()),
            ));
        }
        if let Some(other) = folders.iter().find(|f| f.shard.count != shard.count) {
            return Err(Error::dataset(
                dir,
                format!(
                    "holds shard {shard}, but {} holds shard {}: shards of one run share the count",
                    other.dir.display(),
                    other.shard
                ),
            ));
        }
        folders.push(folder);
    }
    let Some((_, config)) = whole else {
        return Err(Error::invalid(
            "merge --synth",
            "give at least one shard folder",
        ));
    };
    let count = folders[0].shard.count;
    let absent: Vec<String> = (0..count)
        .filter(|&i| !folders.iter().any(|f| f.shard.index == i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !absent.is_empty() {
        return Err(Error::invalid(
            "merge --synth",
            format!(
                "shard {} not given: a merged set needs all {count}",
                absent.join(", ")
            ),
        ));
    }
    check_files(&folders)?;
    write_merged(out, &config, &folders)
}

/// Every image of every shard has all its files ([`super::labelling::IMAGE_FILES`]): else an
/// error naming the shard folder and the first missing files, before anything is written.
fn check_files(folders: &[ShardFolder]) -> Result<()> {
    for folder in folders {
        let missing: Vec<String> = (folder.records.iter())
            .flat_map(|r| {
                let (dir, stem) = super::image_location(&folder.dir, r.id);
                let files = super::labelling::IMAGE_FILES.iter();
                files.map(move |suffix| dir.join(format!("{stem}{suffix}")))
            })
            .filter(|path| !path.is_file())
            .map(|path| {
                path.strip_prefix(&folder.dir)
                    .unwrap_or(&path)
                    .display()
                    .to_string()
            })
            .collect();
        if let Some(first) = missing.first() {
            return Err(Error::dataset(
                &folder.dir,
                format!(
                    "{} file(s) of images its synth.jsonl lists are missing ({first}{}): the shard is incomplete; make it again into an empty folder with the same flags",
                    missing.len(),
                    if missing.len() > 1 { ", ..." } else { "" }
                ),
            ));
        }
    }
    Ok(())
}

/// One shard folder, read and checked to be a finished shard: its settings file, its settings
/// without the shard, and the folder.
fn read_shard(dir: &Path) -> Result<(PathBuf, SynthConfig, ShardFolder)> {
    let settings_path = dir.join("synth.json");
    if !settings_path.is_file() {
        return Err(Error::dataset(
            dir,
            "is not a synth set (no synth.json): give the folders `synth --shard I/N --out` wrote",
        ));
    }
    let config = read_settings(&settings_path)?;
    let Some(shard) = config.shard else {
        return Err(Error::dataset(
            &settings_path,
            "is a whole set, not a shard (its synth.json has no shard)",
        ));
    };
    let records = read_manifest(&dir.join("synth.jsonl"))?;
    let have: std::collections::HashSet<u32> = records.iter().map(|r| r.id).collect();
    let ids = config.ids()?;
    let missing: Vec<String> = (ids.iter().copied())
        .filter(|id| !have.contains(id))
        .map(|id| format!("pcd{id:04}"))
        .collect();
    if !missing.is_empty() {
        let shown = missing.len().min(5);
        return Err(Error::dataset(
            dir,
            format!(
                "shard {shard} is not finished: {} of its {} images missing ({}{}); run it again with the same flags, it resumes",
                missing.len(),
                ids.len(),
                missing[..shown].join(", "),
                if missing.len() > shown { ", ..." } else { "" }
            ),
        ));
    }
    let unsharded = SynthConfig {
        shard: None,
        ..config
    };
    let folder = ShardFolder {
        dir: dir.to_path_buf(),
        shard,
        records,
    };
    Ok((settings_path, unsharded, folder))
}

/// Writes the merged set into `out` (new or empty): every shard's images, the settings
/// without a shard, the manifest and the index in id order.
fn write_merged(out: &Path, config: &SynthConfig, folders: &[ShardFolder]) -> Result<SynthMerge> {
    if out.exists()
        && std::fs::read_dir(out)
            .map_err(|e| Error::io(out, e))?
            .next()
            .is_some()
    {
        return Err(Error::dataset(
            out,
            "already holds files: merge into a new or empty folder",
        ));
    }
    create_dir_all(out)?;
    let mut files = 0;
    let mut all: BTreeMap<u32, SynthRecord> = BTreeMap::new();
    for folder in folders {
        for record in &folder.records {
            files += copy_image(&folder.dir, out, record.id)?;
            all.insert(record.id, record.clone());
        }
    }
    write_json(&out.join("synth.json"), config)?;
    let records: Vec<&SynthRecord> = all.values().collect();
    write_atomic(
        &out.join("synth.jsonl"),
        &crate::util::jsonl::lines(&records)?,
    )?;
    write_index(out, &all)?;
    Ok(SynthMerge {
        shards: folders.len(),
        images: all.len(),
        files,
    })
}

/// Copies image `id`'s files (`pcdNNNN*` in its numbered folder) from `from` into `to`; how many.
fn copy_image(from: &Path, to: &Path, id: u32) -> Result<usize> {
    let (source_dir, stem) = super::image_location(from, id);
    let (target_dir, _) = super::image_location(to, id);
    create_dir_all(&target_dir)?;
    let mut names: Vec<PathBuf> = std::fs::read_dir(&source_dir)
        .map_err(|e| Error::io(&source_dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&stem))
        })
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(Error::dataset(
            &source_dir,
            format!("{stem} is in synth.jsonl but its files are gone: run the shard again"),
        ));
    }
    for path in &names {
        let target = target_dir.join(path.file_name().expect("a file name"));
        std::fs::copy(path, &target).map_err(|e| Error::write(&target, e))?;
    }
    Ok(names.len())
}
