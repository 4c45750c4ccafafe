//! `simgrasp scene new` and `simgrasp scene ceiling-refs`: scenes for a user's own objects.

use anyhow::{Context, Result};
use simgrasp::runs::authoring::{
    DEFAULT_FRICTION, MassSpec, MeshSize, NewObject, NewSceneConfig, add_ceiling_references,
    new_scene,
};
use std::path::PathBuf;

/// The flags of `scene`.
#[derive(clap::Args)]
pub struct SceneArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SceneCommand,
}

/// The `scene` subcommands.
#[derive(clap::Subcommand)]
pub enum SceneCommand {
    /// Write a complete scene from mesh files: each object resting on its most stable face (found
    /// by settling it in several orientations), side by side on the table, both views framed to
    /// them, the default gripper; then check it.
    New(NewArgs),
    /// Add reference grasps to a scene that has none: a lifting grasp and a failing one, found by
    /// trying candidate rectangles in physics (as `ceiling` does) and re-run as written.
    CeilingRefs(CeilingRefsArgs),
}

/// The flags of `scene new`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("size").args(["scale", "size_m"])))]
#[command(group(clap::ArgGroup::new("weight").args(["mass_kg", "density"])))]
pub struct NewArgs {
    /// A mesh file (OBJ or STL), in metres unless --scale or --size-m says otherwise; repeat for a
    /// scene of several objects. The scene references it relative to its own folder (not copied).
    #[arg(long, required = true, value_name = "FILE")]
    pub mesh: Vec<PathBuf>,
    /// File units to metres for every mesh (0.001 for millimetres).
    #[arg(long)]
    pub scale: Option<f64>,
    /// Scale every mesh so its longest side is this long, metres.
    #[arg(long, value_name = "M")]
    pub size_m: Option<f64>,
    /// Each object's mass, kg.
    #[arg(long, value_name = "KG")]
    pub mass_kg: Option<f64>,
    /// Density times each mesh's volume gives its mass, kg/m^3 (default 500).
    #[arg(long, value_name = "KG_M3")]
    pub density: Option<f64>,
    /// Friction coefficient of every object.
    #[arg(long, default_value_t = DEFAULT_FRICTION)]
    pub friction: f64,
    /// The scene's name (snake_case; default: the scene file's name).
    #[arg(long)]
    pub name: Option<String>,
    /// The gripper the scene names: a URDF, or a name in robots/ (default parallel_gripper).
    #[arg(long, value_name = "NAME|URDF", value_parser = super::parse_gripper)]
    pub gripper: Option<PathBuf>,
    /// The scene file to write (its folder is created; an existing file is not overwritten).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The flags of `scene ceiling-refs`.
#[derive(clap::Args)]
pub struct CeilingRefsArgs {
    /// The scene file; its reference grasps are added to it in place.
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,
    /// The most candidate rectangles tried.
    #[arg(long, default_value_t = 300)]
    pub candidates: usize,
    /// Seed of the candidate draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How the candidates become gripper poses.
    #[command(flatten)]
    pub projection: super::ProjectionArgs,
}

/// `simgrasp scene ...`.
pub fn run(args: SceneArgs) -> Result<()> {
    match args.command {
        SceneCommand::New(a) => new(a),
        SceneCommand::CeilingRefs(a) => refs(a),
    }
}

fn new(args: NewArgs) -> Result<()> {
    if args.out.exists() {
        return Err(simgrasp::Error::invalid(
            "out",
            format!(
                "{} exists: choose another file (it is not overwritten)",
                args.out.display()
            ),
        )
        .into());
    }
    let name = match &args.name {
        Some(n) => n.clone(),
        None => args
            .out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let size = MeshSize::from_flags(args.scale, args.size_m);
    let mass = MassSpec::from_flags(args.mass_kg, args.density);
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        simgrasp::util::fsutil::create_dir_all(dir)?;
    }
    let config = NewSceneConfig {
        name,
        objects: args
            .mesh
            .iter()
            .map(|m| NewObject {
                mesh: m.clone(),
                size,
                mass,
                friction: args.friction,
            })
            .collect(),
        gripper_urdf: match &args.gripper {
            Some(urdf) => urdf.clone(),
            None => simgrasp::gripper::resolve(super::DEFAULT_GRIPPER)?,
        },
        out: args.out.clone(),
    };
    let made = new_scene(&config)?;
    simgrasp::util::fsutil::write_atomic(&args.out, made.text.as_bytes())?;
    print_new_scene(&args.out, &made)
}

/// What `scene new` made, and the check of the file it wrote.
fn print_new_scene(
    out: &std::path::Path,
    made: &simgrasp::runs::authoring::NewScene,
) -> Result<()> {
    for o in &made.objects {
        println!(
            "{}: scale {}, {:.1} x {:.1} x {:.1} mm, {:.3} kg ({:.1} cm^3), rests with its centre of mass {:.1} mm up ({} orientations tried)",
            o.name,
            o.scale,
            o.extent_m[0] * 1000.0,
            o.extent_m[1] * 1000.0,
            o.extent_m[2] * 1000.0,
            o.mass_kg,
            o.volume_m3 * 1e6,
            o.com_height_m * 1000.0,
            o.orientations_tried
        );
    }
    for w in &made.warnings {
        println!("warning: {w}");
    }
    let check = simgrasp::runs::check::check_scene_file(out)
        .with_context(|| format!("checking the scene written to {}", out.display()))?;
    for w in &check.warnings {
        println!("warning {}: {w}", out.display());
    }
    let views: Vec<&str> = check.views.iter().map(|v| v.as_str()).collect();
    let file = out.display();
    println!(
        "wrote {file} (checked: views {}; {} warning(s)); next: simgrasp scene ceiling-refs {file} to add reference grasps, or simgrasp batch --scenes {file} ...",
        views.join(", "),
        check.warnings.len() + made.warnings.len(),
    );
    Ok(())
}

fn refs(args: CeilingRefsArgs) -> Result<()> {
    let projection = args.projection.config();
    let references = add_ceiling_references(&args.scene, args.candidates, args.seed, &projection)?;
    for r in &references {
        println!(
            "{}: expected {}, position {:?} m, rpy {:?} rad, opening {} m",
            r.name,
            r.expected.as_str(),
            r.position_m,
            r.rpy_rad,
            r.opening_m
        );
    }
    let file = args.scene.display();
    println!(
        "added {} reference grasps to {file} (run them: simgrasp trial --scene {file} --reference {})",
        references.len(),
        references[0].name
    );
    Ok(())
}
