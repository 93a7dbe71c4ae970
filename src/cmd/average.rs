//! `granavg average`: read particle (+ contact) snapshots, average them, write the fields.

use crate::cli::{
    usage, usage_error, AverageArgs, BranchArg, DimensionArg, GeometryArg, WeightArg,
};
use anyhow::{anyhow, bail, Context, Result};
use granavg::engine::{
    AverageConfig, Averager, Branch, Coordinates, EngineError, FieldTable, TimeWindow,
};
use granavg::model::{Boundary, Dimension, Real, SimBox, Snapshot};
use granavg::output::json_writer::{InputInfo, Provenance};
use granavg::output::series_writer::SeriesWriter;
use granavg::output::{csv_writer, json_writer, plots, vtk_writer, StaleOutputs};
use granavg::volumes::cartesian_grid::SPAN_TOLERANCE;
use granavg::volumes::{CartesianGrid, GeometrySpec, Volumes, WeightScheme};
use granavg_readers::{
    ContactField, ContactFields, FileSet, Kind, ReadOptions, ScriptTime, SnapshotStream,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::time::{Duration, Instant};

/// The files `average` writes; removed first, so a failed run leaves none of them.
const OUTPUTS: [&str; 5] = [
    "fields.csv",
    "fields.json",
    "fields.vtr",
    "fields.vtu",
    "series.csv",
];

/// Wall time per phase, printed to stderr when `GRANAVG_PROFILE` is set (as the simulator's
/// `GRANAVG_SIM_PROFILE`): where a run's time goes, without a profiler.
#[derive(Debug, Default)]
struct Phases {
    /// From the start of `run` to the first snapshot read (files opened, headers, first parse).
    first_read: Duration,
    /// `add_snapshot`, summed over the snapshots.
    add: Duration,
    /// Reading the next snapshot while the current one is averaged, summed.
    read_ahead: Duration,
    /// The joins of the two: what the loop took.
    looped: Duration,
    finish: Duration,
    outputs: Duration,
    snapshots: u64,
}

impl Phases {
    fn print(&self, total: Duration) {
        let s = |d: Duration| d.as_secs_f64();
        eprintln!(
            "phases: first read {:.4} s; {} snapshots: add_snapshot {:.4} s, reading ahead {:.4} s, together {:.4} s; finish {:.4} s; outputs {:.4} s; total {:.4} s",
            s(self.first_read),
            self.snapshots,
            s(self.add),
            s(self.read_ahead),
            s(self.looped),
            s(self.finish),
            s(self.outputs),
            s(total)
        );
    }
}

/// Runs `granavg average`.
pub fn run(args: &AverageArgs) -> Result<()> {
    let began = Instant::now();
    let mut phases = Phases::default();
    let mut opts = read_options(args)?;
    let spec = match args.geometry {
        GeometryArg::Cartesian => {
            GeometrySpec::cartesian(args.bins.as_deref(), args.region.as_deref())
        }
        GeometryArg::Cylindrical => GeometrySpec::cylindrical(
            args.bins.as_deref(),
            args.center.as_deref(),
            args.r_min,
            args.r_max,
        ),
    }
    .map_err(usage_error)?;
    if let GeometrySpec::Cartesian { region, .. } = &spec {
        opts.region.clone_from(region);
    }
    opts.need_periodic_cell = true;
    check_volume_count(args, &spec)?;
    if args.every == 0 {
        usage!("--every 0: expected a positive integer");
    }
    check_time_window(args)?;
    if let Some(h) = args.height.filter(|h| !(h.is_finite() && *h > 0.0)) {
        usage!("--height {h}: expected a positive number");
    }
    // What only multiplies or divides: a zero, negative or non-finite value would give
    // negative densities, ε of the wrong sign or NaN fields without a word.
    for (flag, value) in [
        ("--density", args.density),
        ("--radius", args.radius),
        ("--kt", args.kt),
    ] {
        if let Some(x) = value.filter(|x| !(x.is_finite() && *x > 0.0)) {
            usage!("{flag} {x}: expected a positive finite number");
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create the output folder", args.out.display()))?;
    refuse_inputs_among_outputs(args)?;
    let stale = StaleOutputs::clear(&args.out, &OUTPUTS)
        .map_err(|(p, e)| anyhow!("{}: cannot replace it: {e}", p.display()))?;

    let pool = match args.threads {
        Some(0) => usage!("--threads 0: expected a positive integer"),
        Some(n) => Some(rayon::ThreadPoolBuilder::new().num_threads(n).build()?),
        None => None,
    };
    // Averaging and writing are one job of the pool: between two jobs its threads fall
    // asleep, and the one woken for the second was at times queued behind the other on
    // one core for milliseconds while the second core idled.
    let mut work = || -> Result<(FieldTable, Result<()>)> {
        let Averaged {
            table,
            volumes,
            inputs,
            series,
            spent,
        } = average(args, &opts, &spec, began, &mut phases)?;
        let prov = Provenance {
            command: std::env::args().collect(),
            inputs,
            geometry: spec.to_json(),
            series: series
                .as_ref()
                .map(|s| serde_json::json!({"path": "series.csv", "snapshots": s.snapshots()})),
        };
        let writing = Instant::now();
        let written = write_outputs(args, &table, volumes.as_ref(), &prov, series, spent);
        phases.outputs = writing.elapsed();
        Ok((table, written))
    };
    let (table, written) = match &pool {
        Some(p) => p.install(work)?,
        // On a thread of the global pool as well: run here, every parallel step was handed
        // to the pool and its threads woken from outside.
        None => rayon::scope(|_| work())?,
    };
    stale.finish();
    if let Err(e) = written {
        // A failed run leaves none of the outputs, not even those written before the failure.
        StaleOutputs::remove_written(&args.out, &OUTPUTS);
        return Err(e);
    }
    if !args.quiet {
        summary(&table, &args.out, args.series);
    }
    if std::env::var_os("GRANAVG_PROFILE").is_some() {
        phases.print(began.elapsed());
    }
    Ok(())
}

/// Refuses a run whose output folder holds one of its inputs under an output's name
/// (`average out/fields.csv --out out`): the earlier outputs are put out of the way before
/// anything is read, so the input would be gone before its first byte was read. Compared by
/// the file they are (device and inode, through symbolic links), not by their spelling.
#[cfg(unix)]
fn refuse_inputs_among_outputs(args: &AverageArgs) -> Result<()> {
    use std::os::unix::fs::MetadataExt;
    let id = |p: &Path| std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    let outputs: Vec<_> = OUTPUTS
        .iter()
        .filter_map(|name| {
            let path = args.out.join(name);
            id(&path).map(|i| (i, path))
        })
        .collect();
    if outputs.is_empty() {
        return Ok(());
    }
    let mut inputs = Vec::new();
    for patterns in [&args.particle_files, &args.contacts, &args.walls] {
        // A pattern that matches nothing is the readers' error to report, later.
        inputs.extend(granavg_readers::file_set::expand(patterns).unwrap_or_default());
    }
    inputs.extend(args.input.input_script.iter().cloned());
    for input in &inputs {
        if let Some((_, out)) = outputs.iter().find(|(i, _)| Some(*i) == id(input)) {
            usage!(
                "--out {}: {} is an input of this run (given as {}), and the run replaces its outputs there; give another --out, or move the input",
                args.out.display(),
                out.display(),
                input.display()
            );
        }
    }
    Ok(())
}

#[cfg(not(unix))]
fn refuse_inputs_among_outputs(_: &AverageArgs) -> Result<()> {
    Ok(())
}

/// Formats every output of `table` side by side, closes (with `--sync`, syncs) each on a
/// thread of its own and renames them into place, fields.json last, so that it marks a
/// complete output; releases `spent` while the files close and are renamed.
fn write_outputs(
    args: &AverageArgs,
    table: &FieldTable,
    volumes: &dyn Volumes,
    prov: &Provenance,
    series: Option<SeriesWriter>,
    spent: Spent,
) -> Result<()> {
    // Written as the snapshots went: it closes while the others are formatted.
    let series = series.map(SeriesWriter::close);
    // fields.json, the largest, is formatted first: on one thread its close (and sync)
    // then overlaps the formatting of the others.
    let (json, (csv, (vtk, plotted))) = rayon::join(
        || {
            let path = args.out.join("fields.json");
            json_writer::write_json_unplaced(table, prov, &path)
        },
        || {
            rayon::join(
                || csv_writer::write_csv_unplaced(table, &args.out.join("fields.csv")),
                || {
                    rayon::join(
                        || vtk_writer::write_vtk_unplaced(table, Some(volumes), &args.out),
                        || {
                            if args.plots {
                                plots::write_plots(
                                    table,
                                    &args.out.join(granavg::output::stale_outputs::PLOTS),
                                )
                                .map(|_| ())
                            } else {
                                Ok(())
                            }
                        },
                    )
                },
            )
        },
    );
    // Every output is formatted and closes on a thread of its own: while one pool thread
    // waits for the closes (and syncs) and renames the files, the other releases what the
    // run no longer needs. The release (unmapping 70 MB of inputs, handing back the heaps'
    // free pages: 4–7 ms on the bench snapshot) used to come first, and often outlasted the
    // syncs.
    let commit = || -> Result<()> {
        // The first error in the order csv, vtk, plots, json.
        let (csv, vtk) = (csv?, vtk?.1);
        plotted?;
        let json = json?;
        csv.commit()?;
        vtk.commit()?;
        if let Some(series) = series {
            series.commit()?;
        }
        json.commit()?;
        Ok(())
    };
    let (committed, ()) = rayon::join(commit, || {
        drop(spent);
        crate::allocator::release_free_pages();
    });
    committed
}

/// The contact fields the engine uses (`engine::contact_geometry` and `Averager`): the pair,
/// the periodic flag, the forces, the spring displacement, the overlap, the contact point and
/// a branch vector where a file gives one. No field reads the contact velocities, torque or
/// area, so their columns are skipped unparsed.
const ENGINE_CONTACT_FIELDS: ContactFields = ContactFields::of(&[
    ContactField::Id1,
    ContactField::Id2,
    ContactField::Periodic,
    ContactField::Force,
    ContactField::Fn,
    ContactField::Ft,
    ContactField::History,
    ContactField::Delta,
    ContactField::Cp,
    ContactField::Branch,
]);

/// The shared input options of `average` and `info`, plus `average`'s `--dimension`.
fn read_options(args: &AverageArgs) -> Result<ReadOptions> {
    let mut opts = super::input::read_options(&args.input)?;
    opts.contact_fields = ENGINE_CONTACT_FIELDS;
    opts.skip_particle_loads = true;
    // The engine reads the total force (or fn + ft where the file has no total), fn only for
    // a wall contact without a contact point, and ft only for ξ = −F_t/k_t.
    opts.force_parts_for_total_only = args.kt.is_none();
    opts.map_files_from = (!args.no_mmap && crate::signals::report_truncated_inputs())
        .then_some(granavg_readers::source::MAP_MIN_BYTES);
    opts.dimension = match args.dimension {
        DimensionArg::Auto => None,
        DimensionArg::Two => Some(Dimension::Two),
        DimensionArg::Three => Some(Dimension::Three),
    };
    Ok(opts)
}

/// Where `--dimension 2` is given, what of `snap` says the data are not flat: particle
/// centres spread in z by more than 1e-6 of the box's largest side (or of the largest
/// radius), or a z velocity. The disks are then the spheres' sections through their own
/// centres, stacked on one plane: ν 3.12 of a 3D packing (an acceptance probe), no warning.
fn z_spread(snap: &Snapshot) -> Option<String> {
    let p = &snap.particles;
    let (lo, hi) = p
        .position
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x.z), hi.max(x.z))
        });
    let l = snap.sim_box.lengths();
    let radius = p
        .radius
        .get()
        .map_or(0.0, |r| r.iter().fold(0.0, |m: Real, &a| m.max(a)));
    let scale = l.x.abs().max(l.y.abs()).max(radius);
    if hi - lo > 1e-6 * scale {
        return Some(format!(
            "--dimension 2, but the particle centres spread over z = {lo} to {hi}: 3D data averaged as disks in the xy plane (their volume pi a^2 --height, every z dropped), so nu and the densities are not those of the spheres; leave --dimension to auto or give 3"
        ));
    }
    let vz = p
        .velocity
        .get()
        .and_then(|v| v.iter().map(|v| v.z).find(|&z| z != 0.0));
    vz.map(|vz| {
        format!(
            "--dimension 2, but particles move along z (vz = {vz}): their z motion is dropped in the 2D average"
        )
    })
}

