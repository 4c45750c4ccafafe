//! The Cornell loader on real files (tests/data/cornell, copied from the shared samples) and on
//! synthetic layouts: quirks, point clouds, symbolic links, and errors that name the file.

use crate::common::{bundled_samples, linked_subset, write_png, write_sample};
use simgrasp::cornell::{Dataset, DepthSource};
use simgrasp::{DepthKind, Grasp5};

#[test]
fn reads_the_real_samples_with_their_quirks() {
    let dataset = Dataset::open(&bundled_samples()).unwrap();
    let names: Vec<&str> = dataset.entries().iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["pcd0100", "pcd0132", "pcd0154", "pcd0165"]);
    let by_name = |n: &str| dataset.entries().iter().find(|e| e.name == n).unwrap();
    // pcd0154cneg.txt is empty.
    assert!(by_name("pcd0154").negatives.is_empty());
    assert!(!by_name("pcd0154").positives.is_empty());
    // pcd0165cpos.txt has a NaN rectangle (its third): dropped and counted.
    let e165 = by_name("pcd0165");
    assert_eq!(e165.dropped_non_finite, 1);
    let raw_lines = std::fs::read_to_string(e165.rgb_path.with_file_name("pcd0165cpos.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .count();
    assert_eq!(e165.positives.len(), raw_lines / 4 - 1);
    // The first rectangle of pcd0165 read by hand: p0 (310, 269.716), p1 (313, 301).
    let first = e165.positives[0];
    assert!((first.opening_px - 3f64.hypot(31.284)).abs() < 1e-9);
    assert!((first.angle_rad - (-31.284f64).atan2(3.0)).abs() < 1e-12);
    let counts = dataset.label_counts();
    assert_eq!(counts.images, 4);
    assert_eq!(counts.dropped_non_finite, 1);
    for entry in dataset.entries() {
        assert_eq!(entry.size_px, (640, 480));
        assert!(matches!(entry.depth, DepthSource::Tiff(_)));
        let rgbd = Dataset::load_rgbd(entry).unwrap();
        assert_eq!((rgbd.width(), rgbd.height()), (640, 480));
        assert_eq!(rgbd.depth_kind, DepthKind::RangeFromBase);
        // The derived d.tiff is inpainted: every pixel has a reading.
        assert_eq!(rgbd.depth.valid_count(), 640 * 480);
        // The centre reading is the file's own float, read here from its bytes, and the value
        // the files hold there (read by a separate script: the table about 1.14 m from the
        // robot's base in these four scenes).
        let centre = rgbd.depth.get(320, 240);
        let tiff = std::fs::read(
            entry
                .rgb_path
                .with_file_name(format!("{}d.tiff", entry.name)),
        )
        .unwrap();
        assert_eq!(centre, tiff_float_at(&tiff, 320, 240), "{}", entry.name);
        let by_script = match entry.name.as_str() {
            "pcd0100" | "pcd0154" => 1.139_619_1,
            _ => 1.141_357_1,
        };
        assert!(
            (f64::from(centre) - by_script).abs() < 1e-6,
            "{}: {centre}",
            entry.name
        );
    }
}

/// Pixel (x, y) of a little-endian, uncompressed, one-strip float32 TIFF of width 640, read from
/// its first directory's tags (the layout the bundled d.tiff files have; asserted here).
fn tiff_float_at(bytes: &[u8], x: usize, y: usize) -> f32 {
    let u16_at = |i: usize| u16::from_le_bytes([bytes[i], bytes[i + 1]]);
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
    assert_eq!(&bytes[..4], b"II*\0");
    let ifd = u32_at(4) as usize;
    let tag = |wanted: u16| {
        (0..usize::from(u16_at(ifd)))
            .map(|k| ifd + 2 + 12 * k)
            .find(|&e| u16_at(e) == wanted)
            .map(|e| match u16_at(e + 2) {
                3 => u32::from(u16_at(e + 8)),
                _ => u32_at(e + 8),
            })
            .unwrap()
    };
    // Width 640, 480 rows in one strip, 32 bits, no compression, IEEE float samples.
    assert_eq!(
        [tag(256), tag(257), tag(278), tag(258), tag(259), tag(339)],
        [640, 480, 480, 32, 1, 3]
    );
    let at = tag(273) as usize + 4 * (y * 640 + x);
    f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
}

#[test]
fn flat_folder_and_numbered_subfolders_both_work() {
    let dir = tempfile::tempdir().unwrap();
    let g = [Grasp5::new(20.0, 20.0, 0.0, 10.0, 5.0)];
    write_sample(dir.path(), 100, 40, 30, &g);
    let sub = dir.path().join("02");
    std::fs::create_dir(&sub).unwrap();
    write_sample(&sub, 205, 40, 30, &g);
    let dataset = Dataset::open(dir.path()).unwrap();
    let ids: Vec<u32> = dataset.entries().iter().map(|e| e.id).collect();
    assert_eq!(ids, [100, 205]);
}

/// A 8x6 image whose cloud covers all pixels but (3, 2), each point at range (100 + index) mm.
fn pcd_text() -> String {
    let mut text = String::from(
        "# .PCD v.7 - Point Cloud Data file format\r\nFIELDS x y z rgb index\r\nSIZE 4 4 4 4 4\r\nTYPE F F F F U\r\nCOUNT 1 1 1 1 1\r\nWIDTH 47\r\nHEIGHT 1\r\nPOINTS 47\r\nDATA ascii\r\n",
    );
    for index in 0..48u32 {
        if index == 2 * 8 + 3 {
            continue;
        }
        // A point along (3, 4, 12)/13 at range 100 + index mm, written with mixed formats.
        let range = 100.0 + f64::from(index);
        let (x, y, z) = (range * 3.0 / 13.0, range * 4.0 / 13.0, range * 12.0 / 13.0);
        text += &format!("{x} {y:.6} {z:e} 4.2108e+06 {index}\r\n");
    }
    text
}

#[test]
fn depth_from_a_point_cloud_follows_the_tiff_definition() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("pcd0300r.png"), 8, 6);
    std::fs::write(dir.path().join("pcd0300cpos.txt"), "1 1\n5 1\n5 3\n1 3\n").unwrap();
    std::fs::write(dir.path().join("pcd0300.txt"), pcd_text()).unwrap();
    let dataset = Dataset::open(dir.path()).unwrap();
    let entry = &dataset.entries()[0];
    assert!(matches!(entry.depth, DepthSource::PointCloud(_)));
    // No cneg file: no negatives.
    assert!(entry.negatives.is_empty());
    let rgbd = Dataset::load_rgbd(entry).unwrap();
    let depth = &rgbd.depth;
    // |xyz| / 1000 at pixel (col 5, row 1) = index 13.
    assert!((depth.get(5, 1) - 0.113).abs() < 1e-6);
    assert!((depth.get(0, 0) - 0.100).abs() < 1e-6);
    // The hole at (3, 2) is filled with the mean of its 8 neighbours.
    let neighbours = [10, 11, 12, 18, 20, 26, 27, 28];
    let mean = neighbours
        .iter()
        .map(|i| 0.1 + 0.001 * f64::from(*i))
        .sum::<f64>()
        / 8.0;
    assert!((f64::from(depth.get(3, 2)) - mean).abs() < 1e-6);
    assert_eq!(depth.valid_count(), 48);
}

