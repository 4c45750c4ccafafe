//! Generated objects (`simgrasp objects`): hundreds of watertight, outward-facing OBJ meshes of
//! sixteen kinds in four families, each with a metadata file, drawn from a seed.
//!
//! Object `i` of a library (0-based) draws everything from its own stream of the seed: its kind
//! (uniform over the kinds asked for), whether it is **wide** (10%, for kinds that come wide: its
//! width across is 1.1-1.6 x the gripper's widest opening, so it is graspable only by a wall, a rim
//! or an edge), else its width across at 0.25-0.85 x the opening (cups and mugs from 0.5, bowls
//! from 0.6, bottles from 0.4, vases from 0.35; a hammer's handle 22-32 mm, a bar 20-40 mm); its shape (see `kinds.rs`); its density (uniform 300-800 kg/m^3; mass = density x
//! the mesh's volume) and friction (uniform 0.4-0.9). The same seed gives the same bytes.
//!
//! **Difficulty**, a figure of the shape alone: over 36 horizontal closing directions (every 5
//! degrees of a half turn), the fraction in which a parallel gripper, its pads [`PAD_WIDTH_M`]
//! wide, closing over the top [`GRASP_BAND_M`] of the object (where a top-down grasp's fingers
//! reach), finds a place along the object where what lies between its pads fits inside the widest
//! opening less 1 cm of clearance: `graspable_fraction`; `difficulty` is 1 - that. 0 for a narrow
//! cylinder; a long bar is graspable across its width, not along its length; a box wider than the
//! gripper both ways only diagonally, across a corner; 1 for a wide bowl or cup (the ceiling,
//! `simgrasp ceiling`, measures what a rim or wall pinch can still lift in physics).
//!
//! Files, for object `NNNN_KIND`: `NNNN_KIND.obj` (metres, Z up, resting on z = 0, its base
//! centred on the origin) and `NNNN_KIND.json` ([`ObjectMeta`]); `library.json` lists the settings
//! and the objects.

mod build;
mod kinds;
pub mod mesh;
mod obj_lines;
pub mod urdf_text;

pub use build::{check_closed, volume_m3};
pub use kinds::{Family, Kind};

use crate::objects::mesh::TriangleMesh;
use crate::util::error::{Error, Result};
use crate::util::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The top of an object over which [`ObjectMeta::graspable_fraction`] measures its width, m (the
/// default gripper's fingers reach 0.7 x their 60 mm below the top).
pub const GRASP_BAND_M: f64 = 0.042;
/// The width of the pads [`ObjectMeta::graspable_fraction`] closes, m (the default gripper's).
pub const PAD_WIDTH_M: f64 = 0.03;
/// The most objects a library holds.
pub const MAX_OBJECTS: usize = 100_000;
/// The widest gripper opening a library is sized for, metres: sizes scale with the opening, and a
/// 10 m gripper would ask for 10 m objects on a 20 m table that take minutes to build and weigh.
pub const MAX_LIBRARY_OPENING_M: f64 = 0.5;

/// The settings of a library (`library.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LibraryConfig {
    /// Objects to make.
    pub count: usize,
    /// The seed.
    pub seed: u64,
    /// The kinds drawn from.
    pub kinds: Vec<Kind>,
    /// The gripper's widest opening the sizes are drawn against, m.
    pub max_opening_m: f64,
}

/// One generated object (its `.json` file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectMeta {
    /// `NNNN_KIND`, the stem of its files.
    pub name: String,
    /// Its mesh file, beside this one.
    pub mesh: String,
    /// What it is.
    pub kind: Kind,
    /// Its kind's family.
    pub family: Family,
    /// Its position in the library.
    pub index: usize,
    /// Whether it has a cavity (a cup's, a bowl's).
    pub hollow: bool,
    /// Whether it is wider than the gripper opens (graspable only by a wall, rim or edge).
    pub wide: bool,
    /// The width across it that its size was drawn for, m.
    pub across_m: f64,
    /// Its bounding box, m.
    pub size_m: [f64; 3],
    /// The volume its mesh bounds, m^3.
    pub volume_m3: f64,
    /// Its density, kg/m^3.
    pub density_kg_m3: f64,
    /// Its mass, kg.
    pub mass_kg: f64,
    /// Its friction coefficient.
    pub friction: f64,
    /// The fraction of closing directions its top fits across the gripper (module docs).
    pub graspable_fraction: f64,
    /// 1 - `graspable_fraction`.
    pub difficulty: f64,
    /// Triangles in its mesh.
    pub triangles: usize,
}

/// A made object: its metadata and mesh.
pub struct GeneratedObject {
    /// What was written to its `.json`.
    pub meta: ObjectMeta,
    /// What was written to its `.obj`.
    pub mesh: TriangleMesh,
}

