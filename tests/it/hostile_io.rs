//! Hostile files, round two (issue 30): XML, imported models, crashes in
//! the middle of writing a report, special files, and the options a user
//! hands the tool. Each test fails on the code before the issue: an abort,
//! a hang, a silent acceptance, an injected line or a lost report.

use crate::motion_id::{scratch, simulate, write_loads, write_mot};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs the binary in `dir` with `env`, killed after `limit` (a hang is a
/// failure, reported as exit code -9).
fn run_env(
    args: &[&str],
    dir: &Path,
    env: &[(&str, &str)],
    limit: Duration,
) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_touchdown"));
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            return (
                -9,
                String::from_utf8_lossy(&out.stdout).into(),
                format!(
                    "killed after {limit:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                ),
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn run(args: &[&str], dir: &Path) -> (i32, String, String) {
    run_env(args, dir, &[], Duration::from_secs(120))
}

/// Exit 2, nothing on stdout, and stderr holding every needle.
fn refused(args: &[&str], dir: &Path, needles: &[&str]) {
    let (code, out, err) = run_env(args, dir, &[], Duration::from_secs(60));
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(out.is_empty(), "{args:?} printed {out}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err}\nlacks: {n}");
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn exported_osim(dir: &Path) -> String {
    let (code, osim, err) = run(&["export", "--model", "gymnast", "--format", "osim"], dir);
    assert_eq!(code, 0, "{err}");
    osim
}

#[test]
fn xml_nested_beyond_the_limit_is_refused_at_its_line_not_a_stack_overflow() {
    let dir = scratch("io-deep");
    let d = 20_000;
    let deep = format!(
        "<OpenSimDocument>\n<Model name=\"m\">\n{}{}</Model></OpenSimDocument>\n",
        "<a>".repeat(d),
        "</a>".repeat(d)
    );
    std::fs::write(dir.join("deep.osim"), &deep).unwrap();
    refused(
        &["import", "deep.osim"],
        &dir,
        &["deep.osim:3:", "nested more than 256 deep"],
    );
    let loads = deep
        .replace("Model name=\"m\"", "ExternalLoads")
        .replace("</Model>", "</ExternalLoads>");
    std::fs::write(dir.join("deep.xml"), loads).unwrap();
    let rec = simulate(30);
    write_mot(&rec, &dir.join("m.mot"), None);
    refused(
        &[
            "id",
            "--model",
            "gymnast",
            "--motion",
            "m.mot",
            "--external-loads",
            "deep.xml",
        ],
        &dir,
        &["deep.xml:3:", "nested more than 256 deep"],
    );
}

/// The report directory written by `paper`, its files and contents.
fn report(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// Whether `dir` holds a complete report: its marker lists every other
/// file, and `report.md` and `report.json` are among them.
fn complete(dir: &Path) -> bool {
    let Ok(marker) = std::fs::read_to_string(dir.join(".touchdown-report")) else {
        return false;
    };
    let listed: Vec<&str> = marker.lines().skip(1).collect();
    let present: Vec<String> = listing(dir)
        .into_iter()
        .filter(|n| n != ".touchdown-report")
        .collect();
    listed.contains(&"report.md")
        && listed.contains(&"report.json")
        && listed.len() == present.len()
        && listed.iter().all(|l| present.iter().any(|p| p == l))
}

#[test]
fn a_report_survives_a_crash_at_every_step_and_the_next_run_cleans_up() {
    let dir = scratch("io-crash");
    let limit = Duration::from_secs(120);
    // A first report, and its contents with another model, so that the old
    // and the new report differ.
    let (code, _, err) = run(&["paper", "--out", "rep"], &dir);
    assert_eq!(code, 0, "{err}");
    let first = report(&dir.join("rep"));
    for step in ["staging", "staged", "swapped", "removing"] {
        let (code, _, err) = run_env(
            &["paper", "--model", "gymnast_rich", "--out", "rep"],
            &dir,
            &[("TOUCHDOWN_TEST_CRASH_AT", step)],
            limit,
        );
        assert_ne!(code, 0, "{step}: the crash hook did not fire: {err}");
        assert!(
            complete(&dir.join("rep")),
            "{step}: no complete report after the crash: {:?}",
            listing(&dir.join("rep"))
        );
        let now = report(&dir.join("rep"));
        let expected_new = matches!(step, "swapped" | "removing");
        assert_eq!(
            now != first,
            expected_new,
            "{step}: which report is in place"
        );
        let left = listing(&dir);
        // The next run removes what the crash left and says so.
        let (code, _, err) = run(&["paper", "--out", "rep"], &dir);
        assert_eq!(code, 0, "{step}: {err}");
        assert_eq!(
            listing(&dir),
            vec!["rep".to_string()],
            "{step}: left {left:?}"
        );
        if left.len() > 1 {
            assert!(
                err.contains("note: removed") && err.contains("stopped"),
                "{step}: {err}"
            );
        }
        assert_eq!(report(&dir.join("rep")), first, "{step}");
    }
}

#[test]
fn a_report_moved_aside_by_a_crashed_two_rename_swap_is_put_back() {
    let dir = scratch("io-aside");
    let (code, _, err) = run(&["paper", "--out", "rep"], &dir);
    assert_eq!(code, 0, "{err}");
    let first = report(&dir.join("rep"));
    // What the two-rename swap (systems without RENAME_EXCHANGE) leaves
    // when killed between its renames: no target, the previous report in
    // its holder, and the new one staged; the process is gone (a PID
    // beyond Linux's limit).
    let holder = dir.join(".rep.touchdown-old-4294967294-0");
    std::fs::create_dir(&holder).unwrap();
    std::fs::rename(dir.join("rep"), holder.join("report")).unwrap();
    let stage = dir.join(".rep.touchdown-new-4294967294-0");
    std::fs::create_dir(&stage).unwrap();
    std::fs::write(stage.join("report.md"), "half").unwrap();
    // A directory of another, running process is left alone.
    let running = dir.join(format!(".rep.touchdown-new-{}-0", std::process::id()));
    std::fs::create_dir(&running).unwrap();
    let (code, _, err) = run(&["paper", "--out", "rep"], &dir);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("note: restored the previous report"), "{err}");
    assert!(err.contains("note: removed"), "{err}");
    assert_eq!(report(&dir.join("rep")), first);
    let running_name = running.file_name().unwrap().to_string_lossy().into_owned();
    assert_eq!(listing(&dir), vec![running_name, "rep".to_string()]);
}

#[test]
fn import_escapes_the_file_name_and_refuses_names_that_are_not_the_specs() {
    let dir = scratch("io-inject");
    let osim = exported_osim(&dir);
    // A newline in the file name would add a load contact to the spec.
    let name =
        "x\n[[contact]]\nname = \"evil\"\nsegment = \"foot\"\nat = \"0 m\"\nload = true\n#.osim";
    std::fs::write(dir.join(name), &osim).unwrap();
    std::fs::write(dir.join("plain.osim"), &osim).unwrap();
    let (code, spec, err) = run(&["import", name], &dir);
    assert_eq!(code, 0, "{err}");
    let (_, plain, _) = run(&["import", "plain.osim"], &dir);
    let contacts = |s: &str| s.lines().filter(|l| *l == "[[contact]]").count();
    assert_eq!(contacts(&spec), contacts(&plain), "{spec}");
    assert!(contacts(&plain) > 0);
    assert!(!spec.contains("\"evil\"\nsegment"), "{spec}");
    // Both specs derive (the derivation is the judge of a spec).
    touchdown_derive::parse("injected.toml", &spec).unwrap();
    // Names that would break the spec: refused at their line.
    let cases = [
        (
            osim.replace("foot", "fo ot"),
            "the body `fo ot` may hold only ASCII letters",
        ),
        (
            osim.replacen("<PinJoint name=\"knee\">", "<PinJoint name=\"fn\">", 1),
            "is a Rust keyword",
        ),
        (
            osim.replacen("<Body name=\"foot\">", "<Body name=\"shank\">", 1),
            "named twice",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        assert_ne!(text, &osim, "case {i} changed nothing");
        let f = format!("n{i}.osim");
        std::fs::write(dir.join(&f), text).unwrap();
        refused(&["import", &f], &dir, &[&format!("{f}:"), want]);
    }
}

#[test]
fn import_refuses_what_the_derivation_would_refuse_at_the_osim_line() {
    let dir = scratch("io-import-limits");
    let osim = exported_osim(&dir);
    let long = "a".repeat(2 << 20);
    let cases = [
        (
            osim.replacen("<mass>40.068</mass>", "<mass>1e300</mass>", 1),
            "mass 1e300 kg",
            "[0.000001, 1000000] kg",
        ),
        (
            osim.replacen(
                "<Model name=\"gymnast\">",
                &format!("<Model name=\"{long}\">"),
                1,
            ),
            "the spec would be",
            "1048576 bytes",
        ),
    ];
    for (i, (text, want, limit)) in cases.iter().enumerate() {
        let f = format!("l{i}.osim");
        std::fs::write(dir.join(&f), text).unwrap();
        refused(&["import", &f], &dir, &[&format!("{f}:"), want, limit]);
    }
    // A negative moment of inertia.
    let inertia = osim.find("<inertia>").unwrap();
    let end = osim[inertia..].find("</inertia>").unwrap() + inertia;
    let neg = format!(
        "{}<inertia>0.1 0.1 -0.5 0 0 0{}",
        &osim[..inertia],
        &osim[end..]
    );
    std::fs::write(dir.join("neg.osim"), neg).unwrap();
    refused(
        &["import", "neg.osim"],
        &dir,
        &["neg.osim:", "moment of inertia Izz -0.5"],
    );
    // A chain of 10 000 bodies: refused at the 501st, at once.
    let mut chain = String::from("<OpenSimDocument><Model name=\"chain\"><BodySet><objects>\n");
    for k in 0..10_000 {
        chain.push_str(&format!("<Body name=\"b{k}\"><mass>1</mass></Body>\n"));
    }
    chain.push_str("</objects></BodySet></Model></OpenSimDocument>\n");
    std::fs::write(dir.join("chain.osim"), chain).unwrap();
    refused(
        &["import", "chain.osim"],
        &dir,
        &["chain.osim:502:", "more than 500 bodies"],
    );
    // A structure error names its line.
    let orphan = osim.replacen("<JointSet>", "<JointSet><!-- -->", 1);
    let knee = orphan.find("<PinJoint name=\"knee\">").unwrap();
    let knee_end = orphan[knee..].find("</PinJoint>").unwrap() + knee + "</PinJoint>".len();
    let orphan = format!("{}{}", &orphan[..knee], &orphan[knee_end..]);
    std::fs::write(dir.join("orphan.osim"), &orphan).unwrap();
    let line = 1 + orphan[..orphan.find("<Body name=\"shank\">").unwrap()]
        .matches('\n')
        .count();
    refused(
        &["import", "orphan.osim"],
        &dir,
        &[&format!(
            "orphan.osim:{line}: body shank is the child of no joint"
        )],
    );
}

#[test]
fn special_files_are_refused_unread_by_every_reader() {
    let dir = scratch("io-fifo");
    let fifo = dir.join("pipe");
    let status = Command::new("mkfifo").arg(&fifo).status();
    if !status.is_ok_and(|s| s.success()) {
        eprintln!("skipped: no mkfifo here");
        return;
    }
    let rec = simulate(30);
    write_mot(&rec, &dir.join("m.mot"), None);
    let cases: [&[&str]; 6] = [
        &["inverse", "--model", "gymnast", "--state", "pipe"],
        &["id", "--model", "gymnast", "--motion", "pipe"],
        &[
            "id",
            "--model",
            "gymnast",
            "--motion",
            "m.mot",
            "--external-loads",
            "pipe",
        ],
        &[
            "id",
            "--model",
            "gymnast",
            "--motion",
            "m.mot",
            "--loads",
            "pipe",
            "--apply",
            "foot=ground",
        ],
        &[
            "simulate",
            "--model",
            "gymnast",
            "--height",
            "0.5",
            "--surface",
            "rigid",
            "--plan",
            "pipe",
        ],
        &["import", "pipe"],
    ];
    for args in cases {
        refused(
            args,
            &dir,
            &["pipe", "is a FIFO (named pipe), not a regular file"],
        );
    }
    refused(&["import", "/dev/zero"], &dir, &["is a character device"]);
}

#[test]
fn options_outside_their_range_exit_2() {
    let dir = scratch("io-options");
    let rec = simulate(30);
    write_mot(&rec, &dir.join("m.mot"), None);
    for bad in ["nan", "-5", "0", "inf", "2e6"] {
        refused(
            &[
                "id",
                "--model",
                "gymnast",
                "--motion",
                "m.mot",
                "--lowpass",
                bad,
            ],
            &dir,
            &[
                "--lowpass",
                "admissible range (0, 1000000] Hz (or -1: none)",
            ],
        );
    }
    let (code, _, err) = run(
        &[
            "id",
            "--model",
            "gymnast",
            "--motion",
            "m.mot",
            "--lowpass",
            "-1",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    for (arg, value) in [
        ("--height", "-inf"),
        ("--height", "-0.5"),
        ("--height", "NaN"),
    ] {
        refused(
            &[
                "predict",
                "--model",
                "gymnast",
                arg,
                value,
                "--surface",
                "rigid",
            ],
            &dir,
            &["--height", "admissible range [0.05, 10] m"],
        );
    }
    let heights: Vec<String> = (1..=33)
        .map(|k| format!("{}", 0.05 + 0.01 * k as f64))
        .collect();
    refused(
        &[
            "predict",
            "--model",
            "gymnast",
            "--sweep",
            "--heights",
            &heights.join(","),
        ],
        &dir,
        &["--heights: 33 values given; at most 32 are taken"],
    );
    let mut many = vec![
        "id", "--model", "gymnast", "--motion", "m.mot", "--loads", "m.mot",
    ];
    for _ in 0..65 {
        many.extend(["--apply", "foot=ground"]);
    }
    refused(&many, &dir, &["65 values given; at most 64 are taken"]);
    // A typo in a plan is not another landing: refused when read.
    std::fs::write(
        dir.join("typo.json"),
        r#"{"posture": [], "nodes": [], "activation": [], "gain": []}"#,
    )
    .unwrap();
    refused(
        &[
            "simulate",
            "--model",
            "gymnast",
            "--height",
            "0.32",
            "--surface",
            "rigid",
            "--plan",
            "typo.json",
        ],
        &dir,
        &["--plan typo.json", "unknown field `gain`"],
    );
}

#[test]
fn outputs_that_clash_or_name_a_directory_are_refused_before_anything_is_written() {
    let dir = scratch("io-clash");
    let rec = simulate(30);
    write_mot(&rec, &dir.join("m.mot"), None);
    let before = listing(&dir);
    refused(
        &[
            "id", "--model", "gymnast", "--motion", "m.mot", "--out", "x", "--plot", "x",
        ],
        &dir,
        &["--out x and --plot x name the same path"],
    );
    refused(
        &[
            "id", "--model", "gymnast", "--motion", "m.mot", "--out", "./x", "--plot", "x",
        ],
        &dir,
        &["name the same path"],
    );
    refused(
        &[
            "id", "--model", "gymnast", "--motion", "m.mot", "--out", "new.sto/",
        ],
        &dir,
        &["--out new.sto/", "ends in a path separator"],
    );
    assert_eq!(listing(&dir), before);
}

#[test]
fn a_newline_in_the_motion_path_does_not_end_the_sto_header() {
    let dir = scratch("io-sto");
    let rec = simulate(30);
    let name = "m\nendheader\ntime\tfake.mot";
    write_mot(&rec, &dir.join(name), None);
    let (code, sto, err) = run(&["id", "--model", "gymnast", "--motion", name], &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        sto.lines().filter(|l| *l == "endheader").count(),
        1,
        "{sto}"
    );
    let header: Vec<&str> = sto.lines().take_while(|l| *l != "endheader").collect();
    assert!(
        header
            .iter()
            .any(|l| l.contains("m\\nendheader\\ntime\\tfake.mot")),
        "{header:?}"
    );
}

#[test]
fn an_unknown_label_flood_is_refused_at_once() {
    let dir = scratch("io-labels");
    let mut t = String::from("Coordinates\nversion=1\ninDegrees=no\nendheader\ntime");
    for k in 0..100_000 {
        t.push_str(&format!("\tc{k}"));
    }
    t.push('\n');
    std::fs::write(dir.join("wide.mot"), t).unwrap();
    let (code, _, err) = run_env(
        &["id", "--model", "gymnast", "--motion", "wide.mot"],
        &dir,
        &[],
        Duration::from_secs(60),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("wide.mot:5:2: column `c0` is neither"),
        "{err}"
    );
}

/// The ExternalLoads setup of `motion_cli`, with a data file `data` (its
/// `<datafile>` on line 33).
fn setup_with(data: &str) -> String {
    crate::motion_cli::EXTERNAL_LOADS.replace(
        "<datafile>loads.mot</datafile>",
        &format!("<datafile>{data}</datafile>"),
    )
}

#[test]
fn a_setups_data_file_stays_in_its_directory_and_its_errors_quote_nothing() {
    let dir = scratch("io-datafile");
    let rec = simulate(30);
    write_mot(&rec, &dir.join("m.mot"), None);
    std::fs::create_dir_all(dir.join("grf/sub")).unwrap();
    write_loads(&rec, &dir.join("grf/sub/loads.mot"));
    write_loads(&rec, &dir.join("outside.mot"));
    let secret = dir.join("secret.txt");
    std::fs::write(&secret, "TOPSECRET-label\tx\n1\t2\n").unwrap();
    let id = |setup: &str, extra: &[&str]| {
        let mut a = vec![
            "id",
            "--model",
            "gymnast",
            "--motion",
            "m.mot",
            "--external-loads",
            setup,
        ];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    fn as_refs(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    // Below the setup's directory, and with a comment inside the element.
    std::fs::write(
        dir.join("grf/ok.xml"),
        setup_with("sub/<!-- plate 1 -->loads.mot"),
    )
    .unwrap();
    let args = id("grf/ok.xml", &[]);
    let (code, _, err) = run(&as_refs(&args), &dir);
    assert_eq!(code, 0, "{err}");
    // Outside: `..`, an absolute path, a link out of the directory.
    let abs = secret.display().to_string();
    std::fs::write(dir.join("grf/up.xml"), setup_with("../outside.mot")).unwrap();
    std::fs::write(dir.join("grf/abs.xml"), setup_with(&abs)).unwrap();
    std::os::unix::fs::symlink(&secret, dir.join("grf/link.mot")).unwrap();
    std::fs::write(dir.join("grf/link.xml"), setup_with("link.mot")).unwrap();
    for f in ["grf/up.xml", "grf/abs.xml", "grf/link.xml"] {
        let args = id(f, &[]);
        refused(
            &as_refs(&args),
            &dir,
            &[
                &format!("{f}:33: <datafile>"),
                "outside the setup's directory",
                "--datafile-anywhere",
            ],
        );
    }
    // Allowed, the foreign file's content is not echoed.
    let args = id("grf/abs.xml", &["--datafile-anywhere"]);
    let (code, _, err) = run(&as_refs(&args), &dir);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("the data file it names") && err.contains("secret.txt"),
        "{err}"
    );
    assert!(!err.contains("TOPSECRET"), "{err}");
    let args = id("grf/up.xml", &["--datafile-anywhere"]);
    let (code, _, err) = run(&as_refs(&args), &dir);
    assert_eq!(code, 0, "{err}");
    // A body the model lacks is the setup's error, at the force's line.
    std::fs::write(
        dir.join("grf/hand.xml"),
        setup_with("sub/loads.mot").replacen("<applied_to_body>foot", "<applied_to_body>hand", 1),
    )
    .unwrap();
    let args = id("grf/hand.xml", &[]);
    refused(
        &as_refs(&args),
        &dir,
        &["grf/hand.xml:5: ExternalForce heel_plate: <applied_to_body> `hand` is not a segment"],
    );
}

#[test]
fn paper_with_no_arguments_works_in_an_empty_directory() {
    let dir = scratch("io-empty");
    let (code, out, err) = run(&["paper"], &dir);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("report written to target/touchdown-report/report.md"),
        "{out}"
    );
    assert!(complete(&dir.join("target/touchdown-report")));
    // Again: the previous report is replaced.
    let (code, _, err) = run(&["paper"], &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        listing(&dir.join("target")),
        vec!["touchdown-report".to_string()]
    );
    // A failing run makes no parent.
    let other = scratch("io-empty-fail");
    let (code, _, _) = run(&["paper", "--model", "single_rod"], &other);
    assert_eq!(code, 2);
    assert!(listing(&other).is_empty());
}

#[test]
fn a_temporary_file_left_by_a_crashed_run_is_removed_by_the_next() {
    let dir = scratch("io-tmp");
    let rec = simulate(30);
    write_mot(&rec, &dir.join("m.mot"), None);
    // What `--out x.sto` leaves when killed before its rename (a PID
    // beyond Linux's limit: no longer running), and one of a running
    // process, which is left alone.
    let dead = dir.join(".x.sto.touchdown-tmp-4294967294-0");
    std::fs::write(&dead, "half a table").unwrap();
    let running = format!(".x.sto.touchdown-tmp-{}-0", std::process::id());
    std::fs::write(dir.join(&running), "being written").unwrap();
    let (code, _, err) = run(
        &[
            "id", "--model", "gymnast", "--motion", "m.mot", "--out", "x.sto",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("note: removed") && err.contains("while writing x.sto"),
        "{err}"
    );
    assert_eq!(
        listing(&dir),
        vec![running, "m.mot".to_string(), "x.sto".to_string()]
    );
}
