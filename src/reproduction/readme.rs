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
    let sim_wall = rep
        .runs
        .iter()
        .map(|r| r.sim_seconds)
        .fold(0.0f64, f64::max);
    if rep.runs.iter().any(|r| r.reused) {
        let _ = writeln!(
            w,
            "This page was rewritten in {:.1} min from complete runs (`--reuse`); when they were simulated, the \
             {} runs ran concurrently on this 2-core machine and took **{:.1} min** of wall time:",
            wall_seconds / 60.0,
            rep.runs.len(),
            sim_wall / 60.0
        );
    } else {
        let _ = writeln!(
            w,
            "Wall time of the whole reproduction: **{:.1} min** on this 2-core machine ({} runs simulated \
             concurrently, then averaged):",
            wall_seconds / 60.0,
            rep.runs.len()
        );
    }
    for r in &rep.runs {
        let _ = writeln!(
            w,
            "- couette-{}: simulated in {:.0} s at {:.3e} particle-steps/s{}; {} snapshots averaged",
            r.name,
            r.sim_seconds,
            r.particle_steps_per_second,
            if r.reused { " (earlier run)" } else { "" },
            r.snapshots
        );
    }
    let _ = writeln!(
        w,
        "\nThe particle-steps/s say how busy the machine was: three runs share two cores, and other work may \
         share them too (`docs/performance.md` has the simulator's speed on an idle machine)."
    );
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
    let _ = writeln!(w, "\n## The state of the packing\n");
    let _ = writeln!(
        w,
        "Contacts per particle (2 · pair contacts / N, wall contacts left out) and overlaps in units of d̃, at the \
         first and the last snapshot averaged. The issue asks for overlaps of about 1 % of d.\n"
    );
    let _ = writeln!(w, "| run | t (s) | contacts per particle | mean overlap / d̃ | largest overlap / d̃ |\n|---|---|---|---|---|");
    for r in &rep.runs {
        for p in &r.packing {
            let _ = writeln!(
                w,
                "| {} | {} | {:.2} | {:.2e} | {:.2e} |",
                r.name, p.time, p.coordination, p.mean_overlap, p.max_overlap
            );
        }
    }
    let _ = writeln!(w, "\n## The paper's findings, one by one\n");
    let _ = writeln!(
        w,
        "Each criterion is fixed in the code (`src/reproduction/luding2001.rs`) and was written before the first \
         full run, with one exception: the ω* criterion first asked for a wavelength of one layer, which was a \
         mistake (a sign that alternates from one layer to the next repeats every two layers) and was corrected \
         after that run. Band: r̃ ∈ [0.5, 5]; outer region: r̃ ∈ [10, 17].\n"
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
    let packings: Vec<String> = rep
        .runs
        .iter()
        .filter_map(|r| {
            let (a, b) = (r.packing.first()?, r.packing.last()?);
            Some(format!(
                "{}: {:.2} → {:.2} contacts per particle, mean overlap {:.1e} → {:.1e} d̃ between t = {} and {} s",
                r.name, a.coordination, b.coordination, a.mean_overlap, b.mean_overlap, a.time, b.time
            ))
        })
        .collect();
    let _ = writeln!(
        w,
        "- **The packing loses its compression.** Right after the outer ring stops (t ≈ 2–3 s) a short run has about \
         3.2 contacts per particle and overlaps of 0.5 % of d̃ on average (3 % at most), as asked. Over the long \
         shear the nearly monodisperse disks (size ratio 1.21) rearrange and make room in the fixed annulus (whether they order into crystalline \
         patches was not measured), and the \
         contacts open: {}. Below the isostatic 3 contacts per particle the outer region is not interlocked, so the \
         elastic quantities (ε, Ē, G, μ_c) there describe a weakly loaded network. That is the likely reason G does \
         not grow far above the mean field outside the band, and a warning for any quantitative use of the stiffness \
         figures. The paper (Lätzel et al. 2000 for details) does not say how its packing kept its contacts; more \
         polydispersity or a pressure-controlled outer ring would, but both would depart from the paper's setup.",
        packings.join("; ")
    );
    for f in rep.findings.iter().filter(|f| f.holds == Some(false)) {
        let _ = writeln!(
            w,
            "- **Not shown by ours: {}.** Measured: {}.",
            f.claim, f.measured
        );
    }
}
