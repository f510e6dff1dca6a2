#!/usr/bin/env bash
# Rebuilds the reference models shipped in foothold_learning (docs/reference_models.md) from
# nothing, with the product's own commands:
#   source env.sh && bash docs/reproduce_reference_models.sh [ROOT]
# Terrains of the three families over the ladder plus two thesis terrains, one exploration
# campaign of numbered runs (the same footholds on any machine), the dataset, the four models,
# the leave-one-terrain-out tables, then the package data folder is rewritten from them.
# Heavy steps run at nice 10. About 27 min of collection and 17 min for the rest on 2 shared
# cores (docs/reference_models.md).
set -euo pipefail
cd "$(dirname "$0")/.."

ROOT=${1:-campaigns/reference_models}
SEED=2216
RUNS=20
EXPLORE_RADIUS_M=0.06
EPOCHS=40 # per slip CNN, with early stopping (patience 10) on the validation set
PATIENCE=10
# The failure CNN learns on the natural (not rebalanced) training set, 5-10x larger: fewer
# epochs keep its ten leave-one-terrain-out trainings within about 15 min here.
FAILURE_EPOCHS=20
FAILURE_PATIENCE=5
PACKAGE=ros2_ws/src/foothold_learning/foothold_learning/reference_models

mkdir -p "$ROOT"
COMMANDS=$ROOT/commands.sh
[ -f "$COMMANDS" ] ||
    echo '# The commands that built the reference models (source env.sh first)' >"$COMMANDS"
run() {
    echo "+ $*" >&2
    echo "$*" >>"$COMMANDS"
    "$@"
}

# Levels 1, 3, 5 of each family (2, 6, 10 cm); trenches of 10 cm leave no rim start where all
# four feet stand on solid ground, so gaps stops at level 3.
if [ ! -d "$ROOT/terrains" ]; then
    for family in stones gaps stairs; do
        for level in 1 3 5; do
            [ "$family/$level" = gaps/5 ] && continue
            run foothold terrain generate --family "$family" --level "$level" --count 1 \
                --seed $((SEED + level)) --prefix "${family}L$level" --out "$ROOT/terrains" --quiet
        done
    done
    run foothold terrain generate --count 2 --seed "$SEED" --prefix thesis --out "$ROOT/terrains" \
        --quiet
fi
run nice -n 10 foothold collect --terrains "$ROOT/terrains" --out "$ROOT/campaign" --workers 1 \
    --runs "$RUNS" --seed "$SEED" --explore-radius-m "$EXPLORE_RADIUS_M" --no-viewer-topics \
    --domain-id-base 70
# Each step below is skipped when its output exists (a run stopped half-way resumes).
[ -f "$ROOT/dataset.h5" ] || run nice -n 10 foothold dataset build "$ROOT/campaign/recordings" \
    --terrains "$ROOT/terrains" --out "$ROOT/dataset.h5" --no-progress
TRAIN=(--seed "$SEED" --epochs "$EPOCHS" --patience "$PATIENCE" --quiet)
# The failure classifiers keep every row (`--filters` with no name): the default filters drop
# the last footholds of a run and those after a slip, where the failures are.
FAILURE=(--target failure --filters --seed "$SEED" --epochs "$FAILURE_EPOCHS"
    --patience "$FAILURE_PATIENCE" --quiet)
[ -d "$ROOT/models/patch" ] || run nice -n 10 foothold train "$ROOT/dataset.h5" --model both \
    --inputs patch --out "$ROOT/models/patch" "${TRAIN[@]}"
[ -d "$ROOT/models/state" ] || run nice -n 10 foothold train "$ROOT/dataset.h5" --model both \
    --inputs patch+state --out "$ROOT/models/state" "${TRAIN[@]}"
[ -d "$ROOT/models/failure" ] || run nice -n 10 foothold train "$ROOT/dataset.h5" --model both \
    --out "$ROOT/models/failure" "${FAILURE[@]}"
# Every terrain held out once: SVR and thesis CNN, each also with the state inputs.
[ -f "$ROOT/loto/crossval.md" ] || run nice -n 10 foothold evaluate --dataset "$ROOT/dataset.h5" \
    --cross-validate terrain --cnn-variant thesis --arms state --seed "$SEED" \
    --epochs "$EPOCHS" --patience "$PATIENCE" --out "$ROOT/loto" --quiet
# The failure classifiers, one terrain held out at a time (--cross-validate trains the slip
# regressors only): train without that terrain, evaluate on it.
: >"$ROOT/failure_loto.md"
for terrain in $(ls "$ROOT/terrains" | sed -n 's/\.json$//p' | grep -v terrain_set); do
    echo "# held-out terrain $terrain" >>"$ROOT/failure_loto.md"
    echo >>"$ROOT/failure_loto.md"
    # A fold whose validation set holds no failure is refused by train: its line says so.
    rm -rf "$ROOT/failure_loto/$terrain"
    if run nice -n 10 foothold train "$ROOT/dataset.h5" --model both \
        --holdout-terrain "$terrain" --out "$ROOT/failure_loto/$terrain" "${FAILURE[@]}" \
        2>"$ROOT/failure_loto_$terrain.err"; then
        run nice -n 10 foothold evaluate --dataset "$ROOT/dataset.h5" \
            --models "$ROOT/failure_loto/$terrain" --no-learning-curve \
            --out "$ROOT/failure_loto/$terrain/evaluation" --quiet
        cat "$ROOT/failure_loto/$terrain/evaluation/metrics.md" >>"$ROOT/failure_loto.md"
    else
        cat "$ROOT/failure_loto_$terrain.err" >>"$ROOT/failure_loto.md"
    fi
    echo >>"$ROOT/failure_loto.md"
done
python -m foothold_learning.models.reference_pack --root "$ROOT" --out "$PACKAGE"
cp "$ROOT/loto/crossval.md" docs/results/reference_models_loto.md
cp "$ROOT/failure_loto.md" docs/results/reference_models_failure_loto.md
echo "reference models in $PACKAGE; tables in docs/results/reference_models_*.md"
