#!/usr/bin/env bash
# `make soak` (issue 9 §4; not part of CI or `make test`).
# TODO(issue 9 §4): NOT IMPLEMENTED YET. What it must do:
#   - start build/bin/uwmpd with a per-pid channel prefix (as tests/test_faults_daemon.c);
#   - send 10,000 requests over random solvable scenes (tools/gen_scenes.py solvable ...),
#     a new scene every N requests;
#   - report crashes (target 0), replies lost (target 0), daemon RSS at start and end
#     (target flat), max plan_us against the deadline, and run every OK trajectory
#     through the independent collision check (fuzz/fuzz_check.h);
#   - put the figures in the README.
# The pieces exist: test_faults_daemon.c (daemon start/stop, request/reply bookkeeping),
# test_lcm_e2e.c (RSS from /proc), fuzz/fuzz_check.h (collision check).
echo "make soak: not implemented yet (see the TODO in tests/test_soak.sh)" >&2
exit 2
