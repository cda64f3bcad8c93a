#!/usr/bin/env bash
# Refreshes docs/results from runs: the only thing that writes there. Every graph writes into its
# own run folder (topspin run --out); this script runs the graphs whose outputs are committed,
# copies each output to its name in docs/results and prints which run and file each came from.
#
#   scripts/refresh_results.sh [--build DIR] [--runs DIR] [--interfaces LIST] [--seeds LIST]
#                              [--learning LIST] GROUP...
#
# GROUP: estimation (the estimator A/B tables and CSVs on simulated and real flights, the
# uncalibrated A/B, the simulated model calibration), vision (the simulated vision tables and
# the example frames of docs/vision-nodes.md),
# drills (the six drills, seed 1, and their learning curves), drill-seeds (seeds 2-6 of every
# drill, docs/learning.md), robot (chapter 4.5 tables, topspin-motion-experiments),
# interfaces (the serve and I-play drills over joint RSI, Cartesian RSI with and without the
# planner's joint fallback, and EKI, learning on and off: docs/results/learning_interfaces.md
# and .csv, docs/learning.md "Learning over each interface"), all.
# For interfaces, --interfaces (default joint,cartesian,cartesian_only,eki), --seeds (1,2,3) and
# --learning (on,off) select the rows to run; the rows not selected stay as they are in the
# committed CSV, so `--interfaces eki` reruns the EKI rows alone. Each row names its build.
# Afterwards `git diff --stat docs/results` shows what changed; the docs that quote the numbers
# (docs/estimation.md, docs/learning.md, docs/robot.md, docs/vision.md) are updated by hand.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$root/build
runs=""
groups=()
interfaces=joint,cartesian,cartesian_only,eki
seeds=1,2,3
learning=on,off
while (($#)); do
  case $1 in
    --build) build=$(cd "$2" && pwd); shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --interfaces) interfaces=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --learning) learning=$2; shift 2 ;;
    -h|--help) sed -n '2,21p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    estimation|vision|drills|drill-seeds|robot|interfaces) groups+=("$1"); shift ;;
    all) groups+=(estimation vision drills drill-seeds robot interfaces); shift ;;
    *) echo "refresh_results.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
