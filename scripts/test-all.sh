#!/usr/bin/env bash
# `npm test`: every test suite of the project, in one command.
#   1. the Python environment (.venv) and the registry clips (.cache/data), made when missing;
#   2. static checks: the TypeScript type check of src/, web/, scripts/, tools/ and tests/ (tsconfig.json), the library
#      alone without DOM types (tsconfig.build.json), and the Python lint (ruff, ruff.toml);
#   3. TypeScript unit and parity tests (Vitest, Node);
#   4. Python tests of the training package (pytest);
#   5. browser end-to-end tests of the page (Vitest + playwright-core + Debian chromium).
# Every suite runs even when an earlier one fails; the exit code is non-zero when any failed.
set -uo pipefail
cd "$(dirname "$0")/.."
export OMP_WAIT_POLICY=PASSIVE

bash scripts/setup-python.sh || exit 1
# the tests need only the registry clips; the mirror (Bandai Namco, CMU 131: ../shared/data or GitHub) is for
# training, and tests that use it read ../shared/data directly where it exists
.venv/bin/python -m training fetch --no-mirror || exit 1

failed=()
npx tsc -p tsconfig.json --noEmit || failed+=("typecheck")
npx tsc -p tsconfig.build.json --noEmit || failed+=("typecheck-library")
.venv/bin/ruff check || failed+=("lint")
npx vitest run || failed+=("typescript")
.venv/bin/python -m pytest tests/python -q -p no:cacheprovider || failed+=("python")
npm run --silent test:e2e || failed+=("browser")

if [ ${#failed[@]} -ne 0 ]; then
  echo "test suites failed: ${failed[*]}"
  exit 1
fi
echo "all test suites passed (typecheck, lint, typescript, python, browser)"
