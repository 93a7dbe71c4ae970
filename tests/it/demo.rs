//! `granavg demo`: the embedded default runs the whole chain and writes fields and plots.

use crate::support::{run, tempdir};

#[test]
fn demo_simulates_averages_and_plots() {
    let dir = tempdir("demo");
    let out = run(&["demo", "--out", dir.to_str().unwrap(), "--quiet"]);
    assert!(
        out.status.success(),
        "demo failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fields = dir.join("fields");
    for f in ["fields.csv", "fields.json", "fields.vtu"] {
        assert!(fields.join(f).is_file(), "{f} missing");
    }
    let plots: Vec<_> = std::fs::read_dir(fields.join("plots")).unwrap().collect();
    assert!(!plots.is_empty(), "no plots written");
    assert!(dir.join("sim").join("scene.toml").is_file());

    let mut rdr = csv::Reader::from_path(fields.join("fields.csv")).unwrap();
    let head = rdr.headers().unwrap().clone();
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (r, nu, vphi) = (col("r"), col("nu"), col("v_phi"));
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 12, "12 rings");
    let num = |row: &csv::StringRecord, c: usize| row[c].parse::<f64>().unwrap();
    // Rings ascend in r.
    assert!(rows.windows(2).all(|w| num(&w[0], r) < num(&w[1], r)));
    // A dense packing fills the middle of the gap: 0.5 < ν < π/(2√3), the densest disk packing.
    for row in &rows[2..10] {
        let v = num(row, nu);
        assert!(
            v > 0.5 && v < std::f64::consts::PI / (2.0 * 3f64.sqrt()),
            "ν = {v}"
        );
    }
    // The inner wall turns counter-clockwise and the outer one is fixed: material next to the
    // inner wall moves faster (v_φ > 0) than next to the outer wall.
    let (inner, outer) = (num(&rows[0], vphi), num(&rows[11], vphi));
    assert!(
        inner > 0.0 && inner > outer,
        "v_phi inner {inner}, outer {outer}"
    );
}

/// The fraction of a disk (centre at distance `d` from the axis, radius `a`) between the
/// straight cuts at radial distances `r_lo` and `r_hi` (the `slices` weight of the demo),
/// from the circular-segment area a² acos(h/a) − h √(a² − h²) beyond a chord at distance h.
fn inside_fraction(d: f64, a: f64, r_lo: f64, r_hi: f64) -> f64 {
    let segment = |h: f64| {
        let t = (h / a).clamp(-1.0, 1.0);
        (t.acos() - t * (1.0 - t * t).sqrt()) / std::f64::consts::PI
    };
    1.0 - segment(d - r_lo) - segment(r_hi - d)
}

#[test]
fn demo_rings_hold_exactly_the_particle_area_of_the_dumps() {
    let dir = tempdir("demo_balance");
    let out = run(&["demo", "--out", dir.to_str().unwrap(), "--quiet"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fields/fields.json")).unwrap())
            .unwrap();
    let g = &json["geometry"];
    let (r_lo, r_hi) = (g["r_min"].as_f64().unwrap(), g["r_max"].as_f64().unwrap());
    let window = [
        json["time_window"][0].as_f64().unwrap(),
        json["time_window"][1].as_f64().unwrap(),
    ];
    // Σ_i ν_i π (R_hi² − R_lo²) = ⟨Σ_p π a_p² (fraction of p inside)⟩ over the snapshots used.
    let held: f64 = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let (lo, hi) = (r["r_lo"].as_f64().unwrap(), r["r_hi"].as_f64().unwrap());
            r["nu"].as_f64().unwrap() * std::f64::consts::PI * (hi * hi - lo * lo)
        })
        .sum();
    let script = std::fs::read_to_string(dir.join("sim/in.granavg")).unwrap();
    let dt: f64 = script
        .lines()
        .find_map(|l| l.strip_prefix("timestep "))
        .expect("in.granavg has a timestep line")
        .trim()
        .parse()
        .unwrap();
    let mut areas = Vec::new();
    for e in std::fs::read_dir(dir.join("sim")).unwrap() {
        let p = e.unwrap().path();
        if !p
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with("dump.")
        {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let after = |item: &str| lines.iter().position(|l| l.starts_with(item)).unwrap() + 1;
        // LIGGGHTS' dumps carry no time: it is TIMESTEP x the run's timestep.
        let step: f64 = lines[after("ITEM: TIMESTEP")].trim().parse().unwrap();
        let time = step * dt;
        if time < window[0] || time > window[1] {
            continue;
        }
        let n: usize = lines[after("ITEM: NUMBER OF ATOMS")]
            .trim()
            .parse()
            .unwrap();
        let head = after("ITEM: ATOMS");
        let cols: Vec<&str> = lines[head - 1].split_whitespace().skip(2).collect();
        let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
        let (x, y, rad) = (col("x"), col("y"), col("radius"));
        let area: f64 = lines[head..head + n]
            .iter()
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                let a = v[rad];
                std::f64::consts::PI * a * a * inside_fraction(v[x].hypot(v[y]), a, r_lo, r_hi)
            })
            .sum();
        areas.push(area);
    }
    assert_eq!(areas.len() as u64, json["snapshots_used"].as_u64().unwrap());
    let want = areas.iter().sum::<f64>() / areas.len() as f64;
    assert!(
        (held - want).abs() <= 1e-12 * want,
        "rings hold {held:e}, the dumps {want:e}"
    );
    // The outer ring stops shrinking before the window: no box change among the snapshots used.
    let warnings = json["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .all(|w| !w.as_str().unwrap().contains("box changes")),
        "{warnings:?}"
    );
}
