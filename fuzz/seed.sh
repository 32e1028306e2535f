#!/usr/bin/env bash
# Builds the seed corpora under fuzz/corpus/<target>/ (git-ignored; the fuzzers add to them).
set -euo pipefail
exec python3 "$(dirname "$0")/seed.py"
