//! Scene files written as a person would write them (the layout of `scenes/*.ron`, one field per
//! line, comments saying where numbers came from), from a small description; what is written is
//! read back with the scene loader before anyone sees it.

use crate::grasp::outcome::OutcomeKind;

/// `value` rounded to a millionth (a micrometre, a microradian): what a scene file keeps of it.
pub fn rounded(value: f64) -> f64 {
    (value * 1e6).round() / 1e6
}

/// A number as a scene file writes it: [`rounded`], always with a decimal point so it reads as a
/// float.
pub fn num(value: f64) -> String {
    let rounded = rounded(value);
    let rounded = if rounded == 0.0 { 0.0 } else { rounded };
    let text = format!("{rounded:.6}");
    let text = text.trim_end_matches('0');
    if text.ends_with('.') {
        format!("{text}0")
    } else {
        text.to_string()
    }
}

/// A tuple of numbers: `(0.0, 0.1, 0.72)`.
pub fn tuple(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| num(*v)).collect();
    format!("({})", parts.join(", "))
}

/// A string literal with `"` and `\` escaped.
pub fn string(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

/// One mesh object of a written scene.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshObjectText {
    /// Its name (snake_case).
    pub name: String,
    /// The mesh file as the scene names it (relative to the scene's folder).
    pub mesh: String,
    /// File units to metres.
    pub scale: f64,
    /// Position of the object frame, world, m.
    pub position_m: [f64; 3],
    /// Orientation, URDF rpy, rad.
    pub rpy_rad: [f64; 3],
    /// kg.
    pub mass_kg: f64,
    /// Coulomb coefficient.
    pub friction: f64,
    /// Linear RGB.
    pub colour: [f64; 3],
    /// A comment line above the object (how it was placed).
    pub comment: String,
}

/// A camera view looking from `eye_m` at `target_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewText {
    /// m.
    pub eye_m: [f64; 3],
    /// m.
    pub target_m: [f64; 3],
    /// The world direction up in the image.
    pub up: [f64; 3],
    /// Far clip, m.
    pub far_m: f64,
}

/// A reference grasp to write.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceText {
    /// snake_case name.
    pub name: String,
    /// Its expected outcome.
    pub expected: OutcomeKind,
    /// m.
    pub position_m: [f64; 3],
    /// rad.
    pub rpy_rad: [f64; 3],
    /// m.
    pub opening_m: f64,
}

/// A whole scene of mesh objects on the default table.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneText {
    /// The scene's name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// Table top height, m.
    pub table_height_m: f64,
    /// The table top's size along X and Y, m.
    pub table_size_m: (f64, f64),
    /// The objects.
    pub objects: Vec<MeshObjectText>,
    /// The `top` view.
    pub top: ViewText,
    /// The `tilted` view.
    pub tilted: ViewText,
    /// The gripper URDF as the scene names it.
    pub gripper: String,
}

/// The RON name of an outcome, as scene files spell it.
pub fn outcome_name(kind: OutcomeKind) -> &'static str {
    match kind {
        OutcomeKind::Success => "Success",
        OutcomeKind::Dropped => "Dropped",
        OutcomeKind::Slipped => "Slipped",
        OutcomeKind::Missed => "Missed",
        OutcomeKind::CollisionOnApproach => "CollisionOnApproach",
        OutcomeKind::Unreachable => "Unreachable",
        OutcomeKind::JawsBlocked => "JawsBlocked",
        OutcomeKind::DoublePick => "DoublePick",
        OutcomeKind::PhysicsUnstable => "PhysicsUnstable",
        OutcomeKind::NoGrasp => "NoGrasp",
    }
}

