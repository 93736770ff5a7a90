#!/usr/bin/env bash
#SBATCH --job-name=toc-sweep
#SBATCH --output=logs/slurm/%x-%A_%a.out
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#
# One shard of a TOC Studio sweep, as one task of a Slurm job array. Array task K of N runs
#
#   $TOC_STUDIO $SWEEP_COMMAND $SWEEP_ARGS --shard K/N --out $SWEEP_OUT
#
# and must leave $SWEEP_OUT/shard-K-of-N.json. When all N are done, `toc-studio merge $SWEEP_OUT`
# writes what the same command without --shard would have written.
#
# Submit (from the repository root; the log dir must exist before the job starts):
#
#   mkdir -p logs/slurm
#   SWEEP_COMMAND=design SWEEP_ARGS='scenes/bedroom.ron --tasks shaving,feeding' \
#   SWEEP_OUT=$PWD/sweeps/bedroom sbatch --array=1-8 scripts/slurm/sweep.sbatch
#
# or let scripts/slurm/submit.sh do all of it, merge included.
#
# Environment (sbatch passes the submitting shell's environment to the job):
#   SWEEP_COMMAND  toc-studio command that takes --shard: design or train          (required)
#   SWEEP_ARGS     its arguments, without --shard and --out, parsed as shell words
#                  (quote paths with spaces as in a shell: "my scene.ron")          (default: none)
#   SWEEP_OUT      output directory of the sweep, shared by all shards              (required)
#   SWEEP_SHARDS   N, the number of shards; needed when only some array indices are
#                  (re)submitted, e.g. --array=3,7 of 8. Default: SLURM_ARRAY_TASK_COUNT,
#                  and then the array must be exactly 1-N
#   TOC_STUDIO     the toc-studio binary (default: target/release/toc-studio or
#                  target/debug/toc-studio under the submit directory, the newer one)
#   RAYON_NUM_THREADS  threads per shard (default: the CPUs Slurm gave the task)
#
# The array index is the 1-based shard number K: submit --array=1-N (not 0-based).
# CPUs per shard: `sbatch --cpus-per-task=C` (or submit.sh --cpus C) overrides the default 2.
# Exit code: that of toc-studio; 3 if toc-studio succeeded but wrote no shard file; 2 for a bad
# setup (missing variables, not an array task, bad index).
set -euo pipefail

die() { echo "sweep.sbatch: error: $*" >&2; exit 2; }

if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then
  awk '/^#SBATCH/ || NR == 1 { next } /^#/ { sub(/^# ?/, ""); if (seen || $0 != "") print; seen = 1; next } { exit }' "$0"
  exit 0
fi

[ -n "${SLURM_ARRAY_TASK_ID:-}" ] ||
  die "SLURM_ARRAY_TASK_ID is not set: run this as a Slurm array job (sbatch --array=1-N $0), or set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (or SWEEP_SHARDS) by hand"
[ -n "${SWEEP_COMMAND:-}" ] || die "SWEEP_COMMAND is not set (design or train)"
[ -n "${SWEEP_OUT:-}" ] || die "SWEEP_OUT is not set (the sweep's output directory)"

K=$SLURM_ARRAY_TASK_ID
[[ $K =~ ^[0-9]+$ ]] || die "SLURM_ARRAY_TASK_ID='$K' is not a number"
if [ -n "${SWEEP_SHARDS:-}" ]; then
  N=$SWEEP_SHARDS
  [[ $N =~ ^[0-9]+$ ]] && [ "$N" -ge 1 ] || die "SWEEP_SHARDS='$N' is not a positive number"
else
  N=${SLURM_ARRAY_TASK_COUNT:-}
  [[ $N =~ ^[0-9]+$ ]] && [ "$N" -ge 1 ] ||
    die "SLURM_ARRAY_TASK_COUNT is not set; set SWEEP_SHARDS to the number of shards"
  min=${SLURM_ARRAY_TASK_MIN:-1} max=${SLURM_ARRAY_TASK_MAX:-$N}
  if [ "$min" != 1 ] || [ "$max" != "$N" ]; then
    die "the array is $min-$max with $N tasks; submit --array=1-$N, or set SWEEP_SHARDS=N when submitting only some shards"
  fi
fi
[ "$K" -ge 1 ] && [ "$K" -le "$N" ] ||
  die "array index $K is outside 1..$N (array indices are the 1-based shard numbers: --array=1-$N)"

# Shell-word parsing of SWEEP_ARGS (submit.sh writes it with printf %q).
eval "ARGS=(${SWEEP_ARGS:-})"
for a in "${ARGS[@]}"; do
  case "$a" in
    --shard|--shard=*|--out|--out=*) die "SWEEP_ARGS must not contain $a: this script adds --shard and --out" ;;
  esac
done

cd "${SLURM_SUBMIT_DIR:-$PWD}"
if [ -z "${TOC_STUDIO:-}" ]; then
  for b in target/release/toc-studio target/debug/toc-studio; do
    if [ -x "$b" ] && { [ -z "${TOC_STUDIO:-}" ] || [ "$b" -nt "$TOC_STUDIO" ]; }; then TOC_STUDIO=$b; fi
  done
  [ -n "${TOC_STUDIO:-}" ] || die "no toc-studio binary in $PWD/target/{release,debug}; build it or set TOC_STUDIO"
fi
[ -x "$TOC_STUDIO" ] || die "TOC_STUDIO='$TOC_STUDIO' is not an executable file"

export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-2}}
mkdir -p "$SWEEP_OUT"
shard_file="$SWEEP_OUT/shard-$K-of-$N.json"

echo "sweep.sbatch: shard $K/$N of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname), $RAYON_NUM_THREADS threads, $(date -Is)"
cmd=("$TOC_STUDIO" "$SWEEP_COMMAND" "${ARGS[@]}" --shard "$K/$N" --out "$SWEEP_OUT")
echo "sweep.sbatch: running: ${cmd[*]@Q}"
start=$(date +%s.%N)
rc=0
"${cmd[@]}" || rc=$?
secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
if [ "$rc" -ne 0 ]; then
  echo "sweep.sbatch: shard $K/$N failed with exit code $rc after ${secs} s" >&2
  exit "$rc"
fi
if [ ! -s "$shard_file" ]; then
  echo "sweep.sbatch: error: toc-studio exited 0 but wrote no $shard_file" >&2
  exit 3
fi
echo "sweep.sbatch: shard $K/$N done in ${secs} s: $shard_file"
