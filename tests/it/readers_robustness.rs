//! The readers never panic: the fuzz corpus (fuzz/corpus/<target>/) is replayed, and
//! mutated real engine files are fed to every registered reader.

use crate::support::repo;
use granavg_readers::format::FORMATS;
use granavg_readers::fuzzing;
use granavg_readers::ReadOptions;
use proptest::prelude::*;

fn corpus(target: &str) -> Vec<Vec<u8>> {
    let dir = repo().join("fuzz/corpus").join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

#[test]
fn fuzz_corpus_replays_without_panic() {
    let custom = corpus("dump_custom");
    let local = corpus("dump_local");
    assert!(custom.len() >= 5 && local.len() >= 5, "the corpus is there");
    for b in &custom {
        fuzzing::dump_custom(b);
    }
    for b in &local {
        fuzzing::dump_local(b);
    }
    // The seeds that are whole snapshots read (the corpus is not all junk).
    let opts = ReadOptions::default();
    let ok = custom
        .iter()
        .filter(|b| {
            fuzzing::read_all(&granavg_readers::lammps::DUMP_CUSTOM, b, &opts, false)
                .is_ok_and(|n| n == 4)
        })
        .count();
    assert_eq!(ok, 3, "the three real seeds read 4 particles each");
}

/// The first 40 lines of some real engine outputs: small, so many mutations run quickly.
fn seeds() -> Vec<Vec<u8>> {
    [
        "fixtures/lammps/periodic3d/dump.particles",
        "fixtures/lammps/triclinic/dump.contacts",
        "fixtures/liggghts/periodic3d/dump.contacts",
        "fixtures/liggghts/wall2d/dump.walls",
        "fixtures/liggghts/wall2d/dump.particles",
    ]
    .iter()
    .map(|p| {
        let text = std::fs::read(repo().join(p)).unwrap();
        let end = text
            .iter()
            .enumerate()
            .filter(|(_, &b)| b == b'\n')
            .nth(39)
            .map_or(text.len(), |(i, _)| i + 1);
        text[..end].to_vec()
    })
    .collect()
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize, usize),
    Truncate(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
}

fn apply(mut b: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let n = b.len().max(1);
    match *m {
        Mutation::Flip(i, x) => {
            if !b.is_empty() {
                b[i % n] ^= x | 1;
            }
        }
        Mutation::Insert(i, x) => b.insert(i % (b.len() + 1), x),
        Mutation::Delete(i, k) => {
            let s = i % n;
            let e = (s + k).min(b.len());
            b.drain(s.min(b.len())..e);
        }
        Mutation::Truncate(i) => b.truncate(i % n),
        Mutation::DuplicateLine(i) | Mutation::SwapLines(i, _) if b.is_empty() => {
            let _ = i;
        }
        Mutation::DuplicateLine(i) => {
            let mut lines: Vec<Vec<u8>> = b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
            let k = i % lines.len();
            let l = lines[k].clone();
            lines.insert(k, l);
            b = lines.join(&b'\n');
        }
        Mutation::SwapLines(i, j) => {
            let mut lines: Vec<Vec<u8>> = b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
            let n = lines.len();
            lines.swap(i % n, j % n);
            b = lines.join(&b'\n');
        }
    }
    b
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, x)| Mutation::Flip(i, x)),
        (
            any::<usize>(),
            prop::sample::select(b" \n-+.e0123456789naITEM:[]".to_vec())
        )
            .prop_map(|(i, x)| Mutation::Insert(i, x)),
        (any::<usize>(), 1usize..200).prop_map(|(i, k)| Mutation::Delete(i, k)),
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapLines(i, j)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Every registered reader, on every seed with up to three mutations, returns.
    #[test]
    fn mutated_engine_files_never_panic_any_reader(seed in 0usize..5, muts in prop::collection::vec(mutation(), 1..4)) {
        let mut bytes = seeds()[seed].clone();
        for m in &muts {
            bytes = apply(bytes, m);
        }
        let opts = ReadOptions::default();
        for f in FORMATS {
            for wall in [false, true] {
                let _ = fuzzing::read_all(f, &bytes, &opts, wall);
            }
        }
        fuzzing::dump_custom(&bytes);
        fuzzing::dump_local(&bytes);
    }
}
