#!/usr/bin/env bash
# Submit a TOC Studio sweep as a Slurm job array (one array task per shard), then merge it.
#
#   scripts/slurm/submit.sh --shards N --out DIR [options] -- COMMAND ARGS...
#
#   scripts/slurm/submit.sh --shards 8 --out sweeps/bedroom --wait -- \
#       design scenes/bedroom.ron --tasks shaving,feeding
#
# COMMAND is a toc-studio command that takes --shard K/N (design, train); give its arguments
# without --shard and --out. The array's tasks write DIR/shard-K-of-N.json for K = 1..N.
#
# Options:
#   --shards N        number of shards = array tasks (required)
#   --out DIR         the sweep's directory, on a file system every node sees (required)
#   --wait            wait for the array to end (squeue every $SWEEP_POLL s, default 2), check
#                     every task's state and shard file, then run `toc-studio merge DIR` here.
#                     Without it a merge job is queued after the array (afterok) and the
#                     script returns at once
#   --no-merge        do not merge (with --wait: wait only)
#   --only K,K,...    submit only these shards (say, those that failed), still as K of N;
#                     the others' files must already be in DIR for the merge
#   --merge-out OUT   merge into OUT instead of DIR (toc-studio merge DIR --out OUT)
#   --cpus C          CPUs per shard (default: $SWEEP_CPUS or 2)
#   --logs LOGDIR     Slurm output files, one per shard (default: logs/slurm under the
#                     current directory): LOGDIR/toc-sweep-JOBID_K.out
#   --job-name NAME   Slurm job name (default toc-sweep)
#   --sbatch ARG      pass ARG to sbatch, e.g. --sbatch --partition=short --sbatch --time=2:00:00
#                     (repeatable)
#   -h, --help        this text
#
# The binary: $TOC_STUDIO, else the newer of target/release/toc-studio and
# target/debug/toc-studio in the repository. Relative paths in ARGS are taken from the current
# directory, where the jobs run too.
#
# Prints the array's job id on stdout, and nothing else there (messages and merge output go to
# stderr). Exit code: 0 when the sweep (and the merge, if run) succeeded; the array's or the
# merge's exit code otherwise (1 if a shard file is missing); 2 for bad usage.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
say() { echo "submit: $*" >&2; }
die() { echo "submit: error: $*" >&2; exit 2; }
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

shards="" only="" out="" wait=0 merge=1 merge_out="" cpus=${SWEEP_CPUS:-2} logs="" job_name=toc-sweep
sbatch_extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) [ $# -ge 2 ] || die "--shards needs a value"; shards=$2; shift 2 ;;
    --shards=*) shards=${1#*=}; shift ;;
    --only) [ $# -ge 2 ] || die "--only needs a value"; only=$2; shift 2 ;;
    --only=*) only=${1#*=}; shift ;;
    --out) [ $# -ge 2 ] || die "--out needs a value"; out=$2; shift 2 ;;
    --out=*) out=${1#*=}; shift ;;
    --wait) wait=1; shift ;;
    --no-merge) merge=0; shift ;;
    --merge-out) [ $# -ge 2 ] || die "--merge-out needs a value"; merge_out=$2; shift 2 ;;
    --merge-out=*) merge_out=${1#*=}; shift ;;
    --cpus) [ $# -ge 2 ] || die "--cpus needs a value"; cpus=$2; shift 2 ;;
    --cpus=*) cpus=${1#*=}; shift ;;
    --logs) [ $# -ge 2 ] || die "--logs needs a value"; logs=$2; shift 2 ;;
    --logs=*) logs=${1#*=}; shift ;;
    --job-name) [ $# -ge 2 ] || die "--job-name needs a value"; job_name=$2; shift 2 ;;
    --job-name=*) job_name=${1#*=}; shift ;;
    --sbatch) [ $# -ge 2 ] || die "--sbatch needs a value"; sbatch_extra+=("$2"); shift 2 ;;
    --sbatch=*) sbatch_extra+=("${1#*=}"); shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) die "unknown option '$1' (the toc-studio command goes after --; see --help)" ;;
  esac