/// Rings in a box periodic along x or y share each particle at its images
/// (`CylindricalRings`), from the lattice of the box they were built with (`built`): a box
/// that changes in the xy plane would move the images.
fn check_rings_in_periodic_box(spec: &GeometrySpec, snap: &Snapshot, built: &SimBox) -> Result<()> {
    if !matches!(spec, GeometrySpec::Cylindrical { .. }) {
        return Ok(());
    }
    let plane = |b: &SimBox| {
        let (l, p) = (b.lengths(), b.periodic());
        let xy = [p[0], p[1]];
        (xy, (xy != [false; 2]).then_some([l.x, l.y, b.tilt[0]]))
    };
    let b = &snap.sim_box;
    if snap.dimension == Dimension::Three
        && b.periodic()[2]
        && (b.tilt[1] != 0.0 || b.tilt[2] != 0.0)
    {
        bail!("rings in a box periodic along z with an xz or yz tilt ({}, {}): the part of a particle beyond the box's top face belongs at the bottom, shifted by the tilt into other rings, and rings take images along x and y only; use Cartesian cells (--geometry cartesian) for this box", b.tilt[1], b.tilt[2]);
    }
    if plane(built) != plane(&snap.sim_box) && plane(&snap.sim_box).1.is_some() {
        bail!("the periodic box changes in the xy plane from that of the first snapshot averaged: rings in a periodic box take the particles' images, and need one box (average the snapshots of each box on their own)");
    }
    Ok(())
}