/// Draws object `index` of a library (see the module docs).
pub fn generate_object(config: &LibraryConfig, index: usize) -> Result<GeneratedObject> {
    if config.kinds.is_empty() {
        return Err(Error::invalid("kinds", "give at least one kind"));
    }
    let mut rng = crate::util::rng::substream(
        config.seed ^ crate::util::rng::tags::GENERATED_OBJECTS,
        &[index as u64 + 1],
    );
    let kind = config.kinds[rng.below(config.kinds.len() as u64) as usize];
    let wide = kind.can_be_wide() && rng.unit_f64() < 0.1;
    let open = config.max_opening_m;
    let across = match kind {
        Kind::Hammer => uniform(&mut rng, 0.022, 0.032),
        Kind::Bar => uniform(&mut rng, 0.02, 0.04),
        _ if wide => open * uniform(&mut rng, 1.1, 1.6),
        _ => {
            let (lo, hi) = kind.across_fraction();
            open * uniform(&mut rng, lo, hi)
        }
    };
    let drawn = kinds::draw(kind, across, &mut rng);
    let density = uniform(&mut rng, 300.0, 800.0);
    let friction = uniform(&mut rng, 0.4, 0.9);
    let mesh = drawn.mesh.finish();
    if let Some(why) = check_closed(&mesh) {
        return Err(Error::invalid(
            "objects",
            format!(
                "object {index} ({}) came out open: {why} (a generator bug: please report it with the seed)",
                kind.as_str()
            ),
        ));
    }
    let volume = volume_m3(&mesh);
    let (lo, hi) = bounds(&mesh);
    let graspable = graspable_fraction(&mesh, open);
    let name = format!("{index:04}_{}", kind.as_str());
    let round = |v: f64, digits: i32| (v * 10f64.powi(digits)).round() / 10f64.powi(digits);
    let meta = ObjectMeta {
        mesh: format!("{name}.obj"),
        name,
        kind,
        family: kind.family(),
        index,
        hollow: drawn.hollow,
        wide,
        across_m: round(across, 6),
        size_m: [0, 1, 2].map(|k| round(hi[k] - lo[k], 6)),
        volume_m3: volume,
        density_kg_m3: round(density, 3),
        mass_kg: round(density * volume, 6),
        friction: round(friction, 3),
        graspable_fraction: graspable,
        difficulty: 1.0 - graspable,
        triangles: mesh.triangles.len(),
    };
    Ok(GeneratedObject { meta, mesh })
}

/// A uniform draw in `[lo, hi)`.
fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.unit_f64()
}

fn bounds(mesh: &TriangleMesh) -> ([f64; 3], [f64; 3]) {
    build::bounds(&mesh.vertices)
}

/// Points on the surface of `mesh` at most `spacing_m` apart along each triangle's edges (its
/// vertices and a barycentric grid over each triangle), those at `min_z_m` or above. A triangle
/// whose vertices all lie more than a nanometre below `min_z_m` is skipped without sampling (no
/// point of its grid could reach the height), so only the band's triangles cost anything.
fn surface_points_above(mesh: &TriangleMesh, spacing_m: f64, min_z_m: f64) -> Vec<[f64; 3]> {
    let mut points: Vec<[f64; 3]> = mesh
        .vertices
        .iter()
        .copied()
        .filter(|v| v[2] >= min_z_m)
        .collect();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| nalgebra::Vector3::from(mesh.vertices[i as usize]));
        if a.z.max(b.z).max(c.z) < min_z_m - 1e-9 {
            continue;
        }
        let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
        let n = (longest / spacing_m).ceil().max(1.0) as usize;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let p = a + (b - a) * u + (c - a) * v;
                if p.z >= min_z_m {
                    points.push([p.x, p.y, p.z]);
                }
            }
        }
    }
    points
}

/// The fraction of 36 horizontal closing directions (every 5 degrees of a half turn) in which a
/// parallel gripper with pads [`PAD_WIDTH_M`] wide, closing over the top [`GRASP_BAND_M`] of the
/// mesh, finds some place where the material between its pads is at most `max_opening_m` less
/// 1 cm across (module docs). The surface is sampled every 2 mm.
pub fn graspable_fraction(mesh: &TriangleMesh, max_opening_m: f64) -> f64 {
    let fits = graspable_directions(mesh, max_opening_m);
    fits.iter().filter(|&&f| f).count() as f64 / fits.len() as f64
}

