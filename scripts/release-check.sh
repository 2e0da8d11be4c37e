#!/usr/bin/env bash
# Release check: build what `pip install safb` and `cargo add safb-core` would
# get, and prove it works and carries what it must (and nothing it must not).
#
#   1. the license texts: at the root, and identical copies in crates/safb-core/
#      (cargo packages only files inside the crate's directory);
#   2. `maturin sdist` and the abi3 wheel (`maturin build --release`);
#      `twine check --strict` on both;
#   3. the sdist installed (built from source, PEP 517) into one fresh venv,
#      the wheel into another; in each, `safb reproduce` and a short pytest
#      subset, run from outside the tree;
#   4. `cargo package -p safb-core` (verified: the packaged crate is built);
#   5. each artifact's file list, printed, and checked: license texts present,
#      no tests, benches or build outputs in the wheel, no build outputs in the
#      sdist or the crate, no repository URL in the metadata.
#
#   bash scripts/release-check.sh        # exits non-zero at the first failure
#
# Set CARGO_TARGET_DIR to reuse compiled dependencies (default: ./target, also
# for the build from the sdist). Needs network access to PyPI (numpy, pytest,
# maturin for the isolated sdist build, twine) unless pip's cache has them.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
python=${PYTHON:-python3}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$repo/target}
export CARGO_TERM_COLOR=never PIP_DISABLE_PIP_VERSION_CHECK=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
dist=$work/dist
start=$SECONDS

fail() {
    echo "release-check: FAIL: $*" >&2
    exit 1
}
step() { echo "== [$((SECONDS - start))s] $*"; }

version=$(cargo metadata --no-deps --format-version 1 --offline | "$python" -c 'import json, sys; print(next(p["version"] for p in json.load(sys.stdin)["packages"] if p["name"] == "safb-core"))')
licenses=(LICENSE-MIT LICENSE-APACHE)

step "license texts (version $version)"
for f in "${licenses[@]}"; do
    [ -s "$f" ] || fail "$f is missing at the root"
    for crate in safb-core safb-fpu-sqrt; do
        cmp -s "$f" "crates/$crate/$f" || fail "crates/$crate/$f is missing or differs from $f: cp $f crates/$crate/"
    done
done

# maturin and twine in a venv of their own, kept under the target dir between
# runs: the caller's Python environment is left alone.
step "tools: maturin, twine (in $CARGO_TARGET_DIR/release-check-tools)"
tools=$CARGO_TARGET_DIR/release-check-tools
[ -x "$tools/bin/python" ] || "$python" -m venv "$tools"
"$tools/bin/python" -m pip install --quiet "maturin>=1.9.3,<2" "twine>=6.1"

step "build: sdist and abi3 wheel"
"$tools/bin/maturin" sdist --out "$dist" 2>&1 | tail -n 1
"$tools/bin/maturin" build --release --out "$dist" 2>&1 | tail -n 1
sdist=$(ls "$dist"/safb-"$version".tar.gz) || fail "no sdist safb-$version.tar.gz"
wheel=$(ls "$dist"/safb-"$version"-*abi3*.whl) || fail "no abi3 wheel safb-$version-*abi3*.whl"
ls -l "$sdist" "$wheel"

step "twine check --strict"
"$tools/bin/twine" check --strict "$sdist" "$wheel"

step "contents: sdist ($(basename "$sdist"))"
tar -tzf "$sdist" | sed "s|^safb-$version/||" | sort >"$work/sdist.txt"
cat "$work/sdist.txt"
for f in "${licenses[@]}" "crates/safb-core/${licenses[0]}" "crates/safb-core/${licenses[1]}"; do
    grep -qx "$f" "$work/sdist.txt" || fail "sdist lacks $f"
done
! grep -E '(^|/)target/|\.(so|pyd|dylib|dll|whl)$|(^|/)__pycache__/' "$work/sdist.txt" || fail "sdist ships build outputs (above)"
tar -xzf "$sdist" -C "$work" "safb-$version/PKG-INFO"
! grep -i 'github.com/safb' "$work/safb-$version/PKG-INFO" || fail "sdist metadata names a repository this project does not have"

step "contents: wheel ($(basename "$wheel"))"
"$python" -m zipfile -l "$wheel" | tail -n +2 | awk '{print $1}' | sort >"$work/wheel.txt"
cat "$work/wheel.txt"
for f in "${licenses[@]}"; do
    grep -qx "safb-$version.dist-info/licenses/$f" "$work/wheel.txt" || fail "wheel lacks safb-$version.dist-info/licenses/$f"
