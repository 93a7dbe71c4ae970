#!/bin/bash
# Side-by-side performance comparison of issue 8; writes docs/performance.md and
# docs/performance-scaling.svg (through bench/report.py).
#
#   bench/compare.sh [avg] [sim] [scaling] [stream]     (default: all four sections)
#
# avg     : the same big LIGGGHTS snapshot (bench/make_big_snapshot.sh) read by cat, the pandas
#           pipeline, OVITO (when `import ovito` works) and `granavg average` (2 threads and 1),
#           REPS rounds, the tools taking turns within each round so that they share the load.
# sim     : `granavg simulate couette-bench --steps STEPS` at 1 and 2 threads, before and after
#           LIGGGHTS 3.8 on the same scene (fixtures/liggghts/couette-bench/bench.sh STEPS).
# scaling : granavg (and pandas for reference) on inputs cut from the big snapshot
#           (bench/scale_inputs.py): particles, contacts, volumes, snapshots.
# stream  : 64 copies of the big snapshot at successive TIMESTEPs (4.5 GB, bench/scale_inputs.py
#           snapshots:64, in the page cache): cat, then `granavg average` at 2 threads and 1
#           (and GRANAVG_BASE), REPS rounds; the fields.csv of both thread counts compared.
#
# Every section writes BENCH_DATA/results/<section>.jsonl anew (one run: ratios are meaningful
# within it) plus <section>.meta.json (date, load, commit); report.py renders whatever exists.
# Env: BENCH_DATA (default target/bench-data), REPS (3), STEPS (5000), GRANAVG (default: build
# target/release/granavg), GRANAVG_BASE (an earlier build, also timed in avg: GRANAVG_BASE_LABEL
# names it), NO_REPORT=1 to skip writing docs/, REUSE_LIGGGHTS=1 to keep the last
# LIGGGHTS measurement of the sim section (its 2-rank runs take many minutes under load).
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${BENCH_DATA:-$root/target/bench-data}"
reps="${REPS:-3}"
steps="${STEPS:-5000}"
res="$data/results"
mkdir -p "$res"
sections=("$@")
[ ${#sections[@]} -eq 0 ] && sections=(avg sim scaling stream)
measure() { python3 "$root/bench/measure.py" "$@"; }

if [ -z "${GRANAVG:-}" ]; then
  (cd "$root" && cargo build --release --quiet --bin granavg) || { echo "cargo build failed" >&2; exit 1; }
  GRANAVG="$root/target/release/granavg"
fi
# the big snapshot is only needed by the averaging sections
if [ "${sections[*]}" != sim ]; then
  [ -f "$data/big.particles" ] && [ -f "$data/big.contacts" ] || "$root/bench/make_big_snapshot.sh" "$data"
fi
P="$data/big.particles"; C="$data/big.contacts"
bytes=$(( $(stat -c %s "$P" 2>/dev/null || echo 0) + $(stat -c %s "$C" 2>/dev/null || echo 0) ))
# the pair/gran/local keywords of the bench snapshot's dump local (bench/make_big_snapshot.sh)
keywords=$(cat "$root/bench/keywords")
have_ovito=0; python3 -c "import ovito" 2>/dev/null && have_ovito=1

# `granavg average` on the big files, or why not
avg_state() {
  local probe; probe=$("$GRANAVG" average "$P" --contacts "$C" --liggghts-keywords "$keywords" \
    --bins 1 --weight center --out "$data/out-probe" --quiet 2>&1 >/dev/null)
  if [ $? -eq 0 ]; then echo ok; else echo "${probe:-failed}" | head -1; fi
}
sim_state() {
  local probe; probe=$("$GRANAVG" simulate couette-bench --steps 10 --threads 1 --out "$data/sim-probe" --quiet 2>&1)
  if [ $? -eq 0 ] && echo "$probe" | grep -q "particle-steps/s"; then echo ok; else echo "$probe" | tail -1; fi
}
# `granavg average` of the bench work (every field, 10x10x10 cells, slices) at 2 threads and 1,
# then GRANAVG_BASE (an earlier build, for a before/after ratio under the same load) at 2:
#   granavg_runs SECTION BYTES OUT_PREFIX PARTICLE_FILES... -- CONTACT_FILES...
granavg_runs() {
  local section=$1 nbytes=$2 prefix=$3 ps=() cs runs r label bin t suffix extra
  shift 3
  while [ "$1" != -- ]; do ps+=("$1"); shift; done
  shift
  cs=("$@")
  # The --no-mmap run reads the inputs into buffers, as every build before session 5 did: its
  # peak RSS is the process's own memory, without the mapped input pages.
  runs=("granavg --threads 2|$GRANAVG|2|t2|" "granavg --threads 1|$GRANAVG|1|t1|"
        "granavg --threads 2 --no-mmap|$GRANAVG|2|t2-read|--no-mmap")
  [ -n "${GRANAVG_BASE:-}" ] && runs+=("granavg before --threads 2|$GRANAVG_BASE|2|before|")
  for r in "${runs[@]}"; do
    IFS='|' read -r label bin t suffix extra <<< "$r"
    measure "$out" "$section" "$label" "$nbytes" -- "$bin" average "${ps[@]}" --contacts "${cs[@]}" \
      --liggghts-keywords "$keywords" --bins 10,10,10 --weight slices --threads "$t" --quiet \
      --out "$prefix-$suffix" ${extra:+"$extra"}
  done
}
meta() { # section, extra json fields
  python3 - "$1" "$2" "$root" > "$res/$1.meta.json" <<'EOF'
import json, subprocess, sys, os, datetime
section, extra, root = sys.argv[1], sys.argv[2], sys.argv[3]
def sh(*c):
    return subprocess.run(c, capture_output=True, text=True).stdout.strip()
m = {"section": section, "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
     "uptime": sh("uptime"), "commit": sh("git", "-C", root, "log", "-1", "--format=%h %s"),
     "cpu": sh("sh", "-c", "lscpu | sed -n 's/^Model name: *//p'"), "nproc": os.cpu_count()}
m.update(json.loads(extra))
print(json.dumps(m))
EOF
}

for section in "${sections[@]}"; do
  # Each section starts with the outputs of the one before on disk, not in writeback.
  sync
  out="$res/$section.jsonl"; : > "$out"
  case $section in
  avg)
    state=$(avg_state)
    echo "== avg: $(uptime); granavg average: $state"
    meta avg "$(python3 -c 'import json,sys; print(json.dumps({"granavg_average": sys.argv[1], "bytes": int(sys.argv[2]), "ovito": bool(int(sys.argv[3])), "base_label": sys.argv[4]}))' "$state" $bytes $have_ovito "${GRANAVG_BASE_LABEL:-an earlier build}")"
    cat "$P" "$C" > /dev/null   # page cache warm for everyone
    for r in $(seq "$reps"); do
      echo " round $r"
      measure "$out" avg "cat x10" $((10 * bytes)) -- sh -c "for i in 1 2 3 4 5 6 7 8 9 10; do cat '$P' '$C'; done > /dev/null"
      measure "$out" avg pandas $bytes -- python3 "$root/bench/pandas_pipeline.py" --particles "$P" --contacts "$C" --bins 10,10,10
      [ $have_ovito = 1 ] && measure "$out" avg ovito $bytes -- python3 "$root/bench/ovito_pipeline.py" --particles "$P" --contacts "$C" --bins 10,10,10
      if [ "$state" = ok ]; then
        granavg_runs avg $bytes "$data/out-avg" "$P" -- "$C"
      fi
    done
    ;;
  sim)
    state=$(sim_state)
    echo "== sim: $(uptime); granavg simulate couette-bench: $state"
    meta sim "$(python3 -c 'import json,sys; print(json.dumps({"granavg_simulate": sys.argv[1], "steps": int(sys.argv[2])}))' "$state" "$steps")"
    gsim() {
      [ "$state" = ok ] || return 0
      for t in 1 2; do
        measure "$out" sim "granavg --threads $t ($1)" 0 -- "$GRANAVG" simulate couette-bench --steps "$steps" --threads $t --quiet --out "$data/out-sim-t$t"
      done
    }
    gsim before
    if [ "${REUSE_LIGGGHTS:-0}" = 1 ] && [ -f "$res/liggghts.meta.json" ]; then
      # LIGGGHTS' two-rank runs take many minutes on a loaded machine: REUSE_LIGGGHTS=1 keeps
      # the last LIGGGHTS measurement, and the report says it comes from another run
      echo "  LIGGGHTS: reusing the measurement of $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["date"])' "$res/liggghts.meta.json")"
      sed -n 's/^ranks/ranks/p' "$res/liggghts.out"
    else
      echo "  LIGGGHTS bench.sh $steps (1 rank, then mpirun -np 2) ..."
      meta liggghts "{\"steps\": $steps}"
      bash "$root/fixtures/liggghts/couette-bench/bench.sh" "$steps" > "$res/liggghts.out" 2>&1
      cat "$res/liggghts.out"
      # bench.sh's own logs and CPU times, kept with the results (report.py reads them)
      mkdir -p "$res/liggghts"
      cp "$root"/fixtures/liggghts/couette-bench/{log,time}.[12].* "$res/liggghts/" 2>/dev/null
    fi
    gsim after
    ;;
  scaling)
    state=$(avg_state)
    echo "== scaling: $(uptime); granavg average: $state"
    meta scaling "$(python3 -c 'import json,sys; print(json.dumps({"granavg_average": sys.argv[1]}))' "$state")"
    sc="$data/scaled"
    need=()
    for s in tile:2,1,1 tile:2,2,1 contacts:1 contacts:2 contacts:3 snapshots:2 snapshots:4 snapshots:8; do
      name="${s%%:*}-${s#*:}"; name="${name//,/x}"
      [ -d "$sc/$name" ] || need+=("$s")
    done
    [ ${#need[@]} -gt 0 ] && python3 "$root/bench/scale_inputs.py" "$P" "$C" "$sc" "${need[@]}"
    # "base" is the big snapshot itself: tile 1x1x1, contacts 4/4, 1 snapshot
    run_point() { # series, x, dir-or-base, bins
      local series=$1 x=$2 dir=$3 bins=$4 ps cs b
      if [ "$dir" = base ]; then ps=("$P"); cs=("$C"); else ps=("$sc/$dir"/particles.*); cs=("$sc/$dir"/contacts.*); fi
      b=0; for f in "${ps[@]}" "${cs[@]}"; do b=$((b + $(stat -c %s "$f"))); done
      # In the page cache for both tools: granavg, timed first, otherwise paid the disk
      # reads of inputs that other sections had pushed out of the cache.
      cat "${ps[@]}" "${cs[@]}" > /dev/null
      # Nor the writeback of the point before: the 64 000-cell point writes 773 MB, and a
      # point timed while the disk took them took up to 3× its time (docs/performance.md).
      sync
      if [ "$state" = ok ]; then
        measure "$out" scaling "granavg|$series|$x" $b -- "$GRANAVG" average "${ps[@]}" --contacts "${cs[@]}" \
          --liggghts-keywords "$keywords" --bins "$bins" --weight slices --quiet --out "$data/out-scaling"
      fi
      [ "$series" = volumes ] || measure "$out" scaling "pandas|$series|$x" $b -- python3 "$root/bench/pandas_pipeline.py" \
        --particles "${ps[@]}" --contacts "${cs[@]}" --bins "$bins"
    }
    run_point particles 1 base 10,10,10
    run_point particles 2 tile-2x1x1 10,10,10
    run_point particles 4 tile-2x2x1 10,10,10
    for q in 1 2 3; do run_point contacts $q contacts-$q 10,10,10; done
    run_point contacts 4 base 10,10,10
    for k in 2 4 8; do run_point snapshots $k snapshots-$k 10,10,10; done
    run_point snapshots 1 base 10,10,10
    for nb in 1 5 10 20 40; do run_point volumes $((nb * nb * nb)) base $nb,$nb,$nb; done
    ;;
  stream)
    state=$(avg_state)
    echo "== stream: $(uptime); granavg average: $state"
    sd="$data/scaled/snapshots-64"
    [ -d "$sd" ] || python3 "$root/bench/scale_inputs.py" "$P" "$C" "$data/scaled" snapshots:64
    ps=("$sd"/particles.*); cs=("$sd"/contacts.*)
    b=0; for f in "${ps[@]}" "${cs[@]}"; do b=$((b + $(stat -c %s "$f"))); done
    meta stream "$(python3 -c 'import json,sys; print(json.dumps({"granavg_average": sys.argv[1], "bytes": int(sys.argv[2]), "snapshots": int(sys.argv[3]), "base_label": sys.argv[4]}))' "$state" $b ${#ps[@]} "${GRANAVG_BASE_LABEL:-an earlier build}")"
    cat "${ps[@]}" "${cs[@]}" > /dev/null   # page cache warm
    for r in $(seq "$reps"); do
      echo " round $r"
      measure "$out" stream cat $b -- sh -c "cat $sd/particles.* $sd/contacts.* > /dev/null"
      if [ "$state" = ok ]; then
        granavg_runs stream $b "$data/out-stream" "${ps[@]}" -- "${cs[@]}"
      fi
    done
    if cmp -s "$data/out-stream-t1/fields.csv" "$data/out-stream-t2/fields.csv"; then same=true; else same=false; fi
    python3 - "$res/stream.meta.json" $same <<'EOF2'
import json, sys
m = json.load(open(sys.argv[1])); m["same_fields_t1_t2"] = sys.argv[2] == "true"
json.dump(m, open(sys.argv[1], "w"))
EOF2
    ;;
  *) echo "unknown section $section (avg, sim, scaling, stream)" >&2; exit 2 ;;
  esac
done
if [ "${NO_REPORT:-0}" != 1 ]; then
  if [ "${sections[*]}" = sim ]; then
    # only the simulator section of docs/performance.md is renewed
    python3 "$root/bench/report.py" "$res" "$root/docs" --only sim
  else
    python3 "$root/bench/report.py" "$res" "$root/docs"
  fi
fi
