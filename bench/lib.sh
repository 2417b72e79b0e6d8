# Sourced by the bash bench scripts (bench/*.sh): the checkout's root, the
# plcr to run, the output folder, and a clear stop when something is missing.
#
#   . "$(dirname "$0")/lib.sh"
#   bench_init NAME DEFAULT_OUT "${1:-}"   # sets root, plcr, out (made); stops unless build/plcr exists
#   bench_require PATH WHY                 # stops (exit 2) naming PATH when it does not exist
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
plcr="$root/build/plcr"
bench_name=bench

bench_require() {
  [ -e "$1" ] || { echo "$bench_name: $1 is missing ($2)" >&2; exit 2; }
}

bench_init() {
  bench_name="bench/$1.sh"
  out="${3:-$2}"
  bench_require "$plcr" "build it first: scripts/bootstrap"
  mkdir -p "$out"
}
