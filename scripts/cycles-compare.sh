#!/usr/bin/env bash
# Our renderer against Blender's Cycles on the same plant mesh, at equal resolution, samples,
# bounces and threads (issue 4, section 6; bench/README.md describes the figures).
#   scripts/cycles-compare.sh [-B BUILD_DIR] [--grammar FILE] [-n STEPS] [--size WxH]
#                             [--spp N] [--bounces 0|1] [--threads N] [--runs N] [--out DIR]
# Defaults: build/, the default tree (examples/default_tree.lsys), 1280x720, 16 spp, bounces 0,
# 2 threads, 3 runs, output in a temporary folder (kept with --out).
# Needs BUILD_DIR/bench/render_bench (cmake --build BUILD_DIR --target render_bench); uses
# BUILD_DIR/studio/sylva for the export (`sylva mesh`) and for a whole-process `sylva render`
# when they are built, render_bench --export otherwise.
# Blender (Debian's `blender`, 3.4) is a large optional package that scripts/setup.sh does not
# install: `sudo apt-get install blender`. Without it the script says so and exits with 77.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="$root/build"
grammar="$root/examples/default_tree.lsys"
steps=""
size=1280x720
spp=16
bounces=0
threads=2
runs=3
out=""

while (($#)); do
    case "$1" in
        -B) build=$2; shift 2 ;;
        --grammar) grammar=$2; shift 2 ;;
        -n) steps=$2; shift 2 ;;
        --size) size=$2; shift 2 ;;
        --spp) spp=$2; shift 2 ;;
        --bounces) bounces=$2; shift 2 ;;
        --threads) threads=$2; shift 2 ;;
        --runs) runs=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "cycles-compare: unknown option $1" >&2; exit 2 ;;
    esac
done

bench="$build/bench/render_bench"
sylva="$build/studio/sylva"
if [[ ! -x "$bench" ]]; then
    echo "cycles-compare: $bench not found; build it: cmake --build $build --target render_bench" >&2
    exit 2
fi
if ! command -v blender >/dev/null 2>&1; then
    echo "cycles-compare: blender is not installed (a large optional package that" \
        "scripts/setup.sh leaves out): sudo apt-get install blender" >&2
    exit 77
fi
if [[ -z "$out" ]]; then
    out=$(mktemp -d "${TMPDIR:-/tmp}/sylva-cycles.XXXXXX")
    trap 'rm -rf "$out"' EXIT
else
    mkdir -p "$out"
fi
stepArgs=()
[[ -n "$steps" ]] && stepArgs=(-n "$steps")
now() { date +%s.%N; }

# ---- the mesh: as a user exports it ----------------------------------------------------------
mesh="$out/plant.obj"
if [[ -x "$sylva" ]]; then
    "$sylva" mesh "$grammar" "${stepArgs[@]}" -o "$mesh"
    exporter="sylva mesh"
else
    "$bench" --grammar "$grammar" "${stepArgs[@]}" --export "$mesh" >/dev/null
    exporter="render_bench --export"
fi

# ---- ours: Scene::commit + render::render on the same plant, same settings ------------------
ourLog="$out/ours.txt"
"$bench" --cycles-match --grammar "$grammar" "${stepArgs[@]}" --size "$size" --spp "$spp" \
    --bounces "$bounces" --threads "$threads" --runs "$runs" --image "$out/ours.png" >"$ourLog"
read -r _ px py pz tx ty tz _ _ _ fov < <(grep '^camera ' "$ourLog")
ground=$(awk '/^ground /{print $2}' "$ourLog")
read -r _ sunAz sunEl sunRadius sunIntensity sunR sunG sunB < <(grep '^sun ' "$ourLog")
read -r _ zr zg zb hr hg hb skyIntensity < <(grep '^sky ' "$ourLog")
read -r _ gr gg gb < <(grep '^groundcolor ' "$ourLog")
triangles=$(awk '/^triangles /{print $2}' "$ourLog")

# The whole `sylva render` process (parse, derive, mesh, BVH, render, PNG), when it is built.
sylvaTimes=()
if [[ -x "$sylva" ]] && "$sylva" render --help >/dev/null 2>&1; then
    for ((r = 0; r < runs; r++)); do
        t0=$(now)
        "$sylva" render "$grammar" "${stepArgs[@]}" -o "$out/sylva.png" --size "$size" \
            --spp "$spp" --bounces "$bounces" --threads "$threads" --quiet
        sylvaTimes+=("$(echo "$(now) - $t0" | bc)")
    done
fi