((${#groups[@]})) || { echo "refresh_results.sh: name at least one group (see --help)" >&2; exit 2; }
# list_of NAME VALUE ALLOWED...: VALUE split at commas; every item must be one of ALLOWED.
list_of() {
  local name=$1 value=$2 item
  shift 2
  IFS=, read -r -a items <<<"$value"
  ((${#items[@]})) || { echo "refresh_results.sh: --$name is empty" >&2; exit 2; }
  for item in "${items[@]}"; do
    [[ " $* " == *" $item "* ]] || { echo "refresh_results.sh: --$name: '$item' is not one of: $*" >&2; exit 2; }
  done
}
list_of interfaces "$interfaces" joint cartesian cartesian_only eki
list_of learning "$learning" on off
IFS=, read -r -a seed_list <<<"$seeds"
for s in "${seed_list[@]}"; do
  [[ $s =~ ^[0-9]+$ ]] || { echo "refresh_results.sh: --seeds: '$s' is not a seed (a non-negative integer)" >&2; exit 2; }
done
topspin=$build/bin/topspin
[[ -x $topspin ]] || { echo "refresh_results.sh: $topspin not built (scripts/setup.sh)" >&2; exit 2; }
stamp=$(date -u +%Y%m%dT%H%M%SZ)
runs=${runs:-$build/refresh-runs/$stamp}
mkdir -p "$runs"
results=$root/docs/results

# run NAME GRAPH [topspin run options...]: one run into $runs/NAME.
run() {
  local name=$1 graph=$2
  shift 2
  echo "== $name: topspin run graphs/$graph $*" >&2
  "$topspin" run "$root/graphs/$graph" --out "$runs/$name" --quiet --log-level warn "$@" >/dev/null
}
# take NAME FILE [TARGET]: copy FILE of run NAME to docs/results/TARGET (default: the same name).
take() {
  local name=$1 file=$2 target=${3:-$2}
  cp "$runs/$name/$file" "$results/$target"
  echo "docs/results/$target <- $runs/$name/$file"
}

drills=(serve i_play v_play x_play ball_machine_fixed ball_machine_oscillating)
for group in "${groups[@]}"; do
  case $group in
    estimation)
      run estimators_ab estimators_ab.yaml
      for f in estimators_ab.md estimators_ab_flights.csv estimators_ab_spin.csv; do take estimators_ab $f; done
      run real_flights real_flights.yaml
      for f in real_flights.md real_flights_flights.csv real_flights_spin.csv; do take real_flights $f; done
      run fitted_bounce estimation_real_flights_fitted_bounce.yaml
      for f in real_flights_fitted_bounce.md real_flights_fitted_bounce_flights.csv real_flights_fitted_bounce_spin.csv; do
        take fitted_bounce $f
      done
      run uncalibrated estimation_ab_uncalibrated.yaml
      take uncalibrated estimation_ab_uncalibrated.md
      run calibrate_sim estimation_calibrate_sim.yaml
      take calibrate_sim calibration_sim.txt
      ;;
    vision)
      run sim_vision sim_vision.yaml
      take sim_vision sim_vision.md
      run sim_vision_observation_model sim_vision_observation_model.yaml
      take sim_vision_observation_model sim_vision_observation_model.md
      run vision_example_frames vision_example_frames.yaml
      for f in "$runs/vision_example_frames/frames/"*.png; do
        cp "$f" "$root/docs/images/vision/nodes/"
        echo "docs/images/vision/nodes/$(basename "$f") <- $f"
      done
      ;;
    drills)
      for d in "${drills[@]}"; do
        run "drill_$d" "drill_$d.yaml"
        take "drill_$d" outcomes.csv "drill_${d}_outcomes.csv"
      done
      (cd "$results" && "$topspin" learn-curves $(printf 'drill_%s_outcomes.csv ' "${drills[@]}"))
      ;;
    drill-seeds)
      # Each drill talks RSI over its own loopback port pair, so the seeds could run side by side;
      # one at a time keeps the script simple and the machine free.
      for d in "${drills[@]}"; do
        for seed in 2 3 4 5 6; do
          run "drill_${d}_seed$seed" "drill_$d.yaml" --seed "$seed"
          take "drill_${d}_seed$seed" outcomes.csv "drill_${d}_seed${seed}_outcomes.csv"
        done
      done
      ;;
    interfaces)
      # The learned stroke over each robot interface: the serve and I-play drills with the
      # switches of graphs/sim_rally.yaml, the same seeds for every interface. Port 0: each run
      # gets free loopback ports, so the runs do not depend on who else holds the default ones
      # (the outcomes are the same as on the default ports). Learning off: the drill's own node
      # plays policy/ModelStroke's stroke, held the same way (docs/learning.md, section 11).
      rows=()
      build_id=$(git -C "$root" rev-parse --short HEAD)
      git -C "$root" diff --quiet HEAD -- framework plugins graphs cmake CMakeLists.txt || build_id+="+local"
      for mode in ${learning//,/ }; do
        off=()
        [[ $mode == off ]] && off=(--set nodes.stroke.params.warmup_strokes=200 --set 'nodes.stroke.params.warmup_noise=[0,0,0]')
        for iface in ${interfaces//,/ }; do
          case $iface in
            joint) switch=(--set nodes.robot.params.listen_port=0) ;;
            cartesian) switch=(--set nodes.planner.params.space=cartesian --set nodes.robot.params.listen_port=0) ;;
            # The 2021 paper's generation: Cartesian only, a stroke that breaks a joint limit refused.
            cartesian_only) switch=(--set nodes.planner.params.space=cartesian
                                    --set nodes.planner.params.cartesian_fallback=none
                                    --set nodes.robot.params.listen_port=0) ;;
            eki) switch=(--set nodes.robot.type=robot/KukaEki --set nodes.robot.params.robot_port=0) ;;
          esac
          for d in serve i_play; do
            for seed in "${seed_list[@]}"; do
              name="interfaces_${iface}_${mode}_${d}_seed$seed"
              run "$name" "drill_$d.yaml" --seed "$seed" "${switch[@]}" "${off[@]}"
              "$topspin" learn-curves "$runs/$name/outcomes.csv" >/dev/null
              rows+=("$iface,$mode,$d,$seed,$build_id,$runs/$name")
            done
          done
        done
      done
      python3 - "$results/learning_interfaces.csv" "$results/learning_interfaces.md" "$interfaces" "$learning" "${rows[@]}" <<'PY'
import csv, json, os, sys

csv_path, md_path, interfaces, learning = sys.argv[1:5]
selected = {(i, m) for i in interfaces.split(",") for m in learning.split(",")}
fields = ["interface", "learning", "drill", "seed", "build", "strokes", "hit_rate_last50",
          "return_rate_last50", "error_last50_mm", "warmup_return_rate", "warmup_error_mm",
          "controller_violations", "rsi_missed_cycles", "robot_refused", "planner_strokes",
          "planner_strokes_joint_fallback"]
rows = []
if os.path.exists(csv_path):
    with open(csv_path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if (r["interface"], r["learning"]) not in selected]

def fmt(v, digits):
    return "" if v is None or v == "" else f"{float(v):.{digits}f}"