#[test]
fn symbolic_links_are_followed() {
    let real = tempfile::tempdir().unwrap();
    let g = [Grasp5::new(20.0, 20.0, 0.0, 10.0, 5.0)];
    write_sample(real.path(), 101, 40, 30, &g);
    let linked = tempfile::tempdir().unwrap();
    let folder = linked.path().join("01");
    std::os::unix::fs::symlink(real.path(), &folder).unwrap();
    let files = tempfile::tempdir().unwrap();
    for name in [
        "pcd0101r.png",
        "pcd0101cpos.txt",
        "pcd0101cneg.txt",
        "pcd0101d.tiff",
    ] {
        std::os::unix::fs::symlink(real.path().join(name), files.path().join(name)).unwrap();
    }
    for root in [linked.path(), files.path()] {
        let dataset = Dataset::open(root).unwrap();
        assert_eq!(dataset.entries().len(), 1);
        assert_eq!(dataset.entries()[0].positives.len(), 1);
        Dataset::load_rgbd(&dataset.entries()[0]).unwrap();
    }
}

#[test]
fn errors_name_the_file_and_what_was_expected() {
    let missing = std::path::Path::new("/nonexistent/cornell");
    let err = Dataset::open(missing).unwrap_err().to_string();
    assert!(
        err.contains("/nonexistent/cornell") && err.contains("no such folder"),
        "{err}"
    );

    let empty = tempfile::tempdir().unwrap();
    let err = Dataset::open(empty.path()).unwrap_err().to_string();
    assert!(err.contains("no images found"), "{err}");

    let dir = tempfile::tempdir().unwrap();
    write_sample(
        dir.path(),
        100,
        40,
        30,
        &[Grasp5::new(20.0, 20.0, 0.0, 10.0, 5.0)],
    );
    std::fs::write(dir.path().join("pcd0100cneg.txt"), "1 2\r\n3 4x\r\n").unwrap();
    let err = Dataset::open(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("pcd0100cneg.txt:2:") && err.contains("`4x`"),
        "{err}"
    );

    let dir = tempfile::tempdir().unwrap();
    write_sample(dir.path(), 100, 40, 30, &[]);
    write_png(&dir.path().join("pcd0100r.png"), 41, 30);
    let err = Dataset::open(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("pcd0100r.png is 41x30") && err.contains("pcd0100d.tiff is 40x30"),
        "{err}"
    );

    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("pcd0100r.png"), 8, 6);
    std::fs::write(dir.path().join("pcd0100cpos.txt"), "").unwrap();
    std::fs::write(
        dir.path().join("pcd0100.txt"),
        "FIELDS x y z index\nDATA ascii\n1 2 oops 0\n",
    )
    .unwrap();
    let dataset = Dataset::open(dir.path()).unwrap();
    let err = Dataset::load_rgbd(&dataset.entries()[0])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("pcd0100.txt:3:") && err.contains("oops"),
        "{err}"
    );

    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("pcd0100cpos.txt"), "").unwrap();
    let err = Dataset::open(dir.path()).unwrap_err().to_string();
    assert!(err.contains("pcd0100r.png"), "{err}");
}

