//! Issue 49's property: no combination of paths lets a command's output overwrite one of its
//! inputs or another of its outputs. Every command's flags are parsed as the binary parses them
//! (clap, from the library's flag structs) and their path plan checked
//! (`runs::flags::*::paths`); each command's run checks that plan before anything else, which
//! the binary tests at the end confirm command by command.
//!
//! For every command, every output flag is pointed at every other path flag's file or folder (or
//! at a file inside an input folder, or a folder holding an input file) under an alias drawn at
//! random: the same spelling, `./`, `sub/..`, a symbolic link, the absolute path. Each must be
//! refused, naming the output's flag; the same command with every path its own is accepted.

use crate::common::{path, scenes_dir, simgrasp};
use clap::{Args, FromArgMatches};
use proptest::prelude::*;
use simgrasp::util::distinct::PathPlan;
use std::path::{Path, PathBuf};

/// What a path flag names.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    /// An input file.
    Reads,
    /// An input folder (its files may be read).
    ReadsFolder,
    /// An output file.
    Writes,
    /// An output folder the command fills.
    Fills,
}

/// One command: its name, the arguments it needs besides paths, and its path flags.
struct Case {
    name: &'static str,
    fixed: &'static [&'static str],
    paths: Vec<(&'static str, Role)>,
    plan: fn(&[String]) -> Result<PathPlan, String>,
}

fn plan_of<F: Args + FromArgMatches>(
    args: &[String],
    paths: fn(&F) -> PathPlan,
) -> Result<PathPlan, String> {
    let command = F::augment_args(clap::Command::new("simgrasp").no_binary_name(true));
    let matches = command
        .try_get_matches_from(args)
        .map_err(|e| e.to_string())?;
    let flags = F::from_arg_matches(&matches).map_err(|e| e.to_string())?;
    Ok(paths(&flags))
}

use Role::*;
use simgrasp::runs::flags as f;

