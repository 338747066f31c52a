#!/usr/bin/env bash
# Regenerates the measured part of docs/benchmarks.md: builds the benchmark programs (Release) and
# runs them with fixed seeds on the shared meshes.
#
#   scripts/run-benchmarks.sh [--quick] [--build-dir DIR] [--meshes DIR] [--held-out DIR] [--jobs N]
#
#   --quick        bunny and camel, 3 seeds (2 for Table 1), no lambda sweep, short speed runs
#                  (a few minutes); writes BUILD/bench-results/benchmarks.md and leaves docs/ alone
#   --build-dir    build directory (default: build-bench in the repository)
#   --meshes       folder of closed meshes (default: $GEODESIC_MESHES, else ../shared/meshes
#                  beside the checkout)
#   --held-out     folder of closed meshes none of the method's choices was tuned on (default:
#                  $GEODESIC_HELD_OUT_MESHES; scripts/get-held-out-meshes.sh collects twelve):
#                  settings A and B run on them too, E_hole only (no CGAL ground truth)
#   --jobs N       threads for the build and for exact fields not cached yet (default: nproc)
#
# Exact geodesic fields (CGAL, the E_exact ground truth) are cached in BUILD/exact-geodesics-cache;
# a first full run spends most of its time filling it (10-15 minutes on 2 cores). The Table 1 step
# (paper_table) always recomputes the exact fields of its holed meshes, since their computation is
# what it times: about 5 minutes of a full run on 2 cores.
# scripts/reproduce-evaluation.sh runs this and then scripts/make-figures.sh.
# Only the part of docs/benchmarks.md between the "engine benchmarks" markers is rewritten, so
# other sections of that file survive a regeneration.
set -euo pipefail

source "$(dirname "${BASH_SOURCE[0]}")/bench-args.sh"
parse_bench_args run-benchmarks "$@"

"$root/scripts/install-deps.sh" --bench

# Tests and the service are not needed here; leaving them out keeps the build short.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DGEODESIC_BUILD_TESTS=OFF -DGEODESIC_BUILD_SERVICE=OFF >/dev/null
cmake --build "$build" -j "$jobs" \
  --target accuracy_harness update_rule_accuracy fmm_speed exact_reference_check paper_table \
  path_accuracy

out="$build/bench-results"
rm -rf "$out"  # no stale result of an earlier run may reach the report
mkdir -p "$out"
bin="$build/bench"
rel_bin="$(realpath -m --relative-to="$root" "$bin")"

if [ "$quick" -eq 1 ]; then
  mesh_args=(--meshes "$meshes" --meshes-list bunny,camel)
  seeds_a=3; seeds_b=3; sweep_args=(); speed_args=(--benchmark_min_time=0.1)
  reference_args=()
  table_args=(--meshes "$meshes" --meshes-list bunny,camel --seeds 2 --min-seconds 0.1)
  path_args=(--meshes "$meshes" --meshes-list bunny,camel --pairs 3 --speed-mesh camel)
else
  mesh_args=(--meshes "$meshes")
  seeds_a=5; seeds_b=8
  sweep_args=(--lambda-sweep 0:1:0.1 --lambda-csv "$out/lambda-sweep.csv")
  speed_args=(--grid 1000 --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true
    --benchmark_report_aggregates_only=true)
  reference_args=(--no-cache)  # recompute, so the check is of the current CGAL code
  table_args=(--meshes "$meshes" --seeds 3)
  path_args=(--meshes "$meshes" --pairs 8 --speed-mesh lucy)
fi

# run_step NAME COMMAND...: runs it, keeps its output in $out/NAME.log, and records the command
# (with paths relative to the repository) and its wall time for the report.
declare -A step_command step_seconds step_status
run_step() {
  local name="$1"; shift
  local shown="${*//$bin/$rel_bin}"
  shown="${shown//$meshes/$(realpath -m --relative-to="$root" "$meshes")}"
  shown="${shown//$out/$(realpath -m --relative-to="$root" "$out")}"
  [ -n "$held_out" ] && shown="${shown//$held_out/HELD_OUT}"
  echo "== $name: $shown" >&2
  local start=$SECONDS status=0
  "$@" > "$out/$name.log" || status=$?
  step_command[$name]="$shown"
  step_seconds[$name]=$((SECONDS - start))
  step_status[$name]=$status
  cat "$out/$name.log"
  [ "$status" -eq 0 ] || echo "run-benchmarks: $name exited with $status" >&2
}

