//! `docs/reproduction/luding2001/README.md`, written by `granavg reproduce` from the
//! numbers of the run it just made, so the page can never disagree with the data.

use super::luding2001::{Reproduction, PAPER_S, PAPER_V0};
use std::fmt::Write as _;

/// The README text. `figures` are (file, caption); `commands` the `average` lines run.
pub fn render(
    rep: &Reproduction,
    figures: &[(String, String)],
    wall_seconds: f64,
    commands: &[String],
) -> String {
    let s = &rep.setup;
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(w, "# Reproduction: Luding (2001), simulations A, B and C\n");
    let _ = writeln!(
        w,
        "Written by `granavg reproduce luding2001` (do not edit by hand: rerun it). Everything here was made \
         with granavg's own `simulate` and `average`; the raw dumps are not committed.\n"
    );
    let paper_protocol = (s.t_end - 240.0).abs() < 1e-9
        && (s.window.0 - 180.0).abs() < 1e-9
        && (s.window.1 - 239.0).abs() < 1e-9;
    if !paper_protocol {
        let _ = writeln!(
            w,
            "> **Not the paper's protocol**: this run simulated {} s and averaged {}–{} s (the paper: 240 s, \
             180–239 s). Its numbers only show that the chain works.\n",
            s.t_end, s.window.0, s.window.1
        );
    }
    let _ = writeln!(w, "## Regenerate\n");
    let _ = writeln!(
        w,
        "```sh\ncargo run --release -- reproduce luding2001   # → docs/reproduction/luding2001/, dumps in luding2001-runs/\n```\n"
    );
    let _ = writeln!(
        w,
        "Wall time of the run that wrote this page: **{:.1} min** on this 2-core machine ({} runs simulated \
         concurrently, then averaged).",
        wall_seconds / 60.0,
        rep.runs.len()
    );
    for r in &rep.runs {
        if r.particle_steps_per_second.is_finite() {
            let _ = writeln!(
                w,
                "- couette-{}: simulated in {:.0} s at {:.3e} particle-steps/s; {} snapshots averaged",
                r.name, r.sim_seconds, r.particle_steps_per_second, r.snapshots
            );
        } else {
            let _ = writeln!(
                w,
                "- couette-{}: dumps reused from an earlier complete run; {} snapshots averaged",
                r.name, r.snapshots
            );
        }
    }
    let _ = writeln!(w, "\n## Setup\n");
    let _ = writeln!(
        w,
        "The paper gives the counts, diameters (7.42 and 8.99 mm), ν̄, Ω = 0.1 1/s and the averaging window, but no \
         contact parameters and no radii (`../../../sim/src/builtin.rs` explains every choice):\n"
    );
    let _ = writeln!(w, "| quantity | value |\n|---|---|");
    let rows = [
        ("R_i (inner wheel)", format!("{} m", s.r_inner)),
        (
            "R_o (outer ring, after shrinking from 0.30 m over 2 s)",
            format!("{} m", s.r_outer),
        ),
        (
            "Ω (inner wheel; outer ring fixed)",
            format!("{} 1/s", s.omega),
        ),
        (
            "glued small disks",
            "10 on the inner wheel, 26 on the outer ring, centred on the wall circles".into(),
        ),
        (
            "normal contact",
            format!(
                "linear spring–dashpot, k_n = {} N/m (k_n' = {} N/m², h = 1 m), restitution 0.60",
                s.k_n, s.k_n_prime
            ),
        ),
        (
            "tangential",
            format!(
                "Cundall–Strack spring k_t = {} N/m, Coulomb μ = {}",
                s.k_t, s.mu
            ),
        ),
        (
            "time step",
            format!("{} s (t_c/51); {} s in all", s.dt, s.t_end),
        ),
        (
            "averaging",
            format!(
                "t = {}…{} s, {} rings between R_i and R_o, slices weights",
                s.window.0, s.window.1, s.rings
            ),
        ),
        (
            "velocity fit",
            format!(
                "v_φ/ΩR_i = v0 exp(−r̃/s) over r̃ ∈ [{}, {}], r̃ = (r − R_i)/d̃, d̃ = {} m",
                s.fit_range.0, s.fit_range.1, s.d_tilde
            ),
        ),
    ];
    for (k, v) in rows {
        let _ = writeln!(w, "| {k} | {v} |");
    }
    let _ = writeln!(w, "\n## The paper's numbers beside ours\n");
    let _ = writeln!(
        w,
        "N counts the free disks (the 36 glued ones come on top, as in the paper's ν̄); ν̄ counts glued disks half. \
         The fit errors are one standard error (unweighted least squares, √(χ²/(n−2)·(JᵀJ)⁻¹)).\n"
    );
    w.push_str(&rep.table_markdown());
    let _ = writeln!(w, "\n## The paper's findings, one by one\n");
    let _ = writeln!(
        w,
        "Each criterion was fixed in the code (`src/reproduction/luding2001.rs`) before the runs were looked at. \
         Band: r̃ ∈ [0.5, 5]; outer region: r̃ ∈ [10, 17].\n"
    );
    w.push_str(&rep.findings_markdown());
    let _ = writeln!(w, "\n## Differences and their likely causes\n");
    differences(rep, w);
    let _ = writeln!(w, "\n## Figures\n");
    for (f, c) in figures {
        let _ = writeln!(w, "### {c}\n\n![{c}]({f})\n");
    }
    let _ = writeln!(w, "## The `average` commands run\n\n```sh");
    for c in commands {
        let _ = writeln!(w, "{c}");
    }
    let _ = writeln!(w, "```");
    t
}

