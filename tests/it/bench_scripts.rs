//! The benchmark scripts under `bench/` (issue 8) are not run by the tests (they take minutes and
//! need pandas, OVITO and LIGGGHTS), but they must keep parsing, so that they do not rot.

use crate::support::repo;
use std::process::Command;

fn scripts(ext: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(repo().join("bench"))
        .expect("bench/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn bench_shell_scripts_parse() {
    let sh = scripts("sh");
    assert!(sh.iter().any(|s| s.ends_with("compare.sh")), "{sh:?}");
    for s in sh {
        let out = Command::new("bash").args(["-n", &s]).output().unwrap();
        assert!(
            out.status.success(),
            "bash -n {s}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn bench_python_scripts_compile() {
    let py = scripts("py");
    assert!(
        py.iter().any(|s| s.ends_with("pandas_pipeline.py")),
        "{py:?}"
    );
    // compile() rather than py_compile: a syntax check that writes no __pycache__ into bench/
    let check = "import sys\nfor f in sys.argv[1:]:\n    compile(open(f).read(), f, 'exec')";
    let out = Command::new("python3")
        .arg("-c")
        .arg(check)
        .args(&py)
        .output();
    match out {
        Ok(out) => assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(e) if crate::support::in_ci() => panic!("python3 is needed under CI: {e}"),
        Err(e) => eprintln!("skipped: python3 not runnable: {e}"),
    }
}
