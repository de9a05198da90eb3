//! The `mpmsph` command: a good scene checks, a bad one is refused with its
//! file, line and column and a non-zero exit code, and nothing is written.

use std::process::Command;

fn mpmsph(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mpmsph")).args(args).output().expect("the binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn check_accepts_the_default_scene_and_says_what_would_run() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/plate_hole.toml");
    let (ok, out, err) = mpmsph(&["check", path]);
    assert!(ok, "{err}");
    assert!(out.contains("SPH") && out.contains("MPM") && out.contains("stability limit"), "{out}");
    assert!(out.contains("active: ") && out.contains("damping"), "{out}");
}

#[test]
fn a_bad_scene_is_refused_with_its_position_and_no_output() {
    let dir = std::env::temp_dir().join(format!("mpmsph-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("bad.toml");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/plate_hole.toml"))
        .unwrap()
        .replace("density = 8960.0", "density = -1.0");
    std::fs::write(&scene, &text).unwrap();
    let line = text.lines().position(|l| l.starts_with("density = -1.0")).unwrap() + 1;
    let out = dir.join("out");
    let (ok, _, err) = mpmsph(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains(&format!("bad.toml:{line}:1: `materials.copper.density`: must be positive")), "{err}");
    assert!(!out.exists(), "a refused scene must not create its output folder");
    // An error found only when building is placed in the file too.
    let text = text.replace("density = -1.0", "density = 8960.0").replace("courant = 0.2", "courant = 0.2\ndt = 1.0");
    std::fs::write(&scene, &text).unwrap();
    let line = text.lines().position(|l| l.starts_with("dt = 1.0")).unwrap() + 1;
    let (ok, _, err) = mpmsph(&["check", scene.to_str().unwrap()]);
    assert!(
        !ok && err.contains(&format!("bad.toml:{line}:1: `numerics.dt`")) && err.contains("stability limit"),
        "{err}"
    );
    let (ok, _, err) = mpmsph(&["run", dir.join("missing.toml").to_str().unwrap()]);
    assert!(!ok && err.contains("missing.toml"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn validate_prints_a_table_and_fails_on_unknown_cases() {
    let (ok, out, err) = mpmsph(&["validate", "bar-compression"]);
    assert!(ok, "{err}");
    assert!(out.contains("pass ") && !out.contains("FAIL") && out.contains("all checks passed"), "{out}");
    let (ok, _, err) = mpmsph(&["validate", "no-such-case"]);
    assert!(!ok && err.contains("unknown case `no-such-case`") && err.contains("plate-hole"), "{err}");
}

#[test]
fn the_default_scene_writes_complete_results() {
    let dir = std::env::temp_dir().join(format!("mpmsph-default-{}", std::process::id()));
    let (ok, out, err) = mpmsph(&["--out", dir.to_str().unwrap(), "--threads", "2"]);
    assert!(ok, "{err}");
    assert!(out.contains("time by stage") && out.contains("particles.pvd"), "{out}");
    // It says what accuracy its resolution has: at 5 particles per hole
    // radius the stress concentration is within 10 % of Howland's 3.14.
    let scf: f64 = out
        .split("stress concentration ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no accuracy line: {out}"));
    assert!((scf / mpmsph::cases::plate_hole::SCF_HOWLAND - 1.0).abs() < 0.1, "stress concentration {scf}");
    // summary.json parses and says what ran.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["sph_particles"].as_u64().unwrap() > 0 && summary["mpm_particles"].as_u64().unwrap() > 0);
    assert!(summary["end"]["kinetic"].as_f64().unwrap().is_finite());
    // Every frame the collection lists exists, and nothing was left half written.
    let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
    let frames: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap()).collect();
    assert!(frames.len() >= 2, "{pvd}");
    for f in &frames {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(text.trim_end().ends_with("</VTKFile>"), "{f} is incomplete");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    // The probe has one row per point plus the header.
    let probe = std::fs::read_to_string(dir.join("probe_midline.csv")).unwrap();
    assert_eq!(probe.lines().count(), 42);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_stopped_at_a_step_resumes_from_its_checkpoint() {
    let dir = std::env::temp_dir().join(format!("mpmsph-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ok, text, err) = mpmsph(&["default-scene"]);
    assert!(ok, "{err}");
    let text = text.replace("end_time = 0.00030286630714", "steps = 40");
    assert!(text.contains("steps = 40"));
    let scene = dir.join("short.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let (ok, stdout, err) = mpmsph(&["run", s, "--out", o, "--until-step", "25", "--checkpoint-every", "10"]);
    assert!(ok, "{err}");
    assert!(stdout.contains("stopped: asked to stop at step 25"), "{stdout}");
    let (ok, _, err) = mpmsph(&["run", s, "--resume", o, "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--resume"), "{err}");
    let (ok, _, err) = mpmsph(&["run", s, "--resume", o]);
    assert!(ok, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["resumed_from"].as_u64(), Some(25));
    assert_eq!(summary["end"]["step"].as_u64(), Some(40));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_accuracy_cost_study_writes_its_tables_and_refuses_what_it_cannot_do() {
    let dir = std::env::temp_dir().join(format!("mpmsph-study-{}", std::process::id()));
    let (ok, out, err) = mpmsph(&["study", "accuracy-cost", "wave", "--levels", "2", "--out", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("observed order"), "{out}");
    let csv = std::fs::read_to_string(dir.join("accuracy_cost.csv")).unwrap();
    // A header and every configuration at 2 levels, every error finite.
    let configs = mpmsph::cases::study::Config::sweep().len();
    assert_eq!(csv.lines().count(), 1 + configs * 2, "{csv}");
    for line in csv.lines().skip(1) {
        let error: f64 = line.split(',').nth(6).unwrap().parse().unwrap();
        assert!(error.is_finite() && error >= 0.0, "{line}");
    }
    assert!(dir.join("wave_error_vs_cell.png").exists() && dir.join("accuracy_cost.md").exists());
    let (ok, _, err) = mpmsph(&["study", "speed", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("unknown study"), "{err}");
    let (ok, _, err) = mpmsph(&["study", "accuracy-cost", "plate", "--levels", "2", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("unknown case"), "{err}");
    let (ok, _, err) = mpmsph(&["study", "accuracy-cost", "--levels", "1", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--levels"), "{err}");
    let (ok, _, err) = mpmsph(&["study", "accuracy-cost", "--config", "sph/fast", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("unknown configuration `sph/fast`") && err.contains("mpm/gimp/cubic"), "{err}");
    // One configuration named: only its rows.
    let sub = dir.join("one");
    let label = mpmsph::cases::study::Config::BASELINE.label();
    let (ok, _, err) = mpmsph(&[
        "study",
        "accuracy-cost",
        "wave",
        "--levels",
        "2",
        "--config",
        &label,
        "--out",
        sub.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let csv = std::fs::read_to_string(sub.join("accuracy_cost.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.contains(&label)), "{csv}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Hostile input (issue 26): each is refused with the field that caused it,
/// or stops the run with a non-zero exit and a summary that says why.
#[test]
fn hostile_scenes_are_refused_or_stopped_never_run_forever() {
    let dir = std::env::temp_dir().join(format!("mpmsph-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/bar_compression.toml")).unwrap();
    let check = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        mpmsph(&["check", path.to_str().unwrap()])
    };
    // A name that would put the output outside `out/`.
    for bad in ["../../escape", "/etc", "", "."] {
        let (ok, _, err) =
            check("name.toml", &base.replace("name = \"bar-compression\"", &format!("name = \"{bad}\"")));
        assert!(!ok && err.contains("`name`") && err.contains("output folder"), "{bad:?}: {err}");
    }
    // Time steps that would never end the run, named by what set them.
    let (ok, _, err) = check("end.toml", &base.replace("end_time = ", "end_time = 1e308 # "));
    assert!(!ok && err.contains("`run.end_time`") && err.contains("steps of"), "{err}");
    let (ok, _, err) = check("courant.toml", &base.replace("courant = 0.1", "courant = 1e-300"));
    assert!(!ok && err.contains("`run.end_time`") && err.contains("more than mpmsph allows"), "{err}");
    let (ok, _, err) = check("dt.toml", &base.replace("courant = 0.1", "dt = 1e-300"));
    assert!(!ok && err.contains("`run.end_time`"), "{err}");
    // A file without bound is not read to its end.
    if std::path::Path::new("/dev/zero").exists() {
        let (ok, _, err) = mpmsph(&["check", "/dev/zero"]);
        assert!(!ok && err.contains("larger than a scene may be"), "{err}");
    }
    let (ok, _, err) = mpmsph(&["--threads", "100000", "check", dir.join("end.toml").to_str().unwrap()]);
    assert!(!ok && err.contains("--threads") && err.contains("per core"), "{err}");
    let (ok, _, err) = check("probe.toml", &base.replace("points = 21", "points = 1000000000000"));
    assert!(!ok && err.contains("`output.probe[0].points`"), "{err}");
    // A time series that would hold more rows than memory should.
    let (ok, _, err) = check("series.toml", &base.replace("points = 21", "points = 1000000\nevery = 1"));
    assert!(!ok && err.contains("`output.probe[0].every`") && err.contains("rows"), "{err}");
    // A prescribed node velocity near the largest float throws points off
    // the grid: named, not a panic.
    let impact = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/hard/impact_1d.toml")).unwrap();
    let scene = dir.join("nodes.toml");
    std::fs::write(&scene, impact.replace("value = 0.0", "value = 1e300")).unwrap();
    let (ok, _, err) = mpmsph(&["run", scene.to_str().unwrap(), "--out", dir.join("nodes-out").to_str().unwrap()]);
    assert!(!ok && err.contains("outside the grid") && !err.contains("panicked"), "{err}");
    // A load near the largest float: the run stops, says why, exits non-zero.
    let scene = dir.join("huge.toml");
    std::fs::write(&scene, base.replace("stress = -1.0e6", "stress = -1.0e305")).unwrap();
    let out = dir.join("huge-out");
    let (ok, _, err) = mpmsph(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!ok, "a run to infinity reported success: {err}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
    assert!(summary.contains("\"stopped\"") && !summary.contains("\"stopped\": null"), "{summary}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Faults (issue 26): a signal stops a run cleanly and it resumes exactly; a
/// corrupted or extended checkpoint is refused; a full disk leaves no
/// partial or temporary file; a scene too large for the machine's memory
/// is refused before anything is allocated; a bad selection names its field.
#[test]
fn signals_corruption_full_disks_and_memory_are_reported_not_suffered() {
    let dir = std::env::temp_dir().join(format!("mpmsph-faults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/bar_compression.toml")).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let summary = |out: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };

    // SIGINT mid-run: the step under way finishes, then checkpoint, summary
    // and exit 130; resumed, it ends where a run never interrupted does.
    let long = write("long.toml", &base.replace("end_time = 1.0583005244258363e-2", "end_time = 10.0"));
    let out = dir.join("interrupted");
    let child = Command::new(env!("CARGO_BIN_EXE_mpmsph"))
        .args(["run", &long, "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let ended = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&ended.stderr);
    assert_eq!(ended.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted after step") && err.contains("--resume"), "{err}");
    let s = summary(&out);
    assert!(s["stopped"].as_str().is_some_and(|w| w.contains("interrupted")), "{s}");
    let step = s["end"]["step"].as_u64().unwrap();
    assert!(step > 0);
    let until = (step + 200).to_string();
    let (ok, _, err) = mpmsph(&["run", &long, "--resume", out.to_str().unwrap(), "--until-step", &until]);
    assert!(ok, "{err}");
    let whole = dir.join("whole");
    let (ok, _, err) = mpmsph(&["run", &long, "--out", whole.to_str().unwrap(), "--until-step", &until]);
    assert!(ok, "{err}");
    assert_eq!(summary(&out)["end"]["kinetic"], summary(&whole)["end"]["kinetic"]);
    assert_eq!(summary(&out)["end"]["momentum"], summary(&whole)["end"]["momentum"]);

    // A checkpoint with one byte changed, or one byte more, is refused.
    let cp = whole.join("checkpoint.bin");
    let good = std::fs::read(&cp).unwrap();
    let mut flipped = good.clone();
    flipped[good.len() / 2] ^= 0x10;
    std::fs::write(&cp, &flipped).unwrap();
    let (ok, _, err) = mpmsph(&["run", &long, "--resume", whole.to_str().unwrap()]);
    assert!(!ok && err.contains("checkpoint") && err.contains("corrupted"), "{err}");
    let mut longer = good.clone();
    longer.push(0);
    std::fs::write(&cp, &longer).unwrap();
    let (ok, _, err) = mpmsph(&["run", &long, "--resume", whole.to_str().unwrap()]);
    assert!(!ok && err.contains("after its end"), "{err}");

    // A disk that fills (a file-size limit of 8 KiB, its signal ignored so
    // writes fail with EFBIG): the error names the file, and no partial or
    // temporary file is left.
    let fine = write(
        "fine.toml",
        &format!(
            "{}\n[output]\nvtk_every = 1000\n",
            base.replace("cell = 0.1", "cell = 0.01")
                .replace("spacing = 0.05", "spacing = 0.005")
                .replace("end_time = ", "steps = 2000 # ")
        ),
    );
    let full = dir.join("full");
    let script =
        format!("trap '' XFSZ; ulimit -f 8; exec {} run {fine} --out {}", env!("CARGO_BIN_EXE_mpmsph"), full.display());
    let ended = Command::new("bash").args(["-c", &script]).output().unwrap();
    let err = String::from_utf8_lossy(&ended.stderr);
    assert!(!ended.status.success(), "a run on a full disk reported success: {err}");
    assert!(err.contains("particles_000000.vtu") && !err.contains("panicked"), "{err}");
    for f in std::fs::read_dir(&full).unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with(".tmp-"), "a temporary file was left: {name}");
    }

    // More memory than any machine has: refused by `check`, before filling.
    let plate = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/plate_hole.toml")).unwrap();
    let huge = write(
        "huge.toml",
        &plate.replace("cell = 0.001", "cell = 0.00002").replace("spacing = 0.0005", "spacing = 0.00001"),
    );
    let (ok, _, err) = mpmsph(&["check", &huge]);
    assert!(!ok && err.contains("`bodies[0].spacing`") && err.contains("available"), "{err}");

    // A bad value inside a selection names the selection and the key.
    let side = write("side.toml", &base.replacen("side = \"min\"", "side = \"top\"", 1));
    let (ok, _, err) = mpmsph(&["check", &side]);
    assert!(!ok && err.contains("side.toml:37:") && err.contains("`traction[0].where`"), "{err}");
    assert!(err.contains("layers.side") && err.contains("`min` or `max`"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
