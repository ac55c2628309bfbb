#!/usr/bin/env bash
# Runs LAMMPS on Table 1's agglomerated particle scene (in.table1_dlvo; the scene and the DLVO
# table written by `cargo bench -p dem --bench table1 -- --lammps DIR`) for each neighbour
# skin in SKINS, REPEATS times, and prints LAMMPS's "Loop time" of the timed run as us per
# step, and as CPU time (Loop time x "% CPU use"), which discounts time-slicing.
# Env: LMP (binary, default lmp), REPEATS (5), STEPS (5000), SKINS ("20e-9 50e-9 100e-9 200e-9"),
#      WORK (folder with the scene, default ${TMPDIR:-/tmp}/dem-lammps-table1).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
LMP=${LMP:-lmp}
REPEATS=${REPEATS:-5}
STEPS=${STEPS:-5000}
SKINS=${SKINS:-"20e-9 50e-9 100e-9 200e-9"}
WORK=${WORK:-${TMPDIR:-/tmp}/dem-lammps-table1}
export OMP_NUM_THREADS=1
[ -s "$WORK/table1.data" ] || cargo bench -p dem --bench table1 -- --lammps "$WORK"
# The table ends at the cut-off; LAMMPS wants the pair cut-off inside it.
cut=$(tail -1 "$WORK/dlvo.table" | awk '{printf "%.10e", $2 * (1 - 1e-9)}')
"$LMP" -h | sed -n 2p
echo "steps = $STEPS, repeats = $REPEATS; us per step of each run, min"
for skin in $SKINS; do
  vals=(); cvals=()
  for k in $(seq "$REPEATS"); do
    log="$WORK/log.skin$skin.$k"
    "$LMP" -nocite -screen none -log "$log" -in "$here/in.table1_dlvo" \
      -var dir "$WORK" -var steps "$STEPS" -var skin "$skin" -var cut "$cut" >/dev/null
    # the last "Loop time" is the timed run (the first is the 200-step warm-up)
    t=$(grep '^Loop time' "$log" | tail -1 | awk '{print $4}')
    c=$(grep 'CPU use with' "$log" | tail -1 | awk '{sub("%","",$1); print $1}')
    vals+=("$(awk -v t="$t" -v s="$STEPS" 'BEGIN{printf "%.1f", t/s*1e6}')")
    cvals+=("$(awk -v t="$t" -v c="$c" -v s="$STEPS" 'BEGIN{printf "%.1f", t*c/100/s*1e6}')")
  done
  builds=$(grep '^Neighbor list builds' "$log" | tail -1 | awk '{print $NF}')
  min() { printf '%s\n' "$@" | sort -g | head -1; }
  printf 'skin %6s: wall [%s] min %s | cpu [%s] min %s | list builds %s\n' \
    "$skin" "${vals[*]}" "$(min "${vals[@]}")" "${cvals[*]}" "$(min "${cvals[@]}")" "$builds"
done