/// A `--box` whose cells wrap along a periodic axis of the box they were built with (it spans
/// the box there, see `CartesianGrid::wrapped_axes`) must span every later box along it too:
/// the cells wrap with the period of the first box, and the images of a box that has moved
/// away along that axis would be lost or counted twice. A `--box` that does not span an axis
/// takes the images of each snapshot's own box, so it may change freely.
fn check_box_still_wrapped(
    spec: &GeometrySpec,
    snap: &Snapshot,
    built: Option<&SimBox>,
    dim: Dimension,
) -> Result<()> {
    let (
        GeometrySpec::Cartesian {
            region: Some(region),
            ..
        },
        Some(built),
    ) = (spec, built)
    else {
        return Ok(());
    };
    let then = CartesianGrid::wrapped_axes(built, dim, Some(region));
    let now = CartesianGrid::wrapped_axes(&snap.sim_box, dim, Some(region));
    if let Some(k) = (0..3).find(|&k| then[k] && !now[k]) {
        bail!(
            "--box spans the periodic box along {} in the first snapshot averaged, so its cells wrap there with that period, but this snapshot's box no longer spans it: give a --box inside the box (the particles' periodic images are then counted), or leave --box out so that the cells follow the box",
            ["x", "y", "z"][k]
        );
    }
    Ok(())
}

/// Flags given that the geometry or the data's dimension does not use: said, as an unused
/// `--dt` or `--density` is, so that a user does not read the fields as shaped by them.
fn flags_without_effect(args: &AverageArgs, dim: Dimension) -> Vec<String> {
    let mut notes = Vec::new();
    match args.geometry {
        GeometryArg::Cylindrical if args.region.is_some() => notes.push(
            "--box is not used by cylindrical rings: they span the box's height (3D), between --r-min and --r-max".to_string(),
        ),
        GeometryArg::Cartesian => {
            let given: Vec<&str> = [
                ("--center", args.center.is_some()),
                ("--r-min", args.r_min.is_some()),
                ("--r-max", args.r_max.is_some()),
            ]
            .iter()
            .filter(|(_, g)| *g)
            .map(|(n, _)| *n)
            .collect();
            if !given.is_empty() {
                notes.push(format!(
                    "{} not used by Cartesian cells (give --geometry cylindrical for rings)",
                    match given.len() {
                        1 => format!("{} is", given[0]),
                        _ => format!("{} are", given.join(", ")),
                    }
                ));
            }
        }
        _ => {}
    }
    if let (Some(h), Dimension::Three) = (args.height, dim) {
        notes.push(format!(
            "--height {h} is not used for 3D data: a particle's volume is its sphere's"
        ));
    }
    if dim == Dimension::Two
        && matches!(args.geometry, GeometryArg::Cartesian)
        && args
            .region
            .as_deref()
            .is_some_and(|r| r.split(',').count() == 6)
    {
        notes.push(
            "--box's z range is not used for 2D data: the cells are areas in the xy plane"
                .to_string(),
        );
    }
    notes
}

/// How far (in periods of the box) a `--box` may reach past a periodic box: every particle
/// is counted once per period the region covers, so a region thousands of periods away (a
/// `--box` in millimetres for a box in metres) would take as many images of each.
const MAX_PERIODS_PAST_THE_BOX: Real = 10.0;

/// What a `--box` that reaches past the box means, said once: along a periodic axis the
/// particles' periodic images fill the part beyond (counted; refused beyond
/// [`MAX_PERIODS_PAST_THE_BOX`]); past a fixed side no particle is, so the densities there
/// count empty space. Past a shrink-wrapped side nothing is said: that side only follows the
/// particles.
fn box_past_the_box(spec: &GeometrySpec, b: &SimBox, dim: Dimension) -> Result<Vec<String>> {
    let GeometrySpec::Cartesian {
        region: Some(r), ..
    } = spec
    else {
        return Ok(Vec::new());
    };
    let (blo, bhi) = b.bounding_box();
    let wrapped = CartesianGrid::wrapped_axes(b, dim, Some(r));
    let mut notes = Vec::new();
    for k in 0..dim.count().min(r.len() / 2) {
        let (lo, hi) = (r[2 * k], r[2 * k + 1]);
        let axis = ["x", "y", "z"][k];
        let len = b.hi[k] - b.lo[k];
        let tol = SPAN_TOLERANCE * len.abs();
        let (below, above) = (blo[k] - lo, hi - bhi[k]);
        if wrapped[k] || (below <= tol && above <= tol) {
            continue;
        }
        match b.boundary[k] {
            [Boundary::Periodic, _] => {
                let periods = below.max(above) / len;
                if periods > MAX_PERIODS_PAST_THE_BOX {
                    bail!(
                        "--box reaches {periods:.3e} periods of the periodic box past it along {axis} ({lo} to {hi}, the box {} to {}): each particle would be counted once per period; give a --box near the box (in the units of the files)",
                        blo[k], bhi[k]
                    );
                }
                notes.push(format!(
                    "--box reaches past the periodic box along {axis} ({lo} to {hi}, the box {} to {}): the particles' periodic images fill that part and are counted there",
                    blo[k], bhi[k]
                ));
            }
            [Boundary::Fixed, _] | [_, Boundary::Fixed] => notes.push(format!(
                "--box reaches past the box's fixed sides along {axis} ({lo} to {hi}, the box {} to {}), where no particle is: nu, rho and the stress densities of the cells there count the empty part too",
                blo[k], bhi[k]
            )),
            _ => {}
        }
    }
    Ok(notes)
}

