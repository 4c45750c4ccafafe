//! `simgrasp predict`: a `--model`'s rectangles for one RGB-D image (PNG and depth TIFF or PCD),
//! with the rectangles drawn and, for a map network, its four maps.

use anyhow::Result;
use simgrasp::predict::learned::LoadedModel;
use simgrasp::runs::flags::PredictFlags;

/// `simgrasp predict`.
pub fn predict_command(args: PredictFlags) -> Result<()> {
    args.paths().check()?;
    let loaded = LoadedModel::load(&args.model_flags.spec(&args.model, args.device, args.half))?;
    let predictor = loaded.predictor();
    if args.maps.is_some()
        && let LoadedModel::Network(n) = &loaded
        && !n.meta().model.arch.is_map()
    {
        return Err(simgrasp::Error::invalid(
            "--maps",
            format!(
                "draws a map network's maps; {} is a rectangle regressor ({})",
                args.model.display(),
                n.meta().model.label()
            ),
        )
        .into());
    }
    let rgbd = simgrasp::cornell::read_rgbd(&args.rgb, &args.depth)?;
    let start = std::time::Instant::now();
    let grasps = predictor.predict(&rgbd)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    println!(
        "{} on {} ({ms:.1} ms)",
        predictor.name(),
        args.rgb.display()
    );
    print!("{}", simgrasp::Grasp5::table(&grasps));
    let overlay_path = args.overlay_path();
    let picture = simgrasp::grasp::overlay::overlay(&rgbd.rgb, &[], &[], &grasps, 1);
    simgrasp::util::fsutil::write_png(&overlay_path, &picture)?;
    println!("overlay written to {}", overlay_path.display());
    if let Some(path) = &args.maps {
        let Some(figure) = loaded.maps_figure(&rgbd, &grasps)? else {
            let model = args.model.display();
            let why = format!("draws a map network's maps; {model} returns rectangles");
            return Err(simgrasp::Error::invalid("--maps", why).into());
        };
        simgrasp::util::fsutil::write_png(path, &figure)?;
        println!("maps written to {}", path.display());
    }
    Ok(())
}