load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
run_step reference "$bin/exact_reference_check" "${reference_args[@]}" --markdown "$out/reference.md"
run_step update_rules "$bin/update_rule_accuracy" "${mesh_args[@]}" --seeds "$seeds_b" \
  --jobs "$jobs" --csv "$out/update-rules.csv" --markdown "$out/update-rules.md"
run_step holes_a "$bin/accuracy_harness" "${mesh_args[@]}" --seeds "$seeds_a" --holes 3 \
  --radius 0.05:0.1 --exact --exact-jobs "$jobs" --csv "$out/holes-a.csv" \
  --markdown "$out/holes-a.md"
run_step holes_b "$bin/accuracy_harness" "${mesh_args[@]}" --seeds "$seeds_b" --holes 1:5 \
  --radius 0.03:0.12 --exact --exact-jobs "$jobs" "${sweep_args[@]}" --csv "$out/holes-b.csv" \
  --markdown "$out/holes-b.md"
if [ -n "$held_out" ]; then
  held_args=(--meshes "$held_out")
  [ "$quick" -eq 1 ] && held_args+=(--meshes-list spot,homer)
  run_step held_a "$bin/accuracy_harness" "${held_args[@]}" --seeds "$seeds_a" --holes 3 \
    --radius 0.05:0.1 --csv "$out/held-out-a.csv" --markdown "$out/held-out-a.md"
  run_step held_b "$bin/accuracy_harness" "${held_args[@]}" --seeds "$seeds_b" --holes 1:5 \
    --radius 0.03:0.12 --csv "$out/held-out-b.csv" --markdown "$out/held-out-b.md"
fi
# Table 1 runs every method in a child process of its own, one at a time, so that the children
# do not compete with each other for the cores they are timed on.
run_step table1 "$bin/paper_table" "${table_args[@]}" --exact-jobs "$jobs" \
  --work-dir "$out/table1-meshes" --csv "$out/table1.csv" --markdown "$out/table1.md"
# Paths: 8 pairs per mesh; their sources are update_rule_accuracy's, whose exact fields it cached.
run_step paths "$bin/path_accuracy" "${path_args[@]}" --exact-jobs "$jobs" --markdown "$out/paths.md"
run_step speed "$bin/fmm_speed" "${mesh_args[@]}" "${speed_args[@]}" \
  --benchmark_out="$out/speed.json" --benchmark_out_format=json --markdown "$out/speed.md"

docs="$root/docs"
if [ "$quick" -eq 1 ]; then
  target="$out/benchmarks.md"
  image_dir="$out"
else
  target="$docs/benchmarks.md"
  image_dir="$docs/images"
fi
mkdir -p "$image_dir"

# The lambda curve (paper Fig. 10) as a picture, when gnuplot is present.
lambda_png=""
if [ -s "$out/lambda-sweep.csv" ] && command -v gnuplot >/dev/null; then
  lambda_png="$image_dir/lambda-sweep.png"
  columns=$(head -1 "$out/lambda-sweep.csv" | tr ',' '\n' | wc -l)
  gnuplot <<EOF
set terminal pngcairo size 900,560 noenhanced
set output "$lambda_png"
set datafile separator ","
set key outside right
set xlabel "lambda (weight of the plain FMM field in the priority)"
set ylabel "mean E_hole(open-boundary) %"
set logscale y
set grid
plot for [i=2:$((columns - 1))] "$out/lambda-sweep.csv" using 1:i with linespoints lw 2 title columnhead(i), \
  "$out/lambda-sweep.csv" using 1:$columns with linespoints lw 4 dt 2 lc rgb "black" title "all meshes"
EOF
fi

cpu_model="$(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1)"
commit="$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo "none yet")"
dirty=""
[ -n "$(git -C "$root" status --porcelain 2>/dev/null | head -1)" ] && dirty=" (with uncommitted changes)"
command_line="scripts/run-benchmarks.sh"
[ "$quick" -eq 1 ] && command_line+=" --quick"

