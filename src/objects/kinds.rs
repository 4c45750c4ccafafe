//! The kinds of generated object and how each one's shape is drawn from a seed: solids of
//! revolution, extruded polygons, superquadrics and compounds (a handle on a body). Every shape
//! rests on z = 0 in a stable pose, its base centred on the origin, metres.

use super::build::{MeshBuilder, cuboid, extrude, revolve, superquadric, tube};
use crate::util::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// The families of [`Kind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Solids of revolution from random profiles.
    Revolution,
    /// Random polygons extruded.
    Extrusion,
    /// Superquadrics, tapered or bulged.
    Superquadric,
    /// A handle on a body.
    Compound,
}

/// What a generated object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// A body, a shoulder and a neck; solid or hollow.
    Bottle,
    /// A tapered open cup (hollow).
    Cup,
    /// A wavy profile; solid or hollow.
    Vase,
    /// A wide, low open bowl (hollow).
    Bowl,
    /// A rectangular block.
    Block,
    /// A long narrow bar.
    Bar,
    /// An L-shaped prism.
    LShape,
    /// A T-shaped prism.
    TShape,
    /// A thin plate lying flat.
    Plate,
    /// A random star-shaped polygon extruded.
    Polygon,
    /// An egg lying on its side.
    Egg,
    /// A pear standing up.
    Pear,
    /// A box with rounded edges.
    RoundedBox,
    /// A cup with a handle.
    Mug,
    /// A handle with a head, lying down.
    Hammer,
    /// A bottle with a trigger head.
    SprayBottle,
}

impl Kind {
    /// Every kind, in a fixed order (the order draws pick from).
    pub const ALL: [Kind; 16] = [
        Kind::Bottle,
        Kind::Cup,
        Kind::Vase,
        Kind::Bowl,
        Kind::Block,
        Kind::Bar,
        Kind::LShape,
        Kind::TShape,
        Kind::Plate,
        Kind::Polygon,
        Kind::Egg,
        Kind::Pear,
        Kind::RoundedBox,
        Kind::Mug,
        Kind::Hammer,
        Kind::SprayBottle,
    ];

    /// The kinds a name gives: a kind (`l-shape`), or every kind of a family (`revolution`,
    /// `extrusion`, `superquadric`, `compound`); the error lists the names.
    pub fn parse_list(text: &str) -> std::result::Result<Vec<Kind>, String> {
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

    /// Its family.
    pub fn family(self) -> Family {
        match self {
            Kind::Bottle | Kind::Cup | Kind::Vase | Kind::Bowl => Family::Revolution,
            Kind::Block | Kind::Bar | Kind::LShape | Kind::TShape | Kind::Plate | Kind::Polygon => {
                Family::Extrusion
            }
            Kind::Egg | Kind::Pear | Kind::RoundedBox => Family::Superquadric,
            Kind::Mug | Kind::Hammer | Kind::SprayBottle => Family::Compound,
        }
    }

    /// Its name on the command line and in files (`l-shape`).
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Bottle => "bottle",
            Kind::Cup => "cup",
            Kind::Vase => "vase",
            Kind::Bowl => "bowl",
            Kind::Block => "block",
            Kind::Bar => "bar",
            Kind::LShape => "l-shape",
            Kind::TShape => "t-shape",
            Kind::Plate => "plate",
            Kind::Polygon => "polygon",
            Kind::Egg => "egg",
            Kind::Pear => "pear",
            Kind::RoundedBox => "rounded-box",
            Kind::Mug => "mug",
            Kind::Hammer => "hammer",
            Kind::SprayBottle => "spray-bottle",
        }
    }

    /// The range of its width across, as fractions of the gripper's widest opening, when it is
    /// not wide (containers are not made smaller than a hand would use: a 25 mm bowl is a lid).
    pub fn across_fraction(self) -> (f64, f64) {
        match self {
            Kind::Cup | Kind::Mug => (0.5, 0.85),
            Kind::Bowl => (0.6, 0.85),
            Kind::Bottle | Kind::SprayBottle => (0.4, 0.85),
            Kind::Vase => (0.35, 0.85),
            _ => (0.25, 0.85),
        }
    }

    /// Whether the kind comes in a size wider than the gripper opens (a hammer's handle and a
    /// bar's width are what is grasped; a wide one would be another kind).
    pub fn can_be_wide(self) -> bool {
        !matches!(self, Kind::Hammer | Kind::Bar)
    }
}

/// A drawn shape: its mesh, whether it is hollow, and the width across it that a grasp closes on,
/// m.
pub struct Drawn {
    /// The closed parts.
    pub mesh: MeshBuilder,
    /// Whether it has a cavity open to the outside (a cup's, a bowl's).
    pub hollow: bool,
}

