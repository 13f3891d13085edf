#!/usr/bin/env bash
# The mesh ladder behind Fig. 3's accuracy (VERIFICATION.md, "Fig. 3"):
# configs/sweep_fig3.toml's own meshing (mesh_depth = 3 mm scales h_min,
# surface_h = h_min/16 and the edge bands of h_min/8 with sqrt(u_n / 3 mm)).
# - every point (3 depths x 11 velocities): the figure's mesh and the mesh
#   halved (about 40 min of the hour);
# - u_n = 2 mm at 500 mm/s: h_min x 1.1, 0.9, 0.8 with bands 1 mm wide
#   around the edges and x 1.1-0.7 without them (the edge nodes' scatter
#   that the bands remove).
# Prints, per point, the change of F_s from the figure's mesh. About an
# hour on two cores; LADDER_OUT keeps the runs.
BENCH_OUT=${LADDER_OUT:-${BENCH_OUT:-}}
source "$(dirname "$0")/lib.sh"
base=$PWD/configs/slide.toml
all="[1.0e-5, 3.0e-5, 1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 3.0e-3, 1.0e-2, 3.0e-2, 1.0e-1, 5.0e-1]"
bands='"mesh.refine_x" = [[-6.9e-3, -5.0e-3], [5.0e-3, 5.8e-3]]'
# the scan's bands: 1 mm around each edge at u_n = 2 mm, 500 mm/s (4.42 and
# 4.37 mm from the centre), given at 3 mm (mesh_depth scales them by sqrt(2/3))
scan_bands='"mesh.refine_x" = [[-6.0e-3, -4.776e-3], [4.776e-3, 6.0e-3]]'
variant() { # label h_min [plain: no edge bands | scan: the scan's bands]
  local extra=", $bands, \"mesh.refine_h\" = $(python3 -c "print($2 / 8)")"
  [ "${3:-}" = scan ] && extra=", $scan_bands, \"mesh.refine_h\" = $(python3 -c "print($2 / 8)")"
  [ "${3:-}" = plain ] && extra=""
  printf '[[variant]]\nlabel = "%s"\nset = { "mesh.h_min" = %s, "mesh.surface_h" = %s%s }\n' "$1" "$2" "$(python3 -c "print($2 / 16)")" "$extra"
}
sweep() { # name depths velocities jobs variants...
  local name=$1 depth=$2 velocities=$3 jobs=$4; shift 4
  { printf 'base = "%s"\ndepths = [%s]\nvelocities = %s\nmesh_depth = 3.0e-3\njobs = %s\n' "$base" "$depth" "$velocities" "$jobs"; printf '%s\n' "$@"; } > "$work/$name.toml"
  OPENBLAS_NUM_THREADS=1 "$bin" sweep "$work/$name.toml" --out "$work/$name" --force >/dev/null 2>&1
}
sweep all "1.0e-3, 2.0e-3, 3.0e-3" "$all" 2 "$(variant R/120 2.5e-4)" "$(variant R/240 1.25e-4)"
sweep scan 2.0e-3 "[5.0e-1]" 2 "$(variant R/120 2.5e-4 scan)" "$(variant 'x 1.1' 2.75e-4 scan)" "$(variant 'x 0.9' 2.25e-4 scan)" "$(variant 'x 0.8' 2.0e-4 scan)" \
  "$(variant 'R/120, no bands' 2.5e-4 plain)" "$(variant 'x 1.1, no bands' 2.75e-4 plain)" "$(variant 'x 0.9, no bands' 2.25e-4 plain)" "$(variant 'x 0.8, no bands' 2.0e-4 plain)" "$(variant 'x 0.7, no bands' 1.75e-4 plain)"
python3 - "$work" <<'PY'
import csv, sys
work = sys.argv[1]
print("| u_n | V_s (mm/s) | F_s, the figure's mesh (N/m) | other meshes: change of F_s |")
print("| --- | --- | --- | --- |")
for name in ["all", "scan"]:
    rows = list(csv.DictReader(open(f"{work}/{name}/sweep.csv")))
    by = {}
    for r in rows:
        by.setdefault((r["u_n"], float(r["V_s"])), {})[r["variant"]] = float(r["F_s"])
    for (un, v), f in sorted(by.items()):
        ref = f["R/120"]
        finer = ", ".join(f"{k} {100 * (x / ref - 1):+.2f} %" for k, x in f.items() if k not in ("R/120",))
        print(f"| {un} | {v * 1e3:g} | {ref:.6f} | {finer} |")
PY
