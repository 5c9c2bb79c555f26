#!/bin/sh
# Set up, then run the whole test suite (pytest's exit code is passed through; 5 = no tests = failure).
set -e
cd "$(dirname "$0")/.."
sh scripts/setup.sh
exec .venv/bin/python -m pytest "$@"