/// A shape without a cavity.
fn solid(mesh: MeshBuilder) -> Drawn {
    Drawn {
        mesh,
        hollow: false,
    }
}

/// A solid profile: from the axis at z = 0 along `outer` and back to the axis at its top.
fn solid_profile(outer: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let top = outer.last().expect("a profile").1;
    let mut profile = vec![(0.0, 0.0)];
    profile.extend_from_slice(outer);
    profile.push((0.0, top));
    profile
}

/// A uniform draw in `[lo, hi)`.
fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.unit_f64()
}

/// A hollow profile: the outer one `outer` (points (r, z) from z = 0 up to the rim, r > 0), then
/// the same wall moved inward by `wall` (radially) down to a floor `floor` thick. The inner wall
/// is the outer one translated, so the two never cross.
fn hollow_profile(outer: &[(f64, f64)], wall: f64, floor: f64) -> Vec<(f64, f64)> {
    let mut profile = vec![(0.0, 0.0)];
    profile.extend_from_slice(outer);
    for &(r, z) in outer.iter().rev() {
        if z <= floor {
            break;
        }
        profile.push((r - wall, z));
    }
    // The outer radius at the floor's height, interpolated.
    let at_floor = outer
        .windows(2)
        .find(|w| w[0].1 <= floor && floor <= w[1].1)
        .map_or(outer[0].0, |w| {
            let t = (floor - w[0].1) / (w[1].1 - w[0].1).max(1e-12);
            w[0].0 + t * (w[1].0 - w[0].0)
        });
    profile.push((at_floor - wall, floor));
    profile.push((0.0, floor));
    profile
}

/// Draws a shape of `kind` whose width across (what a grasp closes on) is `across` m.
pub fn draw(kind: Kind, across: f64, rng: &mut SplitMix64) -> Drawn {
    match kind {
        Kind::Bottle | Kind::Cup | Kind::Mug | Kind::Vase | Kind::Bowl => {
            draw_revolved(kind, across, rng)
        }
        Kind::Block | Kind::Bar | Kind::Plate | Kind::LShape | Kind::TShape | Kind::Polygon => {
            draw_extruded(kind, across, rng)
        }
        Kind::Egg | Kind::Pear | Kind::RoundedBox => draw_superquadric(kind, across, rng),
        Kind::Hammer | Kind::SprayBottle => draw_compound(kind, across, rng),
    }
}

/// A bottle of radius `r` m: a body, a shoulder and a neck, solid or hollow (half of them).
fn draw_bottle(r: f64, rng: &mut SplitMix64) -> Drawn {
    let h = uniform(rng, 0.12, 0.24);
    let shoulder = h * uniform(rng, 0.55, 0.7);
    let neck_z = shoulder + h * uniform(rng, 0.1, 0.15);
    let neck_r = (r * uniform(rng, 0.3, 0.45)).max(0.008);
    let hollow = rng.unit_f64() < 0.5;
    let outer = [(r, 0.0), (r, shoulder), (neck_r, neck_z), (neck_r, h)];
    let profile = if hollow {
        // The shoulder offset straight down keeps the inner wall inside the outer one.
        let wall = 0.0025;
        vec![
            (0.0, 0.0),
            (r, 0.0),
            (r, shoulder),
            (neck_r, neck_z),
            (neck_r, h),
            (neck_r - wall, h),
            (neck_r - wall, neck_z - wall),
            (r - wall, shoulder - wall),
            (r - wall, 0.004),
            (0.0, 0.004),
        ]
    } else {
        solid_profile(&outer)
    };
    Drawn {
        mesh: revolve(&profile, super::build::SEGMENTS),
        hollow,
    }
}

