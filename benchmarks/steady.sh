#!/usr/bin/env bash
# Benchmark of the steady solver (src/steady.rs) against the transient path
# for BENCHMARKS.md, in one run: the steady state of configs/slide.toml
# (u_n = 3 mm, V_s = 0.7 mm/s) at R/30 and R/120 on 1 and 2 ranks, solved
# in the indenter's frame (configs/slide_steady.toml), and the transient
# slide at the same resolutions (30 mm of sliding at 0.5 mm per step, and at
# R/120 at 0.125 mm per step, the setting docs/accuracy.md found within 1 %);
# then the Fig. 3 sweep with the comoving method (configs/sweep_fig3.toml,
# R/120, 33 cases, two at a time; FIG3_OUT keeps it). Prints Markdown rows.
source "$(dirname "$0")/lib.sh"
sed 's/h_min = 1.0e-3/h_min = 2.5e-4/' configs/slide_steady.toml > "$work/steady_r120.toml"
sed 's/h_min = 1.0e-3/h_min = 2.5e-4/' configs/slide.toml > "$work/slide_r120.toml"
sed 's/h_min = 1.0e-3/h_min = 2.5e-4/' configs/slide.toml \
  | python3 -c "import sys; print(sys.stdin.read().replace('until = 43.157\nsteps = 60', 'until = 43.157\nsteps = 240'))" > "$work/slide_r120_fine.toml"
row() { # label ranks scene [options]
  local label=$1 ranks=$2 scene=$3; shift 3
  local out="$work/out_$RANDOM"
  run_case "$ranks" "$scene" "$out" "$@"
  python3 - "$label" "$ranks" "$out" <<'PY'
import csv, json, sys
label, ranks, out = sys.argv[1:]
run = json.load(open(out + "/run.json"))
h = list(csv.DictReader(open(out + "/history.csv")))
newton = sum(int(float(r["newton_iterations"])) for r in h)
if len(h) == 1:
    fs = float(h[0]["F_s"])
else:
    tail = [r for r in h if float(r["u_s"]) > float(h[-1]["u_s"]) - 0.008 - 1e-12]
    fs = sum(float(r["F_s"]) for r in tail) / len(tail)
print(f"| {label} | {ranks} | {run['unknowns']['total']} | {len(h)} | {newton} | {run['wall_seconds']:.1f} | {fs:.6f} |")
PY
}
echo "| case | ranks | unknowns | steps | Newton iterations | wall (s) | F_s (N/m) |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
row "steady R/30" 1 configs/slide_steady.toml
row "steady R/30" 2 configs/slide_steady.toml
row "steady R/120" 1 "$work/steady_r120.toml"
row "steady R/120" 2 "$work/steady_r120.toml"
row "transient R/30, 0.5 mm/step" 1 configs/slide.toml
row "transient R/120, 0.5 mm/step" 1 "$work/slide_r120.toml"
row "transient R/120, 0.125 mm/step" 1 "$work/slide_r120_fine.toml"
out=${FIG3_OUT:-$work/fig3}
rm -rf "$out"
start=$(date +%s.%N)
"$bin" sweep configs/sweep_fig3.toml --out "$out" >/dev/null 2>&1
echo "Fig. 3 sweep (33 cases, comoving, R/120, 2 at a time): $(python3 -c "print(f'{$(date +%s.%N) - $start:.0f}')") s"