section="$out/section.md"
{
  echo "<!-- BEGIN engine benchmarks: generated by $command_line; edit the script, not this part -->"
  echo
  echo "Regenerate with \`$command_line\` (builds Release, fixed seeds; exact fields are cached in"
  echo "the build directory, so a first run spends 10-15 minutes more, in CGAL, than the next ones),"
  echo "or everything, these tables and the figures of docs/figures.md, with"
  echo "\`scripts/reproduce-evaluation.sh\`."
  echo "Step times below are those of this run. Google Benchmark's warning that its library \"was"
  echo "built as DEBUG\" is about Debian's libbenchmark package, not about the measured code."
  echo
  echo "| machine fact | value |"
  echo "|---|---|"
  echo "| CPU | $cpu_model |"
  echo "| cores | $(nproc) (shared with other work; load average at start: $load_before) |"
  echo "| date | $(date -u '+%Y-%m-%d %H:%M UTC') |"
  echo "| compiler | $(c++ --version | head -1) |"
  echo "| commit | $commit$dirty |"
  echo "| meshes | \`$(realpath -m --relative-to="$root" "$meshes")\` |"
  echo
  echo "Metrics (docs/algorithm.md): E_hole(X) = mean over the holed mesh M' of"
  echo "|D_X(M') - D_fmm(M)| / D_fmm(M), against plain FMM on the closed mesh M; E_exact(X) = the same"
  echo "against exact polyhedral distance on M (CGAL Surface_mesh_shortest_path). Ratio ="
  echo "E_hole(open-boundary) / E_hole(fmm). Sources, hole counts and radii are drawn from the seed"
  echo "with SplitMix64 (bench/bench_common.h), so every run and every program uses the same ones."
  echo
  echo "## Table 1: time, memory and error per method"
  echo
  echo "The paper's Table 1 on this engine: on each shared mesh with holes punched at fixed seeds,"
  echo "exact polyhedral distance on the holed mesh (CGAL; it stands where the paper has VTP),"
  echo "plain FMM, and open-boundary FMM timed as the paper does, reference (the plain FMM field)"
  echo "+ correction (the rest of the open-boundary solve). E_exact is the paper's E_avg: the"
  echo "mean relative error against exact distance on the closed mesh, over the vertices of the"
  echo "holed mesh. E_exact of the two FMM columns includes plain FMM's own error on the closed"
  echo "mesh (E_exact fmm(M) in the second table), which exact distance does not have. The machine"
  echo "is shared (see above): compare times within this run; fmm ms and the reference part of"
  echo "open ms are the same computation timed in two children, so their difference shows the noise."
  echo
  echo "\`${step_command[table1]}\` (${step_seconds[table1]} s)"
  echo
  cat "$out/table1.md"
  echo
  echo "The paper's own Table 1, for comparison: measured on the authors' machine (1.80 GHz Core"
  echo "i5, 8 GB) with their meshes and their holes, in seconds and MB; E_avg is their mean error."
  echo "Their meshes are coarser (the bunny has 10K faces, ours 28.6K); Campen et al.'s method"
  echo "and the Bottle model have no counterpart here."
  echo
  echo "| model (paper) | VTP s | VTP RAM MB | VTP E_avg | Campen s | Campen RAM MB | Campen E_avg | FMM s | FMM RAM MB | FMM E_avg | Ours s | Ours RAM MB | Ours E_avg |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  echo "| Bunny (10K faces) | 0.97 | 11/11 | 0.148% | 2.71 | 20/23 | 0.057% | 1.40 | 11/14 | 0.158% | 1.4 + 0.56 | 11/14 | 0.034% |"
  echo "| Camel (18K faces) | 1.87 | 18/18 | 0.056% | 3.87 | 30/37 | 0.021% | 1.80 | 17/28 | 0.068% | 1.8 + 0.63 | 18/28 | 0.016% |"
  echo "| Bottle (20K faces) | 2.03 | 20/20 | 0.136% | 3.72 | 42/46 | 0.021% | 1.81 | 17/28 | 0.149% | 1.81 + 0.62 | 18/28 | 0.026% |"
  echo "| Bimba (32K faces) | 2.98 | 28/28 | 0.090% | 4.67 | 49/51 | 0.021% | 2.88 | 25/41 | 0.098% | 2.88 + 0.98 | 25/41 | 0.009% |"
  echo "| Kitten (38K faces) | 3.26 | 34/34 | 0.130% | 5.05 | 51/57 | 0.027% | 4.18 | 29/47 | 0.132% | 4.18 + 0.71 | 29/47 | 0.013% |"
  echo
  echo "## Ground truth: CGAL against MMP"
  echo
  echo "CGAL's exact distances compared with the exact MMP distances shipped with the meshes"
  echo "(\`reference/*.ref\`, column 1); the last column is the"
  echo "E_exact of the reference's own fast marching (column 2) for scale."
  echo
  echo "\`${step_command[reference]}\` (${step_seconds[reference]} s)"
  echo
  cat "$out/reference.md"
  echo
  echo "## Plain FMM: planar against virtual-source update (E_exact, closed meshes)"
  echo
  echo "\`${step_command[update_rules]}\` (${step_seconds[update_rules]} s)"
  echo
  cat "$out/update-rules.md"
  echo
  echo "## Hole error: open-boundary against plain FMM"
  echo
  echo "### Setting A: 3 holes, radius 0.05-0.1"
  echo
  echo "\`${step_command[holes_a]}\` (${step_seconds[holes_a]} s)"
  echo
  cat "$out/holes-a.md"
  echo
  echo "### Setting B: 1-5 holes, radius 0.03-0.12, with the lambda sweep"
  echo
  echo "\`${step_command[holes_b]}\` (${step_seconds[holes_b]} s)"
  echo
  cat "$out/holes-b.md"
  if [ -n "$lambda_png" ]; then
    echo
    echo "![mean E_hole(open-boundary) against lambda]($(realpath -m --relative-to="$(dirname "$target")" "$lambda_png"))"
  fi
  echo
  echo "### Meshes held out"
  echo
  if [ -n "$held_out" ]; then
    echo "Settings A and B on closed meshes that none of the method's choices was tuned on"
    echo "(\`scripts/get-held-out-meshes.sh DIR\` collects them from two public collections of test"
    echo "meshes; \`--held-out DIR\` runs these steps), E_hole only."
    echo
    echo "Setting A: \`${step_command[held_a]}\` (${step_seconds[held_a]} s)"
    echo
    cat "$out/held-out-a.md"
    echo
    echo "Setting B: \`${step_command[held_b]}\` (${step_seconds[held_b]} s)"
    echo
    cat "$out/held-out-b.md"
  else
    echo "Not run: no folder of held-out meshes was given (\`--held-out DIR\`, filled by"
    echo "\`scripts/get-held-out-meshes.sh DIR\`)."
  fi
  echo
  echo "## Geodesic paths against exact distance"
  echo
  echo "The path from a target back to its source (core/geodesic_path.h): the field's descent"
  echo "face by face gives a strip of faces, the funnel pulls the path taut in the unfolded strip,"
  echo "and where it bends round a vertex whose other side has less than pi of surface the strip"
  echo "is re-routed round that side and the funnel run again; a path that comes out more than"
  echo "0.4 % longer than the field's value at its target is traced again from its source, along"
  echo "a march from the target confined to where a shorter route can run, and the shorter kept"
  echo "(the default; GeodesicPathOptions::retrace_long_paths). Sources are the update-rule"
  echo "step's (SourceFromSeed 1-8); each pair costs one exact single-source field."
  echo
  echo "\`${step_command[paths]}\` (${step_seconds[paths]} s)"
  echo
  cat "$out/paths.md"
  echo
  echo "## Speed"
  echo
  echo "On this shared machine even CPU time grows when the other core is busy (shared caches and"
  echo "memory bandwidth, hypervisor steal), by up to about 40 % between runs: compare the ratios"
  echo "within one run rather than absolute times across runs."
  echo
  echo "\`${step_command[speed]}\` (${step_seconds[speed]} s)"
  echo
  cat "$out/speed.md"
  echo
  failed=""
  steps=(reference update_rules holes_a holes_b table1 paths speed)
  [ -n "$held_out" ] && steps+=(held_a held_b)
  for name in "${steps[@]}"; do
    [ "${step_status[$name]}" -eq 0 ] || failed+=" $name (exit ${step_status[$name]})"
  done
  if [ -n "$failed" ]; then
    echo "Steps that did not finish cleanly:$failed; see their logs in the build directory."
    echo
  fi
  echo "<!-- END engine benchmarks -->"
} > "$section"

# Replace the generated block, keeping everything around it.
python3 - "$target" "$section" <<'EOF'
import pathlib, re, sys
target, section = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]).read_text()
old = target.read_text() if target.exists() else ""
pattern = re.compile(r"<!-- BEGIN engine benchmarks.*?<!-- END engine benchmarks -->\n?", re.S)
if pattern.search(old):
    new = pattern.sub(lambda _: section, old, count=1)
else:
    body = re.sub(r"\A# Benchmarks\s*\n", "", old)
    new = "# Benchmarks\n\n" + section + ("\n" + body if body.strip() else "")
target.write_text(new)
EOF
echo "run-benchmarks: wrote $target" >&2
