#!/usr/bin/env bash
# Regenerates the pictures of the paper's evaluation with this engine: the PNG files in
# docs/images/ and docs/figures.md, which shows them with the numbers this run measured.
#
#   scripts/make-figures.sh          builds geodesic, open_boundary_ablation and exact_path into build/,
#                                    reads the shared meshes from ../shared/meshes
#   BUILD_DIR=... MESHES=... scripts/make-figures.sh
#
# Every hole configuration is fixed (mesh, source vertex, seed, radius), so a run on the same
# engine redraws the same pictures. Intermediate meshes and fields go to out/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build}
MESHES=${MESHES:-../shared/meshes}
IMAGES=docs/images
WORK=out/figures
G=$BUILD_DIR/client/cli/geodesic

scripts/install-deps.sh --bench # gnuplot for Fig. 10; python3 and libpng come with the build set

echo "figures: building geodesic, open_boundary_ablation and exact_path"
scripts/build-targets.sh figures "$BUILD_DIR" geodesic open_boundary_ablation exact_path

rm -rf "$WORK"
mkdir -p "$WORK" "$IMAGES"
RENDERS=$WORK/renders.txt # "png<TAB>command" for docs/figures.md
: >"$RENDERS"

# The arguments as a shell would need them typed: single quotes only where needed.
shell_words() {
  local word out=""
  for word in "$@"; do
    if [[ $word =~ ^[A-Za-z0-9_./,:=+-]+$ ]]; then out+=" $word"; else out+=" '$word'"; fi
  done
  echo "${out# }"
}

# render OUT.png ARGS...: geodesic render into docs/images/, remembering the command line.
render() {
  local png=$1
  shift
  "$G" render "$@" --output "$IMAGES/$png" >/dev/null
  printf '%s\tgeodesic render %s --output %s\n' "$png" "$(shell_words "$@")" "$IMAGES/$png" \
    >>"$RENDERS"
  echo "  wrote $IMAGES/$png ($(($(stat -c %s "$IMAGES/$png") / 1024)) KB)"
}

# E_hole of a field on a holed mesh against fmm on the closed mesh, in percent, and the
# vertex where fmm and open-boundary differ most (the heart of the corrected shadow).
evaluate() { # evaluate DIR -> DIR/summary.txt
  python3 - "$1" <<'PY'
import math, sys
d = sys.argv[1]
read = lambda name: [float(x) for x in open(f"{d}/{name}")]
# closed.txt: fmm on the closed mesh at each holed vertex (already mapped through holed.map).
closed, fmm, ob = read("closed.txt"), read("fmm.txt"), read("open-boundary.txt")
shadow = [int(x) for x in open(f"{d}/shadow.txt")]
def e_hole(field):
    errors = [abs(v - c) / c for v, c in zip(field, closed)
              if math.isfinite(v) and math.isfinite(c) and c > 0]
    return 100 * sum(errors) / len(errors)
gap = [a - b if math.isfinite(a) and math.isfinite(b) else 0 for a, b in zip(fmm, ob)]
focus = max(range(len(gap)), key=gap.__getitem__)
with open(f"{d}/summary.txt", "w") as out:
    out.write(f"{e_hole(fmm):.3f} {e_hole(ob):.3f} {sum(shadow)} {len(fmm)} {focus}\n")
PY
}