/// Rings that reach past a side of the box that is not periodic: no particle is there, so
/// ν, ϱ and the stress densities of those rings are diluted by the empty part. Said, not
/// refused: the rings of a Couette cell may well touch its box.
fn rings_outside_box(spec: &GeometrySpec, b: &SimBox) -> Option<String> {
    let GeometrySpec::Cylindrical { center, r_max, .. } = spec else {
        return None;
    };
    let (lo, hi) = b.bounding_box();
    let per = b.periodic();
    let reach = (0..2)
        .filter(|&k| !per[k])
        .map(|k| (center[k] - lo[k]).min(hi[k] - center[k]))
        .fold(Real::INFINITY, Real::min);
    if reach <= 0.0 {
        // Probe 15: "beyond r = -0.973 ... partly outside" for an axis outside the box.
        return Some(format!(
            "the rings' axis ({}, {}) lies outside the box's non-periodic sides ({} to {} in x, {} to {} in y): the rings lie partly or wholly where no particle is, so nu, rho and the stress densities count the empty part too",
            center[0], center[1], lo.x, hi.x, lo.y, hi.y
        ));
    }
    (*r_max > reach).then(|| {
        format!(
            "the rings reach past the box: beyond r = {reach} from the axis they lie partly outside the box's non-periodic sides ({} to {} in x, {} to {} in y), where no particle is, so nu, rho and the stress densities of those rings count the empty part too",
            lo.x, hi.x, lo.y, hi.y
        )
    })
}

/// The warning for 3D rings over a box much taller than its particles (a bed with head-room
/// above it): the rings span the box's whole height, so every density is the bed's scaled by
/// its share of that height (probe 15: ν 0.02–0.05 in a LIGGGHTS annular cell for the bed's
/// 0.3–0.55, without a word). Said where the particles, radii included, fill less than half
/// of a non-periodic height.
fn rings_taller_than_particles(spec: &GeometrySpec, snap: &Snapshot) -> Option<String> {
    if !matches!(spec, GeometrySpec::Cylindrical { .. })
        || snap.dimension != Dimension::Three
        || snap.sim_box.periodic()[2]
        || snap.particles.is_empty()
    {
        return None;
    }
    let (lo, hi) = snap.sim_box.bounding_box();
    let height = hi.z - lo.z;
    let radius = snap.particles.radius.get();
    let (mut bottom, mut top) = (Real::INFINITY, Real::NEG_INFINITY);
    for (i, x) in snap.particles.position.iter().enumerate() {
        let r = radius.map_or(0.0, |r| r[i]);
        bottom = bottom.min(x.z - r);
        top = top.max(x.z + r);
    }
    let (bottom, top) = (bottom.max(lo.z), top.min(hi.z));
    let filled = (top - bottom) / height;
    (height > 0.0 && filled < 0.5).then(|| {
        format!(
            "snapshot at TIMESTEP {}: the particles fill z = {bottom} to {top}, {:.0} % of the height the rings span (the box's, z = {} to {}): every ring's measure is pi (r_o^2 - r_i^2) x that whole height, so nu, rho, mom, ekin, sigma and the other densities are the bed's x {filled:.3}; divide by that, or average in a box of the bed's height",
            snap.timestep,
            100.0 * filled,
            lo.z,
            hi.z
        )
    })
}

/// Refuses a file given with both `--contacts` and `--walls` (probe 15: read once as pair
/// contacts and once as wall contacts, the fabric came out 50 % high without a word): a
/// file holds contacts of one kind.
fn refuse_both_kinds(args: &AverageArgs) -> Result<()> {
    use granavg_readers::file_set::expand;
    let (Ok(c), Ok(w)) = (expand(&args.contacts), expand(&args.walls)) else {
        // A pattern that matches nothing is the readers' error to report.
        return Ok(());
    };
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    };
    if let Some(p) = c.iter().find(|p| w.iter().any(|q| same(p, q))) {
        usage!(
            "{} is given with both --contacts and --walls: a file holds the contacts of one kind (particle pairs: --contacts; particle-wall, wall/gran/local: --walls)",
            p.display()
        );
    }
    Ok(())
}

/// Memory a volume takes through a run: its sums, the derived fields, the rows and their
/// text (measured: 4.07 GB of peak RSS for a million volumes).
const BYTES_PER_VOLUME: u64 = 4096;

/// Refuses more volumes than the volume indices hold, or than the machine's memory: an
/// allocation that fails aborts the process (`--bins 1000,1000,100` asked for 56 GB and
/// ended in a backtrace).
fn check_volume_count(args: &AverageArgs, spec: &GeometrySpec) -> Result<()> {
    let flag = args.bins.as_deref().unwrap_or("1");
    let n = spec.volume_count().unwrap_or(u64::MAX);
    if n > u64::from(u32::MAX) {
        usage!("--bins {flag}: {n} volumes; granavg numbers them in 32 bits (at most {}); give fewer bins", u32::MAX);
    }
    let need = n.saturating_mul(BYTES_PER_VOLUME);
    if let Some(have) = available_memory() {
        if need > have {
            let gb = |b: u64| b as f64 / 1e9;
            usage!(
                "--bins {flag}: {n} volumes need about {:.3} GB of memory (about {BYTES_PER_VOLUME} bytes each), more than the {:.3} GB this machine has available now; give fewer bins",
                gb(need),
                gb(have)
            );
        }
    }
    Ok(())
}

/// The memory the machine can give without swapping (`MemAvailable` of /proc/meminfo, else
/// `MemTotal`): probe 15's 5 000 000 rings passed a check against the total (20 of 23 GB)
/// and grew to 22 GB beside other work.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info
        .lines()
        .find(|l| l.starts_with("MemAvailable:"))
        .or_else(|| info.lines().find(|l| l.starts_with("MemTotal:")))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// `--dt`, `--t-min` and `--t-max` that can select snapshots: a positive finite `--dt`, finite