#[test]
fn joined_datasets_are_numbered_again_and_keep_each_ones_objects() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    linked_subset(&a, &[100, 132], Some("0100 0\n0132 1\n"));
    linked_subset(&b, &[132, 154, 165], Some("0132 0\n0154 0\n0165 1\n"));
    let (da, db) = (Dataset::open(&a).unwrap(), Dataset::open(&b).unwrap());
    let joined = Dataset::joined(vec![da.clone(), db.clone()]).unwrap();
    let names: Vec<&str> = joined.entries().iter().map(|e| e.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "0.pcd0100",
            "0.pcd0132",
            "1.pcd0132",
            "1.pcd0154",
            "1.pcd0165"
        ]
    );
    let ids: Vec<u32> = joined.entries().iter().map(|e| e.id).collect();
    assert_eq!(ids, [0, 1, 2, 3, 4]);
    // Each image keeps its own files and labels.
    let originals = da.entries().iter().chain(db.entries());
    for (mine, theirs) in joined.entries().iter().zip(originals) {
        assert_eq!(mine.rgb_path, theirs.rgb_path);
        assert_eq!(mine.positives, theirs.positives);
    }
    // Object 0 of `a` and object 0 of `b` are different objects.
    let simgrasp::cornell::ObjectIds::Mapped { by_image, .. } = joined.objects() else {
        panic!("both parts have z.txt: {:?}", joined.objects());
    };
    let objects: Vec<(u32, &str)> = by_image.iter().map(|(i, o)| (*i, o.as_str())).collect();
    assert_eq!(
        objects,
        [(0, "0.0"), (1, "0.1"), (2, "1.0"), (3, "1.0"), (4, "1.1")]
    );
    assert_eq!(
        joined.describe(),
        format!("{} + {}", a.display(), b.display())
    );
    // Object-wise folds keep b's object 0 (two images) together.
    let folds = joined
        .folds(simgrasp::cornell::SplitKind::Object, 2, 3)
        .unwrap();
    assert_eq!(folds.fold_of[2], folds.fold_of[3]);
    // Without a mapping in one part, the joined set has none; one part comes back as it is.
    let c = dir.path().join("c");
    linked_subset(&c, &[154], None);
    let unmapped = Dataset::joined(vec![da.clone(), Dataset::open(&c).unwrap()]).unwrap();
    assert_eq!(*unmapped.objects(), simgrasp::cornell::ObjectIds::Unknown);
    let alone = Dataset::joined(vec![db.clone()]).unwrap();
    assert_eq!(alone.entries()[0].name, "pcd0132");
    assert!(Dataset::joined(Vec::new()).is_err());
}

