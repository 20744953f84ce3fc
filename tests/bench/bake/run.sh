#!/bin/bash
# Whole-process figures of kiln next to its peers, measured side by side in
# one run (docs/performance.md, "Whole bakes"). Every kiln run is a fresh
# process; "cold" means an empty cache (--no-cache) and an empty output
# folder, as a CI job starts. Figures are the median of RUNS runs (default 3).
#   tests/bench/bake/run.sh [BUILD_DIR]
# Needs: a release build of kiln, /usr/bin/time, and for the peers Debian's
# blender and python3-numpy, and gltfpack (npm ci --prefix tests/tools).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
kiln="$build/kiln"
runs=${RUNS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# median wall seconds and peak RSS (KiB) of RUNS runs of a command: "S KB"
measure() {
  local prep=$1
  shift
  for _ in $(seq "$runs"); do
    eval "$prep"
    # Wall time from the clock in nanoseconds (time's %e has 10 ms steps),
    # the peak resident set from /usr/bin/time.
    local start end
    start=$(date +%s%N)
    /usr/bin/time -f "%M" -o "$work/time" "$@" >"$work/log" 2>&1 || {
      cat "$work/log" >&2
      exit 1
    }
    end=$(date +%s%N)
    echo "$(awk -v ns=$((end - start)) 'BEGIN {printf "%.3f", ns / 1e9}') $(cat "$work/time")"
  done | sort -n | awk -v n="$runs" '{w[NR]=$1; m[NR]=$2} END {print w[int((n+1)/2)], m[int((n+1)/2)]}'
}

ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.3f", a / b}'; }
row() { printf '| %s | %s s | %s MiB | %s |\n' "$1" "$2" "$(awk -v k="$3" 'BEGIN {printf "%.0f", k / 1024}')" "$4"; }

echo "kiln $("$kiln" --version | cut -d' ' -f2), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| run | wall | peak RSS | against |"
echo "|---|---:|---:|---|"

# Start-up.
read -r version_s version_kb < <(measure : "$kiln" --version)
row "kiln --version" "$version_s" "$version_kb" ""
read -r check_s check_kb < <(measure : "$kiln" check "$root/assets/demo/demo.kiln.json" --root "$root/assets")
row "kiln check assets/demo" "$check_s" "$check_kb" ""

# The subdivision job, against Blender's.
fresh="rm -rf $work/out"
read -r sub_s sub_kb < <(measure "$fresh" "$kiln" bake "$here/subdivide.kiln.json" -o "$work/out" \
  --no-cache -q --report "$work/subdivide.json")
if command -v blender >/dev/null; then
  read -r blender_s blender_kb < <(measure : env -u PYTHONPATH -u PYTHONHOME -u VIRTUAL_ENV \
    blender -b --factory-startup --python "$here/blender_subdivide.py" -- "$work/blender.glb")
  row "blender: grid 316², subdivision level 2, glTF" "$blender_s" "$blender_kb" ""
  row "kiln bake subdivide (cold)" "$sub_s" "$sub_kb" "$(ratio "$sub_s" "$blender_s") x blender"
else
  row "kiln bake subdivide (cold)" "$sub_s" "$sub_kb" "blender not installed"
fi
python3 - "$work/subdivide.json" "$sub_kb" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))["projects"][0]
st = p["stages"]
after = p["ms"] - p["stage_spans"]["evaluate"][1]
print(f"|   stages (ms) | {', '.join(f'{k} {v:.0f}' for k, v in st.items())} | | after evaluate: {after:.0f} ms |")
# Peak memory against what the job must hold: the final mesh (the last op's
# result) and every file written.
mesh = max(o["output_bytes"] for o in p["ops"])
files = p["pack"]["bytes"] + sum(f["bytes"] for e in p["exports"] for f in e["files"])
files += sum(f["bytes"] for f in p.get("scene", {}).get("files", []))
rss = int(sys.argv[2]) * 1024
print(f"|   memory | final mesh {mesh / 2**20:.0f} MiB + outputs {files / 2**20:.0f} MiB | | peak RSS {rss / (mesh + files):.2f} x that |")
print(f"|   pack | {p['pack']['bytes']:,} bytes | | |")
PY
gltfpack="$root/tests/tools/node_modules/gltfpack/cli.js"
if [ -f "$gltfpack" ]; then
  read -r gp_s gp_kb < <(measure : node "$gltfpack" -i "$work/out/surface.glb" -o "$work/gp.glb" -cc)
  after_s=$(python3 -c "import json;p=json.load(open('$work/subdivide.json'))['projects'][0];print((p['ms']-p['stage_spans']['evaluate'][1])/1000)")
  row "gltfpack -cc of kiln's preview" "$gp_s" "$gp_kb" "kiln after evaluate: $(ratio "$after_s" "$gp_s") x"
  pack=$(stat -c %s "$work/out/subdivide.kpack")
  echo "|   sizes | pack $pack, gltfpack $(stat -c %s "$work/gp.glb") bytes | | pack $(ratio "$pack" "$(stat -c %s "$work/gp.glb")") x gltfpack |"
fi

# The texture-heavy project, cold and then re-baked with nothing changed.
read -r tex_s tex_kb < <(measure "$fresh" "$kiln" bake "$here/textures.kiln.json" -o "$work/out" \
  --no-cache -q --report "$work/textures.json")
row "kiln bake textures (cold)" "$tex_s" "$tex_kb" ""
python3 - "$work/textures.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))["projects"][0]
ev = p["stages"]["evaluate"]
print(f"|   stages (ms) | {', '.join(f'{k} {v:.0f}' for k, v in p['stages'].items())} | | (bake - evaluate) / evaluate: {(p['ms'] - ev) / ev:.2f} |")
PY
tex_pack=$(stat -c %s "$work/out/textures.kpack")
# The same cold bake at --pack-level max: what the default level saves in
# time and costs in bytes, whole process.
read -r max_s max_kb < <(measure "$fresh" "$kiln" bake "$here/textures.kiln.json" -o "$work/out" \
  --no-cache -q --pack-level max)
max_pack=$(stat -c %s "$work/out/textures.kpack")
row "kiln bake textures --pack-level max (cold)" "$max_s" "$max_kb" \
  "default takes $(ratio "$tex_s" "$max_s") x its time for $(ratio "$tex_pack" "$max_pack") x its pack ($tex_pack / $max_pack bytes)"
"$kiln" bake "$here/textures.kiln.json" -o "$work/out" --cache-dir "$work/cache" -q
read -r noop_s noop_kb < <(measure : "$kiln" bake "$here/textures.kiln.json" -o "$work/out" \
  --cache-dir "$work/cache" -q)
row "kiln bake textures (no-op re-bake)" "$noop_s" "$noop_kb" "$(ratio "$noop_s" "$tex_s") x cold"