/// bounds and `--t-min` ≤ `--t-max` (an inverted window is refused, not averaged into NaN).
fn check_time_window(args: &AverageArgs) -> Result<()> {
    if let Some(dt) = args.dt {
        if !(dt.is_finite() && dt > 0.0) {
            usage!("--dt {dt}: expected a positive finite timestep length");
        }
    }
    for (flag, t) in [("--t-min", args.t_min), ("--t-max", args.t_max)] {
        if let Some(t) = t.filter(|t| !t.is_finite()) {
            usage!("{flag} {t}: expected a finite time");
        }
    }
    if let (Some(lo), Some(hi)) = (args.t_min, args.t_max) {
        if lo > hi {
            usage!("--t-min {lo} is after --t-max {hi}: the time window holds no time (expected --t-min <= --t-max)");
        }
    }
    Ok(())
}

/// The snapshots `average` uses: `--t-min`, `--t-max`, `--dt` (or the input script's
/// `timestep`), `--every`.
fn time_window(args: &AverageArgs, opts: &ReadOptions) -> TimeWindow {
    let script = script_time(args, opts);
    TimeWindow {
        t_min: args.t_min,
        t_max: args.t_max,
        dt: args.dt.or(script.as_ref().map(|t| t.dt)),
        every: args.every,
        origin: script.and_then(|t| t.origin()),
    }
}

/// The input script's times, where no `--dt` replaces them.
fn script_time(args: &AverageArgs, opts: &ReadOptions) -> Option<ScriptTime> {
    match args.dt {
        None => opts.input_script.as_ref()?.dt().ok()?,
        Some(_) => None,
    }
}

/// The timestep length that turns TIMESTEPs into times where the files carry none, and what
/// gave it: `--dt`, else the `timestep` line of `--input-script` (as the engine's own
/// time; a script whose timestep changes or is a variable gives none).
fn dt(args: &AverageArgs, opts: &ReadOptions) -> Option<(f64, String)> {
    match args.dt {
        Some(dt) => Some((dt, format!("--dt {dt}"))),
        None => script_time(args, opts).map(|t| (t.dt, t.describe())),
    }
}

/// An error of the averaging engine, named with the file; a missing time says why the
/// input script gave none (probe 14b: the reason was only a warning, which a failed run
/// does not print).
fn engine_error(
    here: &str,
    e: EngineError,
    args: &AverageArgs,
    opts: &ReadOptions,
) -> anyhow::Error {
    let why = match (&e, args.dt, opts.input_script.as_ref().map(|s| s.dt())) {
        (EngineError::NoTime { .. }, None, Some(Err(why))) => format!(" ({why})"),
        _ => String::new(),
    };
    anyhow!("{here}: {e}{why}")
}

fn config(
    args: &AverageArgs,
    opts: &ReadOptions,
    dim: Dimension,
    spec: &GeometrySpec,
) -> AverageConfig {
    let mut c = AverageConfig::new(dim);
    c.weight = match args.weight {
        WeightArg::Center => WeightScheme::Center,
        WeightArg::Slices => WeightScheme::Slices,
        WeightArg::Exact => WeightScheme::Exact,
    };
    c.branch = match args.branch {
        BranchArg::Contact => Branch::Contact,
        BranchArg::Radius => Branch::Radius,
    };
    c.coordinates = match spec {
        GeometrySpec::Cartesian { .. } => Coordinates::Cartesian,
        GeometrySpec::Cylindrical { center, .. } => Coordinates::Cylindrical { center: *center },
    };
    c.height = args.height.unwrap_or(1.0);
    c.contact_files = !(args.contacts.is_empty() && args.walls.is_empty());
    c.density = args.density;
    c.radius = args.radius;
    c.kt = args.kt;
    c.window = time_window(args, opts);
    c.warn_outside = matches!(spec, GeometrySpec::Cartesian { region: None, .. });
    c
}

