//! The compute and dump lines of a LAMMPS or LIGGGHTS input script, read to learn what the
//! columns of `dump local` files mean.

use crate::contact_layout::{
    liggghts_history_width, ContactField, ContactLayout, SpecError, HISTORY_TANGENTIAL,
};
use crate::error::ReadError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One `compute ID group style args...` line.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputeDef {
    pub id: String,
    pub style: String,
    pub args: Vec<String>,
    pub line: u64,
}

/// One `dump ID group style N file args...` line.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpDef {
    pub id: String,
    pub style: String,
    pub every: Option<u64>,
    pub file: String,
    pub args: Vec<String>,
    pub line: u64,
}

/// One `pair_style style args...` line.
#[derive(Debug, Clone, PartialEq)]
pub struct PairStyleDef {
    /// The style and its arguments (`gran/hooke/history 2000 1000 0 0 0.5 0`).
    pub words: Vec<String>,
    pub line: u64,
}

/// The parts of an input script granavg understands.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InputScript {
    pub path: PathBuf,
    pub computes: HashMap<String, ComputeDef>,
    pub dumps: Vec<DumpDef>,
    /// Every `pair_style` line, in script order: `p1`..`pN` of `compute pair/local` mean
    /// what the style in force defines.
    pub pair_styles: Vec<PairStyleDef>,
    /// `pair_style`/`pair_coeff` lines that switch on a contact moment the contact forces do
    /// not carry (LAMMPS `granular` `rolling`/`twisting` models, LIGGGHTS `rolling_friction`):
    /// (line, what was set).
    pub contact_moments: Vec<(u64, String)>,
    /// `fix ID group wall/gran ...` lines: particle–wall contacts that only a `--walls` file
    /// (`compute wall/gran/local`, mesh walls only) brings into the fields.
    pub wall_fixes: Vec<WallFix>,
    /// `fix` lines that make the particles rigid clumps (LAMMPS `rigid*`, LIGGGHTS
    /// `multisphere` and `particletemplate/multisphere`): (line, fix ID, group, style).
    pub clump_fixes: Vec<(u64, String, String, String)>,
    /// Lines of `pair_style`/`pair_coeff` that set LAMMPS' JKR normal model.
    pub jkr: Vec<u64>,
    /// The lines that set how TIMESTEP turns into time (`timestep`, `reset_timestep`,
    /// `fix dt/reset`), in the order the engine runs them, those of `include`d files among
    /// them.
    pub clock: Vec<ClockLine>,
    /// `include` lines and what became of them: the file read, or why it was not.
    pub includes: Vec<Include>,
    /// The first LIGGGHTS material line that makes the contacts damped
    /// (`coefficientRestitution` below 1, or `gamman`/`gammat` above 0): (line, what).
    pub damping: Option<(u64, String)>,
    /// The last `units` line: (line, the style). granavg converts no units and labels its
    /// columns in SI.
    pub units: Option<(u64, String)>,
    /// Lines only LIGGGHTS has (`pair_style gran model`, `fix property/global`, `primitive`
    /// or `mesh` walls, `communicate`, `compute pair/gran/local`): LIGGGHTS starts its time
    /// again with `reset_timestep`, where LAMMPS keeps it.
    pub liggghts: bool,
    /// Compute IDs defined again with other arguments (after an `uncompute`): (ID, the
    /// line of the first definition, the line of the other). Which of them wrote a dump
    /// is not in the script's text.
    pub redefined: Vec<(String, u64, u64)>,
}

/// A line that sets how the dumps' TIMESTEPs turn into times.
#[derive(Debug, Clone, PartialEq)]
pub struct ClockLine {
    /// `file:line`, the file being the script or one it includes.
    pub at: String,
    pub set: Clock,
}

/// What a [`ClockLine`] does.
#[derive(Debug, Clone, PartialEq)]
pub enum Clock {
    /// `timestep dt`, the value as written.
    Timestep(String),
    /// `reset_timestep N`: TIMESTEP counts from N after it.
    Reset(String),
    /// `fix ID group dt/reset ...`: the step length changes during the run.
    DtReset(String),
    /// `run N` (`upto`: to TIMESTEP N); `None` where N is not a number (a variable).
    Run { steps: Option<u64>, upto: bool },
    /// `minimize`: as many steps as its iterations, which the script does not say.
    Minimize,
    /// `dump ID ...`, from here on writing snapshots.
    Dump(String),
    /// `undump ID`.
    Undump(String),
}

/// What a script says of its dumps' times: TIMESTEP × dt from where the count last started.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptTime {
    pub dt: f64,
    /// Where the `timestep` line is (`file:line`).
    pub at: String,
    /// LAMMPS keeps its elapsed time across `reset_timestep` (its thermo `time` and dump
    /// TIME go on; measured with lmp, see fixtures/lammps/reset-timestep): the time and the
    /// TIMESTEP the count restarted at, and where. `None`: the time is TIMESTEP × dt.
    pub origin: Option<(f64, u64, String)>,
}

impl ScriptTime {
    /// The time of the snapshot at `timestep` ([`granavg_model::step_time`]).
    pub fn time_of(&self, timestep: u64) -> f64 {
        granavg_model::step_time(timestep, self.dt, self.origin())
    }

    /// The (time, TIMESTEP) the count started again at, where it did.
    pub fn origin(&self) -> Option<(f64, u64)> {
        self.origin.as_ref().map(|(t, step, _)| (*t, *step))
    }

    /// What gives the times, for a note: `the timestep 2e-5 of in.x:13` and the origin.
    pub fn describe(&self) -> String {
        let from = match &self.origin {
            Some((t0, step, at)) => format!(
                ", from the time {t0} at TIMESTEP {step} (LAMMPS' time goes on across the reset_timestep of {at})"
            ),
            None => String::new(),
        };
        format!("TIMESTEP x the timestep {} of {}{from}", self.dt, self.at)
    }
}

/// One `include file` line of a script.
#[derive(Debug, Clone, PartialEq)]
pub struct Include {
    pub line: u64,
    pub file: String,
    /// The path read, or why the file was not read.
    pub read: Result<PathBuf, String>,
    /// Lines granavg reads only from the script itself (compute, dump, pair_style, fix),
    /// found in the included file: (line, the command).
    pub unread: Vec<(u64, String)>,
}

/// What reads an included file: its name as the script writes it to the path found and
/// its text, or why it could not be read.
pub type IncludedFiles<'a> = dyn FnMut(&str) -> Result<(PathBuf, String), String> + 'a;

/// How deep `include`s are followed: LAMMPS allows a nesting this deep, and a file that
/// includes itself is not followed for ever.
const INCLUDE_DEPTH: usize = 8;

/// One `fix ID group wall/gran ...` line of a LIGGGHTS script.
#[derive(Debug, Clone, PartialEq)]
pub struct WallFix {
    pub id: String,
    /// A `primitive` wall (`zplane`, `zcylinder`, ...), which `compute wall/gran/local`
    /// cannot output, rather than a `mesh` one.
    pub primitive: bool,
    /// LAMMPS' `fix wall/gran` (no `primitive`/`mesh` keyword), whose wall contacts no
    /// local dump carries.
    pub lammps: bool,
    pub line: u64,
    /// The history values of its contact model (`rolling_friction epsd` adds three to the
    /// tangential spring's): what `compute wall/gran/local`'s `history` writes for it.
    pub history: usize,
}

/// Whether a fix style makes rigid clumps of particles: LAMMPS `rigid`, `rigid/small`,
/// `rigid/nve`, ... and `poems`; LIGGGHTS `multisphere` (and its variants) and the templates
/// `particletemplate/multisphere` that insert them.
fn is_clump_style(style: &str) -> bool {
    style == "rigid"
        || style.starts_with("rigid/")
        || style == "poems"
        || style.split('/').any(|w| w == "multisphere")
}

