//! The fuzz targets' corpus (fuzz/corpus/<target>/) replayed, and real files mutated
//! (truncated, bytes flipped, digits turned into letters, lines dropped or repeated) fed to
//! every YADE, MercuryDPM, legacy/XML VTK and LIGGGHTS-VTK reader: errors are expected, a panic
//! fails the test.

use granavg_readers::fuzz_entries as fe;
use std::path::PathBuf;

type Entry = (&'static str, fn(&[u8]));

const TARGETS: [Entry; 5] = [
    ("mercury_data", fe::mercury_data),
    ("mercury_fstat", fe::mercury_fstat),
    ("yade_text", fe::yade_text),
    ("vtk", fe::vtk),
    ("scene_toml", granavg_sim::fuzz_entry::scene_toml),
];

fn corpus() -> Vec<(String, PathBuf)> {
    let root = crate::support::repo().join("fuzz/corpus");
    let mut v = Vec::new();
    for (t, _) in TARGETS {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(t))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        assert!(!files.is_empty(), "corpus of {t}");
        v.extend(files.into_iter().map(|f| (t.to_string(), f)));
    }
    v
}

#[test]
fn corpus_replays_without_panics() {
    for (t, f) in corpus() {
        let bytes = std::fs::read(&f).unwrap();
        let entry = TARGETS.iter().find(|(n, _)| *n == t).unwrap().1;
        entry(&bytes);
    }
}

/// xorshift64: a fixed sequence, so a failure reproduces.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(src: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = src.to_vec();
    match rng.below(6) {
        0 => b.truncate(rng.below(b.len() + 1)),
        1 => {
            for _ in 0..1 + rng.below(4) {
                if !b.is_empty() {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
            }
        }
        2 => {
            let digits: Vec<usize> = (0..b.len()).filter(|&i| b[i].is_ascii_digit()).collect();
            if !digits.is_empty() {
                let i = digits[rng.below(digits.len())];
                b[i] = [b'x', b'-', b'.', b'e', b'9', b' '][rng.below(6)];
            }
        }
        3 | 4 => {
            let lines: Vec<&[u8]> = src.split(|&c| c == b'\n').collect();
            if lines.len() > 1 {
                let k = rng.below(lines.len());
                let mut out = Vec::new();
                for (i, l) in lines.iter().enumerate() {
                    if i == k && rng.below(2) == 0 {
                        continue;
                    }
                    out.extend_from_slice(l);
                    out.push(b'\n');
                    if i == k {
                        out.extend_from_slice(l);
                        out.push(b'\n');
                    }
                }
                b = out;
            }
        }
        _ => {
            // Replace a number by a huge or negative one.
            let starts: Vec<usize> = (1..b.len())
                .filter(|&i| b[i].is_ascii_digit() && b[i - 1] == b' ')
                .collect();
            if !starts.is_empty() {
                let i = starts[rng.below(starts.len())];
                let repl: &[u8] =
                    [&b"99999999999999999999"[..], b"-1", b"1e308", b"0", b"nan"][rng.below(5)];
                b.splice(i..i + 1, repl.iter().copied());
            }
        }
    }
    b
}

#[test]
fn mutated_real_files_never_panic_any_reader() {
    let mut inputs: Vec<PathBuf> = corpus().into_iter().map(|(_, f)| f).collect();
    let repo = crate::support::repo();
    for f in [
        "fixtures/yade/iso/exp-intrs-00033076.vtk",
        "fixtures/yade/sheared/rec-intrs.30566.vtp",
        "fixtures/yade/sheared/recbin-intrs.30566.vtp",
    ] {
        inputs.push(repo.join(f));
    }
    // MercuryDPM's own restart files, read beside every .data file, where ../shared is.
    if let Some(shared) = crate::support::shared() {
        for f in [
            "PolydisperseInsertionBoundarySelfTest.restart",
            "TimeDependentPeriodicBoundary3DSelfTest.restart",
        ] {
            inputs.push(shared.join("fixtures-public/mercurydpm").join(f));
        }
    }
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut n = 0;
    for f in &inputs {
        let src = std::fs::read(f).unwrap();
        for _ in 0..60 {
            let m = mutate(&src, &mut rng);
            for (_, entry) in TARGETS {
                entry(&m);
            }
            n += 1;
        }
    }
    assert!(n >= 60 * inputs.len());
}
