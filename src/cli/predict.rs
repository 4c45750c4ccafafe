//! `simgrasp predict`: a `--model`'s rectangles for one RGB-D image (PNG and depth TIFF or PCD),
//! with the rectangles drawn and, for a map network, its four maps.

use super::learn::*;
use anyhow::Result;
use simgrasp::predict::learned::LoadedModel;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct PredictArgs {
    /// A checkpoint folder (made by `simgrasp train`) or a TorchScript file.
    #[arg(long, value_name = "CKPT_DIR|FILE")]
    pub model: PathBuf,
    /// The colour image (PNG).
    #[arg(long, value_name = "FILE")]
    pub rgb: PathBuf,
    /// The depth: a float32 TIFF in metres (pcdNNNNd.tiff, render's depth.tiff), a 16-bit PNG in
    /// millimetres (render's depth.png), or a Cornell point cloud (pcdNNNN.txt).
    #[arg(long, value_name = "FILE")]
    pub depth: PathBuf,
    #[command(flatten)]
    pub script: ScriptInputArgs,
    /// Where to draw the rectangles (PNG). Default: beside the colour image, STEM_pred.png.
    #[arg(long, value_name = "FILE")]
    pub overlay: Option<PathBuf>,
    /// For a map network: also draw its four maps here (PNG): the input crop with the five best
    /// rectangles, quality, angle and opening side by side (docs/grasp-maps.md).
    #[arg(long, value_name = "FILE")]
    pub maps: Option<PathBuf>,
    /// Where to run.
    #[arg(long, value_enum, default_value = "auto")]
    pub device: simgrasp::util::torch::DeviceRequest,
    /// Half precision: float16 on CUDA, bfloat16 on the CPU.
    #[arg(long)]
    pub half: bool,
}

fn read_depth(
    path: &Path,
    width: u32,
    height: u32,
) -> Result<simgrasp::perception::rgbd::DepthImage> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("tif" | "tiff") => simgrasp::perception::depth_tiff::read_depth_tiff(path)?,
        Some("txt" | "pcd") => simgrasp::cornell::read_pcd_depth(path, width, height)?,
        Some("png") => {
            let img = image::open(path)
                .map_err(|e| simgrasp::Error::Image {
                    path: path.to_path_buf(),
                    message: format!("not a readable PNG: {e}"),
                })?
                .to_luma16();
            let metres = img
                .pixels()
                .map(|p| {
                    if p[0] == 0 {
                        f32::NAN
                    } else {
                        f32::from(p[0]) / 1000.0
                    }
                })
                .collect();
            simgrasp::perception::rgbd::DepthImage::from_vec(img.width(), img.height(), metres)
                .expect("sizes agree")
        }
        _ => {
            return Err(simgrasp::Error::dataset(
                path,
                "unknown depth format: expected .tiff (float32 metres), .png (16-bit millimetres) or a Cornell point cloud .txt",
            )
            .into());
        }
    })
}

pub fn predict_command(args: PredictArgs) -> Result<()> {
    let loaded = LoadedModel::load(&args.script.spec(&args.model, args.device, args.half))?;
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
    let rgb = image::open(&args.rgb)
        .map_err(|e| simgrasp::Error::Image {
            path: args.rgb.clone(),
            message: format!("not a readable image: {e}"),
        })?
        .to_rgb8();
    let depth = read_depth(&args.depth, rgb.width(), rgb.height())?;
    if (depth.width(), depth.height()) != rgb.dimensions() {
        return Err(simgrasp::Error::SizeMismatch {
            rgb_path: args.rgb.clone(),
            rgb_width: rgb.width(),
            rgb_height: rgb.height(),
            depth_path: args.depth.clone(),
            depth_width: depth.width(),
            depth_height: depth.height(),
        }
        .into());
    }
    let rgbd = simgrasp::perception::rgbd::Rgbd {
        rgb,
        depth,
        depth_kind: simgrasp::perception::rgbd::DepthKind::CameraZ,
        camera: None,
    };
    let start = std::time::Instant::now();
    let grasps = predictor.predict(&rgbd)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    println!(
        "{} on {} ({ms:.1} ms)",
        predictor.name(),
        args.rgb.display()
    );
    println!("rank  x_px     y_px     angle_deg  opening_px  plate_px");
    for (i, g) in grasps.iter().enumerate() {
        println!(
            "{:>4}  {:>7.1}  {:>7.1}  {:>9.1}  {:>10.1}  {:>8.1}",
            i + 1,
            g.x_px,
            g.y_px,
            g.angle_rad.to_degrees(),
            g.opening_px,
            g.plate_px
        );
    }
    if grasps.is_empty() {
        println!("no rectangle");
    }
    let overlay_path = args.overlay.clone().unwrap_or_else(|| {
        let stem = args
            .rgb
            .file_stem()
            .map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
        args.rgb.with_file_name(format!("{stem}_pred.png"))
    });
    let picture = simgrasp::grasp::overlay::overlay(&rgbd.rgb, &[], &[], &grasps, 1);
    simgrasp::util::fsutil::write_png(&overlay_path, &picture)?;
    println!("overlay written to {}", overlay_path.display());
    if let Some(path) = &args.maps {
        let Some((maps, to_image, to_maps)) = loaded.maps(&rgbd)? else {
            return Err(simgrasp::Error::invalid(
                "--maps",
                format!(
                    "draws a map network's maps; {} returns rectangles",
                    args.model.display()
                ),
            )
            .into());
        };
        let best: Vec<simgrasp::Grasp5> = grasps.iter().take(5).map(to_maps).collect();
        let figure = simgrasp::predict::learned::maps::figure::maps_figure(
            &rgbd.rgb, to_image, &maps, &best,
        )?;
        simgrasp::util::fsutil::write_png(path, &figure)?;
        println!("maps written to {}", path.display());
    }
    Ok(())
}