/// The `reference_grasps: [...]` field, indented as a top-level field.
pub fn references_field(references: &[ReferenceText]) -> String {
    let mut out = String::from("    reference_grasps: [\n");
    for r in references {
        out.push_str(&format!(
            "        (name: {}, expected: {},\n         pose: (position_m: {}, rpy_rad: {}, opening_m: {})),\n",
            string(&r.name),
            outcome_name(r.expected),
            tuple(&r.position_m),
            tuple(&r.rpy_rad),
            num(r.opening_m)
        ));
    }
    out.push_str("    ],\n");
    out
}

fn view(name: &str, comment: &str, v: &ViewText) -> String {
    format!(
        "        // {comment}\n        {name}: (\n            pose: LookAt(eye_m: {}, target_m: {}, up: {}),\n            fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5, width: 640, height: 480, near_m: 0.05, far_m: {},\n        ),\n",
        tuple(&v.eye_m),
        tuple(&v.target_m),
        tuple(&v.up),
        num(v.far_m)
    )
}

impl SceneText {
    /// The scene file's text.
    pub fn render(&self) -> String {
        let mut out = format!(
            "// Written by `simgrasp scene new`; edit freely (`simgrasp check` it after).\nScene(\n    name: {},\n    description: {},\n    table: (size_m: ({}, {}), height_m: {}, friction: 0.6),\n    objects: [\n",
            string(&self.name),
            string(&self.description),
            num(self.table_size_m.0),
            num(self.table_size_m.1),
            num(self.table_height_m)
        );
        for o in &self.objects {
            out.push_str(&format!(
                "        // {}\n        (\n            name: {},\n            shape: Mesh(path: {}, scale: {}),\n            pose: (position_m: {}, rpy_rad: {}),\n            mass_kg: {},\n            friction: {},\n            colour: {},\n        ),\n",
                o.comment,
                string(&o.name),
                string(&o.mesh),
                num(o.scale),
                tuple(&o.position_m),
                tuple(&o.rpy_rad),
                num(o.mass_kg),
                num(o.friction),
                tuple(&o.colour)
            ));
        }
        out.push_str("    ],\n    cameras: {\n");
        out.push_str(&view(
            "top",
            "The default view: straight down at the objects, framed to them.",
            &self.top,
        ));
        out.push_str(&view(
            "tilted",
            "From the front and above (`--view tilted`).",
            &self.tilted,
        ));
        out.push_str(&format!(
            "    }},\n    gripper: (urdf: {}),\n)\n",
            string(&self.gripper)
        ));
        out
    }
}

/// `text` (a scene file) with `field` (a whole top-level field, such as
/// [`references_field`]'s) added before the closing parenthesis of `Scene(...)`; `None` when the
/// text does not end in one.
pub fn insert_field(text: &str, field: &str) -> Option<String> {
    let close = text.rfind(')')?;
    if !text[close + 1..].trim().is_empty() {
        return None;
    }
    let before = text[..close].trim_end();
    let comma = if before.ends_with(',') || before.ends_with('(') {
        ""
    } else {
        ","
    };
    Some(format!("{before}{comma}\n{field})\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_floats_rounded_to_a_micrometre() {
        assert_eq!(num(0.72), "0.72");
        assert_eq!(num(1.0), "1.0");
        assert_eq!(num(-0.0000004), "0.0");
        assert_eq!(num(1.2345678), "1.234568");
        assert_eq!(num(-2.5e-3), "-0.0025");
        assert_eq!(tuple(&[0.0, 1.0, -0.5]), "(0.0, 1.0, -0.5)");
        assert_eq!(string("a \"b\""), "\"a \\\"b\\\"\"");
    }

    #[test]
    fn a_field_goes_before_the_closing_parenthesis() {
        let text = "Scene(\n    name: \"x\",\n    gripper: (urdf: \"g\")\n)\n";
        let out = insert_field(text, "    reference_grasps: [],\n").unwrap();
        assert_eq!(
            out,
            "Scene(\n    name: \"x\",\n    gripper: (urdf: \"g\"),\n    reference_grasps: [],\n)\n"
        );
        assert_eq!(insert_field("Scene() trailing", "x"), None);
    }
}
