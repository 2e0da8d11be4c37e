#!/usr/bin/env bash
# The firmware check: crates/safb-firmware on an emulated Cortex-M4F (QEMU's
# mps2-an386 board), against the same loop built for the host.
#
#   bash scripts/firmware.sh
#
# 1. installs qemu-system-arm (and binutils-arm-none-eabi for the sizes) if
#    missing — with apt-get, only as root (or in CI with passwordless sudo);
#    otherwise it says what to install and fails;
# 2. adds the rustup target thumbv7em-none-eabihf if missing;
# 3. builds the firmware (release: opt-level 3, fat LTO) and the host example
#    (both with safb-core `default-features = false, features = ["libm"]`);
# 4. runs figure 2, the figure-8 and the figure-8 on the rigid-body
#    Crazyflie under QEMU with -icount shift=0, and compares every printed
#    value (`V` lines: final state, Ωr, estimates, as f32 bits) with the
#    host's — any difference fails;
# 5. checks the FPU square root against libm's (the firmware's `S` line);
# 6. prints the instructions per tick (SysTick under -icount counts
#    instructions; the firmware calibrates the ratio with a known loop) and
#    the image sizes.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
target=thumbv7em-none-eabihf
fw=crates/safb-firmware

need=()
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
command -v arm-none-eabi-size >/dev/null || need+=(binutils-arm-none-eabi)
if [ ${#need[@]} -gt 0 ]; then
    sudo=()
    [ "$(id -u)" = 0 ] || sudo=(sudo -n)
    if command -v apt-get >/dev/null && { [ "$(id -u)" = 0 ] || { [ "${CI:-}" = "true" ] && sudo -n true 2>/dev/null; }; }; then
        echo "== installing ${need[*]} (apt-get)"
        timeout 300 "${sudo[@]}" apt-get update -qq
        DEBIAN_FRONTEND=noninteractive timeout 300 "${sudo[@]}" apt-get install -y -qq "${need[@]}" >/dev/null
    elif [[ " ${need[*]} " == *" qemu-system-arm "* ]]; then
        echo "firmware check: qemu-system-arm is not installed, and this is neither root nor CI with sudo, so it was not installed." >&2
        echo "  Debian/Ubuntu: sudo apt-get install qemu-system-arm binutils-arm-none-eabi (QEMU >= 7.2: the mps2-an386 board)" >&2
        exit 1
    else
        echo "(binutils-arm-none-eabi not installed: no image sizes)"
    fi
fi
if ! rustup target list --installed 2>/dev/null | grep -qx "$target"; then
    echo "== rustup target add $target"
    timeout 180 rustup target add "$target"
fi
host=$(rustc -vV | sed -n 's/^host: //p')

echo "== build: firmware ($target) and the host example ($host)"
# From the crate's directory, so that its .cargo/config.toml (target, runner, -Tlink.x) applies.
(cd "$fw" && cargo build --quiet --release --bins)
(cd "$fw" && cargo build --quiet --release --example host --target "$host")
elf=$fw/target/$target/release

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
qemu() {
    timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0 -kernel "$1"
}

echo "== run: figure 2, the figure-8 and the rigid-body figure-8 on the emulated Cortex-M4F, then the host build"
status=0
qemu "$elf/safb-firmware" >"$out/firmware.txt" || status=$?
if [ "$status" != 0 ] || ! grep -qx "D done" "$out/firmware.txt"; then
    cat "$out/firmware.txt" >&2
    echo "firmware check: the firmware did not finish (exit status $status)" >&2
    exit 1
fi
"$fw/target/$host/release/examples/host" >"$out/host.txt"
status=0
qemu "$elf/controller-only" >/dev/null || status=$?
if [ "$status" != 0 ]; then
    echo "firmware check: the controller-only image exited with status $status" >&2
    exit 1
fi

echo "== compare: every value, bit for bit"
grep '^V ' "$out/firmware.txt" >"$out/firmware.values" || true
grep '^V ' "$out/host.txt" >"$out/host.values" || true
n=$(wc -l <"$out/host.values")
if [ "$n" -eq 0 ] || ! diff -u "$out/host.values" "$out/firmware.values"; then
    echo "firmware check: the firmware's values differ from the host's (- host, + firmware)" >&2
    exit 1
fi
echo "$n values equal (figure 2: state, Ωr and 10 estimates after 10 000 ticks; figure-8: the same and 13 estimates after 5 000;"
echo "  rigid-body figure-8: the 17 body states, Ωr and 13 estimates after 5 000)"
read -r _ _ roots mismatches < <(grep '^S sqrt ' "$out/firmware.txt")
if [ "${mismatches:-1}" != 0 ]; then
    echo "firmware check: vsqrt.f32 and libm's sqrtf differ on $mismatches of $roots inputs" >&2
    exit 1
fi
echo "vsqrt.f32 = libm sqrtf on all $roots sweep inputs in [0, 1e6]"

echo "== cost (QEMU -icount shift=0: instructions, not cycles)"
# T <name> <ticks> <SysTick counts>; instructions = counts · calibration.
awk '
    $1 == "T" && $2 == "calibration" { ipc = $3 / $4 }
    $1 == "T" && $2 != "calibration" { ticks[$2] = $3; counts[$2] = $4 }
    END {
        if (!ipc) { print "no calibration line" > "/dev/stderr"; exit 1 }
        for (k in ticks) per[k] = counts[k] * ipc / ticks[k]
        printf "instructions/tick: paper=%.0f tracking=%.0f controller-only=%.0f\n", per["paper"], per["tracking"], per["controller-only"]
        printf "rigid-body figure-8 (Crazyflie): whole tick=%.0f controller-only=%.0f\n", per["rigid"], per["rigid-controller-only"]
        printf "(tracking controller-only=%.0f; one square root: vsqrt.f32 %.0f, libm sqrtf %.0f; SysTick: %.0f instructions a count)\n",
            per["tracking-controller-only"], per["sqrt-fpu"] - per["sqrt-none"], per["sqrt-libm"] - per["sqrt-none"], ipc
    }' "$out/firmware.txt"
if command -v arm-none-eabi-size >/dev/null; then
    for image in controller-only safb-firmware; do
        arm-none-eabi-size -A "$elf/$image" | awk -v img="$image" '
            $1 == ".vector_table" || $1 == ".text" || $1 == ".rodata" { flash += $2 }
            $1 == ".text" { text = $2 }
            $1 == ".data" { flash += $2; ram += $2 }
            $1 == ".bss" || $1 == ".uninit" { ram += $2 }
            END { printf "%s: .text %d B, flash %d B (vectors + text + rodata + data), static RAM %d B (+ stack)\n", img, text, flash, ram }'
    done
fi
awk '$1 == "M" && $2 == "stack" { printf "safb-firmware: peak stack %d B (painted RAM, the whole run)\n", $3 }' "$out/firmware.txt"
echo "firmware check: OK"