done
[ "$(grep -c '^safb/_safb\.abi3\.so$' "$work/wheel.txt")" = 1 ] || fail "wheel lacks safb/_safb.abi3.so (abi3)"
! grep -E '(^|/)(tests?|benches|target|python)/|conftest\.py$|(^|/)test_[^/]*\.py$|\.(rs|c|h|pyc)$|Cargo\.(toml|lock)$' "$work/wheel.txt" || fail "wheel ships tests, benches, sources or build outputs (above)"
metadata=$("$python" -c 'import sys, zipfile; z = zipfile.ZipFile(sys.argv[1]); print(z.read(sys.argv[2]).decode())' "$wheel" "safb-$version.dist-info/METADATA")
grep -qx 'License-Expression: MIT OR Apache-2.0' <<<"$metadata" || fail "wheel METADATA lacks License-Expression: MIT OR Apache-2.0"
for f in "${licenses[@]}"; do grep -qx "License-File: $f" <<<"$metadata" || fail "wheel METADATA lacks License-File: $f"; done
! grep -i 'github.com/safb' <<<"$metadata" || fail "wheel metadata names a repository this project does not have"

# Both installs run from outside the tree, so `import safb` is the installed one.
smoke() { # venv label
    local venv=$1 label=$2 out
    out=$(mktemp -d "$work/reproduce-$label.XXXX")
    (
        cd "$work"
        "$venv/bin/safb" --version
        "$venv/bin/safb" reproduce --out "$out" >"$out.log" || { cat "$out.log"; fail "$label: safb reproduce"; }
        tail -n 3 "$out.log"
        [ "$(ls "$out"/fig*.csv | wc -l)" = 9 ] && [ -s "$out/summary.md" ] || fail "$label: safb reproduce wrote $(ls "$out" | tr '\n' ' ')"
        "$venv/bin/python" -m pytest -q -p no:cacheprovider \
            "$repo/python/tests/test_version.py" "$repo/python/tests/test_readme_example.py" "$repo/python/tests/test_errors.py" ||
            fail "$label: pytest"
    )
}

step "fresh venv: pip install the sdist (builds from source)"
# Cargo hashes path packages by their path relative to the workspace root and
# the sdist's files are dated 2006, so with a warm target dir the build from the
# unpacked sdist would take the tree's artifacts as fresh and compile nothing.
# Dropping the two crates' release artifacts makes it compile the sdist's own
# sources (the dependencies stay compiled).
cargo clean --quiet --release -p safb-core -p safb-py
"$python" -m venv "$work/venv-sdist"
"$work/venv-sdist/bin/python" -m pip install --verbose "$sdist" pytest >"$work/pip-sdist.log" 2>&1 ||
    { tail -n 40 "$work/pip-sdist.log"; fail "pip install $(basename "$sdist")"; }
grep -E 'Compiling safb|Finished .release|Built wheel' "$work/pip-sdist.log" || fail "pip did not build the sdist from source (see $work/pip-sdist.log)"
smoke "$work/venv-sdist" sdist

step "fresh venv: pip install the wheel"
"$python" -m venv "$work/venv-wheel"
"$work/venv-wheel/bin/python" -m pip install --quiet "$wheel" pytest
smoke "$work/venv-wheel" wheel

step "cargo package -p safb-fpu-sqrt -p safb-core (verified; packaged together, so the core's optional path dependency resolves)"
dirty=()
if [ -n "$(git status --porcelain 2>/dev/null)" ]; then
    dirty=(--allow-dirty)
    echo "(working tree has uncommitted changes: --allow-dirty)"
fi
cargo package -p safb-fpu-sqrt -p safb-core --locked "${dirty[@]}" >"$work/package.log" 2>&1 || { cat "$work/package.log"; fail "cargo package -p safb-fpu-sqrt -p safb-core"; }
awk '!/^ *(Compiling|Checking) / || /safb/' "$work/package.log"
crate=$CARGO_TARGET_DIR/package/safb-core-$version.crate
[ -s "$crate" ] || fail "no $crate"

step "contents: crate ($(basename "$crate"))"
tar -tzf "$crate" | sed "s|^safb-core-$version/||" | sort >"$work/crate.txt"
cat "$work/crate.txt"
tar -xzf "$crate" -C "$work"
for f in "${licenses[@]}"; do
    cmp -s "$f" "$work/safb-core-$version/$f" || fail "crate lacks $f or its $f differs from the root's"
done
! grep -E '(^|/)target/|\.(so|rlib|a|o|crate)$' "$work/crate.txt" || fail "crate ships build outputs (above)"
! grep -i 'github.com/safb' "$work/safb-core-$version/Cargo.toml" || fail "crate manifest names a repository this project does not have"

step "summary"
printf '  %-44s %6s files %8s bytes\n' \
    "$(basename "$sdist")" "$(wc -l <"$work/sdist.txt")" "$(stat -c %s "$sdist")" \
    "$(basename "$wheel")" "$(wc -l <"$work/wheel.txt")" "$(stat -c %s "$wheel")" \
    "$(basename "$crate")" "$(wc -l <"$work/crate.txt")" "$(stat -c %s "$crate")"
echo "release-check: OK in $((SECONDS - start)) s"
