#!/usr/bin/env bash
# The cross-validation of the steady solver against the transient one at
# R/60 (VERIFICATION.md, "Against the transient solver on the same mesh"):
# for V_s = 0.05, 0.7 and 10 mm/s at u_n = 3 mm, the steady state (plain
# Galerkin, the transient's discretization) and the transient solver
# started from it (run --initial) sliding on 20 mm at 0.25 mm per step with
# BDF2; with COLD=1 also the 0.7 mm/s transient from rest over 80 mm
# (about 6 minutes). Prints the 5 mm windowed means against the steady values.
BENCH_OUT=${CROSSVAL_OUT:-${BENCH_OUT:-}}
source "$(dirname "$0")/lib.sh"
mkdir -p "$work"
python3 - "$work" <<'PY'
import re, sys
work = sys.argv[1]
st = open("configs/slide_steady.toml").read()
tr = open("configs/slide.toml").read()
def ed(s, a, b):
    assert a in s, a
    return s.replace(a, b, 1)
for V, name in [(5e-5, "v0p05"), (7e-4, "v0p7"), (1e-2, "v10")]:
    dist, n = 0.02, 80
    T = dist / V
    s = ed(st, "h_min = 1.0e-3", "h_min = 5.0e-4")
    s = ed(s, "fine_x = [-0.015, 0.03]", "fine_x = [-0.035, 0.03]")
    s = re.sub(r"(?m)^velocity = .*$", f'velocity = {V}\nstabilization = "none"', s)
    open(f"{work}/steady_{name}.toml", "w").write(s)
    t = ed(tr, "h_min = 1.0e-3", "h_min = 5.0e-4")
    t = ed(t, "fine_x = [-0.045, 0.012]", "fine_x = [-0.035, 0.03]")
    t = ed(t, "depth = [[0.0, 0.0], [0.3, 3.0e-3], [1.0e6, 3.0e-3]]", "depth = [[0.0, 3.0e-3], [1.0e6, 3.0e-3]]")
    t = ed(t, "shear = [[0.0, 0.0], [0.3, 0.0], [43.157, 0.03]]", f"shear = [[0.0, 0.0], [{T:.6f}, {dist}]]")
    t = re.sub(r"\[\[time.stage\]\][^\[]*\[\[time.stage\]\][^\[]*", f"[[time.stage]]\nuntil = {T:.6f}\nsteps = {n}\n\n", t)
    # the steady solve's inflow side (its epsilon_v = 0 condition): the same unknowns
    t = ed(t, '[boundary.left]\nsolid = "free"\nfluid = "drained"', '[boundary.left]\nsolid = "free"\nfluid = "impermeable"')
    t = ed(t, "[output]\nevery = 10", '[solver]\noptions = "-ts_type bdf -ts_bdf_order 2"\n\n[output]\nevery = 1000')
    open(f"{work}/from_steady_{name}.toml", "w").write(t)
# from rest at 0.7 mm/s: indentation, then 80 mm in 320 steps
t = ed(tr, "h_min = 1.0e-3", "h_min = 5.0e-4")
t = ed(t, "fine_x = [-0.045, 0.012]", "fine_x = [-0.095, 0.012]")
t = ed(t, "shear = [[0.0, 0.0], [0.3, 0.0], [43.157, 0.03]]", "shear = [[0.0, 0.0], [0.3, 0.0], [114.585714, 0.08]]")
t = ed(t, "until = 43.157\nsteps = 60", "until = 114.585714\nsteps = 320")
t = ed(t, "[output]\nevery = 10", '[solver]\noptions = "-ts_type bdf -ts_bdf_order 2"\n\n[output]\nevery = 1000')
open(f"{work}/from_rest_v0p7.toml", "w").write(t)
PY
report() { # steady_dir transient_dir
  python3 - "$1" "$2" <<'PY'
import csv, json, sys
s = json.load(open(sys.argv[1] + "/run.json"))["steady_state"]
h = list(csv.DictReader(open(sys.argv[2] + "/history.csv")))[1:]
end = float(h[-1]["u_s"])
print(f"V_s = {s['velocity'] * 1e3:g} mm/s, steady: F_s {s['F_s']:.5f}, F_n {s['F_n']:.4f}, a_left {s['a_left'] * 1e3:.4f}, a_right {s['a_right'] * 1e3:.4f} mm")
for lo in [end - 0.01, end - 0.005]:
    w = [r for r in h if lo < float(r["u_s"]) <= lo + 0.005 + 1e-12]
    m = {k: sum(float(r[k]) for r in w) / len(w) for k in ["F_s", "F_n", "a_left", "a_right"]}
    print(f"  transient {lo * 1e3:.0f}-{(lo + 0.005) * 1e3:.0f} mm: " + ", ".join(f"{k} {m[k] / s[k] - 1:+.2%}" for k in m))
PY
}
for v in v0p05 v0p7 v10; do
  run_case 1 "$work/steady_$v.toml" "$work/steady_$v" --quiet
  run_case 1 "$work/from_steady_$v.toml" "$work/from_steady_$v" --initial "$work/steady_$v" --quiet
  report "$work/steady_$v" "$work/from_steady_$v"
done
if [ "${COLD:-0}" = 1 ]; then
  run_case 1 "$work/from_rest_v0p7.toml" "$work/from_rest_v0p7" --quiet
  echo "from rest:"; report "$work/steady_v0p7" "$work/from_rest_v0p7"
fi
