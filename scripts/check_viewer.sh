#!/usr/bin/env bash
# Checks the movement viewer page in headless Chromium by hand.
#
#   scripts/check_viewer.sh [PAGE.html] [FRAGMENT]
#
# Without PAGE.html, writes the page of the built-in example scene. FRAGMENT (default
# "t=0.65&play=0") sets the page's initial state. Checks that the page reports
# data-status="ok" with an empty error list, that Chromium logged no console message, and that
# the screenshot is not blank. Leaves the DOM dump, the log and the screenshot next to the page.
# Exits 0 with a SKIPPED message when Chromium is not installed.
set -euo pipefail

chromium="${LATENT_DMP_CHROMIUM:-/usr/bin/chromium}"
if [[ ! -x "$chromium" ]]; then
  echo "SKIPPED: $chromium not found (install it with: apt-get install -y chromium)"
  exit 0
fi

root="$(cd "$(dirname "$0")/.." && pwd)"
out="$root/target/viewer-check"
mkdir -p "$out"
page="${1:-}"
fragment="${2:-t=0.65&play=0}"
if [[ -z "$page" ]]; then
  page="$out/manual.html"
  (cd "$root" && cargo run --quiet --release -p latent-dmp-cli --example viewer_page -- "$page")
fi
page="$(cd "$(dirname "$page")" && pwd)/$(basename "$page")"
base="${page%.html}"

run_chromium() {
  local profile
  profile="$(mktemp -d)"
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --hide-scrollbars --user-data-dir="$profile" --enable-logging=stderr --v=0 \
    --virtual-time-budget=2000 --window-size=1000,700 "$@" "file://$page#$fragment"
  rm -rf "$profile"
}

run_chromium --dump-dom >"$base.dom.html" 2>"$base.dom.log"
run_chromium --screenshot="$base.png" >/dev/null 2>"$base.shot.log"

status=0
body="$(grep -o '<body[^>]*>' "$base.dom.html" || true)"
echo "body: $body"
if [[ "$body" != *'data-status="ok"'* ]]; then
  echo "FAIL: page status is not ok"
  grep -o '<ul id="errors"[^>]*>.*</ul>' "$base.dom.html" || true
  status=1
fi
if grep -h -E 'CONSOLE|Uncaught' "$base.dom.log" "$base.shot.log"; then
  echo "FAIL: console messages (above)"
  status=1
fi

# Non-blank screenshot: decode the PNG (8-bit RGB/RGBA, non-interlaced) and count colours.
python3 - "$base.png" <<'PY' || status=1
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat = 8, b""
while pos < len(data):
    length, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + length]
    if kind == b"IHDR":
        width, height, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", body)
    elif kind == b"IDAT":
        idat += body
    pos += 12 + length
assert depth == 8 and color in (2, 6) and interlace == 0, "unsupported PNG layout"
bpp = 3 if color == 2 else 4
raw, stride = zlib.decompress(idat), width * bpp
rows, prev = [], bytearray(stride)
for y in range(height):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(bytes(line))
    prev = line
colours = {row[i:i + 3] for row in rows for i in range(0, stride, bpp)}
print(f"screenshot: {width}x{height}, {len(colours)} distinct colours")
if len(colours) <= 100:
    sys.exit("FAIL: the screenshot looks blank")
PY

if [[ $status -eq 0 ]]; then
  echo "OK: $base.png"
fi
exit $status