/// For each of the 36 closing directions of [`graspable_fraction`] (direction k closes along
/// k x 5 degrees from X), whether the gripper finds a place to close there.
pub fn graspable_directions(mesh: &TriangleMesh, max_opening_m: f64) -> [bool; 36] {
    let top = bounds(mesh).1[2];
    let band = surface_points_above(mesh, 0.002, top - GRASP_BAND_M);
    std::array::from_fn(|k| {
        let a = std::f64::consts::PI * k as f64 / 36.0;
        let (c, s) = (a.cos(), a.sin());
        // Along the closing direction (u) and across it (v, where the pads sit).
        let uv: Vec<(f64, f64)> = band
            .iter()
            .map(|p| (p[0] * c + p[1] * s, -p[0] * s + p[1] * c))
            .collect();
        let (v_lo, v_hi) = uv
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            });
        // Pad positions every 5 mm whose whole width lies on the object (or the one centre
        // position, for an object narrower than a pad): the pads at `from` hold the points with
        // from <= v <= from + pad width, and fit when those points' extent along u (empty: none)
        // leaves 1 cm of the opening.
        let span = v_hi - v_lo;
        let steps = ((span - PAD_WIDTH_M).max(0.0) / 0.005).floor() as usize;
        let from = |step: usize| {
            if span <= PAD_WIDTH_M {
                v_lo
            } else {
                v_lo + 0.005 * step as f64
            }
        };
        // Each point lands in the few positions whose window holds it (the division finds them
        // to within one step of rounding; the comparison decides), instead of a sort per
        // direction: the band holds up to a few hundred thousand points.
        let mut extent = vec![(f64::INFINITY, f64::NEG_INFINITY); steps + 1];
        for &(u, v) in &uv {
            // (Truncation, not floor and ceil: those are library calls on baseline x86-64; it
            // only widens the range when negative, and the range is clamped at 0.)
            let first = (((v - v_lo - PAD_WIDTH_M) / 0.005) as i64 - 1).max(0) as usize;
            let last = ((((v - v_lo) / 0.005) as i64 + 1).max(0) as usize).min(steps);
            for (step, e) in extent.iter_mut().enumerate().take(last + 1).skip(first) {
                let f = from(step);
                if f <= v && v <= f + PAD_WIDTH_M {
                    *e = (e.0.min(u), e.1.max(u));
                }
            }
        }
        extent
            .iter()
            .any(|&(lo, hi)| hi - lo <= max_opening_m - 0.01)
    })
}

/// What [`generate_library`] wrote.
pub struct Library {
    /// The objects, by index.
    pub objects: Vec<ObjectMeta>,
    /// Their mesh files.
    pub meshes: Vec<PathBuf>,
}

impl Library {
    /// A Markdown table of the objects by kind: how many, how many wider than the gripper
    /// opens, their mean difficulty.
    pub fn kind_table(&self) -> String {
        let mut by_kind: std::collections::BTreeMap<&str, (usize, usize, f64)> = Default::default();
        for o in &self.objects {
            let entry = by_kind.entry(o.kind.as_str()).or_default();
            entry.0 += 1;
            entry.1 += usize::from(o.wide);
            entry.2 += o.difficulty;
        }
        let mut table =
            String::from("| kind | objects | wide | mean difficulty |\n|---|---|---|---|\n");
        for (kind, (n, wide, difficulty)) in &by_kind {
            table += &format!(
                "| {kind} | {n} | {wide} | {:.2} |\n",
                difficulty / *n as f64
            );
        }
        table
    }
}

/// Writes a library into `out` (see the module docs); objects are made in parallel, the same
/// bytes for any thread count. A folder holding a library of other settings is refused.
pub fn generate_library(out: &Path, config: &LibraryConfig) -> Result<Library> {
    use rayon::prelude::*;
    if config.count == 0 || config.count > MAX_OBJECTS {
        return Err(Error::invalid(
            "count",
            format!("must be 1 to {MAX_OBJECTS}"),
        ));
    }
    let open = config.max_opening_m;
    if !(open.is_finite() && open > 0.0 && open <= MAX_LIBRARY_OPENING_M) {
        return Err(Error::invalid(
            "--gripper",
            format!(
                "the gripper opens {open} m; objects are sized for grippers opening up to {MAX_LIBRARY_OPENING_M} m (table-top objects: the field's grippers open 0.08 to 0.14 m)"
            ),
        ));
    }
    // One run at a time writes a library: a second into the same folder is refused at once.
    crate::util::fsutil::create_dir_all(out)?;
    let _lock = crate::util::lock::WriteLock::take(out)?;
    let index_path = out.join("library.json");
    if index_path.is_file() {
        let text = std::fs::read_to_string(&index_path).map_err(|e| Error::io(&index_path, e))?;
        let old: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::dataset(&index_path, format!("not a library index: {e}")))?;
        let same = serde_json::to_value(config)
            .ok()
            .is_some_and(|now| old.get("settings") == Some(&now));
        if !same {
            return Err(Error::dataset(
                &index_path,
                "holds a library made with other settings (count, seed, kinds or gripper): choose another --out",
            ));
        }
    }
    let made: Vec<(ObjectMeta, PathBuf)> = (0..config.count)
        .into_par_iter()
        .map(|index| {
            let object = generate_object(config, index)?;
            let mesh_path = out.join(&object.meta.mesh);
            let comment = format!(
                "simgrasp objects: {} (object {index} of seed {}), metres, Z up",
                object.meta.kind.as_str(),
                config.seed
            );
            crate::util::fsutil::write_atomic(
                &mesh_path,
                build::obj_text(&object.mesh, &comment).as_bytes(),
            )?;
            crate::util::fsutil::write_json(
                &out.join(format!("{}.json", object.meta.name)),
                &object.meta,
            )?;
            Ok((object.meta, mesh_path))
        })
        .collect::<Result<_>>()?;
    let (objects, meshes): (Vec<ObjectMeta>, Vec<PathBuf>) = made.into_iter().unzip();
    let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
    crate::util::fsutil::write_json(
        &index_path,
        &serde_json::json!({ "settings": config, "objects": names }),
    )?;
    Ok(Library { objects, meshes })
}