done
[ -n "$shards" ] || die "--shards N is required (see --help)"
[[ $shards =~ ^[0-9]+$ ]] && [ "$shards" -ge 1 ] || die "--shards must be a positive number, not '$shards'"
[ -n "$out" ] || die "--out DIR is required (see --help)"
array="1-$shards"
if [ -n "$only" ]; then
  IFS=, read -r -a only_list <<<"$only"
  [ ${#only_list[@]} -ge 1 ] || die "--only needs shard numbers, e.g. --only 3,7"
  for k in "${only_list[@]}"; do
    [[ $k =~ ^[0-9]+$ ]] && [ "$k" -ge 1 ] && [ "$k" -le "$shards" ] || die "--only: '$k' is not a shard number in 1..$shards"
  done
  array=$only
fi
[[ $cpus =~ ^[0-9]+$ ]] && [ "$cpus" -ge 1 ] || die "--cpus must be a positive number, not '$cpus'"
[ $# -ge 1 ] || die "no toc-studio command after -- (e.g. -- design scenes/bedroom.ron --tasks shaving)"
command=$1; shift
case "$command" in
  design|train) ;;
  -*) die "expected a toc-studio command after --, got '$command'" ;;
  *) say "warning: '$command' is not a command known to take --shard (design, train); trying anyway" ;;
esac
for a in "$@"; do
  case "$a" in
    --shard|--shard=*|--out|--out=*) die "leave $a out of the command: submit.sh adds --shard K/N and --out DIR" ;;
  esac
done
command -v sbatch >/dev/null || die "sbatch not found: is this a Slurm login node? (locally: scripts/slurm/local-slurm.sh start)"

if [ -z "${TOC_STUDIO:-}" ]; then
  for b in "$repo/target/release/toc-studio" "$repo/target/debug/toc-studio"; do
    if [ -x "$b" ] && { [ -z "${TOC_STUDIO:-}" ] || [ "$b" -nt "$TOC_STUDIO" ]; }; then TOC_STUDIO=$b; fi
  done
  [ -n "${TOC_STUDIO:-}" ] || die "no toc-studio binary in $repo/target/{release,debug}: build it (cargo build --release) or set TOC_STUDIO"
fi
[ -x "$TOC_STUDIO" ] || die "TOC_STUDIO='$TOC_STUDIO' is not an executable file"
TOC_STUDIO=$(cd "$(dirname "$TOC_STUDIO")" && pwd)/$(basename "$TOC_STUDIO")

mkdir -p "$out"
out=$(cd "$out" && pwd)
logs=${logs:-$PWD/logs/slurm}
mkdir -p "$logs"
logs=$(cd "$logs" && pwd)
if [ -n "$merge_out" ]; then
  mkdir -p "$(dirname "$merge_out")"
  merge_out=$(cd "$(dirname "$merge_out")" && pwd)/$(basename "$merge_out")
fi
stale=("$out"/shard-*-of-*.json)
if [ -e "${stale[0]}" ] && [ -z "$only" ]; then
  say "warning: $out already holds ${#stale[@]} shard file(s); shards of this run overwrite theirs, merge checks that they agree"
fi

