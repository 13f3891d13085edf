#!/usr/bin/env bash
# Peak memory of a 3D direct solve against `plan`'s estimate (issue 22):
# a unit cube of Q2/Q1 hexahedra (configs/terzaghi_3d.toml's materials and
# load, two steps, rollers on x = 0 and z = 0, the other lateral faces free
# and drained), n elements per side, one rank, MUMPS LU.
#   bash benchmarks/memory_3d.sh [n ...]     (default: 6 10 14 18; needs
# /usr/bin/time, Debian package "time")
source "$(dirname "$0")/lib.sh"
sizes=${*:-6 10 14 18}
printf "%4s %9s %10s %14s %12s %8s\n" n elements unknowns "estimate MiB" "peak MiB" "wall s"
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
  /usr/bin/time -f "%M %e" -o "$work/time_$n" env OPENBLAS_NUM_THREADS=1 "$bin" run "$scene" --out "$work/out_$n" --force >/dev/null 2>&1
  read -r kib wall < "$work/time_$n"
  printf "%4s %9s %10s %14s %12.0f %8s\n" "$n" $((n * n * n)) "$unknowns" "$estimate" "$(python3 -c "print($kib / 1024)")" "$wall"
done