/// Reads a library's objects from its folder (`library.json` and each object's `.json`).
pub fn read_library(dir: &Path) -> Result<Vec<ObjectMeta>> {
    let index_path = dir.join("library.json");
    let text = std::fs::read_to_string(&index_path).map_err(|e| Error::io(&index_path, e))?;
    let index: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::dataset(&index_path, format!("not a library index: {e}")))?;
    let names = index["objects"]
        .as_array()
        .ok_or_else(|| Error::dataset(&index_path, "has no `objects` list: not a library index"))?;
    names
        .iter()
        .map(|name| {
            let name = name
                .as_str()
                .ok_or_else(|| Error::dataset(&index_path, "an object name is not a string"))?;
            let path = dir.join(format!("{name}.json"));
            let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
            serde_json::from_str(&text)
                .map_err(|e| Error::dataset(&path, format!("not an object's metadata: {e}")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct reading of [`graspable_directions`]' rule: per direction, the band's points
    /// sorted across the closing direction, and each pad position's points found in the sorted
    /// list (what the function did before it binned the points).
    fn by_sorting(mesh: &TriangleMesh, max_opening_m: f64) -> [bool; 36] {
        let top = bounds(mesh).1[2];
        let band = surface_points_above(mesh, 0.002, top - GRASP_BAND_M);
        std::array::from_fn(|k| {
            let a = std::f64::consts::PI * k as f64 / 36.0;
            let (c, s) = (a.cos(), a.sin());
            let mut uv: Vec<(f64, f64)> = band
                .iter()
                .map(|p| (p[0] * c + p[1] * s, -p[0] * s + p[1] * c))
                .collect();
            uv.sort_by(|x, y| x.1.total_cmp(&y.1));
            let (v_lo, v_hi) = (uv[0].1, uv[uv.len() - 1].1);
            let span = v_hi - v_lo;
            let steps = ((span - PAD_WIDTH_M).max(0.0) / 0.005).floor() as usize;
            (0..=steps).any(|step| {
                let from = if span <= PAD_WIDTH_M {
                    v_lo
                } else {
                    v_lo + 0.005 * step as f64
                };
                let first = uv.partition_point(|p| p.1 < from);
                let (lo, hi) = uv[first..]
                    .iter()
                    .take_while(|p| p.1 <= from + PAD_WIDTH_M)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.0), hi.max(p.0))
                    });
                hi - lo <= max_opening_m - 0.01
            })
        })
    }

    #[test]
    fn binned_pad_positions_agree_with_sorting_on_every_kind() {
        let config = LibraryConfig {
            count: 16,
            seed: 7,
            kinds: Kind::ALL.to_vec(),
            max_opening_m: 0.10,
        };
        for index in 0..config.count {
            let object = generate_object(&config, index).unwrap();
            // A narrow gripper for every other object, so both outcomes occur.
            let opening = if index % 2 == 0 { 0.10 } else { 0.06 };
            assert_eq!(
                graspable_directions(&object.mesh, opening),
                by_sorting(&object.mesh, opening),
                "object {index} ({:?}), opening {opening} m",
                object.meta.kind
            );
        }
    }

    #[test]
    fn a_box_fits_across_its_short_side_only() {
        // 120 x 60 x 40 mm under a 100 mm gripper (90 mm usable): closing along Y (direction
        // 18) the pads see 60 mm of box at every position; closing along X (direction 0), 120 mm.
        let mesh = build::cuboid([0.12, 0.06, 0.04], [0.0, 0.0, 0.02]).finish();
        let fits = graspable_directions(&mesh, 0.10);
        assert!(fits[18] && !fits[0], "{fits:?}");
        assert_eq!(fits, by_sorting(&mesh, 0.10));
        // Under a 130 mm gripper both fit.
        let wide = graspable_directions(&mesh, 0.13);
        assert!(wide[18] && wide[0], "{wide:?}");
    }
}