fn cases() -> Vec<Case> {
    let mut cases = vec![
        Case {
            name: "trial (a given grasp)",
            fixed: &["--reference", "r"],
            paths: vec![
                ("--scene", Reads),
                ("--gripper", Reads),
                ("--json", Writes),
                ("--record", Writes),
                ("--video", Writes),
                ("--rerun", Writes),
            ],
            plan: |a| plan_of(a, f::TrialFlags::paths),
        },
        Case {
            name: "trial (the closed loop)",
            fixed: &[],
            paths: vec![
                ("--scene", Reads),
                ("--gripper", Reads),
                ("--json", Writes),
                ("--out", Fills),
                ("--video", Writes),
            ],
            plan: |a| plan_of(a, f::TrialFlags::paths),
        },
        Case {
            name: "batch",
            fixed: &["--reason", "r"],
            paths: vec![
                ("--scenes", ReadsFolder),
                ("--gripper", Reads),
                ("--results", Writes),
                ("--baseline", Reads),
                ("--ceiling", Reads),
                ("--json", Writes),
                ("--junit", Writes),
                ("--markdown", Writes),
                ("--plot", Writes),
                ("--write-baseline", Writes),
                ("--html", Writes),
                ("--videos", Fills),
                ("--rerun", Fills),
            ],
            plan: |a| plan_of(a, f::BatchFlags::paths),
        },
        Case {
            name: "merge",
            fixed: &["--reason", "r"],
            paths: vec![
                ("", Reads),
                ("--videos", ReadsFolder),
                ("--baseline", Reads),
                ("--json", Writes),
                ("--markdown", Writes),
                ("--write-baseline", Writes),
                ("--html", Writes),
            ],
            plan: |a| plan_of(a, f::MergeFlags::paths),
        },
        Case {
            name: "merge --synth",
            fixed: &[],
            paths: vec![("", ReadsFolder), ("--synth", Fills)],
            plan: |a| plan_of(a, f::MergeFlags::paths),
        },
        Case {
            name: "bench",
            fixed: &["--scenario", "pile"],
            paths: vec![
                ("--objects", ReadsFolder),
                ("--gripper", Reads),
                ("--results", Writes),
                ("--baseline", Reads),
                ("--json", Writes),
                ("--junit", Writes),
                ("--markdown", Writes),
                ("--pictures", Fills),
            ],
            plan: |a| plan_of(a, f::BenchFlags::paths),
        },
        Case {
            name: "ceiling",
            fixed: &[],
            paths: vec![
                ("--scenes", ReadsFolder),
                ("--gripper", Reads),
                ("--json", Writes),
            ],
            plan: |a| plan_of(a, f::CeilingFlags::paths),
        },
        Case {
            name: "cornell-eval",
            fixed: &[],
            paths: vec![
                ("--dataset", ReadsFolder),
                ("--physics", ReadsFolder),
                ("--predictions", ReadsFolder),
                ("--json", Writes),
                ("--out", Fills),
            ],
            plan: |a| plan_of(a, f::CornellEvalFlags::paths),
        },
        Case {
            name: "objects",
            fixed: &["--count", "1"],
            paths: vec![("--gripper", Reads), ("--out", Fills)],
            plan: |a| plan_of(a, f::ObjectsFlags::paths),
        },
        Case {
            name: "render",
            fixed: &[],
            paths: vec![("--scene", Reads), ("--out", Fills)],
            plan: |a| plan_of(a, f::RenderFlags::paths),
        },
        Case {
            name: "scene new",
            fixed: &[],
            paths: vec![("--mesh", Reads), ("--gripper", Reads), ("--out", Writes)],
            plan: |a| plan_of(a, f::NewSceneFlags::paths),
        },
        Case {
            name: "synth",
            fixed: &["--images", "1"],
            paths: vec![
                ("--scenes", ReadsFolder),
                ("--gripper", Reads),
                ("--out", Fills),
            ],
            plan: |a| plan_of(a, f::SynthFlags::paths),
        },
        Case {
            name: "synth --objects",
            fixed: &["--images", "1"],
            paths: vec![("--objects", ReadsFolder), ("--out", Fills)],
            plan: |a| plan_of(a, f::SynthFlags::paths),
        },
    ];
    #[cfg(feature = "torch")]
    cases.extend([
        Case {
            name: "predict",
            fixed: &[],
            paths: vec![
                ("--model", ReadsFolder),
                ("--rgb", Reads),
                ("--depth", Reads),
                ("--overlay", Writes),
                ("--maps", Writes),
            ],
            plan: |a| plan_of(a, f::PredictFlags::paths),
        },
        Case {
            name: "model probe",
            fixed: &[],
            paths: vec![("--model", ReadsFolder), ("--json", Writes)],
            plan: |a| plan_of(a, f::ProbeFlags::paths),
        },
        Case {
            name: "model import",
            fixed: &["--arch", "ggcnn"],
            paths: vec![("--state-dict", Reads), ("--out", Fills)],
            plan: |a| plan_of(a, f::ImportFlags::paths),
        },
        Case {
            name: "train",
            fixed: &[],
            paths: vec![
                ("--dataset", ReadsFolder),
                ("--init-from", Reads),
                ("--out", Fills),
            ],
            plan: |a| plan_of(a, f::TrainFlags::paths),
        },
    ]);
    // Only a build with the feature takes --rerun at all.
    if !cfg!(feature = "rerun") {
        for case in &mut cases {
            case.paths.retain(|(flag, _)| *flag != "--rerun");
        }
    }
    cases
}

/// A workspace where every path flag of a case has a path of its own: input files exist (a
/// gripper flag names a real URDF, as its parser needs), each input folder holds a file.
struct Workspace {
    dir: tempfile::TempDir,
}

impl Workspace {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        Self { dir }
    }

    fn root(&self) -> &Path {
        self.dir.path()
    }

    /// Flag `k`'s own path (created when it is an input).
    fn own(&self, k: usize, flag: &str, role: Role) -> PathBuf {
        let name = format!("p{k}{}", flag.replace('-', "_"));
        match role {
            Reads => {
                let p = self.root().join(format!("{name}.urdf"));
                let urdf = scenes_dir().join("../robots/parallel_gripper.urdf");
                std::fs::copy(urdf, &p).unwrap();
                p
            }
            ReadsFolder => {
                let p = self.root().join(&name);
                std::fs::create_dir_all(&p).unwrap();
                std::fs::write(p.join("inside.ron"), "()").unwrap();
                p
            }
            Writes => self.root().join(format!("{name}.out")),
            Fills => self.root().join(format!("{name}_dir")),
        }
    }

    /// `target` spelt another way (0: as it is; 1: with a `.` before its name; 2: through
    /// `sub/..`; 3: a symbolic link to it, which may not exist yet; 4: through `sub/../sub/..`).
    fn alias(&self, target: &Path, form: usize) -> PathBuf {
        let name = target.strip_prefix(self.root()).unwrap();
        match form {
            1 => self.root().join(".").join(name),
            2 => self.root().join("sub/..").join(name),
            3 => {
                let link = self.root().join(format!("link{}", rand_suffix(target)));
                if std::fs::symlink_metadata(&link).is_err() {
                    std::os::unix::fs::symlink(target, &link).unwrap();
                }
                link
            }
            4 => self.root().join("sub/../sub/..").join(name),
            _ => target.to_path_buf(),
        }
    }
}

