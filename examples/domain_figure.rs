//! `docs/img/domain_randomisation.png`: eight draws of `synth`'s domain randomisation over a scene
//! library (lights, surfaces, room, camera and sensor noise as `synth` draws them for images
//! pcd0100-pcd0107 of seed 0), colour at half size, four to a row.
//!
//! ```sh
//! cargo run --release --example domain_figure -- scenes docs/img/domain_randomisation.png
//! ```

use image::{Rgb, RgbImage, imageops};
use simgrasp::perception::sensor::SensorModel;
use simgrasp::runs::synth::{
    DomainScene, Randomisation, draw_seed, randomised_domain, randomised_scene,
};
use simgrasp::scene::View;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (scenes, out) = match args.as_slice() {
        [_, scenes, out] => (scenes, out),
        _ => anyhow::bail!("usage: domain_figure SCENE_DIR OUT.png"),
    };
    let library: Vec<_> = simgrasp::scene::load_scene_dir(std::path::Path::new(scenes))?
        .iter()
        .map(|s| s.with_view(View::Top))
        .collect::<Result<_, _>>()?;
    let randomisation = Randomisation::default();
    let (columns, rows) = (4u32, 2u32);
    let (w, h) = (320u32, 240u32);
    let mut sheet = RgbImage::from_pixel(columns * w, rows * h, Rgb([255, 255, 255]));
    for i in 0..columns * rows {
        let seed = draw_seed(0, 100 + i, 0);
        let (_, scene) = randomised_scene(&library, seed)?;
        let DomainScene {
            scene,
            sensor,
            domain: drawn,
        } = randomised_domain(scene, &SensorModel::kinect_v1(), Some(&randomisation), seed)?;
        let image = sensor.apply(
            &simgrasp::sim::capture::render_settled(&scene)?,
            simgrasp::runs::synth::sensor_seed(seed),
        )?;
        let small = imageops::resize(&image.rgb, w, h, imageops::FilterType::Triangle);
        imageops::overlay(
            &mut sheet,
            &small,
            i64::from((i % columns) * w),
            i64::from((i / columns) * h),
        );
        if let Some(d) = drawn {
            println!(
                "pcd{:04}: {} ({}), {:.2} m up, tilted {:.0} degrees",
                100 + i,
                scene.scene.name,
                d.camera,
                d.camera_height_m,
                d.camera_tilt_deg
            );
        }
    }
    sheet.save(out)?;
    println!("{out}");
    Ok(())
}