# holed_case NAME MESH SOURCE SEED RADIUS: punch 3 holes, fmm on the closed mesh restricted to
# the holed one (the reference), fmm and open-boundary on the holed mesh, and the summary.
holed_case() {
  local name=$1 mesh=$2 source=$3 seed=$4 radius=$5
  local d=$WORK/$name
  mkdir -p "$d"
  local punched
  punched=$("$G" punch "$mesh" --holes 3 --radius "$radius" --seed "$seed" --keep "$source" \
    --output "$d/holed.obj" --map "$d/holed.map")
  echo "$punched" | grep . | tail -1 | grep -Eo '[0-9]+$' >"$d/source.txt"
  local s
  s=$(cat "$d/source.txt")
  "$G" compute "$mesh" --source "$source" --method fmm --output "$d/closed_full.txt" >/dev/null
  awk 'NR == FNR { d[NR - 1] = $1; next } { print d[$1] }' "$d/closed_full.txt" "$d/holed.map" \
    >"$d/closed.txt"
  "$G" compute "$d/holed.obj" --source "$s" --method fmm --output "$d/fmm.txt" >/dev/null
  "$G" compute "$d/holed.obj" --source "$s" --method open-boundary \
    --output "$d/open-boundary.txt" --shadow-output "$d/shadow.txt" >/dev/null
  evaluate "$d"
  read -r e_fmm e_ob shadow vertices focus <"$d/summary.txt"
  echo "  $name: $(basename "$mesh"), source $source, seed $seed, 3 holes of radius $radius" \
    "* sqrt(area): $vertices vertices, shadow $shadow; E_hole fmm $e_fmm %," \
    "open-boundary $e_ob %"
}
summary_of() { cat "$WORK/$1/summary.txt"; }
three_panels() { # three_panels NAME: PANELS=(the arguments of fmm | open-boundary | closed)
  local d=$WORK/$1
  PANELS=(--field "$d/fmm.txt" --label fmm --field "$d/open-boundary.txt" --label open-boundary
    --field "$d/closed.txt" --label "fmm, closed mesh" --mark "$(cat "$d/source.txt")")
}

echo "figures: Fig. 1/9 and Fig. 6(c), the bunny"
holed_case bunny "$MESHES/bunny.obj" 13443 27 0.09
d=$WORK/bunny
read -r _ _ _ _ focus <<<"$(summary_of bunny)"
three_panels bunny
render fig01_bunny.png "$d/holed.obj" "${PANELS[@]}" --width 420 --height 420
render fig01_bunny_closeup.png "$d/holed.obj" "${PANELS[@]}" --focus "$focus" --zoom 1.8 \
  --isolines 30 --width 380 --height 380
render fig06c_shadow.png "$d/holed.obj" --field "$d/fmm.txt" --label fmm \
  --field "$d/open-boundary.txt" --label open-boundary --shadow "$d/shadow.txt" \
  --mark "$(cat "$d/source.txt")" --width 420 --height 420

echo "figures: Fig. 13, four models"
# name mesh source seed radius view up zoom width height
fig13_cases=(
  "buddha $MESHES/buddha.obj 6212 23 0.08 0,-1,0 0,0,1 1.3 300 460"
  "lucy $MESHES/lucy.obj 21256 9 0.08 0,0,1 0,1,0 2.2 300 460"
  "bimba $MESHES/bimba.obj 7717 13 0.08 1,0,0.5 0,1,0 1 380 380"
  "bunny13 $MESHES/bunny.obj 12508 8 0.08 0,0,1 0,1,0 1.6 380 380"
)
for case in "${fig13_cases[@]}"; do
  read -r name mesh source seed radius view up zoom width height <<<"$case"
  holed_case "$name" "$mesh" "$source" "$seed" "$radius"
  d=$WORK/$name
  read -r _ _ _ _ focus <<<"$(summary_of "$name")"
  three_panels "$name"
  close_up=()
  [ "$zoom" = 1 ] || close_up=(--focus "$focus" --zoom "$zoom")
  render "fig13_$name.png" "$d/holed.obj" "${PANELS[@]}" --view "$view" --up "$up" \
    "${close_up[@]}" --isolines 30 --width "$width" --height "$height"
done

echo "figures: Fig. 10, mean error against lambda (open_boundary_ablation --lambda-sweep)"
"$BUILD_DIR/bench/open_boundary_ablation" --meshes "$MESHES" --seeds 6 --lambda-sweep \
  --csv "$WORK/lambda.csv" | tee "$WORK/lambda.txt" | sed 's/^/  /'
python3 - "$WORK/lambda.csv" "$WORK/fig10.dat" <<'PY'
import collections, csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
meshes = sorted({r["mesh"] for r in rows})
lambdas = sorted({float(r["lambda"]) for r in rows})
open_error = collections.defaultdict(list)
fmm_error = collections.defaultdict(list)
fill_error = collections.defaultdict(list)
for r in rows:
    open_error[(r["mesh"], float(r["lambda"]))].append(100 * float(r["e_hole_open"]))
    if float(r["lambda"]) == lambdas[0]:
        fmm_error[r["mesh"]].append(100 * float(r["e_hole_fmm"]))
        fill_error[r["mesh"]].append(100 * float(r["e_hole_fill"]))
