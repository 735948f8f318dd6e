#!/usr/bin/env bash
# Run the lint and the test suite (inside `. ./env.sh`). pytest's "no tests collected" (exit 5) is a
# failure here. Lint: ruff with the rule set of ruff.toml (pyflakes, import order, pycodestyle errors).
set -uo pipefail
cd "$(dirname "$0")/.."
ruff check . || { echo "run_tests: lint failed (ruff check .; ruff check --fix . mends import order)" >&2; exit 1; }
python -m pytest test -ra "$@"
status=$?
if [ "$status" -eq 5 ]; then
  echo "run_tests: pytest collected no tests" >&2
  exit 1
fi
exit "$status"
