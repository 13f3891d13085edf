#!/usr/bin/env bash
# Benchmarks of the contact scenes for BENCHMARKS.md, each with the Newton
# predictor and without it (-porocontact_predictor 0: the baseline, measured
# in the same run), on 1 and 2 ranks:
# - configs/indent.toml: indentation to 3 mm and the hold to 1e5 s (R/120);
# - configs/slide.toml: u_n = 3 mm, V_s = 0.7 mm/s, 30 mm of sliding in 60
#   steps, at R/30 (the figures' resolution) and R/120 (the paper's);
# then the whole Fig. 3 sweep (33 runs, two at a time; FIG3_OUT keeps it).
# Prints Markdown tables.
source "$(dirname "$0")/lib.sh"
sed 's/h_min = 1.0e-3/h_min = 2.5e-4/' configs/slide.toml > "$work/slide_r120.toml"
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
tail = [r for r in h if float(r["u_s"]) > float(h[-1]["u_s"]) - 0.008 - 1e-12]
fs = sum(float(r["F_s"]) for r in tail) / len(tail)
# sliding: the steady F_s; indentation: F_n at the end of the hold
key = f"F_s = {fs:.6f}" if float(h[-1]["u_s"]) > 0 else f"F_n = {float(h[-1]['F_n']):.6f}"
print(f"| {label} | {ranks} | {run['unknowns']['total']} | {len(h)} | {newton} | {run['wall_seconds']:.1f} | {run.get('peak_memory_mib') or float('nan'):.0f} | {key} |")
PY
}
echo "| case | ranks | unknowns | steps | Newton iterations | wall (s) | peak memory, rank 0 (MiB) | result (N/m) |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
row "indent R/120, predictor" 1 configs/indent.toml
row "indent R/120, no predictor (baseline)" 1 configs/indent.toml -porocontact_predictor 0
row "indent R/120, predictor" 2 configs/indent.toml
row "slide R/30, predictor" 1 configs/slide.toml
row "slide R/30, no predictor (baseline)" 1 configs/slide.toml -porocontact_predictor 0
row "slide R/30, predictor" 2 configs/slide.toml
row "slide R/120, predictor" 1 "$work/slide_r120.toml"
row "slide R/120, no predictor (baseline)" 1 "$work/slide_r120.toml" -porocontact_predictor 0
row "slide R/120, predictor" 2 "$work/slide_r120.toml"
start=$(date +%s.%N)
"$bin" sweep configs/sweep_fig3.toml --out "${FIG3_OUT:-$work/fig3}" --force >/dev/null 2>&1
echo
echo "Fig. 3 sweep (configs/sweep_fig3.toml, 33 runs at R/30, 2 at a time): $(python3 -c "print(f'{$(date +%s.%N) - $start:.0f}')") s"
rm -rf "$work"
