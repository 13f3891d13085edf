# Sourced by the benchmark scripts: the release binary ($bin) built from
# this checkout, a scratch folder ($work, or the folder named by the
# script's *_OUT variable), and one way to launch a run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/env.sh
cargo build --release --quiet
bin=${CARGO_TARGET_DIR:-$PWD/target}/release/porocontact
work=${BENCH_OUT:-$(mktemp -d)}
mkdir -p "$work"

# run_case RANKS SCENE OUT [OPTIONS...]: one run on RANKS ranks, quiet,
# with single-threaded BLAS (two runs on two cores must not oversubscribe).
run_case() {
  local ranks=$1 scene=$2 out=$3; shift 3
  local launch=()
  [ "$ranks" -gt 1 ] && launch=(mpirun -n "$ranks")
  OPENBLAS_NUM_THREADS=1 "${launch[@]}" "$bin" run "$scene" --out "$out" --force "$@" >/dev/null 2>&1
}
