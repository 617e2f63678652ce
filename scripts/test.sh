#!/usr/bin/env bash
# The whole pickcell test suite: formatting, lints, and every test (unit, integration, doc)
# in release mode, as CI runs it (`.ci/run` calls this script and nothing else).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings

echo "== cargo test --release"
cargo test --release --all-targets
cargo test --release --doc
