#!/usr/bin/env bash
# Runs LAMMPS (pair gran/hooke/history + fix wall/gran hooke/history, serial: 1 MPI rank,
# 1 OpenMP thread) on the dem bench scene for N = 100, 1000, 10000 and prints LAMMPS's own
# "Loop time" of the timed run as us per particle-step, REPEATS times each, with min and
# spread (max-min)/min; "cpu" is Loop time x LAMMPS's "% CPU use" (process CPU time), which
# discounts time-slicing on a loaded machine.
# Env: LMP (binary, default lmp), REPEATS (3), SKIN (50e-9 m), NS ("100 1000 10000"),
#      WORK (scene/log dir, default ${TMPDIR:-/tmp}/dem-lammps).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
LMP=${LMP:-lmp}
REPEATS=${REPEATS:-3}
SKIN=${SKIN:-50e-9}
NS=${NS:-"100 1000 10000"}
WORK=${WORK:-${TMPDIR:-/tmp}/dem-lammps}
export OMP_NUM_THREADS=1
mkdir -p "$WORK"
steps_for() { case $1 in 100) echo 20000 ;; 1000) echo 10000 ;; *) echo 2000 ;; esac; }
stats() {
  printf '%s\n' "$@" | sort -g |
    awk '{a[NR]=$1} END{printf "min %.4f spread %.0f%%", a[1], (a[NR]-a[1])/a[1]*100}'
}
"$LMP" -h | sed -n 2p
echo "skin = $SKIN m, repeats = $REPEATS; us per particle-step of each run, min, spread"
for n in $NS; do
  data="$WORK/n$n.data"
  [ -s "$data" ] || python3 "$here/gen_rsa.py" "$n" "$data" 1
  steps=$(steps_for "$n")
  vals=(); cvals=()
  for k in $(seq "$REPEATS"); do
    log="$WORK/log.n$n.skin$SKIN.$k"
    "$LMP" -nocite -screen none -log "$log" -in "$here/in.sc_phi03" \
      -var data "$data" -var steps "$steps" -var skin "$SKIN" >/dev/null
    # the last "Loop time" is the timed run (the first is the 200-step warm-up)
    t=$(grep '^Loop time' "$log" | tail -1 | awk '{print $4}')
    c=$(grep 'CPU use with' "$log" | tail -1 | awk '{sub("%","",$1); print $1}')
    vals+=("$(awk -v t="$t" -v s="$steps" -v n="$n" 'BEGIN{printf "%.4f", t/(s*n)*1e6}')")
    cvals+=("$(awk -v t="$t" -v c="$c" -v s="$steps" -v n="$n" 'BEGIN{printf "%.4f", t*c/100/(s*n)*1e6}')")
  done
  builds=$(grep '^Neighbor list builds' "$log" | tail -1 | awk '{print $NF}')
  neighs=$(grep '^Total # of neighbors' "$log" | tail -1 | awk '{print $NF}')
  printf '%6s %6s steps: wall [%s] %s | cpu [%s] %s | list builds %s, neighbours %s\n' \
    "$n" "$steps" "${vals[*]}" "$(stats "${vals[@]}")" "${cvals[*]}" "$(stats "${cvals[@]}")" \
    "$builds" "$neighs"
done
