#!/usr/bin/env bash
# Automatic edge bands (mesh.refine_edges) against the hand-placed ones of
# session 6 (VERIFICATION.md, "Automatic edge bands"): the Fig. 3 sweep
# (configs/sweep_fig3.toml, 33 steady states, 2 at a time) with
# - hand: refine_x = [[-6.9e-3, -5.0e-3], [5.0e-3, 5.8e-3]] m at u_n = 3 mm
#   (scaled about the indenter at the shallower depths), the figure's
#   setting until this session;
# - auto: refine_edges = true (configs/sweep_fig3.toml now);
# hand first, then auto, in one session. Prints both sweeps' wall times,
# and per point F_s of each, their difference, and the automatic run's
# passes (solves) and bands. About 15 minutes on two cores; EDGES_OUT keeps
# the runs.
BENCH_OUT=${EDGES_OUT:-${BENCH_OUT:-}}
source "$(dirname "$0")/lib.sh"
hand='"mesh.refine_x" = [[-6.9e-3, -5.0e-3], [5.0e-3, 5.8e-3]]'
sed "s|^base = \"slide.toml\"|base = \"$PWD/configs/slide.toml\"|" configs/sweep_fig3.toml > "$work/auto.toml"
sed "s|\"mesh.refine_edges\" = true|$hand|" "$work/auto.toml" > "$work/hand.toml"
grep -q 'refine_x' "$work/hand.toml" || { echo "configs/sweep_fig3.toml has no mesh.refine_edges to replace" >&2; exit 1; }
for mode in hand auto; do
  start=$(date +%s.%N)
  OPENBLAS_NUM_THREADS=1 "$bin" sweep "$work/$mode.toml" --out "$work/$mode" --force >/dev/null 2>&1
  echo "$mode: $(python3 -c "print(f'{$(date +%s.%N) - $start:.0f}')") s"
done
python3 - "$work" <<'PY'
import csv, json, sys, os
work = sys.argv[1]
rows = {m: {(r["u_n"], float(r["V_s"])): r for r in csv.DictReader(open(f"{work}/{m}/sweep.csv"))} for m in ("hand", "auto")}
print("| u_n | V_s (mm/s) | F_s hand (N/m) | F_s auto (N/m) | auto - hand | solves | bands (mm) |")
print("| --- | --- | --- | --- | --- | --- | --- |")
worst = 0.0
for key in sorted(rows["hand"]):
    h, a = float(rows["hand"][key]["F_s"]), float(rows["auto"][key]["F_s"])
    un, v = key
    mantissa, exponent = f"{v:.4e}".split("e")
    case = f"un{float(un) * 1e3:.3f}mm_v{mantissa}e{int(exponent)}"
    er = json.load(open(os.path.join(work, "auto", case, "out", "run.json")))["steady_state"]["edge_refinement"]
    bands = ", ".join(f"[{lo * 1e3:.2f}, {hi * 1e3:.2f}]" for lo, hi in er["bands"])
    worst = max(worst, abs(a / h - 1))
    print(f"| {float(un) * 1e3:g} mm | {v * 1e3:g} | {h:.6f} | {a:.6f} | {100 * (a / h - 1):+.3f} % | {len(er['passes'])} | {bands} |")
print(f"largest difference: {100 * worst:.3f} %")
PY