# ---- Cycles ----------------------------------------------------------------------------------
cyLog="$out/cycles.txt"
: >"$cyLog"
for ((r = 0; r < runs; r++)); do
    log="$out/blender.$r.log"
    t0=$(now)
    blender -b --factory-startup --python "$root/bench/cycles_scene.py" -- --mesh "$mesh" \
        --out "$out/cycles.png" --size "$size" --samples "$spp" --bounces "$bounces" \
        --threads "$threads" --camera "$px" "$py" "$pz" "$tx" "$ty" "$tz" "$fov" \
        --ground "$ground" --ground-color "$gr" "$gg" "$gb" --sun "$sunAz" "$sunEl" \
        --sun-radius "$sunRadius" --sun-intensity "$sunIntensity" --sun-color "$sunR" "$sunG" \
        "$sunB" --sky-zenith "$zr" "$zg" "$zb" --sky-horizon "$hr" "$hg" "$hb" \
        --sky-intensity "$skyIntensity" >"$log" 2>&1 || { cat "$log" >&2; exit 1; }
    wall=$(echo "$(now) - $t0" | bc)
    line=$(grep '^cycles import' "$log") || { cat "$log" >&2; exit 1; }
    # Cycles' own clock (Time:MM:SS.ss since the render began) at the first sample and at the end.
    first=$(grep -m1 -E '\| Sample 0/' "$log" | sed -E 's/.*Time:([0-9:.]+).*/\1/')
    fin=$(grep -E '\| Finished' "$log" | tail -1 | sed -E 's/.*Time:([0-9:.]+).*/\1/')
    echo "$line wall $wall prep $first finished $fin" >>"$cyLog"
done

# ---- summary -----------------------------------------------------------------------------------
python3 - "$ourLog" "$cyLog" "$size" "$spp" "$bounces" "$threads" "$runs" "$triangles" \
    "$exporter" "${sylvaTimes[@]}" <<'EOF'
import statistics, sys
ours_log, cy_log, size, spp, bounces, threads, runs, tris, exporter = sys.argv[1:10]
sylva = [float(x) for x in sys.argv[10:]]

def secs(t):  # Cycles' "MM:SS.ss" or "HH:MM:SS.ss"
    v = 0.0
    for part in t.split(":"):
        v = v * 60 + float(part)
    return v

def rng(xs):
    return f"{statistics.median(xs):7.2f} ({min(xs):.2f}-{max(xs):.2f})" if xs else "      -"

ours = {"commit": [], "render": [], "total": []}
for line in open(ours_log):
    w = line.split()
    if w and w[0] == "ours":
        for k in ours:
            ours[k].append(float(w[w.index(k) + 1]))
cy = {"import": [], "render": [], "wall": [], "prep": [], "trace": []}
for line in open(cy_log):
    w = line.split()
    d = dict(zip(w[1::2], w[2::2]))
    cy["import"].append(float(d["import"]))
    cy["render"].append(float(d["render"]))
    cy["wall"].append(float(d["wall"]))
    cy["prep"].append(secs(d["prep"]))
    cy["trace"].append(secs(d["finished"]) - secs(d["prep"]))

print(f"Cycles comparison: {tris} triangles (exported by {exporter}), {size}, {spp} spp, "
      f"bounces {bounces}, {threads} threads, CPU; seconds, median (min-max) of {runs} runs")
print(f"  ours   Scene::commit (BVH)                    {rng(ours['commit'])}")
print(f"  ours   render::render                         {rng(ours['render'])}")
print(f"  ours   commit + render                        {rng(ours['total'])}")
if sylva:
    print(f"  ours   whole `sylva render` process           {rng(sylva)}")
print(f"  Cycles preparation (sync, BVH, light maps)    {rng(cy['prep'])}")
print(f"  Cycles path tracing                           {rng(cy['trace'])}")
print(f"  Cycles render (prep + trace + save)           {rng(cy['render'])}")
print(f"  Blender OBJ import                            {rng(cy['import'])}")
print(f"  Blender whole process (start, import, render) {rng(cy['wall'])}")
m = statistics.median
print(f"  Cycles render / ours commit+render:   {m(cy['render']) / m(ours['total']):.2f}x "
      f"(target >= 2)")
print(f"  Cycles path tracing / ours render:    {m(cy['trace']) / m(ours['render']):.2f}x")
if sylva:
    print(f"  Blender process / sylva render process: {m(cy['wall']) / m(sylva):.2f}x")
EOF
echo "images: $out/ours.png $out/cycles.png"
