#!/bin/bash
# Hostile and out-of-range inputs through pcl_dgr_register, as a user would hand them over: prints a
# Markdown table (input, exit status, wall time, peak memory, the tool's reason).
#
#   scripts/bad_inputs.sh [build-dir] [data-dir]
#
# Needs /usr/bin/time (Debian's `time` package) and python3 (standard library only).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
data="${2:-../shared/data}"
tool="$build/examples/pcl_dgr_register"
[ -x "$tool" ] || { echo "bad_inputs.sh: $tool not built" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "bad_inputs.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
kitchen="$data/3dmatch/fragments/7-scenes-redkitchen"
[ -f "$kitchen/cloud_bin_1.ply" ] || { echo "bad_inputs.sh: no redkitchen fragments under $data" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

python3 - "$kitchen/cloud_bin_1.ply" "$work" <<'EOF'
import math, random, struct, sys
source, out = sys.argv[1], sys.argv[2]
def header(n, fmt="binary_little_endian", kind="float"):
    return ("ply\nformat %s 1.0\nelement vertex %d\n" % (fmt, n) +
            "".join("property %s %s\n" % (kind, a) for a in "xyz") + "end_header\n").encode()
def write(name, points, kind="float"):
    code = "d" if kind == "double" else "f"
    with open(out + "/" + name, "wb") as f:
        f.write(header(len(points), kind=kind))
        f.write(b"".join(struct.pack("<3" + code, *p) for p in points))
raw = open(source, "rb").read()
body = raw[raw.index(b"end_header\n") + 11:]
kitchen = [struct.unpack_from("<3f", body, 12 * i) for i in range(len(body) // 12)]
zeros = bytes(1200)
open(out + "/billion_vertices.ply", "wb").write(header(10**9) + zeros)
pcd = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT %s\nWIDTH %d\nHEIGHT 1\n"
       "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA binary\n")
open(out + "/two_billion_points.pcd", "wb").write((pcd % ("1 1 1", 2 * 10**9, 2 * 10**9)).encode() + zeros)
open(out + "/huge_count.pcd", "wb").write((pcd % ("1 1 1000000000", 100, 100)).encode() + zeros)
open(out + "/ascii_overclaim.ply", "wb").write(header(5 * 10**8, "ascii") + b"0 0 0\n1 1 1\n")
open(out + "/truncated.ply", "wb").write(raw[: len(raw) // 3])
open(out + "/garbage.ply", "wb").write(bytes(random.Random(1).getrandbits(8) for _ in range(4096)))
write("empty.ply", [])
write("all_nan.ply", [(math.nan,) * 3] * 1000)
write("collinear.ply", [(t * 3e-4,) * 3 for t in range(10000)])
rng = random.Random(2)
write("plane.ply", [(rng.random() * 3, rng.random() * 3, 0.0) for _ in range(20000)])
write("far_1e8_m.ply", [(x + 1e8, y + 1e8, z + 1e8) for x, y, z in kitchen], "double")
EOF

target="$kitchen/cloud_bin_0.ply"
echo "| input (source; target: redkitchen cloud_bin_0) | exit | wall (s) | peak RSS (MiB) | reason given |"
echo "|---|---|---|---|---|"
run() {
  local name="$1"; shift
  set +e
  /usr/bin/time -f "%e %M" -o "$work/time" "$tool" "$@" --json --quiet > "$work/out" 2> "$work/err"
  local rc=$?
  set -e
  local wall rss reason
  read -r wall rss < <(tail -n 1 "$work/time")
  reason=$(python3 -c 'import json,sys
try: print(json.load(open(sys.argv[1]))["message"])
except Exception: print(open(sys.argv[2]).read().strip().splitlines()[0] if open(sys.argv[2]).read().strip() else "")' \
    "$work/out" "$work/err" | sed "s|$work/||g; s|$data/||g" | cut -c1-220)
  echo "| $name | $rc | $wall | $((rss / 1024)) | $reason |"
}
for f in billion_vertices.ply two_billion_points.pcd huge_count.pcd ascii_overclaim.ply truncated.ply \
         garbage.ply empty.ply all_nan.ply collinear.ply plane.ply far_1e8_m.ply; do
  run "$f" "$work/$f" "$target"
done
run "missing file" "$work/nothing_here.ply" "$target"
run "cloud_bin_1 --voxel 1e-9" "$kitchen/cloud_bin_1.ply" "$target" --voxel 1e-9
run "cloud_bin_1 --voxel 1000" "$kitchen/cloud_bin_1.ply" "$target" --voxel 1000
run "cloud_bin_1 --voxel -1" "$kitchen/cloud_bin_1.ply" "$target" --voxel -1
run "cloud_bin_1 --preset outdoor" "$kitchen/cloud_bin_1.ply" "$target" --preset outdoor
run "cloud_bin_1 (a valid pair, for reference)" "$kitchen/cloud_bin_1.ply" "$target"
