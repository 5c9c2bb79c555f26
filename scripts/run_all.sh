#!/bin/sh
# Set up, then run every shipped recipe into outputs/<recipe name>/.
set -e
cd "$(dirname "$0")/.."
sh scripts/setup.sh
.venv/bin/fabkit run --quiet recipes/*.yaml "$@"
echo "outputs written to $(pwd)/outputs/"
