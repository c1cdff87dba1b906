//! The `mograph` command line: `inspect` and `fk` on the sample and on CMU data, and its errors.

mod common;

use common::cli::mograph;

use bevy_motion_graph::formats::{read_amc, read_asf};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use std::path::{Path, PathBuf};

fn check_fk_json(asf: &Path, amc: &Path, frame: usize) {
    let (code, out, err) = mograph(&[
        "fk",
        "--skeleton",
        asf.to_str().unwrap(),
        "--motion",
        amc.to_str().unwrap(),
        "--frame",
        &frame.to_string(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let joints = v["joints"].as_object().unwrap();
    let s = read_asf(asf).unwrap();
    let clip = read_amc(amc, &s, 120.0).unwrap().to_clip(&s);
    let mut fk = JointTransforms::default();
    forward_kinematics(&s, &clip.pose(frame), &mut fk);
    assert_eq!(joints.len(), s.bones.len() + 1);
    for j in 0..s.joint_count() {
        let p = joints[s.joint_name(j)].as_array().unwrap();
        for (k, want) in fk.positions[j].to_array().iter().enumerate() {
            assert!((p[k].as_f64().unwrap() - *want as f64).abs() < 1e-6);
        }
    }
}

/// Bone names go through serde: a quote or a backslash in a name still gives valid JSON (the
/// hand-written JSON of before printed them raw).
#[test]
fn fk_json_escapes_bone_names() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let tmp = tempfile::tempdir().unwrap();
    let rename = |text: String| text.replace("hand", "ha\\nd\"q");
    let asf = tmp.path().join("tiny.asf");
    let amc = tmp.path().join("tiny.amc");
    std::fs::write(
        &asf,
        rename(std::fs::read_to_string(fixtures.join("tiny.asf")).unwrap()),
    )
    .unwrap();
    std::fs::write(
        &amc,
        rename(std::fs::read_to_string(fixtures.join("tiny.amc")).unwrap()),
    )
    .unwrap();
    assert!(
        read_asf(&asf)
            .unwrap()
            .bones
            .iter()
            .any(|b| b.name == "ha\\nd\"q"),
        "the renamed bone"
    );
    check_fk_json(&asf, &amc, 0);
}

#[test]
fn fk_json_lists_every_bone_and_the_root_in_metres() {
    let dir = common::sample_dir();
    check_fk_json(&dir.join("sample.asf"), &dir.join("sample_walk_01.amc"), 0);
    check_fk_json(&dir.join("sample.asf"), &dir.join("sample_jog_01.amc"), 500);
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn fk_json_of_cmu_16_is_exact_and_in_metres() {
    let cmu = common::cmu_16("cli fk");
    let asf = cmu.join("16.asf");
    let amc = cmu.join("16_01.amc");
    check_fk_json(&asf, &amc, 0);
    check_fk_json(&asf, &amc, 321);
    // The head of a standing CMU subject is about 1.6 m up (Y up, metres).
    let (_, out, _) = mograph(&[
        "fk",
        "--skeleton",
        asf.to_str().unwrap(),
        "--motion",
        amc.to_str().unwrap(),
        "--frame",
        "0",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let head_y = v["joints"]["head"][1].as_f64().unwrap();
    assert!((1.4..1.9).contains(&head_y), "head at {head_y} m");
}

#[test]
fn inspect_summarises_skeletons_and_clips() {
    let dir = common::sample_dir();
    let (code, out, err) = mograph(&[
        "inspect",
        dir.join("sample.asf").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "skeleton");
    assert_eq!(v["bones"], 30);
    assert_eq!(v["dof"], 56);
    assert_eq!(v["channels"], 62);
    // The skeleton is found by the CMU naming rule (sample_walk_01.amc -> sample.asf).
    let (code, out, err) = mograph(&[
        "inspect",
        dir.join("sample_walk_01.amc").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "clip");
    assert_eq!(v["frames"], 1200);
    assert_eq!(v["fps"], 120.0);
    assert_eq!(v["seconds"], 10.0);
    assert_eq!(v["bones"], 29);
    let (code, out, _) = mograph(&["inspect", dir.join("sample_walk_01.amc").to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(out.contains("frames 1200"), "{out}");
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn fk_of_a_bandai_bvh_names_every_joint_in_metres() {
    let bvh = common::mocap_root("cli fk bvh")
        .join("bandai/locomotion-normal/dataset-2_walk_normal_001.bvh");
    let (code, out, err) = mograph(&[
        "fk",
        "--motion",
        bvh.to_str().unwrap(),
        "--frame",
        "0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["metres_per_unit"], 0.01, "centimetres guessed");
    let joints = v["joints"].as_object().unwrap();
    for name in ["joint_Root", "Hips", "Head", "Toes_L", "Hand_R"] {
        assert!(joints.contains_key(name), "{name} missing");
    }
    // Standing: the head a metre or more above the toes.
    let head = joints["Head"][1].as_f64().unwrap();
    let toe = joints["Toes_L"][1].as_f64().unwrap();
    assert!(
        (1.0..2.0).contains(&(head - toe)),
        "head {head} m, toe {toe} m"
    );
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn inspect_finds_the_skeleton_of_a_cmu_clip() {
    let amc = common::cmu_16("cli inspect").join("16_01.amc");
    let (code, out, err) = mograph(&["inspect", amc.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["frames"], 322);
    assert!(v["skeleton"].as_str().unwrap().ends_with("16.asf"));
}

#[test]
fn bad_requests_fail_with_one_line() {
    let dir = common::sample_dir();
    let asf = dir.join("sample.asf");
    let amc = dir.join("sample_walk_01.amc");
    let (code, _, err) = mograph(&[
        "fk",
        "--skeleton",
        asf.to_str().unwrap(),
        "--motion",
        amc.to_str().unwrap(),
        "--frame",
        "1200",
        "--json",
    ]);
    assert_eq!(code, 1);
    assert_eq!(err.lines().count(), 1);
    assert!(
        err.contains("frame 1200 is out of range: the clip has 1200 frames"),
        "{err}"
    );
    let (code, _, err) = mograph(&["inspect", "/no/such/file.asf"]);
    assert_eq!(code, 1);
    assert!(err.starts_with("/no/such/file.asf:0: cannot read"), "{err}");
    // A missing --db folder says so (it once suggested --skeleton), a missing graph names
    // itself once.
    let (code, _, err) = mograph(&["build", "--db", "/no/such/folder"]);
    assert_eq!(code, 1);
    assert!(err.starts_with("/no/such/folder: no such folder;"), "{err}");
    let (code, _, err) = mograph(&[
        "synth",
        "--graph",
        "/no/such.mgraph",
        "--seconds",
        "1",
        "--out",
        "/tmp/unwritten.amc",
    ]);
    assert_eq!(code, 1);
    assert_eq!(err.matches("/no/such.mgraph").count(), 1, "{err}");
    let tmp = tempfile::tempdir().unwrap();
    let lone = tmp.path().join("walk.amc");
    std::fs::copy(&amc, &lone).unwrap();
    let (code, _, err) = mograph(&["inspect", lone.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("has no .asf file"), "{err}");
}

#[test]
fn generate_sample_writes_a_loadable_database() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, out, err) = mograph(&[
        "generate-sample",
        tmp.path().to_str().unwrap(),
        "--seed",
        "7",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 11);
    let (code, _, err) = mograph(&[
        "inspect",
        tmp.path().join("sample_turn_left_01.amc").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

/// `--minutes M --fps F` writes at least M minutes at F frames per second, which `build --db
/// DIR --fps F` reads back (its `frames` the source frames).
#[test]
fn generate_sample_writes_any_number_of_minutes_at_any_rate() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("big");
    let d = dir.to_str().unwrap();
    let (code, out, err) = mograph(&["generate-sample", d, "--minutes", "3", "--fps", "30"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("at 30 fps"), "{out}");
    let (code, out, err) = mograph(&["build", "--db", d, "--fps", "30", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let frames = v["frames"].as_u64().unwrap();
    // Whole clips: at least three minutes, less than one clip (10 s) more.
    assert!((5400..5400 + 300).contains(&frames), "{frames} frames");
    assert_eq!(v["fps"], 30.0);
    assert!(v["transitions"].as_u64().unwrap() > 100, "{out}");
    for bad in ["0", "-1", "nan", "1e9"] {
        let (code, _, err) = mograph(&["generate-sample", d, &format!("--minutes={bad}")]);
        assert_eq!(code, 1, "--minutes {bad}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn build_reports_the_graph_as_json_and_writes_a_loadable_cache() {
    let db = common::sample_dir();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sample.mgraph");
    let (code, stdout, err) = mograph(&[
        "build",
        "--db",
        db.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.is_empty(),
        "no progress bar when stderr is not a terminal: {err}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    // Unknown fields are left out, never null (an Acclaim database has no BVH unit).
    assert!(!stdout.contains("null"), "{stdout}");
    for key in [
        "clips",
        "frames",
        "nodes",
        "edges",
        "transitions",
        "nodes_in_scc",
        "nodes_removed",
    ] {
        assert!(v[key].as_u64().is_some(), "{key} missing in {v}");
    }
    for key in ["parse", "fk", "distance", "graph", "prune", "total"] {
        assert!(v["seconds"][key].as_f64().unwrap() >= 0.0, "seconds.{key}");
    }
    assert_eq!(v["clips"], 10);
    assert_eq!(v["frames"], 9180);
    assert_eq!(v["nodes"], v["nodes_in_scc"]);
    let g = bevy_motion_graph::graph::MotionGraph::load(&out).unwrap();
    assert_eq!(g.nodes.len() as u64, v["nodes"].as_u64().unwrap());
    assert_eq!(
        g.transition_count() as u64,
        v["transitions"].as_u64().unwrap()
    );

    let (code, stdout, err) = mograph(&[
        "build",
        "--db",
        db.to_str().unwrap(),
        "--mode",
        "segments",
        "--window",
        "20",
        "--segment",
        "60",
        "--metric",
        "joint-angle",
        "--threshold-quantile",
        "0.1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(v["transitions"].as_u64().unwrap() > 0);

    let (code, _, err) = mograph(&[
        "build",
        "--db",
        db.to_str().unwrap(),
        "--threshold",
        "1e-12",
    ]);
    assert_eq!(code, 1);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no transition at or below the threshold"),
        "{err}"
    );
}

#[test]
fn heatmap_draws_the_distance_matrix() {
    let db = common::sample_dir();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("m.png");
    let (code, stdout, err) = mograph(&[
        "heatmap",
        "--db",
        db.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--size",
        "256",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("transitions marked"), "{stdout}");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert!(info.width <= 256 && info.width >= 200, "{}", info.width);
    assert_eq!(info.width, info.height);
}

#[test]
fn synth_writes_a_standard_amc_and_a_transition_log() {
    let db = common::sample_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (out, log) = (tmp.path().join("walk.amc"), tmp.path().join("walk.json"));
    let run = |seed: Option<&str>| {
        let mut args = vec![
            "synth",
            "--db",
            db.to_str().unwrap(),
            "--seconds",
            "20",
            "--out",
            out.to_str().unwrap(),
            "--log",
            log.to_str().unwrap(),
        ];
        if let Some(s) = seed {
            args.extend(["--seed", s]);
        }
        let (code, stdout, err) = mograph(&args);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("2400 frames"), "{stdout}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&log).unwrap()).unwrap();
        v.as_array().unwrap().clone()
    };
    let seeded = run(Some("5"));
    assert_eq!(seeded, run(Some("5")), "a seed reproduces the walk");
    assert_ne!(run(None), run(None), "runs without a seed differ");
    let first = &seeded[0];
    for key in ["time_s", "cost"] {
        assert!(first[key].as_f64().is_some(), "{key}");
    }
    assert!(
        first["from"]["clip"]
            .as_str()
            .unwrap()
            .starts_with("sample_")
    );
    assert!(first["to"]["frame"].as_u64().is_some());
    // The AMC reads back against the database's skeleton.
    let s = read_asf(db.join("sample.asf")).unwrap();
    let clip = read_amc(&out, &s, 120.0).unwrap();
    assert_eq!(clip.frame_count(), 2400);
}

#[test]
fn synth_follows_a_path_from_a_prebuilt_graph_and_refuses_bad_options() {
    let db = common::sample_dir();
    let tmp = tempfile::tempdir().unwrap();
    let graph = tmp.path().join("sample.mgraph");
    let (code, _, err) = mograph(&[
        "build",
        "--db",
        db.to_str().unwrap(),
        "--out",
        graph.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let path = tmp.path().join("path.json");
    std::fs::write(&path, r#"[[0, 0], {"x": 0, "z": 6}, [5, 6]]"#).unwrap();
    let out = tmp.path().join("path.amc");
    // No --db: the graph records its folder.
    let (code, stdout, err) = mograph(&[
        "synth",
        "--graph",
        graph.to_str().unwrap(),
        "--seconds",
        "60",
        "--path",
        path.to_str().unwrap(),
        "--blend",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let s = read_asf(db.join("sample.asf")).unwrap();
    let clip = read_amc(&out, &s, 120.0).unwrap().to_clip(&s);
    // The 11 m path ends well before the 60 s limit, near its last point.
    assert!(clip.frame_count() < 60 * 120, "{stdout}");
    let last = clip.pose(clip.frame_count() - 1).root_translation;
    let miss = ((last.x - 5.0).powi(2) + (last.z - 6.0).powi(2)).sqrt();
    assert!(miss < 1.0, "ended {miss} m from the path's end");
    // Bad paths and options: exit 1, one line naming the cause.
    let bad = tmp.path().join("bad.json");
    for (text, want) in [
        ("[[1, 1]]", "at least two distinct points"),
        ("[[0, 0], [1, ", "bad.json:1: not a path"),
        ("{\"x\": 1}", "not a path"),
        // Found by fuzzing: the projection onto this path panicked (`min > max`).
        (
            "[[0, 0], [1e308, 1e308], [-1e308, -1e308]]",
            "path point 1 lies more than 1,000 km from the origin",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let (code, _, err) = mograph(&[
            "synth",
            "--graph",
            graph.to_str().unwrap(),
            "--seconds",
            "5",
            "--path",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 1);
        assert!(err.contains(want), "{text}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    let (code, _, err) = mograph(&[
        "synth",
        "--graph",
        graph.to_str().unwrap(),
        "--seconds",
        "5",
        "--blend",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("--blend"), "{err}");
    // Lengths and rates that overflowed allocations (capacity overflow, an abort at 7.7 PB).
    for (args, want) in [
        (&["--seconds", "1e12"][..], "one run writes at most 1000000"),
        (
            &["--seconds", "1e300"][..],
            "one run writes at most 1000000",
        ),
        (
            &["--seconds", "2", "--fps", "1e308"][..],
            "--fps must be a frame rate",
        ),
        (
            &["--seconds", "2", "--fps", "1e-300"][..],
            "--fps must be a frame rate in [1, 1000], got 1e-300",
        ),
    ] {
        let mut all = vec!["synth", "--graph", graph.to_str().unwrap()];
        all.extend(args);
        all.extend(["--out", out.to_str().unwrap()]);
        let (code, _, err) = mograph(&all);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        // A huge number is shown in exponent form, not as its 301 digits.
        assert!(
            err.len() < 200,
            "{args:?}: a {}-byte error: {err}",
            err.len()
        );
    }
    let (code, _, err) = mograph(&[
        "synth",
        "--graph",
        graph.to_str().unwrap(),
        "--seconds",
        "1e300",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--seconds 1e300 is 1.2") && err.contains("e302 frames"),
        "{err}"
    );
    let walk = common::sample_dir().join("sample_walk_01.amc");
    let asf = common::sample_dir().join("sample.asf");
    let (code, _, err) = mograph(&[
        "inspect",
        walk.to_str().unwrap(),
        "--skeleton",
        asf.to_str().unwrap(),
        "--fps",
        "1e-300",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("--fps must be a frame rate in [1, 1000]"),
        "{err}"
    );
}

#[test]
fn the_cli_reports_malformed_files_on_one_line_with_a_failing_exit_code() {
    let tiny = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tiny.asf");
    for case in common::malformed::cases() {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_mograph"));
        cmd.arg("inspect").arg(&case.file);
        if case.file.extension().unwrap() == "amc" {
            cmd.arg("--skeleton").arg(&tiny);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(!out.status.success(), "{}", case.file.display());
        assert_eq!(
            out.status.code(),
            Some(1),
            "{}: {stderr}",
            case.file.display()
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.starts_with(&format!("{}:{}: ", case.file.display(), case.line)),
            "{stderr}"
        );
    }
}

#[test]
fn inspect_summarises_a_bvh_and_reports_a_broken_one_on_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("two.bvh");
    std::fs::write(
        &file,
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\nMOTION\nFrames: 3\nFrame Time: 0.025\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n",
    )
    .unwrap();
    let (code, out, err) = mograph(&["inspect", file.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "bvh");
    assert_eq!(v["root"], "Hips");
    assert_eq!(v["joints"], 2);
    assert_eq!(v["end_sites"], 1);
    assert_eq!(v["channels"], 9);
    assert_eq!(v["frames"], 3);
    assert_eq!(v["fps"], 40.0);
    // fk: the root at its position channels, the child 10 units above, in metres at --scale.
    let (code, out, err) = mograph(&[
        "fk",
        "--motion",
        file.to_str().unwrap(),
        "--frame",
        "2",
        "--scale",
        "0.01",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints"]["Hips"], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(v["joints"]["Spine"], serde_json::json!([0.0, 0.1, 0.0]));
    assert_eq!(v["metres_per_unit"], 0.01);
    let (code, _, err) = mograph(&["fk", "--motion", file.to_str().unwrap(), "--frame", "3"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("frame 3 is out of range: the file has 3 frames (0 to 2)"),
        "{err}"
    );
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/bvh");
    for broken in bevy_motion_graph::formats::files_with_extension(&dir, "bvh").unwrap() {
        let (code, _, err) = mograph(&["inspect", broken.to_str().unwrap()]);
        assert_eq!(code, 1, "{}: {err}", broken.display());
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with(&format!("{}:", broken.display())), "{err}");
    }
}

#[test]
fn synth_refuses_an_output_name_it_would_not_write() {
    let tmp = tempfile::tempdir().unwrap();
    let db = common::sample_dir();
    for name in ["walk.fbx", "walk", "walk.txt"] {
        let out = tmp.path().join(name);
        let (code, _, err) = mograph(&[
            "synth",
            "--db",
            db.to_str().unwrap(),
            "--seconds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains("cannot write ."), "{err}");
        assert!(err.contains(".amc, .bvh or .glb"), "{err}");
        assert!(!out.exists(), "{name} was written");
    }
}

#[test]
fn convert_writes_an_amc_as_bvh_with_the_same_joint_positions() {
    let dir = common::sample_dir();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("walk.bvh");
    let amc = dir.join("sample_walk_01.amc");
    let (code, text, err) = mograph(&[
        "convert",
        "--motion",
        amc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("1200 frames"), "{text}");
    // The converted file's FK (metres at centimetres) against the Acclaim FK of the same frame.
    let (_, acclaim, _) = mograph(&[
        "fk",
        "--motion",
        amc.to_str().unwrap(),
        "--frame",
        "600",
        "--json",
    ]);
    let (_, bvh, err) = mograph(&[
        "fk",
        "--motion",
        out.to_str().unwrap(),
        "--frame",
        "600",
        "--scale",
        "0.01",
        "--json",
    ]);
    let a: serde_json::Value = serde_json::from_str(&acclaim).unwrap();
    let b: serde_json::Value = serde_json::from_str(&bvh).unwrap_or_else(|_| panic!("{err}"));
    // BVH joints sit at bone starts: Acclaim's `root` and a bone's parent end are BVH origins.
    for (asf_joint, bvh_joint) in [
        ("root", "root"),
        ("lfemur", "ltibia"),
        ("lowerback", "upperback"),
    ] {
        for k in 0..3 {
            let (x, y) = (
                a["joints"][asf_joint][k].as_f64().unwrap(),
                b["joints"][bvh_joint][k].as_f64().unwrap(),
            );
            assert!((x - y).abs() < 1e-5, "{asf_joint}/{bvh_joint}: {x} vs {y}");
        }
    }
    // And back: the .asf is written beside the .amc, with the same bone names and every
    // joint where the original put it.
    let back = tmp.path().join("back.amc");
    let (code, text, err) = mograph(&[
        "convert",
        "--motion",
        out.to_str().unwrap(),
        "--out",
        back.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("back.asf"), "{text}");
    let (code, again, err) = mograph(&[
        "fk",
        "--motion",
        back.to_str().unwrap(),
        "--frame",
        "600",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let c: serde_json::Value = serde_json::from_str(&again).unwrap();
    let joints = a["joints"].as_object().unwrap();
    assert_eq!(joints.len(), c["joints"].as_object().unwrap().len());
    for (name, p) in joints {
        for k in 0..3 {
            let (x, y) = (
                p[k].as_f64().unwrap(),
                c["joints"][name][k].as_f64().unwrap(),
            );
            assert!((x - y).abs() < 1e-5, "{name}: {x} vs {y}");
        }
    }
    let (code, _, err) = mograph(&[
        "convert",
        "--motion",
        out.to_str().unwrap(),
        "--out",
        tmp.path().join("x.fbx").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot convert .bvh to .fbx"), "{err}");
}

/// The format follows `--out`, not the database: one seed gives one motion as AMC and as BVH.
#[test]
fn synth_writes_bvh_with_the_same_motion_as_amc() {
    let tmp = tempfile::tempdir().unwrap();
    let db = common::sample_dir();
    let mut fk = Vec::new();
    for name in ["walk.amc", "walk.bvh"] {
        let out = tmp.path().join(name);
        let (code, text, err) = mograph(&[
            "synth",
            "--db",
            db.to_str().unwrap(),
            "--seconds",
            "3",
            "--seed",
            "4",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(text.contains("360 frames"), "{text}");
        let mut args = vec![
            "fk",
            "--motion",
            out.to_str().unwrap(),
            "--frame",
            "200",
            "--json",
        ];
        let skeleton = db.join("sample.asf");
        if name.ends_with("amc") {
            args.extend(["--skeleton", skeleton.to_str().unwrap()]);
        } else {
            args.extend(["--scale", "0.01"]);
        }
        let (code, json, err) = mograph(&args);
        assert_eq!(code, 0, "{err}");
        fk.push(serde_json::from_str::<serde_json::Value>(&json).unwrap());
    }
    // Acclaim's bone end `lfemur` is BVH's joint `ltibia`.
    for (asf_joint, bvh_joint) in [
        ("root", "root"),
        ("lfemur", "ltibia"),
        ("lowerback", "upperback"),
    ] {
        let b = &fk[1]["joints"][bvh_joint];
        for k in 0..3 {
            let (x, y) = (
                fk[0]["joints"][asf_joint][k].as_f64().unwrap(),
                b[k].as_f64().unwrap(),
            );
            assert!((x - y).abs() < 1e-4, "{asf_joint}/{bvh_joint}: {x} vs {y}");
        }
    }
}

/// `build --json` lists the frames each clip keeps and the speed histograms; `synth --speed`
/// keeps a pace, and path files may give a speed per point.
#[test]
fn build_reports_clips_kept_and_synth_takes_speeds() {
    let dir = common::sample_dir();
    let (code, out, err) = mograph(&["build", "--db", dir.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let clips = v["clips_kept"].as_array().unwrap();
    assert_eq!(clips.len(), v["clips"].as_u64().unwrap() as usize);
    let kept: u64 = clips.iter().map(|c| c["kept"].as_u64().unwrap()).sum();
    assert_eq!(kept, v["frames_kept"].as_u64().unwrap());
    for c in clips {
        assert!(c["kept"].as_u64() <= c["frames"].as_u64());
        assert!(c["name"].as_str().unwrap().starts_with("sample_"));
    }
    let share: f64 = v["motion"]["source"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .sum();
    assert!((share - 1.0).abs() < 1e-9);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paced.amc");
    let path = tmp.path().join("path.json");
    std::fs::write(&path, "[[0, 0, 1.0], [0, 4, 1.5], [3, 4, 1.0]]").unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "synth",
            "--db",
            dir.to_str().unwrap(),
            "--seconds",
            "5",
            "--seed",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        mograph(&args)
    };
    // The sample's jogs run at about 2.9 m/s, its walks at 1.2–1.4: --speed 3 must jog.
    let (code, _, err) = run(&["--speed", "3"]);
    assert_eq!(code, 0, "{err}");
    let skeleton = read_asf(dir.join("sample.asf")).unwrap();
    let poses = read_amc(&out, &skeleton, 120.0)
        .unwrap()
        .to_clip(&skeleton)
        .poses();
    let mut v = bevy_motion_graph::synthesis::ground_speeds(&poses, 120.0, 0.5).split_off(6);
    v.sort_by(f32::total_cmp);
    let median = v[v.len() / 2];
    assert!(
        (2.25..=3.75).contains(&median),
        "--speed 3: median {median} m/s"
    );
    let (code, _, err) = run(&["--path", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&["--speed=-1"]);
    assert_eq!(code, 1);
    assert!(err.contains("--speed"), "{err}");
    std::fs::write(&path, "[[0, 0, 1.0], [0, 4]]").unwrap();
    let (code, _, err) = run(&["--path", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("point 1 has no speed"), "{err}");
}

/// `synth --stick`: a stick file plays and the motion's answers are printed; a malformed stick
/// is refused before any work, on one line naming the entry.
#[test]
fn synth_follows_a_stick_and_names_a_bad_entry() {
    let db = common::sample_dir();
    let tmp = tempfile::tempdir().unwrap();
    let stick = tmp.path().join("stick.json");
    std::fs::write(
        &stick,
        r#"[{"t": 0, "heading": 0, "speed": 1.3}, {"t": 3, "heading": 1.8, "speed": null},
            {"t": 6, "heading": null, "speed": 0}, {"t": 8, "heading": -1.5, "speed": 1.3}]"#,
    )
    .unwrap();
    let out = tmp.path().join("stick.amc");
    let (code, stdout, err) = mograph(&[
        "synth",
        "--db",
        db.to_str().unwrap(),
        "--seconds",
        "11",
        "--seed",
        "2",
        "--stick",
        stick.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("stick: heading changes"), "{stdout}");
    assert!(stdout.contains("2 asked"), "{stdout}");
    let s = read_asf(db.join("sample.asf")).unwrap();
    assert_eq!(read_amc(&out, &s, 120.0).unwrap().frame_count(), 11 * 120);
    let bad = tmp.path().join("bad.json");
    for (text, want) in [
        ("[]", "bad.json: stick entry 0: the stick holds no command"),
        (
            r#"[{"t": 0}, {"t": -2}]"#,
            "bad.json: stick entry 1: t must be a time",
        ),
        (
            r#"[{"t": 0}, {"t": 1, "heading": "north"}]"#,
            "bad.json: stick entry 1: invalid type",
        ),
        (
            r#"[{"t": 0, "haeding": 1}]"#,
            "bad.json: stick entry 0: unknown field `haeding`",
        ),
        (
            r#"[{"t": 0}, {"t": 1}, {"t": 2, "speed": 99}]"#,
            "bad.json: stick entry 2: speed must be between 0 and 15 m/s, got 99",
        ),
        ("[{\"t\": 0}", "bad.json:1: not a stick"),
    ] {
        std::fs::write(&bad, text).unwrap();
        let (code, stdout, err) = mograph(&[
            "synth",
            "--db",
            db.to_str().unwrap(),
            "--seconds",
            "5",
            "--stick",
            bad.to_str().unwrap(),
            "--out",
            tmp.path().join("x.amc").to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{text}: {stdout}");
        assert_eq!(err.lines().count(), 1, "{text}: {err}");
        assert!(err.contains(want), "{text}: {err}");
        assert!(!tmp.path().join("x.amc").exists());
    }
}

/// A `.glb` is a database for every command that takes `--db`: `inspect` lists its joints and
/// clips, `build` and `synth` run on it, and what needs an Acclaim skeleton says so in one line.
#[test]
fn a_glb_is_a_database() {
    let dir = tempfile::tempdir().unwrap();
    let sample = common::sample_dir();
    let glb = dir.path().join("walk.glb");
    let glb_s = glb.to_str().unwrap();
    let (code, _, err) = mograph(&[
        "synth",
        "--db",
        sample.to_str().unwrap(),
        "--seconds",
        "10",
        "--out",
        glb_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = mograph(&["inspect", glb_s, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "gltf");
    assert_eq!(v["fps"], 120.0);
    assert_eq!(v["clips"][0]["name"], "walk");
    assert_eq!(v["clips"][0]["frames"], 1200);
    let speed = v["clips"][0]["root_speed"].as_f64().unwrap();
    assert!(
        (0.5..3.0).contains(&speed) && v["clips"][0]["in_place"] == false,
        "{out}"
    );
    let graph = dir.path().join("walk.mgraph");
    let (code, out, err) = mograph(&[
        "build",
        "--db",
        glb_s,
        "--out",
        graph.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert!(v["edges"].as_u64().unwrap() > 0, "{out}");
    // Five seconds of the same graph and seed, written as `out`.
    let synth = |out: &Path| {
        mograph(&[
            "synth",
            "--db",
            glb_s,
            "--graph",
            graph.to_str().unwrap(),
            "--seconds",
            "5",
            "--seed",
            "5",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let again = dir.path().join("again.glb");
    let (code, _, err) = synth(&again);
    assert_eq!(code, 0, "{err}");
    let back = bevy_motion_graph::formats::gltf::read_gltf(&again, &Default::default()).unwrap();
    assert_eq!(back.clips[0].frame_count(), 600);
    let amc = dir.path().join("walk.amc");
    let (code, _, err) = synth(&amc);
    assert_eq!(code, 1);
    assert!(
        err.contains("no Acclaim skeleton") && err.trim().lines().count() == 1,
        "{err}"
    );
    assert!(!amc.exists());
    // .bvh is written from the core: the same motion (the same graph and seed) as the .glb,
    // every joint within 0.1 mm of where the glTF puts it, on every frame.
    let bvh = dir.path().join("again.bvh");
    let (code, out, err) = synth(&bvh);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("BVH"), "{out}");
    let file =
        bevy_motion_graph::formats::parse_bvh(std::fs::read_to_string(&bvh).unwrap()).unwrap();
    assert_eq!(file.frame_count(), 600);
    let sk = &back.skeleton;
    let mut fk = bevy_motion_graph::skeleton::JointTransforms::default();
    let mut at = bevy_motion_graph::formats::bvh::fk::BvhPose::default();
    let mut worst: f64 = 0.0;
    for (f, pose) in back.clips[0].poses().iter().enumerate() {
        bevy_motion_graph::skeleton::forward_kinematics(sk, pose, &mut fk);
        bevy_motion_graph::formats::bvh::fk::bvh_forward_kinematics(&file, f, &mut at);
        // A bone's BVH joint stands at its start: its parent's end (or the root).
        for bone in sk.bones() {
            let j = file.joint_index(&bone.name).unwrap();
            let start = fk.positions[bone.parent.map_or(0, |p| p + 1)].as_dvec3();
            worst = worst.max((at.positions[j] / 100.0 - start).length());
        }
    }
    eprintln!("bvh out of a glb: largest joint distance {worst:.2e} m");
    assert!(worst < 1e-4, "{worst} m");
}

/// `inspect` says which clips of a glTF file travel and which stay in place (a game pack's
/// walk whose hips never leave the spot).
#[test]
fn inspect_says_a_glb_clip_is_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let db = bevy_motion_graph::database::Database::load_dir(&common::sample_dir(), None, 120.0)
        .unwrap();
    let mut poses = db.clips[0].poses();
    for p in &mut poses {
        (p.root_translation.x, p.root_translation.z) = (0.0, 0.0);
    }
    let mesh = bevy_motion_graph::mannequin::mannequin(&db.skeleton);
    let glb = bevy_motion_graph::formats::gltf::write_glb(
        &db.skeleton,
        &mesh,
        &poses,
        120.0,
        "on_the_spot",
    );
    let path = dir.path().join("spot.glb");
    std::fs::write(&path, glb).unwrap();
    let (code, out, err) = mograph(&["inspect", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["clips"][0]["in_place"], true, "{out}");
    let (code, out, _) = mograph(&["inspect", path.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        out.contains("on_the_spot") && out.contains("in place"),
        "{out}"
    );
}

/// A Blender character's own file in the CLI, as a new user tries it: `inspect --json` names
/// the joints kept and the control rig's helpers dropped, `build --json` keeps every clip by
/// its animation's name, `synth --speed` writes a `.glb` on the same skeleton; a cut file and
/// a file of two different skins are one-line errors, exit code 1, nothing written.
#[test]
fn a_blender_character_through_the_cli() {
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu16_character.glb");
    let f = fixture.to_str().unwrap();
    let (code, out, err) = mograph(&["inspect", f, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints_dropped"].as_array().unwrap().len(), 10, "{out}");
    let kept = v["joints_kept"].as_array().unwrap();
    assert!(kept.iter().any(|j| j == "lfemur") && !kept.iter().any(|j| j == "Master"));
    assert_eq!(v["fps"], 30.0);
    let (code, out, err) = mograph(&["build", "--db", f, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    let clips = v["clips_kept"].as_array().unwrap();
    let names: Vec<&str> = clips.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["idle", "jog", "jump", "run", "turn_left", "walk"]);
    assert!(
        clips.iter().all(|c| c["kept"].as_u64().unwrap() > 0),
        "{out}"
    );
    let dir = tempfile::tempdir().unwrap();
    let walk = dir.path().join("walk.glb");
    let (code, _, err) = mograph(&[
        "synth",
        "--db",
        f,
        "--seconds",
        "10",
        "--speed",
        "1.4",
        "--seed",
        "2",
        "--out",
        walk.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let back = bevy_motion_graph::formats::gltf::read_gltf(&walk, &Default::default()).unwrap();
    assert_eq!(back.skeleton.joint_count(), 31);
    assert_eq!(back.clips[0].frame_count(), 300);

    let bytes = std::fs::read(&fixture).unwrap();
    let cut = dir.path().join("cut.glb");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    // Two skins of different joints, none named.
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let mut json = gltf.document.into_json();
    json.buffers[0].uri = Some("two.bin".into());
    let mut other = json.skins[0].clone();
    other.joints.truncate(5);
    other.inverse_bind_matrices = None;
    json.skins.push(other);
    std::fs::write(dir.path().join("two.bin"), gltf.blob.unwrap()).unwrap();
    let two = dir.path().join("two.gltf");
    std::fs::write(&two, gltf::json::serialize::to_string(&json).unwrap()).unwrap();
    for (bad, says) in [
        (&cut, "not a glTF file"),
        (&two, "skins with different joints"),
    ] {
        let graph = dir.path().join("g.mgraph");
        let (code, _, err) = mograph(&[
            "build",
            "--db",
            bad.to_str().unwrap(),
            "--out",
            graph.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains(bad.to_str().unwrap()) && err.contains(says),
            "{err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!graph.exists());
    }
}
