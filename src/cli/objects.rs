//! `simgrasp objects`: a generated object library, decomposed and cached.

use super::progress_bar;
use anyhow::Result;
use simgrasp::objects::{Kind, LibraryConfig, generate_library};
use simgrasp::runs::authoring::{decompose_library, write_library_scenes};
use simgrasp::runs::flags::ObjectsFlags;

/// `simgrasp objects`.
pub fn run(args: ObjectsFlags) -> Result<()> {
    args.paths().check()?;
    let urdf = match &args.gripper {
        Some(urdf) => urdf.clone(),
        None => simgrasp::gripper::resolve(simgrasp::gripper::DEFAULT_GRIPPER)?,
    };
    let max_opening_m = simgrasp::gripper::GripperModel::load(&urdf)?.max_opening_m();
    let mut kinds: Vec<Kind> = args.kinds.iter().flatten().copied().collect();
    if kinds.is_empty() {
        kinds = Kind::ALL.to_vec();
    }
    kinds.sort();
    kinds.dedup();
    let config = LibraryConfig {
        count: args.count,
        seed: args.seed,
        kinds,
        max_opening_m,
    };
    let start = std::time::Instant::now();
    let library = args.jobs.run(|| generate_library(&args.out, &config))?;
    let generated_s = start.elapsed().as_secs_f64();
    let mut decomposed = String::new();
    if !args.no_decompose {
        let bar = progress_bar(library.meshes.len(), "decomposing");
        let start = std::time::Instant::now();
        args.jobs
            .run(|| decompose_library(&library, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        decomposed = format!(", decomposed in {:.1} s", start.elapsed().as_secs_f64());
    }
    println!(
        "{} objects in {} (generated in {generated_s:.1} s{decomposed}), sizes for a {:.0} mm opening",
        library.objects.len(),
        args.out.display(),
        1000.0 * max_opening_m
    );
    print!("{}", library.kind_table());
    if args.scenes {
        let start = std::time::Instant::now();
        let bar = progress_bar(library.objects.len(), "scenes");
        let warnings = args
            .jobs
            .run(|| write_library_scenes(&args.out, &library, &urdf, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        let warned = match warnings {
            0 => String::new(),
            n => format!(", {n} warning(s): `simgrasp check` shows them"),
        };
        println!(
            "{} scenes in {} ({:.1} s{warned})",
            library.objects.len(),
            args.out.join("scenes").display(),
            start.elapsed().as_secs_f64(),
        );
    }
    Ok(())
}
