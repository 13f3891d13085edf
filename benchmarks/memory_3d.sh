#!/usr/bin/env bash
# Peak memory and time of a 3D solve, MUMPS LU (the default) against the
# field split with GAMG (`-pc_type fieldsplit`), and `plan`'s estimate for
# the default (issue 22):
# a unit cube of Q2/Q1 hexahedra (configs/terzaghi_3d.toml's materials and
# load, two steps, rollers on x = 0 and z = 0, the other lateral faces free
# and drained), n elements per side, one rank.
#   bash benchmarks/memory_3d.sh [n ...]     (default: 6 10 14 18; needs
# /usr/bin/time, Debian package "time")
source "$(dirname "$0")/lib.sh"
sizes=${*:-6 10 14 18}
printf "%4s %9s %10s %14s %-12s %10s %8s %8s\n" n elements unknowns "estimate MiB" solver "peak MiB" "wall s" "Krylov"
for n in $sizes; do
  scene="$work/cube_$n.toml"
  h=$(python3 -c "print(1.0 / $n)")
  sed -e "s|^x = \[0.0, 0.1\]|x = [0.0, 1.0]|" -e "s|^z = \[0.0, 0.1\].*|z = [0.0, 1.0]|" -e "s|^h_min = 0.05|h_min = $h|" \
      -e "s|^steps = 20|steps = 2|" -e "/^probes/d" -e "/^\[verification\]/d" -e "/^reference/d" configs/terzaghi_3d.toml > "$scene"
  # the right and front faces free and drained (the cube is a quarter of a
  # laterally unconfined block), so the solve is a full 3D one
  python3 - "$scene" <<'PY'
import sys, re
p = sys.argv[1]; s = open(p).read()
for side in ("right", "front"):
    s = re.sub(r"(\[boundary\.%s\][^\n]*\n)solid = \"roller\"\nfluid = \"impermeable\"" % side, r'\1solid = "free"\nfluid = "drained"', s)
open(p, "w").write(s)
PY
  plan=$("$bin" plan "$scene")
  unknowns=$(echo "$plan" | awk '/^  total/ {print $2}')
  estimate=$(echo "$plan" | awk '/estimated memory/ {print $3}')
  for solver in lu fieldsplit; do
    opts=()
    [ "$solver" = fieldsplit ] && opts=(-pc_type fieldsplit)
    /usr/bin/time -f "%M %e" -o "$work/time_$n" env OPENBLAS_NUM_THREADS=1 "$bin" run "$scene" --out "$work/out_${n}_$solver" --force "${opts[@]}" >/dev/null 2>&1
    read -r kib wall < "$work/time_$n"
    krylov=$(awk -F, 'NR > 1 {s = s (s ? "+" : "") $5} END {print s}' "$work/out_${n}_$solver/history.csv")
    printf "%4s %9s %10s %14s %-12s %10.0f %8s %8s\n" "$n" $((n * n * n)) "$unknowns" "$estimate" "$solver" "$(python3 -c "print($kib / 1024)")" "$wall" "$krylov"
  done
done
