//! `simgrasp objects`: a generated object library, decomposed and cached.

use super::{progress_bar, with_jobs};
use anyhow::Result;
use simgrasp::objects::{Family, Kind, LibraryConfig, generate_library};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The flags of `objects`.
#[derive(clap::Args)]
pub struct ObjectsArgs {
    /// The folder to write the library into.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Objects to make.
    #[arg(long, value_name = "N")]
    pub count: usize,
    /// The seed of every draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Kinds or families to draw from, comma-separated (default: all). Families: revolution,
    /// extrusion, superquadric, compound; kinds: bottle, cup, vase, bowl, block, bar, l-shape,
    /// t-shape, plate, polygon, egg, pear, rounded-box, mug, hammer, spray-bottle.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_kinds)]
    pub kinds: Vec<Vec<Kind>>,
    /// The gripper whose widest opening the sizes are drawn against, and which --scenes names: a
    /// URDF, or a name in robots/ (default parallel_gripper, 0.10 m).
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
    pub gripper: Option<PathBuf>,
    /// Skip the decompositions (they are then made, and cached, on first use).
    #[arg(long)]
    pub no_decompose: bool,
    /// Also write a scene per object into DIR/scenes (as `scene new --mesh` does: the object on
    /// its most stable face, both views framed, the gripper), so `batch`, `ceiling`, `synth` and
    /// `trial` take the library as they take scenes/.
    #[arg(long)]
    pub scenes: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
}

/// A kind or a family name.
fn parse_kinds(text: &str) -> std::result::Result<Vec<Kind>, String> {
    let text = text.trim();
    let family = match text {
        "revolution" => Some(Family::Revolution),
        "extrusion" => Some(Family::Extrusion),
        "superquadric" => Some(Family::Superquadric),
        "compound" => Some(Family::Compound),
        _ => None,
    };
    if let Some(family) = family {
        return Ok(Kind::ALL
            .into_iter()
            .filter(|k| k.family() == family)
            .collect());
    }
    Kind::ALL
        .into_iter()
        .find(|k| k.as_str() == text)
        .map(|k| vec![k])
        .ok_or_else(|| {
            let names: Vec<&str> = Kind::ALL.iter().map(|k| k.as_str()).collect();
            format!(
                "`{text}` is not a kind or family: expected revolution, extrusion, superquadric, compound or one of {}",
                names.join(", ")
            )
        })
}

/// `simgrasp objects`.
pub fn run(args: ObjectsArgs) -> Result<()> {
    let urdf = match &args.gripper {
        Some(urdf) => urdf.clone(),
        None => simgrasp::gripper::resolve(super::DEFAULT_GRIPPER)?,
    };
    let max_opening_m = simgrasp::gripper::GripperModel::load(&urdf)?.max_opening_m();
    let scene_gripper = args.scenes.then_some(urdf);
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
    let library = with_jobs(args.jobs, || generate_library(&args.out, &config))?;
    let generated_s = start.elapsed().as_secs_f64();
    let mut decomposed_s = 0.0;
    if !args.no_decompose {
        use rayon::prelude::*;
        let bar = progress_bar(library.meshes.len(), "decomposing");
        let start = std::time::Instant::now();
        with_jobs(args.jobs, || {
            library
                .meshes
                .par_iter()
                .map(|mesh| {
                    simgrasp::sim::decomposed_mesh(mesh, [1.0; 3])?;
                    bar.inc(1);
                    Ok(())
                })
                .collect::<simgrasp::Result<Vec<()>>>()
        })?;
        bar.finish_and_clear();
        decomposed_s = start.elapsed().as_secs_f64();
    }
    let mut by_kind: BTreeMap<&str, (usize, usize, f64)> = BTreeMap::new();
    for o in &library.objects {
        let entry = by_kind.entry(o.kind.as_str()).or_default();
        entry.0 += 1;
        entry.1 += usize::from(o.wide);
        entry.2 += o.difficulty;
    }
    println!(
        "{} objects in {} (generated in {generated_s:.1} s{}), sizes for a {:.0} mm opening",
        library.objects.len(),
        args.out.display(),
        if args.no_decompose {
            String::new()
        } else {
            format!(", decomposed in {decomposed_s:.1} s")
        },
        1000.0 * max_opening_m
    );
    println!("| kind | objects | wide | mean difficulty |");
    println!("|---|---|---|---|");
    for (kind, (n, wide, difficulty)) in &by_kind {
        println!("| {kind} | {n} | {wide} | {:.2} |", difficulty / *n as f64);
    }
    if let Some(gripper) = &scene_gripper {
        let start = std::time::Instant::now();
        let warnings = with_jobs(args.jobs, || write_scenes(&args.out, &library, gripper))?;
        println!(
            "{} scenes in {} ({:.1} s{})",
            library.objects.len(),
            args.out.join("scenes").display(),
            start.elapsed().as_secs_f64(),
            if warnings > 0 {
                format!(", {warnings} warning(s): `simgrasp check` shows them")
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

/// Writes `out/scenes/NAME.ron` for each object (an existing one is kept: its object may have
/// been edited); the warnings `scene new` gave, counted.
fn write_scenes(
    out: &std::path::Path,
    library: &simgrasp::objects::Library,
    gripper: &std::path::Path,
) -> simgrasp::Result<usize> {
    use rayon::prelude::*;
    use simgrasp::runs::authoring::{MassSpec, MeshSize, NewObject, NewSceneConfig, new_scene};
    let dir = out.join("scenes");
    simgrasp::util::fsutil::create_dir_all(&dir)?;
    let bar = progress_bar(library.objects.len(), "scenes");
    let warnings = library
        .objects
        .par_iter()
        .zip(&library.meshes)
        .map(|(meta, mesh)| {
            let name = format!("gen_{}", meta.name.replace('-', "_"));
            let path = dir.join(format!("{name}.ron"));
            if path.is_file() {
                bar.inc(1);
                return Ok(0);
            }
            let made = new_scene(&NewSceneConfig {
                name,
                objects: vec![NewObject {
                    mesh: mesh.clone(),
                    size: MeshSize::Scale(1.0),
                    mass: MassSpec::Kg(meta.mass_kg),
                    friction: meta.friction,
                }],
                gripper_urdf: gripper.to_path_buf(),
                out: path.clone(),
            })?;
            simgrasp::util::fsutil::write_atomic(&path, made.text.as_bytes())?;
            bar.inc(1);
            Ok(made.warnings.len())
        })
        .collect::<simgrasp::Result<Vec<usize>>>()?;
    bar.finish_and_clear();
    Ok(warnings.iter().sum())
}
