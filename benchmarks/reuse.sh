#!/usr/bin/env bash
# Benchmarks of the contact steps' linear solves for BENCHMARKS.md (issue 11):
# the default condensation onto one factorization of the bulk per dt
# (-porocontact_reuse_factor condensed), the lagged factor with GMRES
# (lagged), and the baseline of a new factorization at every Newton
# iteration (0), measured in one run, on 1 and 2 ranks:
# - configs/slide.toml (u_n = 3 mm, V_s = 0.7 mm/s, 30 mm of sliding in 60
#   steps) at R/30 and at the paper's R/120;
# - configs/relax.toml, also under force control and with a sealed contact
#   (a geometric relaxation stage: a new dt every step,
#   solved on one rank through MUMPS's Schur complement over the contact,
#   -porocontact_schur 0 for the whole Jacobian's factor kept within a step);
# - the Fig. 8 relaxation sweep (18 runs, configs/sweep_fig8.toml), the
#   baseline and the path without the Schur complement through PETSC_OPTIONS.
# Prints Markdown tables; each result must equal the baseline's to 1e-6 (the
# sweep's histories are compared in full).
source "$(dirname "$0")/lib.sh"
sed 's/h_min = 1.0e-3/h_min = 2.5e-4/' configs/slide.toml > "$work/slide_r120.toml"
# relax.toml under force control (60 N/m) with mu = 0.5, and with a sealed
# contact: rows that are not node-local, condensed through the Schur path
sed -e 's/^depth = .*/force = [[0.0, 0.0], [0.3, 60.0]]/' -e 's/^direction = "left"/direction = "left"\nfriction = 0.5/' configs/relax.toml > "$work/relax_force.toml"
sed -e 's/^direction = "left"/direction = "left"\ndrainage = "sealed"/' configs/relax.toml > "$work/relax_sealed.toml"
row() { # label ranks scene [options]
  local label=$1 ranks=$2 scene=$3; shift 3
  local out="$work/out_$RANDOM"
  run_case "$ranks" "$scene" "$out" --quiet "$@"
  python3 - "$label" "$ranks" "$out" <<'PY'
import csv, json, sys
label, ranks, out = sys.argv[1:]
run = json.load(open(out + "/run.json"))
h = list(csv.DictReader(open(out + "/history.csv")))
newton = sum(int(float(r["newton_iterations"])) for r in h)
c = run.get("contact_linear_solver") or {}
counts = c.get("counts", {})
if c.get("method") == "condensed":
    fact = sum(counts.get(k, 0) for k in ("bulk_factorizations", "schur_factorizations", "direct_factorizations"))
else:
    fact = counts.get("factorizations", newton if c.get("method", "").startswith("a factorization") else "?")
if float(h[-1]["u_s"]) > 0 and float(h[-1]["time"]) < 100:
    tail = [r for r in h if float(r["u_s"]) > float(h[-1]["u_s"]) - 0.008 - 1e-12]
    key = f"F_s = {sum(float(r['F_s']) for r in tail) / len(tail):.9f}"
else:
    key = f"F_s(end) = {float(h[-1]['F_s']):.9e}, F_n(end) = {float(h[-1]['F_n']):.9f}"
print(f"| {label} | {ranks} | {run['unknowns']['total']} | {newton} | {fact} | {counts.get('column_solves', '')} | {run['wall_seconds']:.1f} | {key} |")
PY
}
echo "| case | ranks | unknowns | Newton iterations | factorizations | column solves | wall (s) | result (N/m) |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
for r in 1 2; do
  row "slide R/30, condensed (default)" $r configs/slide.toml
  row "slide R/30, lagged" $r configs/slide.toml -porocontact_reuse_factor lagged
  row "slide R/30, baseline (0)" $r configs/slide.toml -porocontact_reuse_factor 0
done
for r in 1 2; do
  row "slide R/120, condensed (default)" $r "$work/slide_r120.toml"
  row "slide R/120, baseline (0)" $r "$work/slide_r120.toml" -porocontact_reuse_factor 0
done
row "relax R/30, condensed (default: Schur in the hold)" 1 configs/relax.toml
row "relax R/30, condensed, -porocontact_schur 0" 1 configs/relax.toml -porocontact_schur 0
row "relax R/30, lagged over dt changes" 1 configs/relax.toml -porocontact_reuse_factor lagged -porocontact_reuse_across_dt
row "relax R/30, baseline (0)" 1 configs/relax.toml -porocontact_reuse_factor 0
row "relax R/30 under force control, condensed (Schur)" 1 "$work/relax_force.toml"
row "relax R/30 under force control, baseline (0)" 1 "$work/relax_force.toml" -porocontact_reuse_factor 0
row "relax R/30 sealed, condensed (Schur)" 1 "$work/relax_sealed.toml"
row "relax R/30 sealed, baseline (0)" 1 "$work/relax_sealed.toml" -porocontact_reuse_factor 0
echo
for mode in condensed noschur 0; do
  case $mode in
    noschur) opts="-porocontact_schur 0" ;;
    *) opts="-porocontact_reuse_factor $mode" ;;
  esac
  start=$(date +%s.%N)
  PETSC_OPTIONS="$opts" OPENBLAS_NUM_THREADS=1 "$bin" sweep configs/sweep_fig8.toml --out "$work/fig8_$mode" --force >/dev/null 2>&1
  echo "Fig. 8 sweep (18 runs at R/30, 2 at a time), $opts: $(python3 -c "print(f'{$(date +%s.%N) - $start:.1f}')") s"
done
python3 - "$work/fig8_condensed" "$work/fig8_noschur" "$work/fig8_0" <<'PY'
import csv, glob, os, sys
# every case's history, F_s and F_n at every step, to the baseline's, relative to its largest |F_n|
base = sys.argv[3]
for other in sys.argv[1:3]:
    worst = 0.0
    for case in sorted(glob.glob(base + "/*/out/history.csv")):
        name = case.split("/")[-3]
        hb = list(csv.DictReader(open(case)))
        ha = list(csv.DictReader(open(os.path.join(other, name, "out", "history.csv"))))
        assert len(ha) == len(hb), name
        scale = max(abs(float(r["F_n"])) for r in hb)
        worst = max([worst] + [abs(float(x[k]) - float(y[k])) / scale for x, y in zip(ha, hb) for k in ("F_s", "F_n")])
    print(f"Fig. 8 histories, {os.path.basename(other)} against the baseline: largest difference of F_s, F_n {worst:.1e} of F_n")
PY
python3 - "$work/fig8_condensed/sweep.csv" "$work/fig8_0/sweep.csv" <<'PY'
import csv, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
def num(v):
    try:
        return float(v)
    except ValueError:
        return None
worst = (0.0, "")
for k in a[0]:
    if k.startswith("wall") or num(a[0][k]) is None:
        continue
    scale = max(abs(num(y[k])) for y in b) or 1.0
    for x, y in zip(a, b):
        worst = max(worst, (abs(num(x[k]) - num(y[k])) / scale, k))
print(f"Fig. 8 sweep.csv, condensed against the baseline: largest difference {worst[0]:.1e} of a column's largest value" + (" (equal to the printed digits)" if worst[0] == 0 else f" ({worst[1]})"))
PY
rm -rf "$work"