export TOC_STUDIO SWEEP_COMMAND=$command SWEEP_OUT=$out SWEEP_SHARDS=$shards
SWEEP_ARGS=""
[ $# -eq 0 ] || SWEEP_ARGS=$(printf '%q ' "$@")
export SWEEP_ARGS

sbatch_args=(--parsable --export=ALL --array="$array" --job-name="$job_name"
             --cpus-per-task="$cpus" --output="$logs/%x-%A_%a.out" "${sbatch_extra[@]}")
merge_cmd=("$TOC_STUDIO" merge "$out")
[ -z "$merge_out" ] || merge_cmd+=(--out "$merge_out")

say "shards ${only:-1-$shards} of $shards: toc-studio $command $* -> $out (logs: $logs)"
if [ "$wait" = 0 ]; then
  jobid=$(sbatch "${sbatch_args[@]}" "$here/sweep.sbatch")
  jobid=${jobid%%;*}
  echo "$jobid"
  say "submitted job array $jobid (array $array); watch it with: squeue -j $jobid"
  if [ "$merge" = 1 ]; then
    mjob=$(sbatch --parsable --export=ALL --job-name="$job_name-merge" --dependency="afterok:$jobid" \
                  --ntasks=1 --cpus-per-task=1 --output="$logs/%x-%j.out" "${sbatch_extra[@]}" \
                  --wrap="$(printf '%q ' "${merge_cmd[@]}")")
    mjob=${mjob%%;*}
    say "queued merge job $mjob after it (afterok): ${merge_cmd[*]}; log: $logs/$job_name-merge-$mjob.out"
  else
    say "merge when it is done: ${merge_cmd[*]}"
  fi
  exit 0
fi

# --wait. sbatch --wait would do, but it looks at the job only after 2, 10, 42, 74, ... s, so a
# sweep that ends at 11 s returns at 42 s. Ask squeue every $SWEEP_POLL seconds instead (default 2),
# then read each task's state and exit code from scontrol (or sacct where accounting runs).
poll=${SWEEP_POLL:-2}
t0=$(now)
jobid=$(sbatch "${sbatch_args[@]}" "$here/sweep.sbatch")
jobid=${jobid%%;*}
echo "$jobid"
say "submitted job array $jobid (array $array); waiting for it (Ctrl-C stops waiting, not the jobs)"
trap 'say "stopped waiting; the array runs on: squeue -j $jobid, scancel $jobid"; exit 130' INT TERM
errf=$(mktemp)
trap 'rm -f "$errf"' EXIT
fails=0
while :; do
  if left=$(squeue -h -j "$jobid" -o '%i' 2>"$errf"); then
    [ -n "$left" ] || break
    fails=0
  elif grep -qi 'invalid job id' "$errf"; then
    break                       # already gone from the controller's memory: ended
  else
    fails=$((fails + 1))
    [ "$fails" -lt 60 ] || { cat "$errf" >&2; say "squeue keeps failing; the array may still run: squeue -j $jobid"; exit 1; }
  fi
  sleep "$poll"
done
# Task states: "K STATE EXITCODE" per task.
states=$(scontrol -o show job "$jobid" 2>/dev/null |
         sed -n 's/.*ArrayTaskId=\([0-9]*\) .*JobState=\([A-Z_]*\) .*ExitCode=\([0-9:]*\).*/\1 \2 \3/p' || true)
if [ -z "$states" ]; then
  states=$(sacct -n -X -P -j "$jobid" -o JobID,State,ExitCode 2>/dev/null |
           sed -n 's/^[0-9]*_\([0-9]*\)|\([A-Z_]*\)[^|]*|\([0-9:]*\)$/\1 \2 \3/p' || true)
fi
[ -n "$states" ] || say "warning: no task states from scontrol or sacct; judging by the shard files alone"
failed=() rc=0
while read -r k st code; do
  [ -n "${k:-}" ] || continue
  if [ "$st" != COMPLETED ]; then
    failed+=("$k")
    say "shard $k: $st, exit code ${code%%:*}"
    [ "${code%%:*}" -gt "$rc" ] 2>/dev/null && rc=${code%%:*}
  fi
done <<<"$states"
missing=()
for ((k = 1; k <= shards; k++)); do
  if [ ! -s "$out/shard-$k-of-$shards.json" ] || [[ " ${failed[*]} " == *" $k "* ]]; then missing+=("$k"); fi
done
if [ ${#missing[@]} -gt 0 ]; then
  say "the array ended after $(since "$t0") s; shards failed or missing: ${missing[*]}"
  for k in "${missing[@]}"; do
    log="$logs/$job_name-${jobid}_$k.out"
    if [ -e "$log" ]; then
      say "log of shard $k: $log"
      tail -n 10 "$log" | sed 's/^/    /' >&2
    fi
  done
  say "rerun only those: add --only $(IFS=,; echo "${missing[*]}") to the same submit.sh command"
  [ "$rc" -gt 0 ] && exit "$rc"
  exit 1
fi
say "sweep took $(since "$t0") s ($shards shards in $out)"
if [ "$merge" = 1 ]; then
  t1=$(now)
  say "merging: ${merge_cmd[*]}"
  rc=0
  "${merge_cmd[@]}" >&2 || rc=$?
  [ "$rc" -eq 0 ] || { say "merge failed with exit code $rc"; exit "$rc"; }
  say "merge took $(since "$t1") s; results in ${merge_out:-$out}"
fi