/// The honest account: what differs from the paper, with the measured size of it.
fn differences(rep: &Reproduction, w: &mut String) {
    let _ = writeln!(
        w,
        "- **Contact parameters.** The paper defers them to Lätzel et al. (2000); ours are chosen to be \
         quasi-static (Ω t_c ≈ 5e-4) with overlaps near 1 % of d. The shear band's width s and the wall slip v0 \
         depend on friction and on the wall roughness, so they are the numbers least expected to agree."
    );
    for (r, f) in rep.runs.iter().zip(&rep.fits) {
        let Some(i) = ["A", "B", "C"].iter().position(|n| *n == r.name) else {
            continue;
        };
        if let Some(f) = f {
            let _ = writeln!(
                w,
                "- **Run {}**: v0 = {:.3} ± {:.3} against {:.3} ({:+.0} %), s = {:.3} ± {:.3} against {:.3} ({:+.0} %).",
                r.name,
                f.v0,
                f.v0_err,
                PAPER_V0[i],
                100.0 * (f.v0 / PAPER_V0[i] - 1.0),
                f.s,
                f.s_err,
                PAPER_S[i],
                100.0 * (f.s / PAPER_S[i] - 1.0)
            );
        } else {
            let _ = writeln!(w, "- **Run {}**: the velocity profile could not be fitted (no exponential decay in the data).", r.name);
        }
    }
    let _ = writeln!(
        w,
        "- **Wall roughness.** Where the paper's glued disks sit is not given; ours are 36 disks spread over both \
         walls (NOTES.md's reading of ν̄_wall = 0.0047). A rougher inner wall drags more (larger v0)."
    );
    let _ = writeln!(
        w,
        "- **Statistics.** One run per density and {} snapshots; the paper warns that snapshots are correlated. The \
         error bars in the figures are block-average standard errors from `average`'s `_sem` columns.",
        rep.runs.first().map_or(0, |r| r.snapshots)
    );
    for f in rep.findings.iter().filter(|f| !f.holds) {
        let _ = writeln!(
            w,
            "- **Not shown by ours: {}.** Measured: {}.",
            f.claim, f.measured
        );
    }
}