mean = lambda v: sum(v) / len(v)
with open(sys.argv[2], "w") as out:
    # Columns: lambda, then open-boundary per mesh, then fmm per mesh and the CGAL fill baseline
    # per mesh (both flat in lambda).
    out.write("lambda " + " ".join(meshes) + " " + " ".join(f"{m}_fmm" for m in meshes) + " " +
              " ".join(f"{m}_fill" for m in meshes) + "\n")
    for lam in lambdas:
        out.write(f"{lam} " + " ".join(f"{mean(open_error[(m, lam)]):.5f}" for m in meshes) + " " +
                  " ".join(f"{mean(fmm_error[m]):.5f}" for m in meshes) + " " +
                  " ".join(f"{mean(fill_error[m]):.5f}" for m in meshes) + "\n")
PY
num_meshes=$(head -1 "$WORK/fig10.dat" | awk '{ print (NF - 1) / 3 }')
# The y range spans every series (open-boundary, plain fmm and the fill baseline of every mesh),
# with a margin on the log scale, so no line falls outside the picture.
read -r y_low y_high < <(awk 'NR > 1 { for (i = 2; i <= NF; ++i) { if (lo == "" || $i < lo) lo = $i;
  if (hi == "" || $i > hi) hi = $i } } END { printf "%g %g\n", lo / 1.5, hi * 1.5 }' "$WORK/fig10.dat")
gnuplot <<GP
set encoding utf8
set terminal pngcairo size 900,560 font "sans,12"
set output "$IMAGES/fig10_lambda.png"
set title "Mean E_{hole} against λ (3 holes of radius 0.07 sqrt(area), 6 seeds per mesh)"
set xlabel "λ (queue priority: λ D_1 + (1 − λ) D)"
set ylabel "mean E_{hole} (%)"
set logscale y
set yrange [$y_low:$y_high]
set xrange [-0.05:1.3]
set xtics 0,0.25,1
set key right center title "solid: open-boundary\ndashed: plain fmm\ndotted: CGAL fill + fmm" font ",10"
set grid ytics mytics
colours="#1f77b4 #ff7f0e #2ca02c #d62728 #9467bd #8c564b #e377c2 #17becf"
do for [i=1:words(colours)] { set linetype i lc rgb word(colours, i) }
plot for [i=2:$((num_meshes + 1))] "$WORK/fig10.dat" using 1:i with linespoints lw 2 pt 7 \
       lc (i - 1) title columnheader(i) noenhanced, \
     for [i=$((num_meshes + 2)):$((2 * num_meshes + 1))] "$WORK/fig10.dat" using 1:i \
       with lines dt 2 lw 1.5 lc (i - 1 - $num_meshes) notitle, \
     for [i=$((2 * num_meshes + 2)):$((3 * num_meshes + 1))] "$WORK/fig10.dat" using 1:i \
       with lines dt 3 lw 2 lc (i - 1 - 2 * $num_meshes) notitle
GP
printf '%s\t%s\n' fig10_lambda.png \
  "$BUILD_DIR/bench/open_boundary_ablation --meshes $MESHES --seeds 6 --lambda-sweep --csv $WORK/lambda.csv, then gnuplot" \
  >>"$RENDERS"
echo "  wrote $IMAGES/fig10_lambda.png ($(($(stat -c %s "$IMAGES/fig10_lambda.png") / 1024)) KB)"

echo "figures: Fig. 12, one holed sphere at three resolutions"
for level in 4 5 6; do
  d=$WORK/sphere$level
  mkdir -p "$d"
  python3 scripts/holed_icosphere.py "$level" "$d/sphere" | sed 's/^/  /'
  "$G" compute "$d/sphere_closed.obj" --source 0 --method fmm --output "$d/closed_full.txt" \
    >/dev/null
  for method in fmm open-boundary; do
    "$G" compute "$d/sphere_holed.obj" --source 0 --method "$method" --output "$d/$method.txt" \
      >/dev/null
  done
  # The same camera and colour range at every level (distances on the unit sphere are <= pi).
  render "fig12_sphere_level$level.png" "$d/sphere_holed.obj" --field "$d/fmm.txt" --label fmm \
    --field "$d/open-boundary.txt" --label open-boundary --mark 0 --view 0.2,0.5,1 \
    --min-value 0 --max-value 3.14159 --width 300 --height 300
