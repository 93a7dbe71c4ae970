#!/bin/bash
# Whether two granavg builds give the same bytes, for a change to the hot path that must not
# move a value: fields.vtr and the rows of fields.json (its head names the binary that ran)
# in 16 configurations of the bench snapshot (bench/make_big_snapshot.sh) and its 8-snapshot
# stream (bench/scale_inputs.py snapshots:8): 1 and 2 threads, slices, exact and centre
# weights, --no-mmap, --kt.
#
#   bench/same_bytes.sh BUILD_A BUILD_B
#
# Prints each configuration that differs, then the counts; exits 1 if any differs or fails.
set -uo pipefail
[ $# -eq 2 ] || { echo "usage: bench/same_bytes.sh BUILD_A BUILD_B" >&2; exit 2; }
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${BENCH_DATA:-$root/target/bench-data}"
keywords=$(cat "$root/bench/keywords")
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
same=0
differ=0

run() { # build out args...
  local build=$1 out=$2
  shift 2
  rm -rf "$out"
  if ! "$build" average "$@" --liggghts-keywords $keywords --quiet --out "$out" >/dev/null 2>"$work/err"; then
    echo "FAILED $build $*: $(head -1 "$work/err")"
    differ=$((differ + 1))
    return 1
  fi
  sed -n '/"rows"/,$p' "$out/fields.json" >"$out/rows"
}

compare() { # label args...
  local label=$1
  shift
  run "$A" "$work/a" "$@" && run "$B" "$work/b" "$@" || return
  for f in rows fields.vtr; do
    if cmp -s "$work/a/$f" "$work/b/$f"; then
      same=$((same + 1))
    else
      differ=$((differ + 1))
      echo "DIFFERENT $label $f"
    fi
  done
}

A=$1
B=$2
P="$data/big.particles"
C="$data/big.contacts"
for cfg in "slices 2" "slices 1" "exact 2" "center 2" "slices 2 --no-mmap" "slices 1 --kt 1000"; do
  set -- $cfg
  w=$1 t=$2
  shift 2
  compare "one snapshot: $cfg" "$P" --contacts "$C" --bins 10,10,10 --weight "$w" --threads "$t" "$@"
done
S="$data/scaled/snapshots-8"
for t in 1 2; do
  compare "8 snapshots, $t threads" "$S"/particles.* --contacts "$S"/contacts.* --bins 10,10,10 --weight slices --threads $t
done
echo "same $same, different $differ"
[ $differ -eq 0 ]
