#!/usr/bin/env bash
# Regenerates every table and figure of docs/results.md from nothing, with one command:
#   source env.sh && bash docs/reproduce_results.sh [ROOT] [RUNS]
# The campaign is a count of numbered runs in lockstep (`collect --runs`), so the footholds,
# labels and every table below are the same on any machine; only the wall time differs.
# Run again with a larger RUNS on the same ROOT: the campaign resumes (runs RUNS_before..RUNS-1)
# and the analysis goes to ROOT/runs_RUNS. Tables land in docs/results/ and figures in
# docs/media/results/, as the tools wrote them.
set -euo pipefail
cd "$(dirname "$0")/.."

ROOT=${1:-campaigns/reference_v3}
RUNS=${2:-40}
SEED=2016
HOLDOUT=terrain_003 # the held-out terrain of the single-split model and its figures
TABLES=docs/results
FIGURES=docs/media/results

run() { echo "+ $*" >&2; "$@"; }

[ -d "$ROOT/terrains" ] ||
    run foothold terrain generate --count 8 --seed "$SEED" --out "$ROOT/terrains"
[ -d "$ROOT/unseen" ] || run foothold terrain generate --count 1 --seed $((SEED + 1000)) \
    --prefix unseen --out "$ROOT/unseen"
run foothold collect --terrains "$ROOT/terrains" --out "$ROOT/campaign" --workers 2 \
    --runs "$RUNS" --seed "$SEED" --domain-id-base 60
OUT=$ROOT/runs_$RUNS # the analysis of this many runs
mkdir -p "$OUT"
run foothold dataset build "$ROOT/campaign/recordings" --terrains "$ROOT/terrains" \
    --out "$OUT/dataset.h5" --no-progress | tee "$OUT/dataset_build.txt"
run foothold dataset plot "$OUT/dataset.h5" --out "$OUT/figures"
# Every terrain held out once: SVR and both CNN variants per fold, paired tests across folds.
run foothold evaluate --dataset "$OUT/dataset.h5" --cross-validate terrain \
    --cnn-variant thesis modern --seed "$SEED" --out "$OUT/crossval" --quiet
# The same folds on the contact-point label, for the label comparison of docs/results.md.
run foothold evaluate --dataset "$OUT/dataset.h5" --cross-validate terrain --target contact \
    --cnn-variant thesis --seed "$SEED" --out "$OUT/crossval_contact" --quiet
# One split for the figures, the learning curve and the score map.
run foothold train "$OUT/dataset.h5" --model both --out "$OUT/models" \
    --holdout-terrain "$HOLDOUT" --seed "$SEED" --quiet
run foothold evaluate --dataset "$OUT/dataset.h5" --models "$OUT/models" --seed "$SEED" \
    --out "$OUT/evaluation" --quiet
run foothold scoremap "$ROOT/unseen/unseen_000.png" --models "$OUT/models" --heading 0 \
    --out "$OUT/scoremaps" --quiet
run foothold report --campaign "$OUT"

mkdir -p "$TABLES" "$FIGURES"
# The campaign table: summary.json as `foothold collect` prints it at the end of a session.
cp "$ROOT/campaign/summary.json" "$TABLES/campaign_summary.json"
python -c 'import json, sys
from rich.console import Console
from process_supervisor.summary import print_summary
with open(sys.argv[2], "w") as out:
    print_summary(json.load(open(sys.argv[1])), Console(file=out, width=100, color_system=None))
' "$ROOT/campaign/summary.json" "$TABLES/campaign_summary.txt"
cp "$OUT/dataset_build.txt" "$OUT/figures/heavy_slip_rates.txt" "$OUT/crossval/crossval.md" \
    "$OUT/crossval/crossval.json" "$OUT/evaluation/metrics.md" "$TABLES/"
cp "$OUT/crossval_contact/crossval.md" "$TABLES/crossval_contact_label.md"
cp "$OUT"/crossval/*.png "$OUT"/evaluation/*.png "$OUT"/scoremaps/*.png \
    "$OUT"/figures/{slip_histogram,footholds_on_terrain_000,patches_*}.png "$FIGURES/"
# The reference models shipped with foothold_learning, from their own campaign.
run bash docs/reproduce_reference_models.sh
echo "tables in $TABLES, figures in $FIGURES, report $OUT/report.html"
