#!/usr/bin/env bash
# Times CaNS (Costa 2018, github.com/CaNS-World/CaNS, Fortran + MPI + FFTW) on the grid of
# `cargo bench -p fluid --bench step`: plane Couette flow, 40^3 cells, walls in one
# direction (z for CaNS, y for us), periodic in the other two. Prints the median and the
# minimum of CaNS's own per-step timer ("Average, minimum & maximum elapsed time", its
# `is_timing` output) over steps 21..299, for explicit diffusion (RK3, as the paper) and
# implicit diffusion (`is_impdiff = T`, Crank-Nicolson in each RK substep, our default
# scheme's counterpart), on 1 and 2 MPI ranks.
#
# Needs: gfortran, libopenmpi-dev, libfftw3-dev (apt) and a CaNS checkout built with
# `make libs && make` (the 2decomp-fft submodule; `make libs` needs -j1).
# Env: CANS (the cans binary, default ./build/cans of $CANS_DIR), CANS_DIR (checkout),
#      WORK (run dir, default ${TMPDIR:-/tmp}/fluid-cans), RANKS ("1 2").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
CANS_DIR=${CANS_DIR:-/tmp/cans}
CANS=${CANS:-$CANS_DIR/build/cans}
WORK=${WORK:-${TMPDIR:-/tmp}/fluid-cans}
RANKS=${RANKS:-"1 2"}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
for imp in F T; do
  dir="$WORK/impdiff_$imp"
  mkdir -p "$dir/data"
  sed "s/is_impdiff = F/is_impdiff = $imp/" "$here/input.nml" > "$dir/input.nml"
  for np in $RANKS; do
    (cd "$dir" && mpirun --allow-run-as-root --oversubscribe -np "$np" "$CANS" > "out$np.log" 2>&1)
    python3 - "$dir/out$np.log" "$imp" "$np" <<'PY'
import statistics, sys
lines = open(sys.argv[1]).read().split("\n")
t = [float(lines[i + 1].split()[0]) for i, l in enumerate(lines) if "Average, minimum" in l]
t = t[20:-1]  # skip the start-up steps and the last one (it writes a checkpoint)
print(f"CaNS 40^3 Couette, implicit diffusion {sys.argv[2]}, {sys.argv[3]} rank(s): "
      f"median {1e3 * statistics.median(t):.2f} ms/step, min {1e3 * min(t):.2f} ms ({len(t)} steps)")
PY
  done
done
