//! `simgrasp scene new` and `simgrasp scene ceiling-refs`: scenes for a user's own objects.

use anyhow::{Context, Result};
use simgrasp::runs::authoring::{
    MassSpec, MeshSize, NewObject, NewSceneConfig, add_ceiling_references, new_scene,
};
use simgrasp::runs::flags::{CeilingRefsFlags, NewSceneFlags, SceneCommand, SceneFlags};

/// `simgrasp scene ...`.
pub fn run(args: SceneFlags) -> Result<()> {
    match args.command {
        SceneCommand::New(a) => new(a),
        SceneCommand::CeilingRefs(a) => refs(a),
    }
}

fn new(args: NewSceneFlags) -> Result<()> {
    args.paths().check()?;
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
            None => simgrasp::gripper::resolve(simgrasp::gripper::DEFAULT_GRIPPER)?,
        },
        out: args.out.clone(),
    };
    let made = new_scene(&config)?;
    simgrasp::util::fsutil::write_new(&args.out, made.text.as_bytes())?;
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

fn refs(args: CeilingRefsFlags) -> Result<()> {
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