/// A rolling or twisting model switched on by a `pair_style` or `pair_coeff` line: LAMMPS
/// `pair granular` keywords `rolling <model>`/`twisting <model>` (not `none`), LIGGGHTS
/// `rolling_friction <model>` (not `off`).
fn contact_moment(words: &[String]) -> Option<String> {
    words.windows(2).find_map(|w| {
        let off = |m: &str| m == "none" || m == "off";
        match w[0].as_str() {
            "rolling" | "twisting" | "rolling_friction" if !off(&w[1]) => {
                Some(format!("{} sets {} {}", words[0], w[0], w[1]))
            }
            _ => None,
        }
    })
}

/// Whether a LIGGGHTS `fix ID group property/global NAME STYLE [N] values...` makes the
/// contacts damped: a `coefficientRestitution` below 1, or a damping coefficient
/// (`gamman`, `gammat`, `gamman_abs`, `gammat_abs`) above 0; what it sets, where so.
fn damped_material(words: &[String]) -> Option<String> {
    let name = words.get(4)?.as_str();
    let style = words.get(5)?.as_str();
    // `peratomtypepair N v...` and `peratomtype v...`: the numbers after the count.
    let values = match style {
        "peratomtypepair" => words.get(7..)?,
        _ => words.get(6..)?,
    };
    let nums = values.iter().filter_map(|v| v.parse::<f64>().ok());
    let damped = match name {
        "coefficientRestitution" => nums.clone().any(|e| e < 1.0),
        "gamman" | "gammat" | "gamman_abs" | "gammat_abs" => nums.clone().any(|g| g > 0.0),
        _ => false,
    };
    damped.then(|| format!("{name} {}", values.join(" ")))
}

/// The value names of a `pair/local` or `property/local` compute, without the optional
/// `cutoff type|radius` keyword that follows them.
fn values(args: &[String]) -> &[String] {
    let end = args
        .iter()
        .position(|a| a == "cutoff")
        .unwrap_or(args.len());
    &args[..end]
}

/// Meaning of one column a compute produces: `Some((field, component))` or ignored, and
/// what an ignored column holds where that is known.
type Column = (Option<(ContactField, u8)>, Option<String>);
type Columns = Vec<Column>;

/// What `p1`..`pN` of `compute pair/local` are: the extra values the pair style's
/// `single()` fills, which differ from style to style.
#[derive(Debug, Clone, PartialEq)]
enum PairExtras {
    /// `pair_style granular`: 12 values, p10-p12 the branch vector.
    Granular,
    /// `gran/hooke`, `gran/hooke/history`, `gran/hertz/history`: 10 values, no branch vector.
    Gran,
    /// A style (or none) whose values granavg does not know: the reason, for `info`.
    Unknown(String),
}

const KNOWN_PAIR_STYLES: &str = "granular, gran/hooke, gran/hooke/history, gran/hertz/history";

/// The style without an accelerator suffix: `gran/hooke/history/omp` computes what
/// `gran/hooke/history` does.
fn base_style(name: &str) -> &str {
    for suffix in [
        "/kk/device",
        "/kk/host",
        "/kk",
        "/omp",
        "/opt",
        "/gpu",
        "/intel",
    ] {
        if let Some(base) = name.strip_suffix(suffix) {
            return base;
        }
    }
    name
}

fn family(name: &str) -> Option<PairExtras> {
    match base_style(name) {
        "granular" => Some(PairExtras::Granular),
        "gran/hooke" | "gran/hooke/history" | "gran/hertz/history" => Some(PairExtras::Gran),
        _ => None,
    }
}

impl PairExtras {
    fn of(style: Option<&PairStyleDef>, compute_line: u64) -> PairExtras {
        let Some(style) = style else {
            return PairExtras::Unknown(format!(
                "no pair_style line before the compute (line {compute_line}) says what pN is"
            ));
        };
        let name = style.words.first().map(String::as_str).unwrap_or("");
        if let Some(f) = family(name) {
            return f;
        }
        let unknown = || {
            PairExtras::Unknown(format!(
                "pair_style {} (line {}) is not one whose pN granavg knows ({KNOWN_PAIR_STYLES})",
                style.words.join(" "),
                style.line
            ))
        };
        if !matches!(name, "hybrid" | "hybrid/overlay" | "hybrid/scaled") {
            return unknown();
        }
        // The sub-style names are the words that are not their numeric arguments, NULL
        // coefficients, the gran styles' limit_damping flag or hybrid/scaled's v_ factors.
        let subs: Vec<&str> = style.words[1..]
            .iter()
            .map(String::as_str)
            .filter(|w| {
                w.parse::<f64>().is_err()
                    && *w != "NULL"
                    && *w != "limit_damping"
                    && !w.starts_with("v_")
            })
            .collect();
        let fams: Vec<Option<PairExtras>> = subs.iter().map(|s| family(s)).collect();
        match fams.first() {
            // Each pair type takes pN from its own sub-style: one meaning only where all agree.
            Some(Some(f)) if fams.iter().all(|g| g.as_ref() == Some(f)) => f.clone(),
            _ => unknown(),
        }
    }

    /// The meaning of `pN` (1-based): a field, or a note on what the ignored column holds.
    fn value(&self, n: u32, style: &str) -> Result<Column, String> {
        use ContactField as F;
        let xyz = |k: u32| ["x", "y", "z"][k as usize];
        let note = |what: String| Ok((None, Some(format!("p{n} of pair_style {style}: {what}"))));
        match self {
            PairExtras::Unknown(why) => {
                Ok((None, Some(format!("p{n}: meaning not known ({why})"))))
            }
            PairExtras::Granular | PairExtras::Gran if (1..=3).contains(&n) => {
                Ok((Some((F::Ft, (n - 1) as u8)), None))
            }
            PairExtras::Granular | PairExtras::Gran if n == 4 => {
                note("magnitude of the tangential force".into())
            }
            // Established with lmp on fixtures/lammps/gran-styles (fixtures/lammps/COLUMNS.md).
            PairExtras::Gran if (5..=7).contains(&n) => note(format!(
                "normal relative velocity ((v1 - v2).n) n, {}",
                xyz(n - 5)
            )),
            PairExtras::Gran if (8..=10).contains(&n) => note(format!(
                "tangential relative velocity (v1 - v2) - its normal part, {}",
                xyz(n - 8)
            )),
            PairExtras::Granular if (5..=7).contains(&n) => {
                note(format!("rolling torque on particle 1, {}", xyz(n - 5)))
            }
            PairExtras::Granular if n == 8 => note("magnitude of the rolling torque".into()),
            PairExtras::Granular if n == 9 => note("magnitude of the twisting torque".into()),
            PairExtras::Granular if (10..=12).contains(&n) => {
                Ok((Some((F::Branch, (n - 10) as u8)), None))
            }
            PairExtras::Granular => Err(format!("pair_style {style} has p1..p12 only, not p{n}")),
            PairExtras::Gran => Err(format!("pair_style {style} has p1..p10 only, not p{n}")),
        }
    }
}

impl InputScript {
    /// Reads `path`.
    ///
    /// Its `include` files are read for their `timestep` lines, found beside the script
    /// (where LAMMPS is usually run) or else from the working directory; a probe's script
    /// whose `timestep` was in an included file had its dumps' times taken for missing.
    pub fn read(path: impl AsRef<Path>) -> Result<InputScript, ReadError> {
        let path = path.as_ref();
        // A FIFO given as the script would block the read for ever (acceptance probe 14b).
        crate::source::refuse_streams(path)?;
        let text = std::fs::read(path).map_err(|e| ReadError::io(path, &e))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut files = |file: &str| -> Result<(PathBuf, String), String> {
            if file.contains('$') {
                return Err("its name is a variable, which granavg does not evaluate".into());
            }
            let beside = dir.join(file);
            let found = [beside.clone(), PathBuf::from(file)]
                .into_iter()
                .find(|p| p.is_file())
                .ok_or_else(|| format!("no file {} (nor {file} here)", beside.display()))?;
            let text = std::fs::read(&found).map_err(|e| format!("{}: {e}", found.display()))?;
            Ok((found, String::from_utf8_lossy(&text).into_owned()))
        };
        Ok(Self::parse_following(
            path,
            &String::from_utf8_lossy(&text),
            &mut files,
            0,
        ))
    }

