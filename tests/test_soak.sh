#!/usr/bin/env bash
# `make soak` (issue 9 §4; not part of CI or `make test`): tools/soak.py,
# 10,000 requests over random solvable scenes against a private uwmpd.
# Arguments go to soak.py, e.g. `make soak SOAK_ARGS="--requests 200"`.
set -euo pipefail
cd "$(dirname "$0")/.."
# In a private network namespace when the machine allows it (tools/netns.sh).
exec tools/netns.sh build/venv/bin/python tools/soak.py "$@"
