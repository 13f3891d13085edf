#!/usr/bin/env bash
# The mesh ladder behind Fig. 3's accuracy (VERIFICATION.md, "Fig. 3"):
# configs/sweep_fig3.toml's own meshing with only h_min and surface_h
# changed (mesh_depth = 3 mm scales both with sqrt(u_n / 3 mm)).
# - u_n = 3 mm, 11 velocities: R/60, R/120 (the figure), R/240;
# - u_n = 1 mm (0.01-500 mm/s) and 2 mm (30-500 mm/s): the mesh halved;
# - u_n = 2 mm, 30-500 mm/s: halved twice (about 17 GB and 6 min per case).
# Prints, per point, the change of F_s from the figure's mesh. About an
# hour on two cores; LADDER_OUT keeps the runs.
BENCH_OUT=${LADDER_OUT:-${BENCH_OUT:-}}
source "$(dirname "$0")/lib.sh"
base=$PWD/configs/slide.toml
all="[1.0e-5, 3.0e-5, 1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 3.0e-3, 1.0e-2, 3.0e-2, 1.0e-1, 5.0e-1]"
variant() { # label h_min
  printf '[[variant]]\nlabel = "%s"\nset = { "mesh.h_min" = %s, "mesh.surface_h" = %s }\n' "$1" "$2" "$(python3 -c "print($2 / 16)")"
}
sweep() { # name depth velocities jobs variants...
  local name=$1 depth=$2 velocities=$3 jobs=$4; shift 4
  { printf 'base = "%s"\ndepths = [%s]\nvelocities = %s\nmesh_depth = 3.0e-3\njobs = %s\n' "$base" "$depth" "$velocities" "$jobs"; printf '%s\n' "$@"; } > "$work/$name.toml"
  OPENBLAS_NUM_THREADS=1 "$bin" sweep "$work/$name.toml" --out "$work/$name" --force >/dev/null 2>&1
}
sweep u3 3.0e-3 "$all" 2 "$(variant R/60 5.0e-4)" "$(variant R/120 2.5e-4)" "$(variant R/240 1.25e-4)"
sweep u1 1.0e-3 "$all" 2 "$(variant R/120 2.5e-4)" "$(variant R/240 1.25e-4)"
sweep u2 2.0e-3 "[3.0e-2, 1.0e-1, 5.0e-1]" 1 "$(variant R/120 2.5e-4)" "$(variant R/240 1.25e-4)" "$(variant R/480 6.25e-5)"
python3 - "$work" <<'PY'
import csv, sys
work = sys.argv[1]
print("| u_n | V_s (mm/s) | F_s, the figure's mesh (N/m) | finer meshes: change of F_s |")
print("| --- | --- | --- | --- |")
for name in ["u1", "u2", "u3"]:
    rows = list(csv.DictReader(open(f"{work}/{name}/sweep.csv")))
    by = {}
    for r in rows:
        by.setdefault(float(r["V_s"]), {})[r["variant"]] = float(r["F_s"])
    for v, f in sorted(by.items()):
        ref = f["R/120"]
        finer = ", ".join(f"{k} {100 * (x / ref - 1):+.2f} %" for k, x in f.items() if k not in ("R/120",))
        print(f"| {rows[0]['u_n']} | {v * 1e3:g} | {ref:.6f} | {finer} |")
PY