    /// Parses script text (comments and `&` continuations handled); `include` lines are
    /// recorded but not followed.
    pub fn parse(path: impl Into<PathBuf>, text: &str) -> InputScript {
        Self::parse_following(
            path,
            text,
            &mut |_| Err("the script was given as text, without its directory".into()),
            INCLUDE_DEPTH,
        )
    }

    /// Parses script text, reading the text of each `include`d file through `files` while
    /// fewer than [`INCLUDE_DEPTH`] includes deep.
    pub fn parse_following(
        path: impl Into<PathBuf>,
        text: &str,
        files: &mut IncludedFiles<'_>,
        depth: usize,
    ) -> InputScript {
        let mut s = InputScript {
            path: path.into(),
            ..Default::default()
        };
        let clock = |s: &mut InputScript, line: u64, set: Clock| {
            let at = format!("{}:{line}", s.path.display());
            s.clock.push(ClockLine { at, set });
        };
        let mut pending = String::new();
        let mut first_line = 0;
        // Every definition's style, arguments and line, uncompute or not.
        let mut defined: HashMap<String, (String, Vec<String>, u64)> = HashMap::new();
        // `variable NAME equal NUMBER` as the script goes: what `timestep ${NAME}` and
        // `run ${NAME}` mean (probe 15: the idiom gave no times). Other styles (`index`,
        // which the command line's -var can set) and expressions are not evaluated.
        let mut numbers: HashMap<String, String> = HashMap::new();
        let value = |numbers: &HashMap<String, String>, w: &str| -> String {
            let name = w
                .strip_prefix("${")
                .and_then(|n| n.strip_suffix('}'))
                .or_else(|| w.strip_prefix('$').filter(|n| n.len() == 1));
            name.and_then(|n| numbers.get(n).cloned())
                .unwrap_or_else(|| w.to_string())
        };
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim_end();
            if pending.is_empty() {
                first_line = i as u64 + 1;
            }
            if let Some(head) = line.strip_suffix('&') {
                pending.push_str(head);
                pending.push(' ');
                continue;
            }
            pending.push_str(line);
            let words: Vec<String> = pending.split_whitespace().map(str::to_string).collect();
            pending.clear();
            match words.first().map(String::as_str) {
                Some("compute") if words.len() >= 4 => {
                    // LAMMPS' contact compute is pair/local.
                    s.liggghts |=
                        matches!(words[3].as_str(), "pair/gran/local" | "wall/gran/local");
                    let def = (words[3].clone(), words[4..].to_vec(), first_line);
                    match defined.get(&words[1]) {
                        Some((style, args, line)) if (style, args) != (&def.0, &def.1) => {
                            s.redefined.push((words[1].clone(), *line, first_line));
                        }
                        Some(_) => {}
                        None => {
                            defined.insert(words[1].clone(), def);
                        }
                    }
                    s.computes.insert(
                        words[1].clone(),
                        ComputeDef {
                            id: words[1].clone(),
                            style: words[3].clone(),
                            args: words[4..].to_vec(),
                            line: first_line,
                        },
                    );
                }
                Some("pair_style" | "pair_coeff") => {
                    if let Some(m) = contact_moment(&words) {
                        s.contact_moments.push((first_line, m));
                    }
                    if words.iter().any(|w| w == "jkr") {
                        s.jkr.push(first_line);
                    }
                    // `pair_style gran model ...` is LIGGGHTS 3 syntax only.
                    s.liggghts |= words.get(1).is_some_and(|w| w == "gran")
                        && words.get(2).is_some_and(|w| w == "model");
                    if words[0] == "pair_style" && words.len() >= 2 {
                        s.pair_styles.push(PairStyleDef {
                            words: words[1..].to_vec(),
                            line: first_line,
                        });
                    }
                }
                Some("fix")
                    if words.len() >= 4
                        && (words[3] == "wall/gran" || words[3] == "wall/gran/region") =>
                {
                    if let Some(m) = contact_moment(&words) {
                        s.contact_moments.push((first_line, m));
                    }
                    // LIGGGHTS names the wall `primitive` or `mesh`; LAMMPS' syntax has
                    // neither word, and all its granular walls are planes, cylinders or
                    // regions (an acceptance probe found a LAMMPS plane called a mesh).
                    let liggghts = words.iter().any(|w| w == "primitive" || w == "mesh");
                    s.liggghts |= liggghts;
                    s.wall_fixes.push(WallFix {
                        id: words[1].clone(),
                        primitive: !liggghts || words.iter().any(|w| w == "primitive"),
                        lammps: !liggghts,
                        line: first_line,
                        history: liggghts_history_width(&words),
                    });
                }
                Some("fix") if words.len() >= 4 && is_clump_style(&words[3]) => {
                    s.clump_fixes.push((
                        first_line,
                        words[1].clone(),
                        words[2].clone(),
                        words[3].clone(),
                    ));
                }
                // LIGGGHTS' material properties, which LAMMPS has no fix for.
                Some("fix") if words.len() >= 4 && words[3] == "property/global" => {
                    s.liggghts = true;
                    if s.damping.is_none() {
                        s.damping = damped_material(&words).map(|w| (first_line, w));
                    }
                }
                Some("unfix") if words.len() >= 2 => {
                    s.wall_fixes.retain(|f| f.id != words[1]);
                    s.clump_fixes.retain(|f| f.1 != words[1]);
                }
                Some("variable") if words.len() >= 3 => {
                    let literal = words.get(3).filter(|v| {
                        words[2] == "equal" && words.len() == 4 && v.parse::<f64>().is_ok()
                    });
                    match literal {
                        Some(v) => numbers.insert(words[1].clone(), v.clone()),
                        None => numbers.remove(&words[1]),
                    };
                }
                Some("timestep") if words.len() >= 2 => {
                    let set = Clock::Timestep(value(&numbers, &words[1]));
                    clock(&mut s, first_line, set);
                }
                Some("reset_timestep") if words.len() >= 2 => {
                    let set = Clock::Reset(words[1].clone());
                    clock(&mut s, first_line, set);
                }
                Some("fix") if words.len() >= 4 && words[3] == "dt/reset" => {
                    let set = Clock::DtReset(words[1].clone());
                    clock(&mut s, first_line, set);
                }
                Some("run") if words.len() >= 2 => {
                    let set = Clock::Run {
                        steps: value(&numbers, &words[1]).parse().ok(),
                        upto: words[2..].iter().any(|w| w == "upto"),
                    };
                    clock(&mut s, first_line, set);
                }
                Some("minimize") => clock(&mut s, first_line, Clock::Minimize),
                Some("undump") if words.len() >= 2 => {
                    clock(&mut s, first_line, Clock::Undump(words[1].clone()))
                }
                Some("communicate") => s.liggghts = true,
                Some("units") if words.len() >= 2 => {
                    s.units = Some((first_line, words[1].clone()));
                }
                Some("include") if words.len() >= 2 => {
                    let file = words[1].clone();
                    let mut inc = Include {
                        line: first_line,
                        file: file.clone(),
                        read: Err(String::new()),
                        unread: Vec::new(),
                    };
                    inc.read = if depth >= INCLUDE_DEPTH {
                        Err(format!("includes are followed {INCLUDE_DEPTH} deep only"))
                    } else {
                        files(&file).map(|(found, text)| {
                            let sub = Self::parse_following(&found, &text, files, depth + 1);
                            s.clock.extend(sub.clock.iter().cloned());
                            s.liggghts |= sub.liggghts;
                            inc.unread = sub.definitions();
                            s.includes.extend(sub.includes);
                            found
                        })
                    };
                    s.includes.push(inc);
                }
                Some("uncompute") if words.len() >= 2 => {
                    s.computes.remove(&words[1]);
                }
                Some("dump") if words.len() >= 5 => {
                    clock(&mut s, first_line, Clock::Dump(words[1].clone()));
                    s.dumps.push(DumpDef {
                        id: words[1].clone(),
                        style: words[3].clone(),
                        every: words[4].parse().ok(),
                        file: words.get(5).cloned().unwrap_or_default(),
                        args: words.get(6..).map(<[String]>::to_vec).unwrap_or_default(),
                        line: first_line,
                    })
                }
                _ => {}
            }
        }
        s
    }

    /// The timestep length of the script's `timestep` line, where it is, and where the count
    /// of steps last started: what turns the dumps' TIMESTEPs into times where they carry
    /// none, as the engine's own time. `Ok(None)` without a `timestep` line; an error (a
    /// sentence for `warnings`) where the script gives no such time: a length granavg cannot
    /// read (`timestep ${dt}`), a change of length (another `timestep`, `fix dt/reset`), or a
    /// LAMMPS `reset_timestep` after steps the script does not count (`run ${n}`, `minimize`)
    /// or with a dump writing on both sides of it.
    pub fn dt(&self) -> Result<Option<ScriptTime>, String> {
        let no_times = "the script gives no times for the dumps' TIMESTEPs";
        let mut dt: Option<(f64, &str, &str)> = None;
        // LAMMPS' TIMESTEP now, where the script's runs tell it, and (time, TIMESTEP) where
        // its elapsed time was last brought up to date.
        let mut step: Option<u64> = Some(0);
        let mut origin: Option<(f64, u64, String)> = None;
        let mut dumps: Vec<(&str, &str)> = Vec::new();
        for c in &self.clock {
            match &c.set {
                Clock::Timestep(v) => {
                    let x = match v.parse::<f64>() {
                        Ok(x) if x.is_finite() && x > 0.0 => x,
                        _ => return Err(format!(
                            "{}: timestep {v} is no positive number granavg can read: {no_times} (give --dt)",
                            c.at
                        )),
                    };
                    match dt {
                        None => dt = Some((x, v, &c.at)),
                        Some((d, first, at)) if d != x => {
                            return Err(format!(
                                "{}: timestep {v} after timestep {first} at {at}: TIMESTEP x dt is no time after the change, so {no_times} (give --dt, or dump times: LAMMPS dump_modify time yes)",
                                c.at
                            ))
                        }
                        Some(_) => {}
                    }
                }
                Clock::Run { steps, upto } => {
                    step = match (step, steps) {
                        (Some(now), Some(n)) if *upto => Some((*n).max(now)),
                        (Some(now), Some(n)) => now.checked_add(*n),
                        _ => None,
                    }
                }
                Clock::Minimize => step = None,
                Clock::Dump(id) => dumps.push((id, &c.at)),
                Clock::Undump(id) => dumps.retain(|d| d.0 != id),
                Clock::Reset(n) => {
                    let n: u64 = n.parse().map_err(|_| {
                        format!("{}: reset_timestep {n} is no step number granavg can read: {no_times} (give --dt)", c.at)
                    })?;
                    if self.liggghts {
                        // LIGGGHTS' time is TIMESTEP x dt, reset or not (measured).
                        step = Some(n);
                        continue;
                    }
                    let now = match step {
                        Some(now) if now == n => continue,
                        Some(now) => now,
                        None => {
                            return Err(format!(
                                "{}: reset_timestep {n}: LAMMPS' time goes on across it, from the steps run before, which the script does not count (a run of variable length, or a minimize): {no_times} (give --dt to take TIMESTEP x dt, or dump times: LAMMPS dump_modify time yes)",
                                c.at
                            ))
                        }
                    };
                    if let Some((id, at)) = dumps.first() {
                        return Err(format!(
                            "{}: reset_timestep {n} while dump {id} ({at}) writes: its TIMESTEPs start again, so one TIMESTEP is two times and {no_times} (give dump times: LAMMPS dump_modify time yes)",
                            c.at
                        ));
                    }
                    let Some((x, _, _)) = dt else {
                        return Err(format!(
                            "{}: reset_timestep {n} after steps of the default length (no timestep line before it): {no_times} (give --dt)",
                            c.at
                        ));
                    };
                    // LAMMPS: atime += (ntimestep - atimestep) dt; atimestep = ntimestep.
                    let t = granavg_model::step_time(now, x, origin.as_ref().map(|o| (o.0, o.1)));
                    origin = Some((t, n, c.at.clone()));
                    step = Some(n);
                }
                Clock::DtReset(id) => {
                    return Err(format!(
                        "{}: fix {id} dt/reset changes the step length during the run: TIMESTEP x dt is no time, so {no_times} (give dump times: LAMMPS dump_modify time yes)",
                        c.at
                    ))
                }
            }
        }
        Ok(dt.map(|(dt, _, at)| ScriptTime {
            dt,
            at: at.to_string(),
            origin,
        }))
    }

    /// The lines of this script that granavg reads only from the script it is given, not
    /// from one it includes: (line, command).
    fn definitions(&self) -> Vec<(u64, String)> {
        let mut out: Vec<(u64, String)> = self
            .computes
            .values()
            .map(|c| (c.line, "compute".to_string()))
            .chain(self.dumps.iter().map(|d| (d.line, "dump".to_string())))
            .chain(
                self.pair_styles
                    .iter()
                    .map(|p| (p.line, "pair_style".to_string())),
            )
            .chain(self.wall_fixes.iter().map(|f| (f.line, "fix".to_string())))
            .chain(self.clump_fixes.iter().map(|f| (f.0, "fix".to_string())))
            // pair_coeff lines too (and wall fixes, listed already): by their line.
            .chain(self.jkr.iter().map(|l| (*l, "contact model".to_string())))
            .chain(
                self.contact_moments
                    .iter()
                    .map(|m| (m.0, "contact model".to_string())),
            )
            .collect();
        out.sort();
        out.dedup_by_key(|d| d.0);
        out
    }

    /// Warnings for `include` lines: a file not read (its `timestep` is then not known), or
    /// one whose computes, dumps, pair styles or fixes granavg does not take (they are read
    /// from the given script only).
    pub fn include_warnings(&self) -> Vec<String> {
        let here = |i: &Include| format!("{}:{}: include {}", self.path.display(), i.line, i.file);
        self.includes
            .iter()
            .filter_map(|i| match &i.read {
                Err(why) => Some(format!(
                    "{}: not read ({why}): a timestep, compute or fix line there is not known to granavg",
                    here(i)
                )),
                Ok(found) if !i.unread.is_empty() => {
                    let lines: Vec<String> = i
                        .unread
                        .iter()
                        .map(|(l, what)| format!("{what} at line {l}"))
                        .collect();
                    Some(format!(
                        "{}: {} has {}, which granavg reads from the given script only (only timestep lines are taken from included files): give the script that defines them as --input-script, or --contact-columns",
                        here(i),
                        found.display(),
                        lines.join(", ")
                    ))
                }
                Ok(_) => None,
            })
            .collect()
    }

    /// The warning for damped LIGGGHTS contacts: `pair/gran/local` recomputes each row's
    /// force at dump time, its damping part from the velocities then, not those of the step
    /// the engine took, so σ from the rows is not LIGGGHTS' own stress in a flow. Acceptance
    /// probe 15 measured it in a LIGGGHTS annular shear cell (restitution 0.5): 0.5 % over
    /// the cell, up to 1.9 % ring by ring against `compute stress/atom`, and 2e-16 with
    /// restitution 1 (the same cell; a damped LAMMPS run: 1.5e-6).
    pub fn damping_warning(&self) -> Option<String> {
        let (line, what) = self.damping.as_ref()?;
        Some(format!(
            "{}:{line}: {what}: damped contacts: LIGGGHTS' compute pair/gran/local recomputes the damping force at dump time from the velocities then, so sigma and the fields from the contact rows may differ from LIGGGHTS' own stress (compute stress/atom, pressure) where the flow is sheared (by 0.5 % over an annular shear cell and up to 1.9 % per ring at restitution 0.5, in an acceptance probe)",
            self.path.display()
        ))
    }

    /// The warning for a script in other units than SI (probe 15: `units cgs` numbers went
    /// out labelled Pa and kg/m^3); `None` for `units si` or no `units` line (LIGGGHTS'
    /// default is si; LAMMPS' lj, which a granular script rarely keeps).
    pub fn units_warning(&self) -> Option<String> {
        let (line, style) = self.units.as_ref()?;
        if style == "si" {
            return None;
        }
        let scale = match style.as_str() {
            "cgs" => " (cgs: stress in dyn/cm^2 = 0.1 Pa, density in g/cm^3 = 1000 kg/m^3, lengths in cm)",
            "lj" => " (lj: reduced units, dimensionless)",
            _ => "",
        };
        Some(format!(
            "{}:{line}: units {style}: granavg converts no units, so every number is in the run's {style} units{scale}, while the units fields.json gives its columns are SI's",
            self.path.display()
        ))
    }

    /// The warning for a script whose contacts carry moments of their own (rolling or
    /// twisting resistance), which the couple stress does not include; `None` without any.
    pub fn contact_moment_warning(&self) -> Option<String> {
        let (line, what) = self.contact_moments.first()?;
        Some(format!(
            "{}:{line}: {what}: the couple stress (couple_*) and torque_resistance count only the moments l x f of the contact forces about the particle centres (the paper's M); the rolling/twisting torques the engine applies at the contacts are not in them",
            self.path.display()
        ))
    }

    /// What a JKR run's contact rows leave out, where the script sets LAMMPS' JKR model.
    ///
    /// An acceptance probe compared a LAMMPS JKR run's `compute pair/local` rows with LAMMPS'
    /// own pressure: `single()` gave rows of zeros for some overlapping pairs (left out) and no
    /// row carries the adhesive necks in tension past touching, so the rows' stress was 5–64 %
    /// more compressive than the engine's (σ_zz 1173 against 714 Pa). granavg can only average
    /// the forces the dump holds.
    pub fn jkr_warning(&self) -> Option<String> {
        let line = self.jkr.first()?;
        Some(format!(
            "{}:{line}: the JKR normal model: LAMMPS' compute pair/local does not carry every JKR contact force (rows of zeros for some overlapping pairs, none for the necks in tension past touching), so sigma and the fields from the contacts may differ from LAMMPS' own pressure; compare the whole-box sigma with its compute pressure",
            self.path.display()
        ))
    }

    /// The error for a script whose particles are rigid clumps; `None` without such a fix.
    ///
    /// The members of a clump are spheres of their own in the dumps, but they are parts of
    /// one body: LIGGGHTS writes the whole body's mass on every member (ρ, momentum and
    /// ekin came out twice the engine's for two-sphere bodies), the members overlap (ν
    /// counted the overlap twice, +18.5 %), and the body's stress takes the forces inside
    /// it, with branch vectors to its centre, which no contact row carries (σ 14 % below
    /// LAMMPS' pressure for `fix rigid/small` dimers). YADE clumps are refused for the same
    /// reasons; a silent wrong density is worse than none.
    pub fn clump_error(&self) -> Option<String> {
        // The body fix rather than the template that inserts its bodies, where both are.
        let (line, id, group, style) = self
            .clump_fixes
            .iter()
            .find(|f| !f.3.starts_with("particletemplate"))
            .or(self.clump_fixes.first())?;
        Some(format!(
            "{}:{line}: fix {id} {group} {style}: the particles of group {group} are rigid clumps, whose member spheres the dumps list as particles; granavg averages spheres as independent particles, which for clumps counts a body's mass once per member (LIGGGHTS multisphere), counts the members' overlaps twice in nu and leaves out of sigma the forces inside each body (the engine's stress takes branch vectors to the body centres): clumps are not supported",
            self.path.display()
        ))
    }

    /// The warning for a script with granular walls, whose contacts the fields leave out
    /// where no wall file is given (`walls_given == false`), or where the wall is primitive
    /// (LIGGGHTS dumps only mesh walls); `None` without such walls.
    pub fn wall_warning(&self, walls_given: bool) -> Option<String> {
        let missing: Vec<&WallFix> = self
            .wall_fixes
            .iter()
            .filter(|f| !walls_given || f.primitive)
            .collect();
        let first = missing.first()?;
        let names: Vec<String> = missing
            .iter()
            .map(|f| {
                let kind = if f.primitive { "primitive" } else { "mesh" };
                format!("{} ({kind}, line {})", f.id, f.line)
            })
            .collect();
        let hint = if missing.iter().all(|f| f.lammps) {
            "LAMMPS dumps no wall contacts as rows (the `contacts` keyword of fix wall/gran gives per-atom wall forces, f_ID[1..8], which granavg does not read)"
        } else if missing.iter().all(|f| f.primitive) {
            "LIGGGHTS cannot dump primitive-wall contacts (compute wall/gran/local takes mesh walls only)"
        } else {
            "give the dump local of a compute wall/gran/local with --walls"
        };
        Some(format!(
            "{}:{}: fix wall/gran {}: the particle-wall contact forces are not in sigma, fabric, couple or contacts of the volumes those walls touch (not in the engine's pressure either); {hint}",
            self.path.display(),
            first.line,
            names.join(", ")
        ))
    }

    /// The computes of a granular contact style (`pair/gran/local`, `wall/gran/local`).
    pub fn granular_computes(&self) -> impl Iterator<Item = &ComputeDef> {
        self.computes
            .values()
            .filter(|c| c.style == "pair/gran/local" || c.style == "wall/gran/local")
    }

    fn columns_of(&self, c: &ComputeDef) -> Result<(Columns, bool), SpecError> {
        let at = |msg: String| SpecError(format!("{}:{}: {msg}", self.path.display(), c.line));
        if let Some((_, first, again)) = self.redefined.iter().find(|r| r.0 == c.id) {
            // A probe's dump written under the first of two layouts was read by the second:
            // σ_xx 7746 Pa for 14647, with only overlap warnings to show for it.
            return Err(SpecError(format!(
                "{}:{again}: compute {} is defined again with other arguments (first at line {first}): which definition wrote the dump is not in the script; give --contact-columns",
                self.path.display(),
                c.id
            )));
        }
        match c.style.as_str() {
            "pair/gran/local" | "wall/gran/local" => {
                let wall = c.style == "wall/gran/local";
                let kws: Vec<&str> = c.args.iter().map(String::as_str).collect();
                // The history size is the pair style's (in force where the compute is
                // defined); wall contacts keep their wall fix's: the widest of the mesh
                // walls (the ones the compute dumps) defined before it. A probe's
                // `rolling_friction epsd` wall file of 38 columns was refused as one of 35.
                let history = match wall {
                    false => self
                        .pair_styles
                        .iter()
                        .rev()
                        .find(|p| p.line < c.line)
                        .map_or(HISTORY_TANGENTIAL, |p| liggghts_history_width(&p.words)),
                    true => self
                        .wall_fixes
                        .iter()
                        .filter(|f| !f.primitive && f.line < c.line)
                        .map(|f| f.history)
                        .max()
                        .unwrap_or(HISTORY_TANGENTIAL),
                };
                let l = ContactLayout::from_liggghts_keywords_with_history(&kws, wall, history)
                    .map_err(|e| at(e.0))?;
                Ok((l.columns.into_iter().zip(l.notes).collect(), wall))
            }
            "pair/local" => {
                // The pair style in force where the compute is defined. LAMMPS asks the
                // style in force when the dump is written; a script that switches styles
                // between runs is not followed here.
                let style = self.pair_styles.iter().rev().find(|p| p.line < c.line);
                let extras = PairExtras::of(style, c.line);
                let style_name = style.map(|p| p.words[0].as_str()).unwrap_or("?");
                let mut cols = Vec::new();
                for a in values(&c.args) {
                    use ContactField as F;
                    let note = |what: &str| (None, Some(what.to_string()));
                    cols.push(match a.as_str() {
                        // fx fy fz are single()'s force along x_I - x_J on atom I: for the
                        // granular styles the normal force only (their single() says so;
                        // checked with lmp, fixtures/lammps/COLUMNS.md).
                        "fx" => (Some((F::Fn, 0)), None),
                        "fy" => (Some((F::Fn, 1)), None),
                        "fz" => (Some((F::Fn, 2)), None),
                        "dist" => note("centre distance |x1 - x2|"),
                        "eng" => note("pair energy"),
                        "force" => note("signed magnitude of the normal force"),
                        a if a.starts_with('p') && a[1..].parse::<u32>().is_ok_and(|n| n >= 1) => {
                            let n = a[1..].parse::<u32>().unwrap_or(0);
                            extras.value(n, style_name).map_err(|e| {
                                at(format!(
                                    "compute {}: pair/local value `{a}`: {e} (pair_style on line {})",
                                    c.id,
                                    style.map(|p| p.line).unwrap_or(0)
                                ))
                            })?
                        }
                        other => return Err(at(format!("pair/local value `{other}` is not known to granavg; give --contact-columns"))),
                    });
                }
                Ok((cols, false))
            }
            "property/local" => {
                let mut cols = Vec::new();
                for a in values(&c.args) {
                    cols.push(match a.as_str() {
                        "patom1" => (Some((ContactField::Id1, 0)), None),
                        "patom2" => (Some((ContactField::Id2, 0)), None),
                        _ => (None, None),
                    });
                }
                Ok((cols, false))
            }
            other => Err(at(format!(
                "compute {} has style {other}, which granavg does not read contacts from",
                c.id
            ))),
        }
    }

    /// The layout of a `dump local` file whose ENTRIES header is `header`: each `c_ID[k]`
    /// token is looked up in compute `ID`. `Ok(None)` where the header names no compute of
    /// this script.
    pub fn layout_for_header(&self, header: &[String]) -> Result<Option<ContactLayout>, SpecError> {
        let mut layout = ContactLayout {
            columns: Vec::with_capacity(header.len()),
            wall: false,
            origin: format!("--input-script {}", self.path.display()),
            notes: Vec::with_capacity(header.len()),
        };
        let mut found = false;
        let mut cache: HashMap<&str, (Columns, bool)> = HashMap::new();
        for tok in header {
            let Some(rest) = tok.strip_prefix("c_") else {
                layout.columns.push(None);
                layout.notes.push(None);
                continue;
            };
            let (id, k) = match rest.split_once('[') {
                Some((id, k)) => (
                    id,
                    k.strip_suffix(']').and_then(|k| k.parse::<usize>().ok()),
                ),
                None => (rest, Some(1)),
            };
            let Some(c) = self.computes.get(id) else {
                return Err(SpecError(format!(
                    "{}: the header's column {tok} names compute {id}, which the input script does not define",
                    self.path.display()
                )));
            };
            if !cache.contains_key(id) {
                cache.insert(id, self.columns_of(c)?);
            }
            let (cols, wall) = &cache[id];
            found = true;
            layout.wall |= *wall;
            let Some(k) = k else {
                return Err(SpecError(format!("column {tok} is not c_ID[k]")));
            };
            match k.checked_sub(1).and_then(|i| cols.get(i)) {
                Some((m, note)) => {
                    layout.columns.push(*m);
                    layout.notes.push(note.clone());
                }
                None => {
                    return Err(SpecError(format!(
                        "{}:{}: compute {id} has {} columns, the file's header asks for {tok}",
                        self.path.display(),
                        c.line,
                        cols.len()
                    )))
                }
            }
        }
        if !found {
            return Ok(None);
        }
        // LAMMPS pair/local gives the normal and tangential parts, never their sum; nothing
        // to add. Duplicates (the same compute twice) would be ambiguous.
        for (i, a) in layout.columns.iter().enumerate() {
            if a.is_some() && layout.columns[..i].contains(a) {
                return Err(SpecError(format!(
                    "the header names {} twice",
                    a.map(|(f, _)| f.name()).unwrap_or("?")
                )));
            }
        }
        layout
            .check_complete()
            .map_err(|e| SpecError(format!("{}: {e}", self.path.display())))?;
        Ok(Some(layout))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_compute_defined_again_with_other_columns_is_refused_for_its_dumps() {
        let text = "compute pl all pair/local fx fy fz p1 p2 p3\ndump d all local 1 c.* c_pl[*]\nrun 10\nuncompute pl\ncompute pl all pair/local p1 p2 p3 fx fy fz\n";
        let s = InputScript::parse("in.r", text);
        assert_eq!(s.redefined, vec![("pl".to_string(), 1, 5)]);
        let c = &s.computes["pl"];
        let e = s.columns_of(c).unwrap_err().0;
        assert!(
            e.starts_with(
                "in.r:5: compute pl is defined again with other arguments (first at line 1)"
            ),
            "{e}"
        );
        // The same definition again is no ambiguity.
        let s = InputScript::parse(
            "in.r",
            "compute pl all pair/local fx fy fz\nuncompute pl\ncompute pl all pair/local fx fy fz\n",
        );
        assert!(s.redefined.is_empty());
    }

    #[test]
    fn the_timestep_line_gives_dt_unless_it_changes_or_is_a_variable() {
        let dt = |text: &str| {
            InputScript::parse("in.t", text)
                .dt()
                .map(|t| t.map(|t| (t.dt, t.at)))
        };
        assert_eq!(dt("units si\n"), Ok(None));
        assert_eq!(
            dt("units si\ntimestep 2e-5 # s\nrun 10\n"),
            Ok(Some((2e-5, "in.t:2".into())))
        );
        // The same length again is no change.
        assert_eq!(
            dt("timestep 1e-5\nrun 5\ntimestep 0.00001\n"),
            Ok(Some((1e-5, "in.t:1".into())))
        );
        let e = dt("timestep 1e-5\nrun 5\ntimestep 2e-5\n").unwrap_err();
        assert!(
            e.starts_with("in.t:3: timestep 2e-5 after timestep 1e-5 at in.t:1: "),
            "{e}"
        );
        // A variable of one number is that number (probe 15: the common idiom gave none);
        // one granavg cannot evaluate gives no times.
        assert_eq!(
            dt("variable d equal 1e-5\ntimestep ${d}\n"),
            Ok(Some((1e-5, "in.t:2".into())))
        );
        assert_eq!(
            dt("variable d equal 2e-5\nvariable d equal 1e-5\ntimestep $d\n"),
            Ok(Some((1e-5, "in.t:3".into())))
        );
        let e = dt("variable d equal 2*1e-5\ntimestep ${d}\n").unwrap_err();
        assert!(
            e.starts_with("in.t:2: timestep ${d} is no positive number"),
            "{e}"
        );
        let e = dt("variable d index 1e-5\ntimestep ${d}\n").unwrap_err();
        assert!(e.contains("timestep ${d}"), "{e}");
        assert!(dt("timestep -1\n").is_err());
    }

    /// LAMMPS keeps its time across `reset_timestep`, LIGGGHTS starts it again (both
    /// measured: fixtures/lammps/reset-timestep, fixtures/liggghts/reset-timestep).
    #[test]
    fn a_reset_of_the_step_count_keeps_lammps_time_and_restarts_liggghts_time() {
        let time = |text: &str| InputScript::parse("in.t", text).dt();
        // Settling for 20000 + 5000 steps of 1e-5 s, then counting from 0 again: LAMMPS'
        // time at the reset is 25000 x 1e-5 = 0.25 s, and TIMESTEP 500 after it is 0.255 s.
        let t = time("timestep 1e-5\nrun 20000\nrun 5000 post no\nreset_timestep 0\nrun 500\n")
            .unwrap()
            .unwrap();
        assert_eq!(t.dt, 1e-5);
        assert_eq!(t.origin, Some((25000.0 * 1e-5, 0, "in.t:4".to_string())));
        // `upto` runs to the TIMESTEP it names; a later reset adds the steps since.
        let t = time(
            "timestep 0.5\nrun 10\nrun 30 upto\nreset_timestep 100\nrun 4\nreset_timestep 0\n",
        )
        .unwrap()
        .unwrap();
        // 30 steps (15) to the first reset, 4 more (2) to the second.
        assert_eq!(t.origin, Some((17.0, 0, "in.t:6".to_string())));
        // Before any step it only sets where the count starts (0 after read_data anyway).
        let t = time("reset_timestep 0\ntimestep 1e-5\nrun 10\n")
            .unwrap()
            .unwrap();
        assert_eq!((t.dt, t.origin), (1e-5, None));
        // LIGGGHTS (its material fixes, or its contact compute): the time is TIMESTEP x dt
        // after the reset too.
        let t = time(
            "compute c all pair/gran/local pos force\ntimestep 1e-5\nrun 1000\nreset_timestep 0\n",
        )
        .unwrap()
        .unwrap();
        assert_eq!((t.dt, t.origin), (1e-5, None));
        let t = time("fix m all property/global youngsModulus peratomtype 5e6\ntimestep 1e-5\nrun 1000\nreset_timestep 0\nrun 10\n")
            .unwrap()
            .unwrap();
        assert_eq!((t.dt, t.origin), (1e-5, None));
        // What the script does not count, or a dump on both sides, gives no times.
        let t = time("variable n equal 300\ntimestep 1e-5\nrun ${n}\nreset_timestep 0\n")
            .unwrap()
            .unwrap();
        assert_eq!(t.origin, Some((300.0 * 1e-5, 0, "in.t:4".to_string())));
        let e = time("timestep 1e-5\nrun ${n}\nreset_timestep 0\n").unwrap_err();
        assert!(
            e.starts_with("in.t:3: reset_timestep 0: LAMMPS' time goes on"),
            "{e}"
        );
        let e = time("timestep 1e-5\nminimize 0 1e-8 10 10\nreset_timestep 0\n").unwrap_err();
        assert!(e.contains("a minimize"), "{e}");
        let e = time(
            "timestep 1e-5\ndump d all custom 10 d.* id x\nrun 100\nreset_timestep 0\nrun 100\n",
        )
        .unwrap_err();
        assert!(
            e.starts_with("in.t:4: reset_timestep 0 while dump d (in.t:2) writes"),
            "{e}"
        );
        let t = time(
            "timestep 1e-5\ndump d all custom 10 d.* id x\nrun 100\nundump d\nreset_timestep 0\n",
        )
        .unwrap()
        .unwrap();
        assert_eq!(t.origin, Some((100.0 * 1e-5, 0, "in.t:5".to_string())));
        let e = time("timestep 1e-5\nfix ad all dt/reset 10 1e-6 1e-4 0.01\nrun 5\n").unwrap_err();
        assert!(e.starts_with("in.t:2: fix ad dt/reset changes"), "{e}");
    }

    #[test]
    fn an_included_files_timestep_counts_in_the_scripts_order() {
        let mut files = |f: &str| -> Result<(PathBuf, String), String> {
            match f {
                "settings.in" => Ok((
                    "run/settings.in".into(),
                    "# settings\ntimestep 2e-5\n".into(),
                )),
                "models.in" => Ok((
                    "run/models.in".into(),
                    "pair_style gran model hooke tangential history\ncompute cpl all pair/gran/local pos force\n".into(),
                )),
                "self.in" => Ok(("run/self.in".into(), "include self.in\n".into())),
                _ => Err(format!("no file run/{f}")),
            }
        };
        let s = InputScript::parse_following(
            "run/in.main",
            "include settings.in\nrun 10\n",
            &mut files,
            0,
        );
        let t = s.dt().unwrap().unwrap();
        assert_eq!((t.dt, t.at.as_str()), (2e-5, "run/settings.in:2"));
        assert!(s.include_warnings().is_empty());
        // A change in the script after the include is a change of length.
        let s = InputScript::parse_following(
            "run/in.main",
            "include settings.in\nrun 10\ntimestep 1e-5\n",
            &mut files,
            0,
        );
        let e = s.dt().unwrap_err();
        assert!(
            e.starts_with("run/in.main:3: timestep 1e-5 after timestep 2e-5 at run/settings.in:2"),
            "{e}"
        );
        // Definitions of an included file are named, not taken; a missing file is named.
        let s = InputScript::parse_following(
            "run/in.main",
            "include models.in\ninclude gone.in\n",
            &mut files,
            0,
        );
        assert!(s.computes.is_empty());
        let w = s.include_warnings();
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].starts_with("run/in.main:1: include models.in: run/models.in has pair_style at line 1, compute at line 2, which granavg reads from the given script only"),
            "{}",
            w[0]
        );
        assert!(
            w[1].starts_with("run/in.main:2: include gone.in: not read (no file run/gone.in)"),
            "{}",
            w[1]
        );
        // A file that includes itself is followed INCLUDE_DEPTH deep, then named.
        let s = InputScript::parse_following("run/in.main", "include self.in\n", &mut files, 0);
        assert_eq!(s.includes.len(), INCLUDE_DEPTH + 1);
        let w = s.include_warnings();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("includes are followed 8 deep only"),
            "{}",
            w[0]
        );
        // Text without its directory follows nothing, and says so.
        let s = InputScript::parse("in.t", "include settings.in\n");
        assert!(s.dt().unwrap().is_none());
        assert!(s.include_warnings()[0].contains("not read"));
    }

    #[test]
    fn damped_liggghts_materials_are_found() {
        let w = |t: &str| InputScript::parse("in.d", t).damping_warning();
        let fix = "fix m3 all property/global";
        assert!(w(&format!(
            "{fix} coefficientRestitution peratomtypepair 2 1 1 1 1\n"
        ))
        .is_none());
        assert!(w(&format!("{fix} gamman peratomtypepair 1 0\n")).is_none());
        // The count 2 of peratomtypepair is no value.
        let d = w(&format!(
            "{fix} youngsModulus peratomtype 5e6 5e6\n{fix} coefficientRestitution peratomtypepair 2 1 0.5 0.5 1\n"
        ))
        .unwrap();
        assert!(
            d.starts_with("in.d:2: coefficientRestitution 1 0.5 0.5 1: damped contacts"),
            "{d}"
        );
        assert!(w(&format!("{fix} gamman peratomtypepair 1 1000\n"))
            .unwrap()
            .starts_with("in.d:1: gamman 1000: damped"));
    }

    #[test]
    fn units_other_than_si_are_warned_about() {
        let w = |t: &str| InputScript::parse("in.u", t).units_warning();
        assert_eq!(w("units si\n"), None);
        assert_eq!(w("atom_style sphere\n"), None);
        let cgs = w("units cgs\n").unwrap();
        assert!(
            cgs.starts_with("in.u:1: units cgs: granavg converts no units"),
            "{cgs}"
        );
        assert!(cgs.contains("0.1 Pa"), "{cgs}");
        // The last line counts.
        assert!(w("units lj\nunits si\n").is_none());
        assert!(w("units si\nunits micro\n")
            .unwrap()
            .starts_with("in.u:2: units micro"));
    }

    #[test]
    fn lammps_granular_walls_are_primitive_and_have_no_wall_dump() {
        let s = InputScript::parse(
            "in.w",
            "fix w all wall/gran granular hooke 2000 0.5 tangential linear_history 1000 0.0 0.5 zplane 0 NULL contacts\n",
        );
        let w = s.wall_warning(false).unwrap();
        assert!(
            w.starts_with("in.w:1: fix wall/gran w (primitive, line 1): "),
            "{w}"
        );
        assert!(w.contains("LAMMPS dumps no wall contacts as rows"), "{w}");
        assert!(!w.contains("wall/gran/local"), "{w}");
        let s = InputScript::parse(
            "in.l",
            "fix lid all wall/gran model hertz tangential history mesh n_meshes 1 meshes cad\n",
        );
        let w = s.wall_warning(false).unwrap();
        assert!(
            w.contains("lid (mesh, line 1)") && w.contains("compute wall/gran/local with --walls"),
            "{w}"
        );
    }

    #[test]
    fn rigid_and_multisphere_fixes_are_clumps_until_unfixed() {
        let s = InputScript::parse(
            "in.ms",
            "fix pts1 all particletemplate/multisphere 1 atom_type 1 nspheres 2\nfix ms all multisphere\nfix w all wall/gran model hertz primitive type 1 zplane 0\n",
        );
        let e = s.clump_error().unwrap();
        assert!(e.starts_with("in.ms:2: fix ms all multisphere: "), "{e}");
        let s = InputScript::parse(
            "in.rig",
            "fix 1 all nve/sphere\nfix rig bodies rigid/small molecule\n",
        );
        let e = s.clump_error().unwrap();
        assert!(e.starts_with("in.rig:2: fix rig bodies rigid/small: the particles of group bodies are rigid clumps"), "{e}");
        let s = InputScript::parse(
            "in.r",
            "fix rig all rigid molecule\nunfix rig\nfix 2 all rigidity\nfix 3 all nve/sphere\n",
        );
        assert_eq!(s.clump_error(), None);
    }

    #[test]
    fn liggghts_script_with_continuation() {
        let s = InputScript::parse(
            "in.x",
            "# a comment\ncompute cpgl all pair/gran/local pos vel &\n  id force contactPoint # end\n\
             dump dc all local 1000 contacts.* c_cpgl[1] c_cpgl[2]\n",
        );
        let c = &s.computes["cpgl"];
        assert_eq!(c.style, "pair/gran/local");
        assert_eq!(c.args, ["pos", "vel", "id", "force", "contactPoint"]);
        assert_eq!(c.line, 2);
        assert_eq!(s.dumps[0].file, "contacts.*");
        assert_eq!(s.dumps[0].line, 4);
        let header: Vec<String> = (1..=21).map(|k| format!("c_cpgl[{k}]")).collect();
        let l = s.layout_for_header(&header).unwrap().unwrap();
        assert_eq!(l.find(ContactField::Id1).unwrap()[0], 12);
        assert_eq!(l.find(ContactField::Cp).unwrap(), [18, 19, 20]);
        let mut too_long = header.clone();
        too_long.push("c_cpgl[22]".into());
        assert_eq!(
            s.layout_for_header(&too_long).unwrap_err().0,
            "in.x:2: compute cpgl has 21 columns, the file's header asks for c_cpgl[22]"
        );
    }

    #[test]
    fn lammps_pair_local_with_property_local() {
        let s = InputScript::parse(
            "in.lmp",
            "pair_style granular\n\
             compute pl all pair/local fx fy fz p1 p2 p3 p4 p10 p11 p12 cutoff radius\n\
             compute pa all property/local patom1 patom2 cutoff radius\n",
        );
        let header: Vec<String> = ["index", "c_pa[1]", "c_pa[2]"]
            .iter()
            .map(|s| s.to_string())
            .chain((1..=10).map(|k| format!("c_pl[{k}]")))
            .collect();
        let l = s.layout_for_header(&header).unwrap().unwrap();
        assert_eq!(l.find(ContactField::Id1).unwrap()[0], 1);
        assert_eq!(l.find(ContactField::Id2).unwrap()[0], 2);
        assert_eq!(l.find(ContactField::Fn).unwrap(), [3, 4, 5]);
        assert_eq!(l.find(ContactField::Ft).unwrap(), [6, 7, 8]);
        assert_eq!(l.find(ContactField::Branch).unwrap(), [10, 11, 12]);
        assert!(!l.has(ContactField::Force));
    }

    fn pl_header() -> Vec<String> {
        ["c_pa[1]", "c_pa[2]"]
            .iter()
            .map(|s| s.to_string())
            .chain((1..=14).map(|k| format!("c_pl[{k}]")))
            .collect()
    }

    fn gran_script(pair_style: &str) -> InputScript {
        InputScript::parse(
            "in.g",
            &format!(
                "{pair_style}\n\
                 compute pl all pair/local dist fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 cutoff radius\n\
                 compute pa all property/local patom1 patom2 cutoff radius\n"
            ),
        )
    }

    #[test]
    fn gran_styles_have_no_branch_vector_among_their_pn() {
        for style in [
            "pair_style gran/hooke/history 2000 1000 0 0 0.5 0",
            "pair_style gran/hooke 2000 NULL 0 NULL 0.5 0 limit_damping",
            "pair_style gran/hertz/history/omp 1e7 NULL 0 0 0.5 1",
            "pair_style hybrid gran/hooke/history 2000 1000 0 0 0.5 0 gran/hertz/history 1e7 NULL 0 0 0.5 1",
        ] {
            let l = gran_script(style).layout_for_header(&pl_header()).unwrap().unwrap();
            assert_eq!(l.find(ContactField::Fn).unwrap(), [3, 4, 5], "{style}");
            assert_eq!(l.find(ContactField::Ft).unwrap(), [6, 7, 8], "{style}");
            assert!(!l.has(ContactField::Branch), "{style}");
            assert!(l.columns[9..].iter().all(Option::is_none), "{style}");
            let meaning = &l.describe(&pl_header())[10].meaning;
            assert!(
                meaning.contains("p5 of pair_style") && meaning.contains("normal relative velocity"),
                "{style}: {meaning}"
            );
        }
        // LAMMPS refuses p11 with these styles: a script asking for it is not theirs.
        let s = InputScript::parse(
            "in.g",
            "pair_style gran/hooke/history 2000 1000 0 0 0.5 0\n\
             compute pl all pair/local fx fy fz p1 p2 p3 p11\n",
        );
        let h: Vec<String> = (1..=7).map(|k| format!("c_pl[{k}]")).collect();
        assert_eq!(
            s.layout_for_header(&h).unwrap_err().0,
            "in.g:2: compute pl: pair/local value `p11`: pair_style gran/hooke/history has p1..p10 only, not p11 (pair_style on line 1)"
        );
    }

    #[test]
    fn rolling_and_twisting_models_are_found_and_none_or_off_is_not() {
        let moments = |t: &str| InputScript::parse("in.s", t).contact_moments;
        assert_eq!(
            moments("pair_style granular\npair_coeff * * hooke 1000 0 tangential linear_history 500 0 0.5 rolling sds 200 0 0.3 damping mass_velocity\n"),
            vec![(2, "pair_coeff sets rolling sds".to_string())]
        );
        assert_eq!(
            moments("pair_style gran model hertz tangential history rolling_friction cdt\n"),
            vec![(1, "pair_style sets rolling_friction cdt".to_string())]
        );
        assert!(moments("pair_style gran model hertz tangential history rolling_friction off\npair_coeff * * hooke 1 0 tangential linear_nohistory 1 0.5 rolling none twisting none\n").is_empty());
        let s = InputScript::parse(
            "in.s",
            "pair_coeff * * hooke 1 0 tangential mindlin NULL 1 0.5 twisting marshall\n",
        );
        assert_eq!(
            s.contact_moment_warning()
                .unwrap()
                .split(": the couple")
                .next()
                .unwrap(),
            "in.s:1: pair_coeff sets twisting marshall"
        );
        assert!(InputScript::parse("in.s", "pair_style granular\n")
            .contact_moment_warning()
            .is_none());
    }

    #[test]
    fn unknown_or_mixed_pair_styles_leave_pn_unmapped_and_say_why() {
        let cases = [
            ("", "no pair_style line before the compute (line 2)"),
            (
                "pair_style lj/cut 2.5",
                "pair_style lj/cut 2.5 (line 1) is not one whose pN granavg knows",
            ),
            (
                "pair_style hybrid granular gran/hooke/history 2000 1000 0 0 0.5 0",
                "pair_style hybrid granular gran/hooke/history",
            ),
        ];
        for (style, why) in cases {
            let l = gran_script(style)
                .layout_for_header(&pl_header())
                .unwrap()
                .unwrap();
            assert_eq!(l.find(ContactField::Fn).unwrap(), [3, 4, 5], "{style}");
            assert!(
                !l.has(ContactField::Ft) && !l.has(ContactField::Branch),
                "{style}"
            );
            let d = l.describe(&pl_header());
            assert!(
                d[6].meaning.starts_with("ignored: p1: meaning not known (")
                    && d[6].meaning.contains(why),
                "{style}: {}",
                d[6].meaning
            );
        }
        // The style in force is the last one before the compute.
        let s = InputScript::parse(
            "in.g",
            "pair_style gran/hooke/history 2000 1000 0 0 0.5 0\n\
             pair_style granular\n\
             compute pl all pair/local fx fy fz p1 p2 p3 p10 p11 p12\n\
             compute pa all property/local patom1 patom2\n\
             pair_style gran/hooke 2000 1000 0 0 0.5 0\n",
        );
        let h: Vec<String> = ["c_pa[1]", "c_pa[2]"]
            .iter()
            .map(|s| s.to_string())
            .chain((1..=9).map(|k| format!("c_pl[{k}]")))
            .collect();
        let l = s.layout_for_header(&h).unwrap().unwrap();
        assert_eq!(l.find(ContactField::Branch).unwrap(), [8, 9, 10]);
    }
}