fn rand_suffix(p: &Path) -> String {
    format!(
        "{:x}",
        simgrasp::util::rng::fnv1a(p.as_os_str().as_encoded_bytes().iter().copied())
    )
}

/// The arguments of `case` with every path its own, except `swap`: (flag index, path).
fn args_of(case: &Case, own: &[PathBuf], swap: Option<(usize, &Path)>) -> Vec<String> {
    let mut args: Vec<String> = case.fixed.iter().map(|s| s.to_string()).collect();
    for (k, (flag, _)) in case.paths.iter().enumerate() {
        let p = match swap {
            Some((i, p)) if i == k => p,
            _ => own[k].as_path(),
        };
        if !flag.is_empty() {
            args.push(flag.to_string());
        }
        args.push(p.display().to_string());
    }
    args
}

/// The clashes of `case` as (output flag index, the other flag's, the path the output is
/// given): every output at every
/// other path flag's file or folder, at a file inside an input folder, and an output folder at a
/// folder holding an input file.
fn clashes(
    ws: &Workspace,
    case: &Case,
    own: &[PathBuf],
    form: usize,
) -> Vec<(usize, usize, PathBuf)> {
    let mut out = Vec::new();
    for (o, (_, role)) in case.paths.iter().enumerate() {
        if !matches!(role, Writes | Fills) {
            continue;
        }
        for (t, (_, other)) in case.paths.iter().enumerate() {
            if t == o {
                continue;
            }
            match (role, other) {
                // A file written over a file read or written, or over a folder filled.
                (Writes, Reads | Writes | Fills) => out.push((o, t, ws.alias(&own[t], form))),
                // A file written over a file inside a folder read.
                (Writes, ReadsFolder) => {
                    out.push((o, t, ws.alias(&own[t].join("inside.ron"), form)));
                }
                // A folder filled that is, or holds, an input or another filled folder.
                (Fills, ReadsFolder | Fills) => out.push((o, t, ws.alias(&own[t], form))),
                (Fills, Reads) => out.push((o, t, ws.root().to_path_buf())),
                // An output file inside a filled folder is the command's to keep apart.
                (Fills, Writes) => {}
                _ => {}
            }
        }
    }
    out
}

/// Every case accepts its own paths, and refuses every clash in every spelling, naming the
/// output's flag.
#[test]
fn no_path_lets_an_output_overwrite_an_input_or_another_output() {
    let mut checked = 0;
    for case in cases() {
        let ws = Workspace::new();
        let own: Vec<PathBuf> = case
            .paths
            .iter()
            .enumerate()
            .map(|(k, &(flag, role))| ws.own(k, flag, role))
            .collect();
        let plan = (case.plan)(&args_of(&case, &own, None))
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        plan.check_distinct()
            .unwrap_or_else(|e| panic!("{}: its own paths: {e}", case.name));
        for form in 0..5 {
            for (o, t, p) in clashes(&ws, &case, &own, form) {
                let args = args_of(&case, &own, Some((o, &p)));
                let plan = (case.plan)(&args).unwrap_or_else(|e| panic!("{}: {e}", case.name));
                let err = plan
                    .check_distinct()
                    .err()
                    .unwrap_or_else(|| panic!("{}: accepted {}", case.name, args.join(" ")));
                // Over an input, the output is named; two outputs on one file, either.
                let names = |k: usize| {
                    err.to_string()
                        .starts_with(&format!("{}: ", case.paths[k].0))
                };
                let two_outputs = matches!(case.paths[t].1, Writes | Fills);
                assert!(
                    names(o) || (two_outputs && names(t)),
                    "{}: {err}",
                    case.name
                );
                checked += 1;
            }
        }
    }
    // A floor from the table: at least one clash per output flag per spelling.
    assert!(checked >= 5 * 40, "{checked}");
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x00_7075),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Any two of a case's path flags given one path (in any spelling), one of them an output:
    /// refused, whichever two.
    #[test]
    fn any_two_flags_on_one_path_are_refused_when_one_writes(
        case_index in 0usize..64, a in 0usize..16, b in 0usize..16, form in 0usize..5
    ) {
        let cases = cases();
        let case = &cases[case_index % cases.len()];
        let (a, b) = (a % case.paths.len(), b % case.paths.len());
        prop_assume!(a != b);
        let ws = Workspace::new();
        let own: Vec<PathBuf> = case
            .paths
            .iter()
            .enumerate()
            .map(|(k, &(flag, role))| ws.own(k, flag, role))
            .collect();
        let (ra, rb) = (case.paths[a].1, case.paths[b].1);
        let writes = |r: Role| matches!(r, Writes | Fills);
        prop_assume!(writes(ra) || writes(rb));
        // The writer takes the other's path.
        let (w, t) = if writes(ra) { (a, b) } else { (b, a) };
        let same = ws.alias(&own[t], form);
        let args = args_of(case, &own, Some((w, &same)));
        let plan = (case.plan)(&args).unwrap();
        prop_assert!(plan.check_distinct().is_err(), "{}: accepted {}", case.name, args.join(" "));
    }
}