for arg in sys.argv[5:]:
    iface, mode, drill, seed, build, run = arg.split(",", 5)
    with open(os.path.join(run, "outcomes_curve.csv"), newline="") as f:
        curve = list(csv.DictReader(f))
    last, warm = curve[-1], curve[min(30, len(curve)) - 1]   # the learn-curves table's rows
    s = json.load(open(os.path.join(run, "summary.json")))
    robot, controller, planner = s.get("robot", {}), s.get("controller", {}), s.get("planner", {})
    rsi = iface != "eki"
    rows.append({
        "interface": iface, "learning": mode, "drill": drill, "seed": seed, "build": build,
        "strokes": len(curve),
        "hit_rate_last50": last["hit_rate_50"], "return_rate_last50": last["return_rate_50"],
        "error_last50_mm": fmt(1000 * float(last["error_returned_50_m"]), 1) if last["error_returned_50_m"] else "",
        "warmup_return_rate": warm["return_rate_30"],
        "warmup_error_mm": fmt(1000 * float(warm["error_returned_30_m"]), 1) if warm["error_returned_30_m"] else "",
        "controller_violations": controller.get("violations", ""),
        "rsi_missed_cycles": robot.get("missed_cycles", "") if rsi else "",
        "robot_refused": robot.get("refused_setpoints", "") if rsi else robot.get("commands_refused", ""),
        # EKI ignores the planner's setpoints: its strokes are the robot node's, not the planner's.
        "planner_strokes": planner.get("strokes_completed", "") if rsi else "",
        "planner_strokes_joint_fallback": planner.get("strokes_joint_fallback", "") if rsi else "",
    })

order = {"joint": 0, "cartesian": 1, "cartesian_only": 2, "eki": 3, "on": 0, "off": 1, "serve": 0, "i_play": 1}
rows.sort(key=lambda r: (order[r["drill"]], order[r["learning"]], order[r["interface"]], int(r["seed"])))
with open(csv_path, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)

names = {"joint": "joint RSI", "cartesian": "Cartesian RSI (joint fallback)",
         "cartesian_only": "Cartesian RSI only (no fallback)", "eki": "EKI",
         "serve": "serve (2.0, 0)", "i_play": "I-play (2.4, 0)", "on": "APRG", "off": "off (model stroke)"}
def cell(vals, scale, digits, unit=""):
    vals = [scale * float(v) for v in vals if v != ""]
    if not vals:
        return "n/a"
    mean = sum(vals) / len(vals)
    spread = f" ({min(vals):.{digits}f}-{max(vals):.{digits}f})" if len(vals) > 1 else ""
    return f"{mean:.{digits}f}{unit}{spread}"
def total(vals):
    vals = [int(float(v)) for v in vals if v != ""]
    return str(sum(vals)) if vals else "n/a"

def share(g):
    done = [(float(r["planner_strokes"]), float(r["planner_strokes_joint_fallback"])) for r in g
            if r.get("planner_strokes") not in (None, "") and r.get("planner_strokes_joint_fallback") not in (None, "")]
    if not done or sum(n for n, _ in done) == 0:
        return "n/a"
    return f"{100 * sum(j for _, j in done) / sum(n for n, _ in done):.0f}"

out = ["# The learned stroke over each robot interface", "",
       "Written by `scripts/refresh_results.sh interfaces` (docs/learning.md, \"Learning over each "
       "interface\"); the per-seed figures: `learning_interfaces.csv`. Last 50 of 200 strokes "
       "(`topspin learn-curves`); error = mean distance of the returned balls' landing points from "
       "the goal; warm-up = the first 30 strokes. Cells: mean over the seeds (smallest-largest seed).",
       "",
       "| drill | learning | interface | seeds | build | hit rate, last 50 [%] | return rate, last 50 [%] "
       "| error to goal, last 50 [mm] | warm-up: return rate [%], error [mm] | controller violations "
       "| RSI missed cycles | refused (RSI setpoints / EKI commands) | planned strokes ended in joint space [%] |",
       "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
groups = {}
for r in rows:
    groups.setdefault((r["drill"], r["learning"], r["interface"]), []).append(r)
for (drill, mode, iface), g in groups.items():
    seeds = ",".join(r["seed"] for r in g)
    builds = ",".join(sorted({r["build"] for r in g}))
    out.append(f"| {names[drill]} | {names[mode]} | {names[iface]} | {seeds} | {builds} "
               f"| {cell([r['hit_rate_last50'] for r in g], 100, 0)} "
               f"| {cell([r['return_rate_last50'] for r in g], 100, 0)} "
               f"| {cell([r['error_last50_mm'] for r in g], 1, 0)} "
               f"| {cell([r['warmup_return_rate'] for r in g], 100, 0)}, {cell([r['warmup_error_mm'] for r in g], 1, 0)} "
               f"| {total([r['controller_violations'] for r in g])} "
               f"| {total([r['rsi_missed_cycles'] for r in g])} "
               f"| {total([r['robot_refused'] for r in g])} "
               f"| {share(g)} |")
with open(md_path, "w") as f:
    f.write("\n".join(out) + "\n")
PY
      echo "docs/results/learning_interfaces.md, docs/results/learning_interfaces.csv <- $runs/interfaces_*" >&2
      ;;
    robot)
      echo "== robot: topspin-motion-experiments --out $runs/robot" >&2
      "$build/bin/topspin-motion-experiments" --out "$runs/robot" >/dev/null
      for f in ch45_results.md ch45_results.json ch45_corrections.png; do take robot $f; done
      ;;
  esac
done
echo "runs kept in $runs" >&2
