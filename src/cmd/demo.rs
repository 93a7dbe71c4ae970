//! `granavg demo`: the embedded default. It runs the whole chain a user would run by
//! hand — `simulate couette-quick`, then `average` in rings — through the same code as
//! those verbs, so the demo can never show something the tool does not do.

use crate::cli::{Cli, Command, DemoArgs};
use anyhow::{bail, Context, Result};
use clap::Parser;
use granavg_sim::builtin;
use granavg_sim::runner::run_to_dir;
use granavg_sim::Simulation;

/// The scene the demo simulates.
const SCENE: &str = "couette-quick";

pub fn run(args: &DemoArgs) -> Result<()> {
    let scene = builtin::scene(SCENE).context("the demo scene is missing from the built-ins")?;
    let sim_dir = args.out.join("sim");
    let fields_dir = args.out.join("fields");
    let say = |s: &str| {
        if !args.quiet {
            println!("{s}");
        }
    };

    say(&format!(
        "granavg demo: 1/2 simulate {SCENE} ({}) into {}",
        scene.scene.description,
        sim_dir.display()
    ));
    let mut sim = Simulation::new(&scene)?;
    for w in sim.warnings() {
        eprintln!("warning: {w}");
    }
    let end = sim.step_of(scene.scene.t_end);
    let stats = run_to_dir(&mut sim, end, &sim_dir, !args.quiet)?;

    // The rings span the gap between the walls' centres; the averaging window starts once
    // the outer ring has stopped shrinking.
    let ring = scene
        .shrinking_ring
        .as_ref()
        .context("the demo scene has no shrinking outer ring")?;
    let r_i = scene
        .inner_cylinder()
        .map(|c| c.radius)
        .context("the demo scene has no inner wall")?;
    let (r_o, t_min) = (ring.to, ring.duration);
    let sim_str = sim_dir.display().to_string();
    let argv: Vec<String> = [
        "granavg",
        "average",
        &format!("{sim_str}/dump.*"),
        "--contacts",
        &format!("{sim_str}/contacts.*"),
        "--input-script",
        &format!("{sim_str}/in.granavg"),
        "--allow-missing-contacts",
        "--geometry",
        "cylindrical",
        "--center",
        "0,0",
        "--r-min",
        &format!("{r_i}"),
        "--r-max",
        &format!("{r_o}"),
        "--bins",
        "12",
        "--t-min",
        &format!("{t_min}"),
        "--out",
        &fields_dir.display().to_string(),
        "--plots",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(args.quiet.then(|| "--quiet".to_string()))
    .collect();
    let mut argv = argv;
    if std::fs::read_dir(&sim_dir)?
        .filter_map(|e| e.ok())
        .any(|e| e.file_name().to_string_lossy().starts_with("walls."))
    {
        argv.splice(5..5, ["--walls".to_string(), format!("{sim_str}/walls.*")]);
    }
    say(&format!(
        "granavg demo: 2/2 {}",
        argv[1..]
            .iter()
            .map(|a| if a.contains('*') {
                format!("'{a}'")
            } else {
                a.clone()
            })
            .collect::<Vec<_>>()
            .join(" ")
    ));
    let cli = Cli::try_parse_from(&argv).context("the demo's own average command line")?;
    let Command::Average(avg) = cli.command else {
        bail!("the demo's average command line did not parse as `average`");
    };
    super::average::run(&avg)?;
    say(&format!(
        "granavg demo: {} snapshots of {} particles simulated ({:.3e} particle-steps/s); fields in {}/fields.csv, plots in {}/plots/",
        stats.snapshots,
        stats.particles,
        stats.particle_steps_per_second(),
        fields_dir.display(),
        fields_dir.display()
    ));
    Ok(())
}