/// Streams every snapshot through the averager.
fn average(
    args: &AverageArgs,
    opts: &ReadOptions,
    spec: &GeometrySpec,
    began: Instant,
    phases: &mut Phases,
) -> Result<Averaged> {
    if let Some(e) = opts.input_script.as_ref().and_then(|s| s.clump_error()) {
        bail!("{e}");
    }
    refuse_both_kinds(args)?;
    let particles = FileSet::open(&args.particle_files, opts, Some(Kind::Particles))?;
    let mut inputs = vec![input_info(&particles)];
    let contacts = if args.contacts.is_empty() {
        None
    } else {
        let set = FileSet::open(&args.contacts, opts, Some(Kind::Contacts))?;
        inputs.push(input_info(&set));
        Some(set.contacts(opts, false)?)
    };
    let walls = if args.walls.is_empty() {
        None
    } else {
        let set = FileSet::open(&args.walls, opts, Some(Kind::Walls))?;
        inputs.push(input_info(&set));
        Some(set.contacts(opts, true)?)
    };
    let allow_missing =
        args.allow_missing_contacts || (args.contacts.is_empty() && args.walls.is_empty());
    let mut stream =
        SnapshotStream::new(particles.particles(opts)?, contacts, walls, allow_missing);
    // Snapshots outside the time window are not averaged: they need no contacts. One
    // without a time where the window needs one is not excused: the averager says why.
    // As the averager counts them: the snapshots in the window, of which every K-th is used.
    let window = time_window(args, opts);
    let mut in_window = 0u64;
    stream.excuse_unpaired(move |timestep, time| {
        match window.holds(window.time_of(timestep, time)) {
            Some(false) => true,
            Some(true) => {
                in_window += 1;
                (in_window - 1) % window.every.max(1) as u64 != 0
            }
            None => false,
        }
    });
    let mut series = if args.series {
        Some(SeriesWriter::create(&args.out.join("series.csv"))?)
    } else {
        None
    };
    let bar = progress(args.quiet);
    // Two snapshots: while one is averaged, the next is read (the engine's serial steps and
    // the readers' then overlap); the first error in file order is still the one reported.
    let mut snap = Snapshot::default();
    let mut ahead = Snapshot::default();
    let mut averager: Option<Averager> = None;
    // The box the averager's volumes were built from, and the first box used.
    let mut built_from = None;
    let mut used_box = None;
    let mut box_changed: Option<u64> = None;
    // The box the cells follow now, where they follow it.
    let mut followed = None;
    let mut read = 0u64;
    // The whole box the volumes were built from: the rings' periodic lattice, and the box a
    // `--box` wraps with (see `check_rings_in_periodic_box`, `check_box_still_wrapped`).
    let mut built_box: Option<SimBox> = None;
    let mut rings_outside: Option<String> = None;
    let mut rings_taller: Option<String> = None;
    let mut box_past: Vec<String> = Vec::new();
    // The first snapshot whose time is before that of the snapshot read before it.
    let mut backwards: Option<String> = None;
    // The first snapshot whose z spread says that `--dimension 2` flattens 3D data.
    let mut forced_flat: Option<String> = None;
    // The first snapshot read that carries its own time (which `--dt` then does not replace).
    let mut own_time: Option<u64> = None;
    // Whether a snapshot read carries no time of its own (and needs TIMESTEP x dt).
    let mut without_time = false;
    // The first and last snapshot read (TIMESTEP, time), for the error of an empty window.
    let mut span: Option<(SnapshotAt, SnapshotAt)> = None;
    let path = |stream: &SnapshotStream| stream.particle_reader().path().display().to_string();
    let mut more = stream.next(&mut snap)?;
    phases.first_read = began.elapsed();
    while more {
        read += 1;
        if snap.time.is_some() && own_time.is_none() {
            own_time = Some(snap.timestep);
        }
        without_time |= snap.time.is_none();
        // The file of this snapshot, named before the stream moves on to the next one.
        let here = path(&stream);
        if args.contacts.is_empty() && args.walls.is_empty() {
            // No contact files at all: every contact field is NaN (said once by the engine).
            snap.has_contacts = false;
        }
        // The volumes are those of the first snapshot *used*: until one is, a snapshot of
        // the time window with another box rebuilds them (nothing has been summed yet).
        let rebuild = match &averager {
            None => true,
            Some(av) => {
                av.snapshots_used() == 0
                    && built_from.as_ref() != Some(&shaping(&snap.sim_box, spec, snap.dimension))
                    && av
                        .in_time_window(snap.timestep, av.time_of(&snap))
                        .map_err(|e| engine_error(&here, e, args, opts))?
            }
        };
        if rebuild {
            built_box = Some(snap.sim_box.clone());
            rings_outside = rings_outside_box(spec, &snap.sim_box);
            rings_taller = rings_taller_than_particles(spec, &snap);
            box_past = box_past_the_box(spec, &snap.sim_box, snap.dimension)
                .map_err(|e| anyhow!("{here}: {e}"))?;
            let dim = snap.dimension;
            let volumes = spec.build(&snap.sim_box, dim).map_err(|e| anyhow!("{e}"))?;
            averager = Some(Averager::new(volumes, config(args, opts, dim, spec)));
            built_from = Some(shaping(&snap.sim_box, spec, dim));
        }
        let av = averager
            .as_mut()
            .ok_or_else(|| anyhow!("no averager after the first snapshot"))?;
        // A periodic cell that changes (fix deform, a periodic triaxial cell) takes its cells
        // along: each snapshot is averaged over the same fractions of its own box.
        if let (false, true, Some(first)) = (
            rebuild,
            follows_the_box(spec, &snap.sim_box),
            built_from.as_ref(),
        ) {
            let cells = followed_box(&snap.sim_box, first, snap.dimension);
            let shape = shaping(&cells, spec, snap.dimension);
            if followed.as_ref().or(built_from.as_ref()) != Some(&shape) {
                let volumes = spec
                    .build(&cells, snap.dimension)
                    .map_err(|e| anyhow!("{here}: {e}"))?;
                av.follow_box(volumes).map_err(|e| anyhow!("{here}: {e}"))?;
                followed = Some(shape);
            }
        }
        check_rings_in_periodic_box(
            spec,
            &snap,
            built_box.get_or_insert_with(|| snap.sim_box.clone()),
        )
        .map_err(|e| anyhow!("{here}: snapshot at TIMESTEP {}: {e}", snap.timestep))?;
        check_box_still_wrapped(spec, &snap, built_box.as_ref(), av.config().dimension)
            .map_err(|e| anyhow!("{here}: snapshot at TIMESTEP {}: {e}", snap.timestep))?;
        if snap.dimension != av.config().dimension {
            bail!(
                "{here}: snapshot at TIMESTEP {} is {}D but the first snapshot was {}D (give --dimension)",
                snap.timestep,
                snap.dimension.count(),
                av.config().dimension.count()
            );
        }
        if forced_flat.is_none() && matches!(args.dimension, DimensionArg::Two) {
            forced_flat = z_spread(&snap)
                .map(|w| format!("{here}: snapshot at TIMESTEP {}: {w}", snap.timestep));
        }
        let joined = Instant::now();
        let ((used, added), (next, read_ahead)) = rayon::join(
            || {
                let t = Instant::now();
                (av.add_snapshot(&snap), t.elapsed())
            },
            || {
                let t = Instant::now();
                (stream.next(&mut ahead), t.elapsed())
            },
        );
        phases.looped += joined.elapsed();
        phases.add += added;
        phases.read_ahead += read_ahead;
        phases.snapshots += 1;
        let used = used.map_err(|e| engine_error(&here, e, args, opts))?;
        if let (true, Some(series), Some(shape), Some(built)) = (
            used,
            series.as_mut(),
            built_from.as_ref(),
            built_box.as_ref(),
        ) {
            let alone = averaged_alone(args, opts, spec, &snap, shape, built)
                .map_err(|e| anyhow!("{here}: {e}"))?;
            series.append(snap.timestep, av.time_of(&snap), &alone)?;
        }
        let this = (snap.timestep, av.time_of(&snap));
        if let (None, Some((_, (before, Some(t0)))), Some(t)) = (&backwards, span, this.1) {
            if t < t0 {
                backwards = Some(format!(
                    "{here}: snapshot at TIMESTEP {} has time {t}, before the time {t0} of the snapshot before it (TIMESTEP {before}): times go backwards (snapshots with ITEM: TIME beside others timed TIMESTEP x --dt, or a `timestep` change), so --t-min/--t-max select by these times, not in TIMESTEP order; time_window is the least and the greatest time used",
                    snap.timestep
                ));
            }
        }
        span = Some((span.map_or(this, |s| s.0), this));
        // Say so if the box moves among the snapshots used, where that moves the volumes.
        if used {
            let shape = shaping(&snap.sim_box, spec, snap.dimension);
            match &used_box {
                None => used_box = Some(shape),
                Some(b) if box_changed.is_none() && *b != shape => {
                    box_changed = Some(snap.timestep)
                }
                _ => {}
            }
        }
        bar.inc(1);
        more = next?;
        std::mem::swap(&mut snap, &mut ahead);
    }
    bar.finish_and_clear();
    let (Some(av), Some(built_from)) = (averager, built_from) else {
        bail!(
            "{}: no snapshot in the particle files",
            args.particle_files.join(" ")
        );
    };
    if av.snapshots_used() == 0 {
        bail!("{}", empty_window(args, read, span));
    }
    let mut warnings: Vec<String> = stream.warnings().to_vec();
    if let Some(w) = opts
        .input_script
        .as_ref()
        .and_then(|s| s.contact_moment_warning())
    {
        warnings.push(w);
    }
    if let Some(w) = opts.input_script.as_ref().and_then(|s| s.jkr_warning()) {
        warnings.push(w);
    }
    if let Some(w) = opts.input_script.as_ref().and_then(|s| s.units_warning()) {
        warnings.push(w);
    }
    // Only where contact rows are averaged.
    if let (false, Some(w)) = (
        args.contacts.is_empty() && args.walls.is_empty(),
        opts.input_script.as_ref().and_then(|s| s.damping_warning()),
    ) {
        warnings.push(w);
    }
    if let Some(w) = opts
        .input_script
        .as_ref()
        .and_then(|s| s.wall_warning(stream.reads_walls()))
    {
        warnings.push(w);
    }
    if let Some(c) = stream
        .particle_reader()
        .columns()
        .iter()
        .find(|c| c.name == "mol")
    {
        // A LAMMPS molecule may be a rigid body (fix rigid/small molecule) or bonded
        // particles; the dump alone does not say which, the script does (see clump_error).
        warnings.push(format!(
            "{}: column {} ({}) gives the particles molecule ids: granavg averages every sphere as an independent particle; if the molecules are rigid bodies (fix rigid, fix rigid/small), nu counts their members' overlaps twice and sigma leaves out the forces inside each body{}",
            stream.particle_reader().path().display(),
            c.index,
            c.name,
            if opts.input_script.is_some() {
                ""
            } else {
                " (give --input-script: granavg refuses the rigid bodies it finds there)"
            }
        ));
    }
    if let (Some((_, given)), Some(t)) = (dt(args, opts), own_time) {
        warnings.push(format!(
            "{given} is not used where a snapshot carries its own time (the first at TIMESTEP {t}): times are the files' own, TIMESTEP x dt only for snapshots without one"
        ));
    }
    // Said only where some snapshot needs TIMESTEP x dt (probe 14b: the warning came with
    // dumps that all carried ITEM: TIME).
    if let (None, true, Some(Err(e))) = (
        args.dt,
        without_time,
        opts.input_script.as_ref().map(|s| s.dt()),
    ) {
        warnings.push(e);
    }
    if let Some(s) = &opts.input_script {
        warnings.extend(s.include_warnings());
    }
    warnings.extend(rings_outside);
    warnings.extend(rings_taller);
    warnings.extend(box_past);
    warnings.extend(flags_without_effect(args, av.config().dimension));
    warnings.extend(forced_flat);
    warnings.extend(backwards);
    if let Some(t) = box_changed {
        warnings.push(if followed.is_some() {
            box_followed_warning(
                t,
                shrink_wrapped_axes(&built_from, av.config().dimension).as_deref(),
            )
        } else {
            box_changed_warning(t, spec)
        });
    }
    // The same volumes again, for the cell corners of the VTK output (the parts of the box
    // that `shaping` leaves out do not change them).
    let volumes = spec
        .build(&built_from, av.config().dimension)
        .map_err(|e| anyhow!("{e}"))?;
    let finishing = Instant::now();
    let mut table = av.finish();
    phases.finish = finishing.elapsed();
    warnings.append(&mut table.warnings);
    if let Some(s) = &series {
        let single = s.warnings(&warnings);
        warnings.extend(single);
    }
    table.warnings = warnings;
    // Every input contributed one snapshot to each paired snapshot read.
    for i in &mut inputs {
        i.snapshots = read;
    }
    Ok(Averaged {
        table,
        volumes,
        inputs,
        series,
        spent: Spent(Box::new((stream, snap, ahead))),
    })
}

