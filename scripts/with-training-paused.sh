#!/usr/bin/env bash
# Runs a command with every `python -m training train` process on this machine paused (SIGSTOP), and resumes
# them afterwards whatever happens (SIGCONT in an EXIT trap). For benchmarks that need both cores while a
# training run holds one; the run itself loses only wall time.
# TDCN_NO_TRAINING_PAUSE=1 (or the file /tmp/tdcn-no-training-pause) turns the pause off: the command then runs
# beside the training runs, and the script says so on stderr (figures measured so share the CPU with them).
# Usage: bash scripts/with-training-paused.sh CMD [ARGS...]
set -uo pipefail
if [ -n "${TDCN_NO_TRAINING_PAUSE:-}" ] || [ -e /tmp/tdcn-no-training-pause ]; then
  echo "with-training-paused: pausing is switched off (training runs have priority now): this command shares the CPU with them" >&2
  exec "$@"
fi
PIDS=$(pgrep -f 'python -m training train' || true)
resume() { [ -n "$PIDS" ] && kill -CONT $PIDS 2>/dev/null; true; }
trap resume EXIT INT TERM
[ -n "$PIDS" ] && kill -STOP $PIDS && echo "with-training-paused: paused $(echo $PIDS | wc -w) training process(es)" >&2
"$@"
