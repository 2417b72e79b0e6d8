#!/bin/sh
# report.html in a real browser: plcr video --report on the first 20 keypoint
# frames of the bundled sample (with its video, so the page has the overlay),
# then headless Chromium:
#   --dump-dom at ?frame=5: the page's self-check (no script error, the 3D
#     view drew, the slider at frame 5, the overlay's time seeked there and
#     mapped back to frame 5);
#   --dump-dom at ?seek=0.41: the overlay's time set, the slider follows (frame 12);
#   --screenshot of ?shot=1 at two frames: every joint of the CSV, projected
#     with the page's documented camera (pipeline/video_report.h), sits on a
#     pixel of the track's colour; the two frames' joints differ, and where a
#     joint of one frame lies far from the other's skeleton that screenshot
#     shows none there.
#
#   tests/report/run_report_test.sh PLCR_BINARY [SOURCE_DIR]
#
# Exit 0 passed, 1 failed, 77 skipped (chromium or python3 missing:
# apt-get install chromium; .ci/packages-tools). PLCR_REPORT_KEEP=1 keeps the temp dir.
set -eu

plcr=${1:?usage: run_report_test.sh PLCR_BINARY [SOURCE_DIR]}
src=${2:-$(cd "$(dirname "$0")/../.." && pwd)}
skip() { echo "SKIP: $*" >&2; exit 77; }
chrome=""
for c in chromium chromium-browser; do
  if command -v "$c" >/dev/null 2>&1; then chrome=$c; break; fi
done
[ -n "$chrome" ] || skip "chromium is not installed (apt-get install chromium)"
command -v python3 >/dev/null 2>&1 || skip "python3 is not installed"

work=$(mktemp -d /tmp/plcr-report.XXXXXX)
cleanup() { [ "${PLCR_REPORT_KEEP:-0}" = 1 ] && echo "kept $work" >&2 || rm -rf "$work"; }
trap cleanup EXIT

mkdir "$work/keypoints"
for f in $(ls "$src/samples/cmu_13_30/openpose" | sort | head -n 20); do
  cp "$src/samples/cmu_13_30/openpose/$f" "$work/keypoints/"
done
"$plcr" video --keypoints "$work/keypoints" --video "$src/samples/cmu_13_30/video.mp4" --out "$work/out" --report \
  --quiet >"$work/video.log" 2>&1 || { cat "$work/video.log" >&2; echo "FAIL: plcr video --report" >&2; exit 1; }

browse() {  # URL-QUERY MODE [OUTPUT]
  # A fresh profile each time; the page's relative overlay.mp4 is read from the folder.
  set -- "$1" "$2" "${3:-}"
  if [ "$2" = dom ]; then
    "$chrome" --headless --no-sandbox --disable-gpu --user-data-dir="$work/profile-dom" --virtual-time-budget=5000 \
      --dump-dom "file://$work/out/report.html?$1" 2>>"$work/chromium.log"
  else
    "$chrome" --headless --no-sandbox --disable-gpu --user-data-dir="$work/profile-shot" --hide-scrollbars \
      --force-device-scale-factor=1 --window-size=640,480 --virtual-time-budget=5000 \
      --screenshot="$3" "file://$work/out/report.html?$1" >>"$work/chromium.log" 2>&1
  fi
}
browse "frame=5" dom >"$work/dom5.html"
browse "seek=0.41" dom >"$work/seek.html"
browse "frame=2&shot=1" shot "$work/frame2.png"
browse "frame=17&shot=1" shot "$work/frame17.png"

python3 - "$work" <<'EOF'
import csv, html, json, math, re, struct, sys, zlib

work = sys.argv[1]
failures = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)

def selfcheck(path):
    m = re.search(r'<pre id="selfcheck"[^>]*>([^<]*)</pre>', open(path).read())
    return json.loads(html.unescape(m.group(1))) if m else None

c = selfcheck(work + "/dom5.html")
check(c is not None, "dom at ?frame=5 has the self-check")
if c:
    check(c["errors"] == [], "no script errors: %s" % c["errors"])
    check(c["ok"] is True, "the self-check says ok")
    check(c["frame"] == 5 and c["index"] == 5, "the slider is at frame 5 (%s)" % c["frame"])
    check(c["drawn_pixels"] > 1000, "the 3D view drew %d pixels" % c["drawn_pixels"])
    check(c["plots"] == 4 and all(n > 0 for n in c["plot_points"]), "4 plots with points: %s" % c["plot_points"])
    o = c["overlay"] or {}
    check(o.get("ready_state", 0) >= 1 and o.get("index") == 5,
          "the overlay seeked to frame 5 and maps back to it (%s)" % o)