/// `snap` averaged on its own, for series.csv: over the volumes the run averages it over
/// (its own box's where the cells follow a changing periodic box, from the run's first
/// `shape`; else those built from `built`, the box of the snapshot the run's volumes were
/// built from), with every setting of the run but the time window, and without standard
/// errors.
///
/// Built from the box itself, not from its shape: the shape of rings has no periodic axis
/// (it is what decides a rebuild), so rings built from it took no periodic images, and the
/// outer rings of a periodic box lost up to all of their particles in series.csv alone
/// (acceptance probe 14).
fn averaged_alone(
    args: &AverageArgs,
    opts: &ReadOptions,
    spec: &GeometrySpec,
    snap: &Snapshot,
    shape: &SimBox,
    built: &SimBox,
) -> Result<FieldTable> {
    let cells = if follows_the_box(spec, &snap.sim_box) {
        followed_box(&snap.sim_box, shape, snap.dimension)
    } else {
        built.clone()
    };
    let volumes = spec
        .build(&cells, snap.dimension)
        .map_err(|e| anyhow!("{e}"))?;
    let mut config = config(args, opts, snap.dimension, spec);
    config.window = TimeWindow {
        dt: config.window.dt,
        origin: config.window.origin,
        every: 1,
        ..TimeWindow::default()
    };
    config.standard_errors = false;
    let mut one = Averager::new(volumes, config);
    one.add_snapshot(snap).map_err(|e| anyhow!("{e}"))?;
    Ok(one.finish())
}

/// A snapshot's TIMESTEP and time (where known).
type SnapshotAt = (u64, Option<f64>);

/// The error of a time window that took none of the `read` snapshots (first and last in `span`).
fn empty_window(args: &AverageArgs, read: u64, span: Option<(SnapshotAt, SnapshotAt)>) -> String {
    let bound = |t: Option<f64>, none: &str| t.map_or(none.to_string(), |t| t.to_string());
    let at = |(ts, t): SnapshotAt| match t {
        Some(t) => format!("TIMESTEP {ts} (t = {t})"),
        None => format!("TIMESTEP {ts}"),
    };
    let seen = match span {
        Some((a, b)) => format!("the {read} snapshots run from {} to {}", at(a), at(b)),
        None => "no snapshot was read".to_string(),
    };
    format!(
        "{}: no snapshot in the time window [{}, {}]: {seen} (expected --t-min/--t-max/--dt to select at least one)",
        args.particle_files.join(" "),
        bound(args.t_min, "-inf"),
        bound(args.t_max, "inf"),
    )
}