done
python3 - "$WORK" >"$WORK/fig12.md" <<'PY'
import math, sys
work = sys.argv[1]
levels = [4, 5, 6]
def read(path):
    return [float(x) for x in open(path)]
def positions(path):
    return [tuple(map(float, l.split()[1:4])) for l in open(path) if l.startswith("v ")]
rows, fields, maps = [], {}, {}
for level in levels:
    d = f"{work}/sphere{level}"
    closed_pos = positions(f"{d}/sphere_closed.obj")
    original = [int(x) for x in open(f"{d}/sphere_holed.map")]
    s = closed_pos[0]
    # Exact distance on the unit sphere: the great-circle angle to the source.
    exact = [math.acos(max(-1.0, min(1.0, sum(a * b for a, b in zip(p, s))))) for p in closed_pos]
    closed = read(f"{d}/closed_full.txt")
    fmm, ob = read(f"{d}/fmm.txt"), read(f"{d}/open-boundary.txt")
    def mean_rel(field, reference, index):
        e = [abs(v - reference[i]) / reference[i] for v, i in zip(field, index)
             if reference[i] > 0 and math.isfinite(v)]
        return 100 * sum(e) / len(e)
    identity = list(range(len(closed)))
    e_fmm, e_ob = mean_rel(fmm, closed, original), mean_rel(ob, closed, original)
    rows.append((level, len(closed), len(fmm), mean_rel(closed, exact, identity), e_fmm, e_ob,
                 e_ob / e_fmm, mean_rel(ob, exact, original)))
    fields[level] = {o: (a, b) for o, a, b in zip(original, fmm, ob)}
# The vertices of level 4 exist at every level, at the same place: compare the fields there.
shared = sorted(set.intersection(*(set(f) for f in fields.values())) & set(range(2562)))
finest = fields[levels[-1]]
print("| level | vertices (closed) | vertices (holed) | E_exact of fmm, closed | E_hole fmm "
      "| E_hole open-boundary | ratio | E_exact of open-boundary, holed "
      "| open-boundary vs level 6 on the shared vertices |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for level, vc, vh, e_closed, e_fmm, e_ob, ratio, e_ob_exact in rows:
    f = fields[level]
    gaps = [abs(f[v][1] - finest[v][1]) / finest[v][1] for v in shared if finest[v][1] > 0]
    versus = "—" if level == levels[-1] else f"mean {100 * sum(gaps) / len(gaps):.3f} %, max {100 * max(gaps):.2f} %"
    print(f"| {level} | {vc} | {vh} | {e_closed:.3f} % | {e_fmm:.3f} % | {e_ob:.3f} % "
          f"| {ratio:.2f} | {e_ob_exact:.3f} % | {versus} |")
print(f"\n({len(shared)} shared vertices: the level-4 vertices that every holed mesh kept.)")
PY
sed 's/^/  /' "$WORK/fig12.md"


echo "figures: a geodesic path across a hole, and plain fmm's detour"
# On the bunny of Fig. 1, from the source to the vertex where the two fields differ most: its
# path crosses a hole.
d=$WORK/bunny
read -r _ _ _ _ focus <<<"$(summary_of bunny)"
for method in fmm open-boundary; do
  "$G" path "$d/holed.obj" --source "$(cat "$d/source.txt")" --target "$focus" \
    --method "$method" --output "$d/path_$method.obj" >"$d/path_$method.out"
done
render fig_path_across_hole.png "$d/holed.obj" --field "$d/fmm.txt" --label fmm \
  --path "$d/path_fmm.obj" --field "$d/open-boundary.txt" --label open-boundary \
  --path "$d/path_open-boundary.obj" --mark "$(cat "$d/source.txt")" --focus "$focus" \
  --zoom 1.4 --width 420 --height 420

echo "figures: geodesic paths against CGAL's exact paths"
# exact_paths NAME MESH SOURCE TARGET...: the engine's paths (plain fmm field, the default
# straightening) and CGAL's exact ones from the same targets, and the worst length ratio.
exact_paths() {
  local name=$1 mesh=$2 source=$3
  shift 3
  local d=$WORK/paths_$name targets=()
  mkdir -p "$d"
  for t in "$@"; do targets+=(--target "$t"); done
  "$G" compute "$mesh" --source "$source" --method fmm --output "$d/fmm.txt" >/dev/null
  "$G" path "$mesh" --source "$source" "${targets[@]}" --method fmm --output "$d/ours.obj" \
    >"$d/ours.out"
  "$BUILD_DIR/bench/exact_path" "$mesh" --source "$source" "${targets[@]}" \
    --output "$d/exact.obj" >"$d/exact.out"
  paste <(grep -o '^path [0-9]*: length [0-9.e+-]*' "$d/ours.out" | awk '{print $4}') \
    <(grep -o 'exact length [0-9.e+-]*' "$d/exact.out" | awk '{print $3}') |
    awk '{ r = $1 / $2; if (r > worst) worst = r; sum += r } END {
      printf "%d paths, length / exact: mean %.5f, worst %.5f\n", NR, sum / NR, worst }' \
    >"$d/summary.txt"
  echo "  $name: $(cat "$d/summary.txt")"
}
# The bunny from the middle of its flank to eight targets spread over the side in view.
exact_paths bunny "$MESHES/bunny.obj" 8755 10002 2458 7599 6300 11666 991 11720 10420
d=$WORK/paths_bunny
render fig_paths_exact_bunny.png "$MESHES/bunny.obj" --field "$d/fmm.txt" \
  --label "geodesic path (fmm)" --path "$d/ours.obj" --field "$d/fmm.txt" --label "CGAL exact" \
  --path "$d/exact.obj" --mark 8755 --width 420 --height 420
