//! The command line, as fixed by the contract (`CONTRACT.md`).

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// A flag value that granavg refuses once clap has parsed it (`--bins 0`, `--every 0`, a
/// malformed `--contact-columns`): a bad command line, exit status 2 as for clap's own
/// errors (the contract: 1 for bad input or a failed run, 2 for a bad command line).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Returns a [`UsageError`] made as `format!` makes its text (`bail!` for a bad flag value).
macro_rules! usage {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::cli::UsageError(format!($($arg)*))))
    };
}
pub(crate) use usage;

/// A [`UsageError`] of `message`, for `map_err`.
pub fn usage_error(message: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(UsageError(message.to_string()))
}

#[derive(Debug, Parser)]
#[command(
    name = "granavg",
    version,
    about = "Continuum fields (stress, fabric, strain, spin, ...) from DEM particle and contact dumps",
    long_about = "granavg turns LIGGGHTS, LAMMPS, YADE and MercuryDPM particle and contact \
                  files into continuum fields with the micro-macro averaging of Luding (2001): \
                  volume fraction, velocity, stress, fabric, elastic deformation gradient, \
                  spin, couple stress, curvature, velocity gradient and stiffnesses."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Wait until every output file, and its name in the folder, is on disk before
    /// reporting success (fsync), so that the outputs survive a crash of the operating
    /// system. Without it, every file still appears whole or not at all while the system
    /// runs (written under a temporary name and renamed into place).
    #[arg(long, global = true)]
    pub sync: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Average particle (+ contact) snapshots into continuum fields.
    Average(Box<AverageArgs>),
    /// Run the reference DEM on a built-in scene or a scene file (TOML).
    Simulate(SimulateArgs),
    /// Say what each file is: format, snapshots, counts, and what every column means.
    Info(InfoArgs),
    /// Measure what accuracy costs in time: error against exact answers, per setting.
    Accuracy(AccuracyArgs),
    /// The embedded default: simulate a small Couette cell, average it, write fields and plots.
    Demo(DemoArgs),
    /// Reproduce a paper end to end (simulate + average + fits + figures): `luding2001`.
    Reproduce(ReproduceArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Auto,
    Liggghts,
    Lammps,
    Yade,
    Mercury,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GeometryArg {
    Cartesian,
    Cylindrical,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WeightArg {
    Center,
    Slices,
    Exact,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BranchArg {
    Contact,
    Radius,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DimensionArg {
    Auto,
    #[value(name = "2")]
    Two,
    #[value(name = "3")]
    Three,
}

/// How to understand input files; shared by `average` and `info`.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// Input format; `auto` decides from content, not from file extensions alone.
    #[arg(long, value_enum, default_value = "auto")]
    pub format: FormatArg,
    /// What the columns of a contact file mean, 1-based: `id1=13,id2=14,force=16:18,cp=33:35`.
    #[arg(long, value_name = "SPEC")]
    pub contact_columns: Option<String>,
    /// The keyword list given to LIGGGHTS `compute pair/gran/local` (`pos,vel,id,force,...`).
    #[arg(long, value_name = "LIST")]
    pub liggghts_keywords: Option<String>,
    /// The engine's input script, read for its compute/dump lines, and for its `timestep`,
    /// which turns TIMESTEPs into times as --dt does where files carry none.
    #[arg(long, value_name = "FILE")]
    pub input_script: Option<PathBuf>,
    /// Periodic axes, e.g. `xyz` or `xy`, where files do not say.
    #[arg(long, value_name = "AXES")]
    pub periodic: Option<String>,
}

#[derive(Debug, Clone, Args)]
pub struct AverageArgs {
    /// Particle files (globs are expanded when quoted: 'dump.*').
    #[arg(required = true, value_name = "PARTICLE_FILES")]
    pub particle_files: Vec<String>,
    /// Contact files, paired with particle snapshots by TIMESTEP.
    #[arg(long, num_args = 1.., value_name = "FILES")]
    pub contacts: Vec<String>,
    /// Particle-wall contact files (LIGGGHTS `wall/gran/local`).
    #[arg(long, num_args = 1.., value_name = "FILES")]
    pub walls: Vec<String>,
    /// Accept particle snapshots that have no contact snapshot.
    #[arg(long)]
    pub allow_missing_contacts: bool,
    #[command(flatten)]
    pub input: InputArgs,
    /// Shape of the averaging volumes.
    #[arg(long, value_enum, default_value = "cartesian")]
    pub geometry: GeometryArg,
    /// Cartesian: bins per axis (`1` = one volume over the whole box); cylindrical: rings.
    #[arg(long, value_name = "N[,N[,N]]")]
    pub bins: Option<String>,
    /// Cartesian averaging region (default: the snapshot's box).
    #[arg(
        long = "box",
        value_name = "xlo,xhi,ylo,yhi[,zlo,zhi]",
        allow_hyphen_values = true
    )]
    pub region: Option<String>,
    /// Cylindrical axis position (axis along z).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub center: Option<String>,
    /// Cylindrical: inner radius of the radial range.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub r_min: Option<f64>,
    /// Cylindrical: outer radius of the radial range.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub r_max: Option<f64>,
    /// How a particle is shared among volumes.
    #[arg(long, value_enum, default_value = "slices")]
    pub weight: WeightArg,
    /// Start of the time window (inclusive).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub t_min: Option<f64>,
    /// End of the time window (inclusive).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub t_max: Option<f64>,
    /// Timestep length, to turn TIMESTEPs into times where files carry no time.
    #[arg(long, value_name = "DT", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Use every K-th snapshot of the window.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub every: usize,
    /// Branch vector: centre to contact point (default), or the paper's a_p n^c.
    #[arg(long, value_enum, default_value = "contact")]
    pub branch: BranchArg,
    /// `auto`: 2 where every z and vz is 0.
    #[arg(long, value_enum, default_value = "auto")]
    pub dimension: DimensionArg,
    /// 2D only: disk height; particle volume V = π a² H [default: 1].
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub height: Option<f64>,
    /// Material density where files carry no mass.
    #[arg(long, value_name = "RHO", allow_hyphen_values = true)]
    pub density: Option<f64>,
    /// Particle radius where files carry none.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Tangential contact stiffness: ξ = −F_t / k_t (F_t the tangential force on the particle)
    /// in place of the files' history, for ε and κ; needed where files carry no history.
    #[arg(long, value_name = "KT", allow_hyphen_values = true)]
    pub kt: Option<f64>,
    /// Output folder (created; files inside replaced atomically).
    #[arg(long, value_name = "DIR", default_value = "granavg-out")]
    pub out: PathBuf,
    /// Also write DIR/plots/*.svg.
    #[arg(long)]
    pub plots: bool,
    /// Also write DIR/series.csv: every column of fields.csv but the `_sem` ones, for each
    /// snapshot used averaged on its own (one row per snapshot and volume, after the columns
    /// snapshot, timestep, time): stress against time, say. Costs a second pass of the
    /// averaging per snapshot.
    #[arg(long)]
    pub series: bool,
    /// Worker threads (default: all cores); results do not depend on N.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress bar, no summary; errors still go to stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Read the inputs into buffers instead of mapping files of 1 MiB and more into memory
    /// (network file systems; inputs another program may rewrite during the run). Same
    /// results, a little slower.
    #[arg(long)]
    pub no_mmap: bool,
}

#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// A built-in scene name (see --list) or a scene file (TOML).
    #[arg(required_unless_present = "list", value_name = "SCENE")]
    pub scene: Option<String>,
    /// List the built-in scenes, one per line.
    #[arg(long)]
    pub list: bool,
    /// Output folder.
    #[arg(long, value_name = "DIR", required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// Simulated time to stop at.
    #[arg(long, value_name = "T")]
    pub t_end: Option<f64>,
    /// Stop after N steps.
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// Worker threads; results are identical for every N.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Continue from a restart file.
    #[arg(long, value_name = "FILE")]
    pub restart: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Args)]
