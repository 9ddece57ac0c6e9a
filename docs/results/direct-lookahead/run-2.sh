#!/usr/bin/env bash
# The direct look-ahead's second round (4aa69e5-ec271d6: keep simulated once a decision, grid2op's
# cascade and game over answered by ForecastGrid itself, candidates without building grid2op's
# actions, the shield's indicators in one pass): run.sh's three benches again, the same commands,
# written to experiments/direct-lookahead-2 (copied here to round-2/).  Run from the repository root.
set -euo pipefail
OUT=experiments/direct-lookahead-2 exec bash "$(dirname "$0")/run.sh"