s = selfcheck(work + "/seek.html")
check(s is not None and s["errors"] == [] and s["frame"] == 12,
      "?seek=0.41: the slider followed the overlay to frame 12 (%s)" % (s and s["frame"]))

# The CSV's joints (world frame, metres), per frame.
joints = {}
with open(work + "/out/trajectories.csv") as f:
    for row in csv.DictReader(f):
        if row["x_m"] != "nan":
            joints.setdefault(int(row["frame"]), []).append(tuple(float(row[k]) for k in ("x_m", "y_m", "z_m")))
everything = [p for ps in joints.values() for p in ps]
lo = [min(p[a] for p in everything) for a in range(3)]
hi = [max(p[a] for p in everything) for a in range(3)]
centre = [(lo[a] + hi[a]) / 2 for a in range(3)]
radius = max(1e-6, math.dist(lo, hi) / 2)
W, H, yaw, pitch = 640, 480, math.radians(30), math.radians(20)
scale = 0.45 * min(W, H) / radius
def project(p):  # the page's camera (pipeline/video_report.h)
    px, py, pz = (p[a] - centre[a] for a in range(3))
    x1 = math.cos(yaw) * px + math.sin(yaw) * pz
    z1 = -math.sin(yaw) * px + math.cos(yaw) * pz
    y2 = math.cos(pitch) * py - math.sin(pitch) * z1
    return (W / 2 + scale * x1, H / 2 - scale * y2)

def read_png(path):  # 8-bit RGB or RGBA, non-interlaced (what Chromium writes)
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat = 8, b""
    while at < len(data):
        n, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        at += 12 + n
    assert depth == 8 and colour in (2, 6), (depth, colour)
    bpp = 3 if colour == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, cc = prev[i], prev[i - bpp] if i >= bpp else 0
            if kind == 1: line[i] = (line[i] + a) & 255
            elif kind == 2: line[i] = (line[i] + b) & 255
            elif kind == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                pa, pb, pc = abs(b - cc), abs(a - cc), abs(a + b - 2 * cc)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else cc)) & 255
        rows.append(line)
        prev = line
    return w, h, lambda x, y: tuple(rows[y][x * bpp:x * bpp + 3])

colour = (0xff, 0x7f, 0x0e)  # track 0 (kReportTrackColours[0])
def near(rgb): return sum(abs(rgb[k] - colour[k]) for k in range(3)) < 60
def seg_distance(p, a, b):
    ax, ay, bx, by = a[0], a[1], b[0], b[1]
    t = max(0, min(1, ((p[0] - ax) * (bx - ax) + (p[1] - ay) * (by - ay)) / max(1e-9, (bx - ax) ** 2 + (by - ay) ** 2)))
    return math.hypot(p[0] - ax - t * (bx - ax), p[1] - ay - t * (by - ay))
parents = [-1, 0, 1, 2, 3, 4, 2, 6, 7, 2, 9, 10, 0, 12, 13, 0, 15, 16]
projected = {}
for frame in (2, 17):
    w, h, pixel = read_png("%s/frame%d.png" % (work, frame))
    check((w, h) == (W, H), "frame %d: a %dx%d screenshot" % (frame, w, h))
    uv = [project(p) for p in joints[frame]]
    projected[frame] = (uv, pixel)
    hits = sum(near(pixel(int(u), int(v))) for u, v in uv if 0 <= u < W and 0 <= v < H)
    check(hits == 18, "frame %d: %d of 18 joints on a pixel of the track's colour where the CSV puts them" % (frame, hits))
moved = sum(math.dist(a, b) > 3 for a, b in zip(projected[2][0], projected[17][0]))
check(moved >= 5, "the skeleton moved between frames 2 and 17 (%d joints by more than 3 px)" % moved)
for shown, other in ((2, 17), (17, 2)):
    uv, pixel = projected[shown]
    far = [q for q in projected[other][0]
           if min(seg_distance(q, uv[j], uv[parents[j]] if parents[j] >= 0 else uv[j]) for j in range(18)) > 12]
    wrong = sum(near(pixel(int(q[0]), int(q[1]))) for q in far)
    check(wrong == 0, "frame %d's screenshot: nothing drawn at the %d joints of frame %d far from its skeleton"
          % (shown, len(far), other))
print("report test: " + ("FAILED: " + "; ".join(failures) if failures else "passed"))
sys.exit(1 if failures else 0)
EOF