pub struct InfoArgs {
    /// Files to describe.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<String>,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputArgs,
}

#[derive(Debug, Clone, Args)]
pub struct AccuracyArgs {
    /// A reduced study that finishes in under two minutes.
    #[arg(long)]
    pub quick: bool,
    /// Output folder.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "granavg-demo")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// What to reproduce: `luding2001` (simulations A, B, C of Luding 2001 and every figure).
    #[arg(value_name = "PAPER", default_value = "luding2001")]
    pub paper: String,
    /// Where the summary, figures and README go.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "docs/reproduction/luding2001"
    )]
    pub out: PathBuf,
    /// Where the raw dumps and fields go (large; not meant to be committed).
    #[arg(long, value_name = "DIR", default_value = "luding2001-runs")]
    pub work: PathBuf,
    /// Reuse a run folder whose scene and last snapshot are already complete.
    #[arg(long)]
    pub reuse: bool,
    /// Only these runs (comma-separated among A, B, C).
    #[arg(long, value_name = "LIST", default_value = "A,B,C")]
    pub runs: String,
    /// Simulated time (default: the paper's 240 s). Shorter runs are for trying the chain
    /// out; the README then says so.
    #[arg(long, value_name = "T")]
    pub t_end: Option<f64>,
    /// Averaging window (default: the paper's 180 s to 239 s).
    #[arg(long, value_name = "T")]
    pub t_min: Option<f64>,
    #[arg(long, value_name = "T")]
    pub t_max: Option<f64>,
    /// Seconds between snapshots written (default 1 s).
    #[arg(long, value_name = "T", default_value_t = 1.0)]
    pub dump_every: f64,
    /// Worker threads in all (default: all cores); results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}
