#!/bin/bash
# Sensitivity ensemble of the R = 0.3 mm LAMMPS-peer run (issue #3).
#
# Runs the `--preset peer-r03` compression several times with perturbations
# far below any physical scale (a seeded 1e-12 m jitter of the initial
# sphere centres, or the time step x 0.999), one run at a time, and prints
# for each: peak and its travel, largest load, first bond break, and the
# intact bonds at a few travels. Optionally (LMP=path) also runs the LAMMPS
# deck on one rank (the peer's curve `fd_r03_np2.csv` is from 2 ranks; the
# two differ only in the order of floating-point sums).
#
# Usage (from the repository root, after `cargo build --release`):
#   scripts/peer_r03_ensemble.sh OUTDIR [VARIANT ...]
# VARIANT: `base`, `dt0999` (dt = 0.999e-7 s), `pos:SEED` (1e-12 m jitter
# with that seed), `lammps-np1` (needs LMP=/path/to/lmp), `lammps-np1:DT`
# (the same with the time step DT in s, e.g. 0.999e-7: another draw of
# LAMMPS's collapse). Default:
# `dt0999 pos:1 pos:2`.
# One R = 0.3 run is 430 000-540 000 steps: 22-24 min of wall time for ours
# on one thread under load 5-11 (about 15 min on a quiet core), LAMMPS one
# rank similar. The LAMMPS run is capped at 2.6 mm of travel (the peer's
# 2-rank run stopped there by the deck's own rule; a 1-rank run that
# collapses early is compacted afterwards and its load rises past the
# first peak, so the rule alone would run it to 5 mm).
set -euo pipefail
OUT=${1:?usage: $0 OUTDIR [VARIANT ...]}
shift
VARIANTS=("$@")
[ ${#VARIANTS[@]} -eq 0 ] && VARIANTS=(dt0999 pos:1 pos:2)
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=${FERTIBOND:-$ROOT/target/release/fertibond}
mkdir -p "$OUT"

summarise() {  # summarise CSV DISPCOL LOADCOL BONDCOL
  python3 - "$@" <<'EOF'
import csv, sys
path, dc, lc, bc = sys.argv[1:5]
rows = list(csv.DictReader(open(path)))
d = [float(r[dc]) for r in rows]; f = [float(r[lc]) for r in rows]; b = [int(float(r[bc])) for r in rows]
k = max(range(len(f)), key=f.__getitem__)
fb = next((d[i] for i in range(len(b)) if b[i] < b[0]), None)
def at(x):
    i = min(range(len(d)), key=lambda i: abs(d[i] - x))
    return f"{b[i]}@{d[i]:.3f}"
print(f"max load {f[k]:.2f} N at {d[k]:.4f} mm; first break {fb} mm; bonds "
      + " ".join(at(x) for x in (0.9, 0.95, 1.0, 1.5, 1.8, 2.0)))
EOF
}

for v in "${VARIANTS[@]}"; do
  dir="$OUT/$v"
  case "$v" in
    base) extra=() ;;
    dt0999) extra=(--timestep-s 0.999e-7) ;;
    pos:*) extra=(--perturb-positions-m 1e-12 --perturb-seed "${v#pos:}") ;;
    lammps-np1|lammps-np1:*)
      : "${LMP:?set LMP=/path/to/lmp for $v}"
      ldt=1e-7; [ "$v" != lammps-np1 ] && ldt=${v#lammps-np1:}
      mkdir -p "$dir"
      cp "$ROOT/data/peers/lammps/in.pellet" "$dir/"
      (cd "$dir" && OMP_NUM_THREADS=1 /usr/bin/time -f "%e s" "$LMP" -in in.pellet \
        -log log.lammps -screen none -var tag r03_np1 -var R 0.3e-3 -var dt "$ldt" \
        -var dmax 2.6e-3 -var dpre 0.8e-3 -var nout 500 -var dchunk 0.05e-3 \
        -var fdrop 0.3 -var dpast 0.2e-3) 2>&1 | tail -1
      echo "$v: $(summarise "$dir/fd_r03_np1.csv" disp_mm F_top_N n_bonds)"
      continue ;;
    *) echo "unknown variant $v" >&2; exit 2 ;;
  esac
  "$BIN" simulate --preset peer-r03 --threads 1 --quiet --out "$dir" "${extra[@]}" \
    > "$dir.log" 2>&1 || {
      echo "$v: run failed, see $dir.log"
      [ -f "$dir/curve.partial.csv" ] &&
        echo "$v (partial curve, up to the failure): $(summarise "$dir/curve.partial.csv" displacement_mm load_top_N intact_bonds)"
      continue
    }
  grep -E "Y1|Y2|steps in" "$dir.log" | tr '\n' ' '
  echo
  echo "$v: $(summarise "$dir/curve.csv" displacement_mm load_top_N intact_bonds)"
done
