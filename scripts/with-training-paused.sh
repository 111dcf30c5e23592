#!/usr/bin/env bash
# Runs a command with every `python -m training train` process on this machine paused (SIGSTOP), and resumes
# them afterwards whatever happens (SIGCONT in an EXIT trap). For benchmarks that need both cores while a
# training run holds one; the run itself loses only wall time.
# Usage: bash scripts/with-training-paused.sh CMD [ARGS...]
set -uo pipefail
PIDS=$(pgrep -f 'python -m training train' || true)
resume() { [ -n "$PIDS" ] && kill -CONT $PIDS 2>/dev/null; true; }
trap resume EXIT INT TERM
[ -n "$PIDS" ] && kill -STOP $PIDS && echo "with-training-paused: paused $(echo $PIDS | wc -w) training process(es)" >&2
"$@"
