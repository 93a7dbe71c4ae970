//! `granavg simulate` refusing what it cannot run: out-of-range scene numbers (at read
//! time, with file, line and key), a run whose state stops being finite, stale outputs of
//! an earlier run, `--threads 0` and a SCENE that is nothing.

use crate::support::{one_error_line, one_usage_error, run, tempdir};
use std::path::Path;

/// Two discs meeting head-on; the line numbers below are those of this text.
const PAIR: &str = r#"[scene]
name = "pair"
dimension = 2
dt = 1.0e-5
t_end = 0.01

[output]
every = 0.001

[[species]]
name = "a"
radius = 0.005
density = 2000.0

[particles.explicit]
species = ["a", "a"]
x = [[-0.0055, 0.0], [0.0055, 0.0]]
v = [[0.1, 0.0], [-0.1, 0.0]]

[normal]
k_n = 1.0e4
gamma_n = 20.0

[tangential]
k_t = 2.0e3
gamma_t = 0.0
mu = 0.3

[rotation]
"#;

fn write_scene(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

#[test]
fn the_pair_scene_itself_runs() {
    let dir = tempdir("sim_bad_pair_ok");
    let scene = write_scene(&dir, "pair.toml", PAIR);
    let out = dir.join("out");
    let o = run(&[
        "simulate",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("dump.1000").is_file());
}

#[test]
fn out_of_range_numbers_are_refused_with_file_line_and_key() {
    let dir = tempdir("sim_bad_values");
    // (line replaced, its replacement, the error after "FILE:")
    let cases = [
        ("k_n = 1.0e4", "k_n = -10000.0", "21: normal.k_n = -10000: expected a stiffness (N/m) > 0 and finite"),
        ("k_n = 1.0e4", "k_n = inf", "21: normal.k_n = inf: expected a stiffness (N/m) > 0 and finite"),
        ("mu = 0.3", "mu = nan", "27: tangential.mu = NaN: expected a friction coefficient >= 0 and finite"),
        ("gamma_n = 20.0", "gamma_n = -1.0", "22: normal.gamma_n = -1: expected a damping rate (1/s) >= 0 and finite (below 0 the restitution exceeds 1)"),
        ("gamma_t = 0.0", "gamma_t = nan", "26: tangential.gamma_t = NaN: expected a damping rate (1/s) >= 0 and finite (below 0 the restitution exceeds 1)"),
        ("k_t = 2.0e3", "k_t = 0.0", "25: tangential.k_t = 0: expected a stiffness (N/m) > 0 and finite"),
        ("radius = 0.005", "radius = 0.0", "12: species[0].radius = 0: expected a radius (m) > 0 and finite"),
        ("density = 2000.0", "density = -inf", "13: species[0].density = -inf: expected a density (kg/m³) > 0 and finite"),
        ("dt = 1.0e-5", "dt = 0.0", "4: scene.dt = 0: expected a time step (s) > 0 and finite"),
        ("t_end = 0.01", "t_end = inf", "5: scene.t_end = inf: expected a time (s) >= 0 and finite"),
        ("every = 0.001", "every = -1.0", "8: output.every = -1: expected a time (s) >= 0 and finite"),
        ("v = [[0.1, 0.0], [-0.1, 0.0]]", "v = [[0.1, 0.0], [nan, 0.0]]", "18: particles.explicit.v[1][0] = NaN: expected a velocity (m/s), finite"),
        ("dimension = 2", "dimension = 4", "3: scene.dimension = 4: expected 2 or 3"),
    ];
    for (k, (from, to, expected)) in cases.iter().enumerate() {
        assert!(PAIR.contains(from), "{from}");
        let scene = write_scene(&dir, &format!("bad{k}.toml"), &PAIR.replace(from, to));
        let out = dir.join(format!("out{k}"));
        let line = one_error_line(&["simulate", &scene, "--out", out.to_str().unwrap()]);
        assert_eq!(line, format!("{scene}:{expected}"));
        assert!(
            !out.exists(),
            "{to}: nothing is written for a refused scene"
        );
    }
}

/// Particle 2 flies at 1.7e308 m/s with dt = 1 s and nothing to touch: x = 1.7e308 after
/// step 1, 3.4e308 = inf after step 2 (velocity Verlet with no force: x += v dt).
#[test]
fn a_run_gone_non_finite_stops_at_the_step_and_removes_its_outputs() {
    let dir = tempdir("sim_bad_nonfinite");
    let scene = write_scene(
        &dir,
        "fly.toml",
        "[scene]\nname = \"fly\"\ndimension = 2\ndt = 1.0\nt_end = 10.0\n\n[output]\nevery = 1.0\n\n\
         [[species]]\nname = \"a\"\nradius = 0.005\ndensity = 2000.0\n\n\
         [particles.explicit]\nspecies = [\"a\", \"a\"]\nx = [[0.0, 0.0], [0.0, 1.0]]\n\
         v = [[0.0, 0.0], [1.7e308, 0.0]]\n",
    );
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let line = one_error_line(&[
        "simulate",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        line,
        format!("{scene}: step 2 (t = 2 s): particle 2 has a non-finite position; the run is stopped (an unstable contact law or time step: check k_n, k_t, the damping and dt)")
    );
    // dump.0 and dump.1 were written before step 2; none of the run's files stay.
    assert_eq!(names_in(&out), ["notes.txt"]);
}

#[test]
fn a_second_run_into_the_same_folder_leaves_nothing_of_the_first() {
    let dir = tempdir("sim_bad_stale");
    let scene = write_scene(&dir, "pair.toml", PAIR);
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let sim = |extra: &[&str]| {
        let mut args = vec!["simulate", scene.as_str(), "--out", o, "--quiet"];
        args.extend(extra);
        let r = run(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    };
    let snapshots = |steps: &[u64]| {
        let mut n: Vec<String> = steps
            .iter()
            // The scene has no walls: no walls files (LIGGGHTS writes none without a wall).
            .flat_map(|s| [format!("contacts.{s}"), format!("dump.{s}")])
            .collect();
        n.extend(["in.granavg", "restart.bin", "scene.toml"].map(String::from));
        n
    };
    // A run to step 500 leaves its restart there; keep it for the third run.
    sim(&["--steps", "500"]);
    std::fs::copy(out.join("restart.bin"), dir.join("restart.500")).unwrap();
    // Files of the user's, some of them named like (but not as) the run's.
    for f in ["dump.100.gz", "dump.x", "mydump.300", "notes.txt"] {
        std::fs::write(out.join(f), "mine").unwrap();
    }
    let mine = ["dump.100.gz", "dump.x", "mydump.300", "notes.txt"].map(String::from);
    // A walls file of an earlier run of a scene with walls is an earlier run's output too.
    std::fs::write(out.join("walls.100"), "earlier").unwrap();
    sim(&[]);
    sim(&["--steps", "250"]);
    let mut expected = snapshots(&[0, 100, 200, 250]);
    expected.extend(mine.clone());
    expected.sort();
    assert_eq!(names_in(&out), expected);
    // A run resumed at step 500 keeps the snapshots up to 500 (the part it continues)
    // and replaces the later ones of the full run.
    sim(&[]);
    let restart = dir.join("restart.500");
    sim(&["--restart", restart.to_str().unwrap(), "--steps", "250"]);
    let mut expected = snapshots(&[0, 100, 200, 300, 400, 500, 600, 700, 750]);
    expected.extend(mine);
    expected.sort();
    assert_eq!(names_in(&out), expected);
}

#[test]
fn threads_0_is_a_bad_command_line() {
    let dir = tempdir("sim_bad_threads");
    let out = dir.join("out");
    let line = one_usage_error(&[
        "simulate",
        "couette-quick",
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "0",
    ]);
    assert_eq!(
        line,
        "--threads 0: expected a positive integer (see granavg --help)"
    );
    assert!(!out.exists());
}

#[test]
fn a_scene_that_is_neither_built_in_nor_a_file_is_named_as_such() {
    let dir = tempdir("sim_bad_nosuch");
    let line = one_error_line(&[
        "simulate",
        "nosuch",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(
        line,
        "nosuch: neither a built-in scene (see `granavg simulate --list`) nor a readable scene file (no such file)"
    );
}
