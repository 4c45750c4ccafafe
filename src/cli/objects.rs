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
    /// The gripper whose widest opening the sizes are drawn against (default: the widest opening
    /// of robots/parallel_gripper.urdf, 0.10 m).
    #[arg(long, value_name = "URDF")]
    pub gripper: Option<PathBuf>,
    /// Skip the decompositions (they are then made, and cached, on first use).
    #[arg(long)]
    pub no_decompose: bool,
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

/// The default gripper's widest opening, m (robots/parallel_gripper.urdf).
const DEFAULT_MAX_OPENING_M: f64 = 0.10;

/// `simgrasp objects`.
pub fn run(args: ObjectsArgs) -> Result<()> {
    let max_opening_m = match &args.gripper {
        Some(urdf) => simgrasp::gripper_model::GripperModel::load(urdf)?.max_opening_m(),
        None => DEFAULT_MAX_OPENING_M,
    };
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
    Ok(())
}