/// A solid of revolution (a mug with its handle) of `kind`, `across` m wide (see [`draw`]).
fn draw_revolved(kind: Kind, across: f64, rng: &mut SplitMix64) -> Drawn {
    let r = across / 2.0;
    match kind {
        Kind::Bottle => draw_bottle(r, rng),
        Kind::Cup | Kind::Mug => {
            let h = uniform(rng, 0.07, 0.12);
            let bottom = r * uniform(rng, 0.75, 1.0);
            let wall = uniform(rng, 0.003, 0.004);
            let floor = uniform(rng, 0.004, 0.008);
            let profile = hollow_profile(&[(bottom, 0.0), (r, h)], wall, floor);
            let mut mesh = revolve(&profile, super::build::SEGMENTS);
            if kind == Kind::Mug {
                mesh.append(mug_handle(bottom, r, h, wall, rng));
            }
            Drawn { mesh, hollow: true }
        }
        Kind::Vase => {
            let h = uniform(rng, 0.1, 0.22);
            let phase = uniform(rng, 0.0, std::f64::consts::TAU);
            let waves = uniform(rng, 0.6, 1.6);
            let outer: Vec<(f64, f64)> = (0..=8)
                .map(|k| {
                    let z = h * k as f64 / 8.0;
                    let s = 0.5 + 0.5 * (phase + waves * std::f64::consts::TAU * z / h).sin();
                    (r * (0.65 + 0.35 * s), z)
                })
                .collect();
            let hollow = rng.unit_f64() < 0.5;
            let profile = if hollow {
                let min_r = outer.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
                hollow_profile(&outer, (0.4 * min_r).min(0.003), 0.006)
            } else {
                solid_profile(&outer)
            };
            Drawn {
                mesh: revolve(&profile, super::build::SEGMENTS),
                hollow,
            }
        }
        Kind::Bowl => {
            let h = r * uniform(rng, 0.45, 0.75);
            let bottom = r * uniform(rng, 0.35, 0.5);
            let outer: Vec<(f64, f64)> = (0..=6)
                .map(|k| {
                    let t = k as f64 / 6.0;
                    (bottom + (r - bottom) * t.sqrt(), h * t)
                })
                .collect();
            let wall = uniform(rng, 0.003, 0.005);
            Drawn {
                mesh: revolve(&hollow_profile(&outer, wall, 0.005), super::build::SEGMENTS),
                hollow: true,
            }
        }
        _ => unreachable!("{kind:?} is drawn elsewhere"),
    }
}

/// An extruded outline of `kind`, `across` m wide (see [`draw`]).
fn draw_extruded(kind: Kind, across: f64, rng: &mut SplitMix64) -> Drawn {
    let r = across / 2.0;
    match kind {
        Kind::Block => {
            let long = across * uniform(rng, 1.0, 1.6);
            let h = uniform(rng, 0.03, 0.1);
            solid(cuboid([long, across, h], [0.0, 0.0, h / 2.0]))
        }
        Kind::Bar => {
            let long = uniform(rng, 0.12, 0.22);
            let h = uniform(rng, 0.015, 0.03);
            solid(cuboid([long, across, h], [0.0, 0.0, h / 2.0]))
        }
        Kind::Plate => {
            let long = across * uniform(rng, 1.0, 1.8);
            let h = uniform(rng, 0.006, 0.012);
            solid(cuboid([long, across, h], [0.0, 0.0, h / 2.0]))
        }
        Kind::LShape | Kind::TShape => {
            // Arms `across` wide; the long side 2-3 arm widths (at most 20 cm).
            let a = across;
            let long = (a * uniform(rng, 2.0, 3.0)).min(0.2).max(1.6 * a);
            let other = (a * uniform(rng, 1.6, 2.5)).min(0.2).max(1.6 * a);
            let h = uniform(rng, 0.02, 0.05);
            let polygon: Vec<[f64; 2]> = if kind == Kind::LShape {
                vec![
                    [0.0, 0.0],
                    [long, 0.0],
                    [long, a],
                    [a, a],
                    [a, other],
                    [0.0, other],
                ]
            } else {
                let half = long / 2.0;
                vec![
                    [-a / 2.0, 0.0],
                    [a / 2.0, 0.0],
                    [a / 2.0, other - a],
                    [half, other - a],
                    [half, other],
                    [-half, other],
                    [-half, other - a],
                    [-a / 2.0, other - a],
                ]
            };
            let mut mesh = extrude(&polygon, h);
            centre_xy(&mut mesh, &polygon);
            solid(mesh)
        }
        Kind::Polygon => {
            let n = 5 + rng.below(5) as usize;
            let start = uniform(rng, 0.0, std::f64::consts::TAU);
            let polygon: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    // Angles spread round the circle with jitter: a star-shaped, simple polygon.
                    let a = start
                        + std::f64::consts::TAU * (k as f64 + 0.35 * rng.unit_f64()) / n as f64;
                    let radius = r * uniform(rng, 0.75, 1.15);
                    [radius * a.cos(), radius * a.sin()]
                })
                .collect();
            let h = uniform(rng, 0.025, 0.08);
            let mut mesh = extrude(&polygon, h);
            centre_xy(&mut mesh, &polygon);
            solid(mesh)
        }
        _ => unreachable!("{kind:?} is drawn elsewhere"),
    }
}

