#!/usr/bin/env bash
# The whole test suite, from a fresh clone: installs what the tests need,
# then runs the Rust tests (unit, integration, doc tests), the no_std link
# check, the no-panic link check, and pytest against the installed Python
# package.
#
#   bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
python=${PYTHON:-python3}

echo "== install: the Python package, its test extras and rotorpy"
"$python" -m pip install --quiet --disable-pip-version-check "maturin>=1.9,<2"
# The [rotorpy] extra for python/tests/test_rotorpy.py (skipped without it) and benches/python/rotorpy_compare.py.
"$python" -m pip install --quiet --disable-pip-version-check ".[test,rotorpy]"

echo "== cargo test (workspace)"
cargo test --workspace

echo "== no_std: a heap-free consumer with its own panic handler must link without std/alloc"
cargo build --quiet --release --manifest-path crates/safb-nostd-check/Cargo.toml
if rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then
    cargo build --quiet --release --manifest-path crates/safb-nostd-check/Cargo.toml --target thumbv7em-none-eabihf
    echo "built for thumbv7em-none-eabihf (Cortex-M4F)"
else
    echo "thumbv7em-none-eabihf not installed (rustup target add thumbv7em-none-eabihf): host check only"
fi

echo "== no panic: #[no_panic] on the f32/f64 control path (tick, command, adapt, step, actuate, sin_cos_f32), release build"
cargo run --quiet --release --manifest-path crates/safb-nopanic-check/Cargo.toml

echo "== pytest (against the installed package, from outside the source tree)"
cd "$(mktemp -d)"
"$python" -m pytest "$repo/python/tests"

echo "== rotorpy: safb's tracking law against rotorpy's SE3Control, short (benches/python/rotorpy_compare.py --short)"
"$python" "$repo/benches/python/rotorpy_compare.py" --short
