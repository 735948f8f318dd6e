#!/usr/bin/env bash
# Run the lint and the test suite (inside `. ./env.sh`). pytest's "no tests collected" (exit 5) is a
# failure here. Lint: ruff with the rule set of ruff.toml (pyflakes, import order, pycodestyle errors), and
# vulture for dead code.
set -uo pipefail
cd "$(dirname "$0")/.."
ruff check . || { echo "run_tests: lint failed (ruff check .; ruff check --fix . mends import order)" >&2; exit 1; }
# Dead code: a name nothing uses (scripts/dead_code_allowlist.py lists those only a library or asdict reads).
dead_code_paths=(pbd_grasp test scripts/dead_code_allowlist.py)
[ -d examples ] && dead_code_paths+=(examples)
vulture "${dead_code_paths[@]}" --min-confidence 60 --ignore-decorators "@pytest.fixture" \
  || { echo "run_tests: dead code (vulture): remove it, or list a name only a library uses in scripts/dead_code_allowlist.py" >&2; exit 1; }
python -m pytest test -ra --durations=25 "$@"
status=$?
if [ "$status" -eq 5 ]; then
  echo "run_tests: pytest collected no tests" >&2
  exit 1
fi
exit "$status"