/// What [`average`] gives: the fields, the volumes (for the VTK cells), the inputs read and
/// what is left to release.
struct Averaged {
    table: FieldTable,
    volumes: Box<dyn Volumes>,
    inputs: Vec<InputInfo>,
    series: Option<SeriesWriter>,
    spent: Spent,
}

/// What the run no longer needs once the fields are derived: the mapped inputs and the
/// snapshot buffers. Unmapping and freeing them at the end of [`average`] took 3–6 ms on one
/// thread while the other waited; kept until every output is formatted, they are released
/// while the outputs close (docs/performance.md).
struct Spent(#[allow(dead_code)] Box<(SnapshotStream, Snapshot, Snapshot)>);

/// The parts of `b` that shape the volumes of `spec` for `dim`-dimensional data, the rest
/// set to fixed values: 2D rings depend on no part of the box, 3D rings on its z extent only
/// (their height), Cartesian cells on all of it but z (and the z tilts) in 2D.
fn shaping(b: &SimBox, spec: &GeometrySpec, dim: Dimension) -> SimBox {
    let mut s = b.clone();
    let keep_xy = matches!(spec, GeometrySpec::Cartesian { .. });
    let keep_z = dim == Dimension::Three;
    let fixed = [Boundary::Fixed; 2];
    if !keep_xy {
        for k in 0..2 {
            s.lo[k] = 0.0;
            s.hi[k] = 0.0;
            s.boundary[k] = fixed;
        }
        s.tilt[0] = 0.0;
    }
    if !keep_z || !keep_xy {
        s.tilt[1] = 0.0;
        s.tilt[2] = 0.0;
    }
    if !keep_z {
        s.lo.z = 0.0;
        s.hi.z = 0.0;
        s.boundary[2] = fixed;
    }
    s
}

/// Whether the Cartesian cells follow a changing box: where no `--box` fixes the region
/// and the box is periodic along some axis, it is the material's own cell (positions wrap
/// with its period), so the cells are fractions of it, snapshot by snapshot.
fn follows_the_box(spec: &GeometrySpec, b: &SimBox) -> bool {
    matches!(spec, GeometrySpec::Cartesian { region: None, .. }) && b.periodic().iter().any(|&p| p)
}

/// Whether axis `k` of `b` is shrink-wrapped on either side (`s`, `m`).
fn shrink_wrapped(b: &SimBox, k: usize) -> bool {
    b.boundary[k]
        .iter()
        .any(|s| matches!(s, Boundary::Shrink | Boundary::ShrinkMin))
}

/// The shrink-wrapped axes of `b` among the first `dim` ones, as `"z"` or `"x, z"`.
fn shrink_wrapped_axes(b: &SimBox, dim: Dimension) -> Option<String> {
    let axes: Vec<&str> = ["x", "y", "z"]
        .into_iter()
        .enumerate()
        .take(dim.count())
        .filter(|&(k, _)| shrink_wrapped(b, k))
        .map(|(_, a)| a)
        .collect();
    (!axes.is_empty()).then(|| axes.join(", "))
}

/// The box whose fractions the cells are for a snapshot with box `b` where they follow a
/// changing periodic box: `b` itself, except along its shrink-wrapped axes, which keep the
/// extent of `first` (the box the cells were built from). A shrink-wrapped extent hugs the
/// particles (the top of a settling pour falls with them), it is no material cell: cells
/// that followed it moved through a resting bed (an acceptance probe found ν(z) of a
/// settled `p p fs` pour off by a factor 2.5, and ν reported above the bed).
fn followed_box(b: &SimBox, first: &SimBox, dim: Dimension) -> SimBox {
    let mut cells = b.clone();
    for k in 0..dim.count() {
        if shrink_wrapped(b, k) {
            cells.lo[k] = first.lo[k];
            cells.hi[k] = first.hi[k];
        }
    }
    cells
}

/// What the volumes are when a periodic box changes: see [`follows_the_box`].
fn box_followed_warning(timestep: u64, shrink: Option<&str>) -> String {
    let fixed = shrink.map_or(String::new(), |axes| {
        format!(
            "; along the shrink-wrapped {axes} the cells stay fixed in space, with the first \
             snapshot's extent"
        )
    });
    format!(
        "the periodic box changes (first at TIMESTEP {timestep}): the cells follow it, each \
         snapshot averaged over the same fractions of its own box and per its own cell \
         measure; the cell bounds and centres written, and the spacings of the velocity \
         gradient, are those of the first snapshot used{fixed}"
    )
}

/// What the volumes are when the box moves: they stay fixed in space (Eulerian), so a
/// part of the region the box has left is empty and holds ν = 0.
fn box_changed_warning(timestep: u64, spec: &GeometrySpec) -> String {
    let fixed = match spec {
        GeometrySpec::Cartesian {
            region: Some(_), ..
        } => "those of --box".to_string(),
        GeometrySpec::Cartesian { region: None, .. } => {
            "the cells of the first snapshot used (give --box to choose the region)".to_string()
        }
        GeometrySpec::Cylindrical { .. } => {
            "the rings given, with the box height of the first snapshot used in 3D".to_string()
        }
    };
    format!(
        "the box changes (first at TIMESTEP {timestep}): the volumes stay fixed in space \
         ({fixed}) with fixed measures, so parts of them the box has left count as empty, \
         and along periodic axes positions wrap with that first box's period"
    )
}

fn input_info(set: &FileSet) -> InputInfo {
    let paths: Vec<String> = set
        .files
        .iter()
        .map(|(p, _)| p.display().to_string())
        .collect();
    InputInfo {
        path: paths.join(" "),
        paths,
        format: set.format.name.to_string(),
        snapshots: 0,
    }
}

fn progress(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new_spinner();
    if let Ok(style) =
        ProgressStyle::with_template("{spinner} {pos} snapshots averaged ({per_sec}, {elapsed})")
    {
        bar.set_style(style);
    }
    bar
}

fn summary(table: &FieldTable, out: &Path, series: bool) {
    eprintln!(
        "averaged {} snapshots into {} volumes: {}{}",
        table.meta.snapshots_used,
        table.rows.len(),
        out.display(),
        if series {
            " (each snapshot on its own in series.csv)"
        } else {
            ""
        }
    );
    for w in &table.warnings {
        eprintln!("warning: {w}");
    }
}