/// The binary checks each command's plan before any work: a clash is exit 2 naming the flag, and
/// the input is left as it was.
#[test]
fn every_command_refuses_a_clash_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    let scene_text = std::fs::read_to_string(scenes_dir().join("box.ron"))
        .unwrap()
        .replace(
            "../robots/parallel_gripper.urdf",
            path(&scenes_dir().join("../robots/parallel_gripper.urdf")),
        );
    let scene = scenes.join("box.ron");
    std::fs::write(&scene, &scene_text).unwrap();
    let urdf = dir.path().join("g.urdf");
    std::fs::copy(scenes_dir().join("../robots/parallel_gripper.urdf"), &urdf).unwrap();
    let urdf_text = std::fs::read(&urdf).unwrap();
    let (s, sc, g) = (path(&scene), path(&scenes), path(&urdf));
    let mut runs: Vec<(Vec<&str>, &str, &Path)> = vec![
        (
            vec!["trial", "--scene", s, "--reference", "x", "--json", s],
            "--json",
            &scene,
        ),
        (vec!["trial", "--scene", s, "--out", sc], "--out", &scene),
        (vec!["render", "--scene", s, "--out", sc], "--out", &scene),
        (
            vec!["batch", "--scenes", sc, "--results", s],
            "--results",
            &scene,
        ),
        (
            vec!["ceiling", "--scenes", sc, "--json", s],
            "--json",
            &scene,
        ),
        (
            vec!["synth", "--scenes", sc, "--images", "1", "--out", sc],
            "--out",
            &scene,
        ),
        (
            vec![
                "objects",
                "--count",
                "1",
                "--gripper",
                g,
                "--out",
                path(dir.path()),
            ],
            "--out",
            &urdf,
        ),
        (
            vec!["scene", "new", "--mesh", g, "--out", g],
            "--out",
            &urdf,
        ),
    ];
    let merge_input = dir.path().join("r.jsonl");
    std::fs::write(&merge_input, "").unwrap();
    runs.push((
        vec![
            "merge",
            path(&merge_input),
            "--markdown",
            path(&merge_input),
        ],
        "--markdown",
        &merge_input,
    ));
    // The torch commands refuse before loading anything: a stand-in model folder and image do.
    let model = dir.path().join("model");
    std::fs::create_dir(&model).unwrap();
    let checkpoint = model.join("checkpoint.json");
    std::fs::write(&checkpoint, "{}").unwrap();
    let rgb = dir.path().join("rgb.png");
    std::fs::write(&rgb, "not yet a picture").unwrap();
    #[cfg(feature = "torch")]
    {
        let (m, c, r) = (path(&model), path(&checkpoint), path(&rgb));
        runs.push((
            vec!["model", "probe", "--model", m, "--json", c],
            "--json",
            &checkpoint,
        ));
        runs.push((
            vec![
                "predict",
                "--model",
                m,
                "--rgb",
                r,
                "--depth",
                r,
                "--overlay",
                r,
            ],
            "--overlay",
            &rgb,
        ));
        runs.push((
            vec![
                "model",
                "import",
                "--arch",
                "ggcnn",
                "--state-dict",
                c,
                "--out",
                m,
            ],
            "--out",
            &checkpoint,
        ));
    }
    for (args, flag, input) in &runs {
        let before = std::fs::read(input).unwrap();
        let out = simgrasp(args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("{flag}: ")), "{args:?}: {err}");
        assert_eq!(std::fs::read(input).unwrap(), before, "{args:?}");
    }
    assert_eq!(std::fs::read(&urdf).unwrap(), urdf_text);
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), scene_text);
}
