#!/usr/bin/env bash
# End-to-end test of sweeps on Slurm, on this machine: a sharded sweep through a local one-node
# Slurm cluster, merged, must give byte for byte the files of the same command run once.
#
#   scripts/slurm/test-sweep.sh
#   SWEEP_ARGS='--budget 200' scripts/slurm/test-sweep.sh        # smaller problem
#
# Steps, each timed: start Slurm (scripts/slurm/local-slurm.sh start: installs slurm-wlm and munge
# if missing; skipped when a usable Slurm already answers), submit the array and wait
# (submit.sh --wait), merge (toc-studio merge), the single run without --shard; then compare
# every file of the merged and the single output (cmp), and stop the daemons this test started.
# It builds nothing.
#
# Environment:
#   TOC_STUDIO          the binary                     (default target/debug/toc-studio)
#   TEST_SWEEP_COMMAND  command and arguments           (default: design scenes/bed_away_from_wall.ron --tasks shaving)
#   SWEEP_ARGS          more arguments, e.g. small-budget flags, appended to it   (default: none)
#   TEST_SWEEP_SHARDS   number of shards                (default 4)
#   TEST_SWEEP_CPUS     CPUs per shard                  (default 1)
#   TEST_SWEEP_WORK     work dir                        (default: a new dir under /tmp)
#   TEST_SWEEP_KEEP=1   keep the work dir after a pass  (it is always kept after a failure)
#
# Exit code: 0 when every file matches; 1 on any difference or failed step; 2 for bad setup.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
say() { echo "test-sweep: $*" >&2; }
die() { echo "test-sweep: error: $*" >&2; exit "${2:-1}"; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then
  awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0
fi
[ $# -eq 0 ] || die "no arguments expected (configure with environment variables; see --help)" 2

cd "$repo"
bin=${TOC_STUDIO:-target/debug/toc-studio}
[ -x "$bin" ] || die "no toc-studio binary at '$bin' (build it, or set TOC_STUDIO); this test builds nothing" 2
TOC_STUDIO=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
export TOC_STUDIO

read -r -a base <<<"${TEST_SWEEP_COMMAND:-design scenes/bed_away_from_wall.ron --tasks shaving}"
eval "extra=(${SWEEP_ARGS:-})"
args=("${base[@]:1}" "${extra[@]}")
command=${base[0]:-}
[ -n "$command" ] || die "TEST_SWEEP_COMMAND is empty" 2
shards=${TEST_SWEEP_SHARDS:-4}
cpus=${TEST_SWEEP_CPUS:-1}

work=${TEST_SWEEP_WORK:-$(mktemp -d /tmp/toc-sweep-test.XXXXXX)}
mkdir -p "$work"
[ -z "$(ls -A "$work")" ] || die "work dir $work is not empty" 2
# train writes one model file; design a directory of files.
single_out=$work/single merged_out=$work/merged
if [ "$command" = train ]; then single_out=$work/single/model.json merged_out=$work/merged/model.json; fi

started=0 passed=0
cleanup() {
  local rc=$?
  if [ "$started" = 1 ]; then
    "$here/local-slurm.sh" stop || { say "stopping Slurm failed"; rc=1; }
  fi
  if [ "$passed" = 1 ] && [ "${TEST_SWEEP_KEEP:-0}" != 1 ]; then rm -rf "$work"; else say "work dir kept: $work"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

t_all=$(now)
say "binary $TOC_STUDIO; $shards shards of: $command ${args[*]}"

# 1. Slurm
t=$(now)
if "$here/local-slurm.sh" status --quiet 2>/dev/null; then
  say "Slurm is already up: using it (and leaving it running)"
else
  started=1
  "$here/local-slurm.sh" start
fi
time_slurm=$(since "$t")

# 2+3. sweep and merge (submit.sh reports the time of each)
say "sweep: $shards shards, $cpus CPU(s) each"
rc=0
"$here/submit.sh" --shards "$shards" --cpus "$cpus" --out "$work/shards" --merge-out "$merged_out" \
  --logs "$work/logs" --job-name toc-sweep-test --wait -- "$command" "${args[@]}" \
  >"$work/jobid" 2> >(tee "$work/submit.log" >&2) || rc=$?
wait   # for tee
[ "$rc" -eq 0 ] || die "submit.sh failed (exit $rc); shard logs in $work/logs"
time_sweep=$(sed -n 's/^submit: sweep took \([0-9.]*\) s.*/\1/p' "$work/submit.log")
time_merge=$(sed -n 's/^submit: merge took \([0-9.]*\) s.*/\1/p' "$work/submit.log")
for ((k = 1; k <= shards; k++)); do
  [ -s "$work/shards/shard-$k-of-$shards.json" ] || die "missing $work/shards/shard-$k-of-$shards.json"
done

# 4. the same command once, without --shard
say "single run: $command ${args[*]} --out $single_out"
t=$(now)
rc=0
"$TOC_STUDIO" "$command" "${args[@]}" --out "$single_out" >"$work/single.log" 2>&1 || rc=$?
time_single=$(since "$t")
[ "$rc" -eq 0 ] || { tail -n 20 "$work/single.log" >&2; die "the single run failed (exit $rc); log $work/single.log"; }

# 5. compare every file
(cd "$work/merged" && find . -type f | sed 's|^\./||' | sort) >"$work/files.merged"
(cd "$work/single" && find . -type f | sed 's|^\./||' | sort) >"$work/files.single"
bad=0
if ! diff "$work/files.single" "$work/files.merged" >"$work/files.diff"; then
  say "the merged and the single output do not hold the same files (< single only, > merged only):"
  sed 's/^/    /' "$work/files.diff" >&2
  bad=1
fi
n=0
while IFS= read -r f; do
  [ -f "$work/merged/$f" ] || continue
  n=$((n + 1))
  if ! cmp -s "$work/single/$f" "$work/merged/$f"; then
    say "DIFFERS: $f ($(cmp "$work/single/$f" "$work/merged/$f" 2>&1 | head -n1))"
    bad=1
  fi
done <"$work/files.single"
[ "$n" -gt 0 ] || { say "the single run wrote no file to compare"; bad=1; }

printf '\ntest-sweep: wall times (s)\n' >&2
printf '  %-28s %8s\n' "slurm install+start" "$time_slurm" \
  "sweep ($shards shards, submit+wait)" "${time_sweep:-?}" "merge" "${time_merge:-?}" \
  "single run" "$time_single" "total" "$(since "$t_all")" >&2
if [ "$bad" = 0 ]; then
  passed=1
  say "PASS: $n file(s) identical between the merged $shards-shard sweep and the single run"
else
  die "FAIL: the merged sweep differs from the single run (outputs in $work)"
fi
