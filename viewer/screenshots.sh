#!/usr/bin/env bash
# Screenshots of the Rerun viewer on Enact recordings, for docs/viewer/.
#
#   bash viewer/screenshots.sh [OUT_DIR]      (default docs/viewer)
#
# Records a 3D deliver execution, a 2D intercept execution and a short 3D teaching run with
# `--rerun save`, then opens each in the native viewer (the `rerun` of viewer/requirements.txt)
# under Xvfb with Mesa's software Vulkan (lavapipe), which renders one frame and saves it
# (`rerun --screenshot-to`). Needs Xvfb and mesa-vulkan-drivers; installs them with apt when
# run as root and they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/viewer}"
mkdir -p "$out"

if ! command -v Xvfb >/dev/null || ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            xvfb xauth mesa-vulkan-drivers libvulkan1 libxkbcommon-x11-0 >/dev/null
    else
        echo "screenshots.sh: needs Xvfb and mesa-vulkan-drivers (apt-get install xvfb mesa-vulkan-drivers)" >&2
        exit 1
    fi
fi
command -v rerun >/dev/null || pip install -q -r viewer/requirements.txt

cargo build -q -p enact
enact=target/debug/enact
work="$(mktemp -d)"
trap 'kill "${xvfb:-0}" 2>/dev/null || true; rm -rf "$work"' EXIT

"$enact" execute --scenario worlds/scenarios/3d/deliver/01.toml --rerun save "$work/deliver-3d.rrd" >/dev/null
"$enact" execute --scenario worlds/scenarios/2d/intercept/01.toml --rerun save "$work/intercept-2d.rrd" >/dev/null
"$enact" teach go --world 3d --episodes 6 --lexicon "$work/lexicon" --rerun save "$work/teach-go-3d.rrd" >/dev/null

display=:$((90 + RANDOM % 9))
Xvfb "$display" -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
sleep 2
mkdir -p "$work/xdg" && chmod 700 "$work/xdg"
for name in deliver-3d intercept-2d teach-go-3d; do
    rm -f "$out/$name.png"
    # Rerun 0.36.3 sometimes panics while quitting after the screenshot ("Failed to take store
    # hub"); the picture is already saved then, so the exit status alone does not decide.
    DISPLAY="$display" XDG_RUNTIME_DIR="$work/xdg" RERUN_ANALYTICS=false WGPU_BACKEND=vulkan \
        timeout 120 rerun "$work/$name.rrd" --window-size 1600x1000 --screenshot-to "$out/$name.png" \
        >"$work/$name.log" 2>&1 || true
    if ! grep -q "Screenshot saved" "$work/$name.log" || [ ! -s "$out/$name.png" ]; then
        cat "$work/$name.log" >&2
        echo "screenshots.sh: no screenshot of $name" >&2
        exit 1
    fi
    echo "wrote $out/$name.png"
done