# The worst pair of bench/path_accuracy before the retrace of long paths, seen along the robe's
# folds.
exact_paths buddha "$MESHES/buddha.obj" 10223 1530
d=$WORK/paths_buddha
render fig_paths_exact_buddha.png "$MESHES/buddha.obj" --field "$d/fmm.txt" \
  --label "geodesic path (fmm)" --path "$d/ours.obj" --field "$d/fmm.txt" --label "CGAL exact" \
  --path "$d/exact.obj" --mark 10223 --mark 1530 --focus 4007 --zoom 5 --view 0,-1,-0.6 \
  --up 0,0,1 --width 360 --height 360

# ---------------------------------------------------------------------------- docs/figures.md --
command_of() { awk -F '\t' -v png="$1" '$1 == png { print $2 }' "$RENDERS"; }
caption_numbers() { # caption_numbers NAME -> "E_hole: fmm X %, open-boundary Y %"
  read -r e_fmm e_ob shadow vertices _ <<<"$(summary_of "$1")"
  echo "E_hole (mean relative error against fmm on the closed mesh, $vertices vertices):" \
    "fmm $e_fmm %, open-boundary $e_ob %; shadow region $shadow vertices"
}
figure() { # figure PNG CAPTION
  # shellcheck disable=SC2016  # the backticks are Markdown
  printf '![%s](images/%s)\n\n%s\n\n```sh\n%s\n```\n\n' "$1" "$1" "$2" "$(command_of "$1")"
}
{
  cat <<'MD'
# Figures

The paper's figures, redrawn with this engine by `scripts/make-figures.sh` (which also wrote this
page: every number below is what that run measured). Each picture comes from `geodesic render`
(orthographic camera, one camera and one colour range for all panels of an image; viridis from
purple = near to yellow = far; dark isolines at evenly spaced distances; light grey is the inside
of the surface seen through a hole, white the background; the red dot is the source). The
commands below are those the script ran (paths under `out/figures/`, written by the same run).

Holes are punched by `geodesic punch` (3 geodesic balls, radius given as a fraction of
sqrt(surface area), fixed seeds), and the third panel is plain fast marching on the *closed*
mesh, restricted to the vertices of the holed one: the field the holes hide, which the
open-boundary method tries to recover. E_hole is defined in [algorithm.md](algorithm.md).

## Fig. 1 / Fig. 9: plain fast marching bends around holes, open-boundary crosses them