#[test]
fn the_first_images_of_a_dataset_are_the_dataset_of_those_images_alone() {
    let dir = tempfile::tempdir().unwrap();
    let (all, first) = (dir.path().join("all"), dir.path().join("first"));
    linked_subset(
        &all,
        &[100, 132, 154, 165],
        Some("0100 0\n0132 1\n0154 1\n0165 2\n"),
    );
    linked_subset(&first, &[100, 132], Some("0100 0\n0132 1\n"));
    let cut = Dataset::open(&all).unwrap().first_images(2);
    let alone = Dataset::open(&first).unwrap();
    assert_eq!(cut.entries().len(), 2);
    for (mine, theirs) in cut.entries().iter().zip(alone.entries()) {
        assert_eq!((mine.id, &mine.name), (theirs.id, &theirs.name));
        assert_eq!(mine.positives, theirs.positives);
        assert_eq!(mine.negatives, theirs.negatives);
    }
    let objects = |d: &Dataset| match d.objects() {
        simgrasp::cornell::ObjectIds::Mapped { by_image, .. } => by_image.clone(),
        other => panic!("z.txt was written: {other:?}"),
    };
    assert_eq!(objects(&cut), objects(&alone));
    assert_eq!(
        cut.describe(),
        format!("{} (first 2 images)", all.display())
    );
    // Cut parts joined: each part cut on its own, then numbered again.
    let joined = Dataset::joined(vec![
        Dataset::open(&all).unwrap().first_images(1),
        Dataset::open(&first).unwrap().first_images(5),
    ])
    .unwrap();
    let names: Vec<&str> = joined.entries().iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["0.pcd0100", "1.pcd0100", "1.pcd0132"]);
    assert_eq!(
        joined.describe(),
        format!("{} (first 1 image) + {}", all.display(), first.display())
    );
}

#[test]
fn the_kinds_subset_keeps_the_images_that_show_none_of_the_kinds_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let (src, dst) = (dir.path().join("src"), dir.path().join("dst"));
    // Four tables by hand: a bowl alone, a cup with an egg, a cup beside a bowl, a library scene.
    linked_subset(
        &src,
        &[100, 132, 154, 165],
        Some(
            "0100 0 0007_bowl\n0132 1 0002_cup+0003_egg\n0154 2 0004_cup+0005_bowl\n0165 3 banana\n",
        ),
    );
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/measure/kinds-subset");
    let subset = |dst: &std::path::Path, kinds: &str| {
        let run = std::process::Command::new("python3")
            .arg(&script)
            .args([src.as_os_str(), dst.as_os_str()])
            .arg(kinds)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    };
    subset(&dst, "bowl,spray-bottle");
    let kept = Dataset::open(&dst).unwrap();
    let names: Vec<&str> = kept.entries().iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["pcd0132", "pcd0165"]);
    let simgrasp::cornell::ObjectIds::Mapped { by_image, .. } = kept.objects() else {
        panic!("the subset has a z.txt: {:?}", kept.objects());
    };
    let objects: Vec<(u32, &str)> = by_image.iter().map(|(i, o)| (*i, o.as_str())).collect();
    assert_eq!(objects, [(132, "1"), (165, "3")]);
    // Each kept image is the original's, labels and all.
    let whole = Dataset::open(&src).unwrap();
    assert_eq!(kept.entries()[1].positives, whole.entries()[3].positives);
    // A library scene named after a dropped kind goes too.
    let again = dir.path().join("again");
    subset(&again, "banana");
    assert_eq!(Dataset::open(&again).unwrap().entries().len(), 3);
}