/// A superquadric or rounded solid of `kind`, `across` m wide (see [`draw`]).
fn draw_superquadric(kind: Kind, across: f64, rng: &mut SplitMix64) -> Drawn {
    let r = across / 2.0;
    match kind {
        Kind::Egg => {
            let long = r * uniform(rng, 1.25, 1.6);
            let taper = uniform(rng, 0.1, 0.25);
            let a = [long, r, r * uniform(rng, 0.92, 1.0)];
            let mut mesh = superquadric(a, 1.0, 1.0, 16, |[x, y, z]| {
                let s = 1.0 - taper * x / long;
                [x, y * s, z * s]
            });
            rest_on_table(&mut mesh);
            solid(mesh)
        }
        Kind::Pear => {
            let tall = r * uniform(rng, 1.3, 1.8);
            let narrowing = uniform(rng, 0.3, 0.5);
            let mut mesh = superquadric([r, r, tall], 0.8, 1.0, 16, |[x, y, z]| {
                let t = ((z / tall + 1.0) / 2.0).clamp(0.0, 1.0);
                let s = 1.0 - narrowing * t.powf(1.5);
                [x * s, y * s, z]
            });
            rest_on_table(&mut mesh);
            solid(mesh)
        }
        Kind::RoundedBox => {
            let long = across * uniform(rng, 1.0, 1.5);
            let h = uniform(rng, 0.03, 0.09);
            let e1 = uniform(rng, 0.15, 0.4);
            let e2 = uniform(rng, 0.15, 0.4);
            let mut mesh = superquadric([long / 2.0, r, h / 2.0], e1, e2, 16, |p| p);
            rest_on_table(&mut mesh);
            solid(mesh)
        }
        _ => unreachable!("{kind:?} is drawn elsewhere"),
    }
}

/// A compound of parts of `kind`, `across` m wide (see [`draw`]).
fn draw_compound(kind: Kind, across: f64, rng: &mut SplitMix64) -> Drawn {
    let r = across / 2.0;
    match kind {
        Kind::Hammer => {
            let handle_r = r;
            let length = uniform(rng, 0.2, 0.3);
            let head = [
                uniform(rng, 0.025, 0.035),
                uniform(rng, 0.08, 0.12),
                (2.0 * handle_r + uniform(rng, 0.004, 0.012)).max(0.025),
            ];
            let axis_z = head[2] / 2.0;
            // The handle's end cap half a millimetre inside the head's face.
            let mut mesh = tube(
                &[[0.0, 0.0, axis_z], [length + 0.0005, 0.0, axis_z]],
                handle_r,
                20,
            );
            mesh.append(cuboid(head, [length + head[0] / 2.0, 0.0, axis_z]));
            mesh.translate([-(length + head[0]) / 2.0, 0.0, 0.0]);
            solid(mesh)
        }
        Kind::SprayBottle => {
            let h = uniform(rng, 0.14, 0.22);
            let mut mesh = revolve(
                &[(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)],
                super::build::SEGMENTS,
            );
            let head = [
                r * uniform(rng, 1.3, 1.7),
                r * uniform(rng, 0.8, 1.0),
                uniform(rng, 0.025, 0.04),
            ];
            // The trigger head sits on the top, reaching out over the front (+X).
            mesh.append(cuboid(
                head,
                [head[0] / 2.0 - 0.6 * r, 0.0, h - 0.0005 + head[2] / 2.0],
            ));
            solid(mesh)
        }
        _ => unreachable!("{kind:?} is drawn elsewhere"),
    }
}

/// A mug's handle: a tube from inside the wall out and round a half circle and back, on +X.
fn mug_handle(bottom: f64, top: f64, h: f64, wall: f64, rng: &mut SplitMix64) -> MeshBuilder {
    let outer_at = |z: f64| bottom + (top - bottom) * z / h;
    let tube_r = uniform(rng, 0.004, 0.0055);
    let (z1, z2) = (h * uniform(rng, 0.2, 0.3), h * uniform(rng, 0.7, 0.8));
    let reach = uniform(rng, 0.004, 0.008);
    let centre_z = (z1 + z2) / 2.0;
    let radius = (z2 - z1) / 2.0;
    let x_out = outer_at(z2).max(outer_at(z1)) + reach;
    let mut path = vec![[outer_at(z1) - 0.4 * wall, 0.0, z1]];
    for k in 0..=12 {
        let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 12.0;
        path.push([x_out + radius * a.cos(), 0.0, centre_z + radius * a.sin()]);
    }
    path.push([outer_at(z2) - 0.4 * wall, 0.0, z2]);
    tube(&path, tube_r, 16)
}

/// Moves an extruded polygon so its bounding box is centred on the origin in XY.
fn centre_xy(mesh: &mut MeshBuilder, polygon: &[[f64; 2]]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in polygon {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    mesh.translate([-(lo[0] + hi[0]) / 2.0, -(lo[1] + hi[1]) / 2.0, 0.0]);
}

/// Moves a shape up so its lowest point is on z = 0.
fn rest_on_table(mesh: &mut MeshBuilder) {
    let lowest = mesh.bounds().0[2];
    mesh.translate([0.0, 0.0, -lowest]);
}