MD
  figure fig01_bunny.png "Bunny with 3 holes. $(caption_numbers bunny)."
  figure fig01_bunny_closeup.png "The same, zoomed on the shadow of the largest hole (30 isolines): \
fmm's isolines wrap around the rim; open-boundary's cross the hole as on the closed mesh."
  cat <<'MD'
## Fig. 6(c): the shadow region

MD
  figure fig06c_shadow.png "Orange: the shadow, the vertices whose plain-fmm value came through a \
hole's rim; only these are re-marched by open-boundary. Left fmm, right open-boundary."
  cat <<'MD'
## Geodesic paths: across a hole, and around it

MD
  path_fmm=$(grep -o 'length [0-9.e+-]*' "$WORK/bunny/path_fmm.out" | head -1)
  path_ob=$(grep -Eo 'length [0-9.e+-]+ to source [0-9]+, across holes [0-9.e+-]+ \([0-9.]+ %\)' \
    "$WORK/bunny/path_open-boundary.out" | sed 's/ to source [0-9]*//' | head -1)
  figure fig_path_across_hole.png "The path from the source to the vertex where the two fields \
differ most (geodesic path, pink): plain fmm's walks around the hole ($path_fmm), \
open-boundary's crosses it on the hole's fill ($path_ob)."
  cat <<'MD'
## Geodesic paths against CGAL's exact paths

`geodesic path` (the plain fmm field's descent, pulled taut by the funnel and re-routed round
vertices; pink) beside CGAL's exact shortest paths (`bench/exact_path`, Surface_mesh_shortest_path)
between the same points, drawn over the same fmm field.

MD
  figure fig_paths_exact_bunny.png "Bunny, from the red dot to eight targets on the side in view: \
$(cat "$WORK/paths_bunny/summary.txt")."
  figure fig_paths_exact_buddha.png "Buddha, the pair bench/path_accuracy measured worst before \
paths were retraced (source 10223, target 1530, both marked; the target is hidden in a fold): \
$(cat "$WORK/paths_buddha/summary.txt"). Descended from the target, the path went round the folds \
of the robe another way (1.0214 of the exact length, and 0.7 % longer than the field's value \
there); traced again from the source (GeodesicPathOptions::retrace_long_paths) it takes the exact \
route."
  cat <<'MD'
## Fig. 10: mean error against λ

MD
  figure fig10_lambda.png "Mean E_hole of open-boundary (solid), of plain fmm (dashed) and of the \
CGAL fill + fmm (dotted) per mesh for λ in {0, 0.25, 0.5, 0.75, 1}. The default model, the \
marched fill, orders its queue by distance and corrects its labels to convergence, so it does not \
read λ and its lines are flat; λ orders the paper's shadow re-march (--patch-model none and the \
pairwise models), whose result also hardly depends on it. The paper's optimum is not reproduced \
(see [algorithm.md](algorithm.md))."
  echo "The table the benchmark printed:"
  echo
  grep '^|' "$WORK/lambda.txt"
  echo
  cat <<'MD'
## Fig. 12: one shape, three resolutions

A unit icosphere at subdivision levels 4, 5 and 6, with three holes cut at the same places
(spherical caps; `scripts/holed_icosphere.py`), source at the same vertex. The exact distance is
the great-circle angle, so E_exact needs no external reference here.

MD
  for level in 4 5 6; do
    printf '![level %s](images/fig12_sphere_level%s.png) ' "$level" "$level"
  done
  printf '\n\nLevels 4, 5, 6 (left to right), each fmm | open-boundary.\n\n'
  cat "$WORK/fig12.md"
  printf '\n```sh\n'
  for level in 4 5 6; do command_of "fig12_sphere_level$level.png"; done
  printf '```\n\n'
  cat <<'MD'
## Fig. 13: four models

fmm | open-boundary | fmm on the closed mesh; close-ups are centred on the vertex where fmm and
open-boundary differ most.

MD
  for case in "${fig13_cases[@]}"; do
    read -r name mesh source seed _ <<<"$case"
    figure "fig13_$name.png" "$(basename "$mesh"), source vertex $source, seed $seed. \
$(caption_numbers "$name")."
  done
} >docs/figures.md
echo "figures: wrote docs/figures.md and $(find "$IMAGES" -name 'fig*.png' | wc -l) figures in $IMAGES/"
