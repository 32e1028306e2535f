#!/usr/bin/env bash
# Every check the project has: formatting, lints, all tests, docs, and the wasm32 build.
# This is the README's test command, and what CI runs (through .ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all --check

echo "== cargo clippy (all targets, -D warnings)"
cargo clippy --workspace --all-targets --locked -- -D warnings

echo "== cargo test"
cargo test --workspace --locked

echo "== cargo doc (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

echo "== wasm32-unknown-unknown build of the core, threads off"
cargo build -p phong --lib --no-default-features --target wasm32-unknown-unknown --locked

echo "== benches compile"
cargo bench --workspace --no-run --locked

echo "all checks passed"
