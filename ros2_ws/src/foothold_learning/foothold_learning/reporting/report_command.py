"""`foothold report`: one self-contained HTML page (PNG figures embedded as base64)."""

from __future__ import annotations

import base64
import html
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foothold_learning.artifacts import atomic_path, read_json
from foothold_learning.dataset.reader import filter_counts, filter_mask, load_dataset
from foothold_learning.errors import FootholdLearningError
from foothold_learning.evaluation.crossval import CV_JSON, CV_PNG
from foothold_learning.evaluation.evaluate_command import (
    METRICS_JSON,
    set_title,
    thesis_rmse_text,
)
from foothold_learning.evaluation.paired import format_ci
from foothold_learning.models.splits import SLIP_BOUNDARY_M
from foothold_learning.models.train_command import TRAINING_FIGURE
from foothold_learning.reporting.figures import plot_slip_histogram
from foothold_learning.reporting.improve_section import IMPROVE_DIR, improve_section
from foothold_learning.reporting.tables import NOT_SHOWN, fmt, set_heading
from foothold_learning.reporting.walk_eval_section import WALK_EVAL_DIR, walk_eval_section

REPORT_FILE = 'report.html'
STYLE = (
    'body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}'
    'table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;'
    'padding:3px 8px;text-align:right}th{background:#eee}img{max-width:100%}'
    'code{background:#f4f4f4}'
)


@dataclass(frozen=True)
class ReportInputs:
    """Where the pieces of a campaign are; any may be None (its section is skipped)."""

    dataset: Path | None = None
    models: Path | None = None
    evaluation: Path | None = None
    scoremaps: Path | None = None
    walk_eval: Path | None = None
    improve: Path | None = None

    @classmethod
    def from_campaign(cls, campaign: str | Path) -> ReportInputs:
        """Campaign layout: dataset.h5 (or the one *.h5), models/, evaluation/, scoremaps/,
        walk_eval/, improve/."""
        root = Path(campaign)
        if not root.is_dir():
            what = 'is a file, not a folder' if root.exists() else 'does not exist'
            raise FootholdLearningError(
                f'campaign directory {root} {what}; pass the folder of a campaign (--campaign)'
            )
        datasets = (
            [root / 'dataset.h5']
            if (root / 'dataset.h5').is_file()
            else sorted(root.glob('*.h5')) + sorted(root.glob('dataset/*.h5'))
        )
        sub = {
            name: (root / name if (root / name).is_dir() else None)
            for name in ('models', 'evaluation', 'scoremaps', WALK_EVAL_DIR, IMPROVE_DIR)
        }
        return cls(datasets[0] if datasets else None, **sub)


def _image(path: Path | None = None, png: bytes | None = None, alt: str = '') -> str:
    """An <img> with the PNG embedded, so the page is one file."""
    if png is None:
        if path is None or not path.is_file():
            return ''
        png = path.read_bytes()
    data = base64.b64encode(png).decode('ascii')
    return f'<p><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"></p>'


def _table(header: list[str], rows: list[list]) -> str:
    """A small HTML table (numbers formatted to 5 decimals)."""

    def cell(value) -> str:
        return f'{value:.5f}' if isinstance(value, float) else html.escape(str(value))

    head = ''.join(f'<th>{html.escape(h)}</th>' for h in header)
    body = ''.join('<tr>' + ''.join(f'<td>{cell(v)}</td>' for v in row) + '</tr>' for row in rows)
    return f'<table><tr>{head}</tr>{body}</table>'


def _dataset_section(path: Path, boundary_m: float) -> str:
    """Counts per terrain and filter, and the slip histogram (thesis Fig 4.1)."""
    dataset = load_dataset(path)
    keep = filter_mask(dataset)
    terrains, counts = np.unique(dataset.terrain_id, return_counts=True)
    rows = [
        [
            t,
            int(n),
            len(np.unique(dataset.run_id[dataset.terrain_id == t])),
            int(keep[dataset.terrain_id == t].sum()),
            int((dataset.slip_m[(dataset.terrain_id == t) & keep] > boundary_m).sum()),
        ]
        for t, n in zip(terrains, counts)
    ]
    histogram = plot_slip_histogram(dataset.slip_m[keep], boundary_m)
    flags = filter_counts(dataset)
    return ''.join(
        [
            '<h2>Dataset</h2>',
            (
                f'<p><code>{html.escape(str(path))}</code>, sha256 <code>{dataset.sha256[:16]}'
                f'</code>, builder {html.escape(dataset.builder_version)}: {len(dataset)} '
                f'footholds, {int(keep.sum())} left after all filters.</p>'
            ),
            _table(['terrain', 'footholds', 'runs', 'unfiltered', f'slip > {boundary_m} m'], rows),
            _table(['filter', 'footholds flagged'], [[k, v] for k, v in flags.items()]),
            _image(png=histogram, alt='slip histogram'),
        ]
    )


def _models_section(models: Path) -> str:
    """Split counts, model settings and the CNN training curve."""
    parts = ['<h2>Models</h2>']
    metas = {
        name: read_json(models / f'{name}.json')
        for name in ('svr', 'cnn')
        if (models / f'{name}.json').is_file()
    }
    if not metas:
        return ''
    split = next(iter(metas.values()))['split']
    parts.append(
        f'<p>Split config: <code>{html.escape(json.dumps(split["config"]))}</code>'
        '. Runs are assigned to one set each before rebalancing, so no foothold '
        'and no run is in two sets.</p>'
    )
    parts.append(
        _table(
            ['set', 'runs', 'footholds (filtered)', 'after rebalancing'],
            [
                [k, split['n_runs'][k], split['natural'][k], split['balanced'][k]]
                for k in split['natural']
            ],
        )
    )
    if 'svr' in metas:
        m = metas['svr']
        grid = m.get('grid_search') or {}
        parts.append(
            f'<p><b>SVR</b>: C={m["config"]["C"]}, epsilon={m["config"]["epsilon"]}'
            f', gamma={m["config"]["gamma"]}, {m["n_support_vectors"]} support '
            f'vectors, fit {m["fit_seconds"]:.1f} s'
            + (f'; grid search best {grid["best_params"]}' if grid else '')
            + '.</p>'
        )
    if 'cnn' in metas:
        m = metas['cnn']
        parts.append(
            f'<p><b>CNN</b>: {html.escape(json.dumps(m["architecture"]))}, '
            f'{m["n_parameters"]} parameters, {m["epochs_run"]} epochs run, best '
            f'epoch {m["best_epoch"]}, fit {m["fit_seconds"]:.1f} s.</p>'
        )
        parts.append(_image(models / TRAINING_FIGURE, alt='CNN training curve'))
    return ''.join(parts)


def _evaluation_section(evaluation: Path) -> str:
    """The chapter 5 table(s), scatter plots and learning curve."""
    path = evaluation / METRICS_JSON
    if not path.is_file():
        return ''
    result = read_json(path)
    parts = ['<h2>Evaluation</h2>']
    holdout = result['split']['config'].get('holdout_terrain')
    for key, card in result['table'].items():
        parts.append(_scorecard_html(set_title(*key.split('_'), holdout), card))
    parts.append(f'<p>Thesis chapter 5 (its validation set): {thesis_rmse_text()}.</p>')
    for name in ('scatter_val.png', 'scatter_test.png', 'learning_curve.png'):
        parts.append(_image(evaluation / name, alt=name))
    return ''.join(parts)


def _crossval_section(evaluation: Path) -> str:
    """Leave-one-terrain-out summary and paired tests, if crossval.json is there."""
    path = evaluation / CV_JSON
    if not path.is_file():
        return ''
    result = read_json(path)
    rows = [
        [key, value['n_folds'], value['mean'], value['std']]
        for key, value in result['summary'].items()
        if value['mean'] is not None
    ]
    tests = [
        [
            c['a'],
            c['b'],
            c['metric'],
            f'{c["wins_a"]} / {c["wins_b"]} / {c["ties"]}',
            f'{c["sign_test_p"]:.3g}',
            c['mean_difference'],
            format_ci(c),
        ]
        for c in result['comparisons']
    ]
    verdicts = ''.join(
        f'<li>{html.escape(c["verdict"])}</li>' for c in result['comparisons'] if c['primary']
    )
    return ''.join(
        [
            f'<h2>Leave-one-terrain-out cross-validation ({len(result["folds"])} folds)</h2>',
            _table(['set.metric.model', 'folds used', 'mean', 'std'], rows),
            _table(
                ['a', 'b', 'metric', 'folds a / b / ties', 'sign test p', 'mean a - b', 'CI'],
                tests,
            ),
            f'<ul>{verdicts}</ul>',
            _image(evaluation / CV_PNG, alt='cross-validation'),
        ]
    )


def _scorecard_html(title: str, card: dict) -> str:
    """One evaluated set: size, baseline source, warning, regression and ranking tables."""
    base, small = card['baseline'], card['warning'] is not None
    parts = [
        f'<h3>{html.escape(title)} ({html.escape(set_heading(card))})</h3>',
        f'<p>Constant baselines from the {base["train_set"]} (n = {base["n_train"]}): '
        f'mean {base["mean_m"]:.5f} m, median {base["median_m"]:.5f} m.</p>',
    ]
    if small:
        parts.append(
            f'<p><b>Warning</b>: {html.escape(card["warning"])}; ratios are not shown and '
            'the ranking is indicative only.</p>'
        )
    parts.append(
        _table(
            ['predictor', 'RMSE [m]', 'MAE [m]', 'RMSE / mean RMSE'],
            [
                [p, m['rmse_m'], m['mae_m'], NOT_SHOWN if small else m['rmse_ratio_to_mean']]
                for p, m in card['regression'].items()
            ],
        )
    )
    if 'ranking' in card:
        tail = round(100 * card['tail_fraction'])
        parts.append(
            _table(
                [
                    'predictor',
                    'ROC-AUC',
                    f'average precision (base rate {fmt(card["heavy_rate"], 3)})',
                    f'heavy rate, safest {tail} %',
                    f'heavy rate, riskiest {tail} %',
                ],
                [
                    [
                        p,
                        fmt(r['roc_auc'], 3),
                        fmt(r['average_precision'], 3),
                        fmt(r['heavy_rate_safest'], 3),
                        fmt(r['heavy_rate_riskiest'], 3),
                    ]
                    for p, r in card['ranking'].items()
                ],
            )
        )
    return ''.join(parts)


def _scoremap_section(scoremaps: Path) -> str:
    """Every score-map figure with its timings and fast-vs-slow check."""
    parts = ['<h2>Score maps</h2>']
    for meta_path in sorted(scoremaps.glob('scoremap_*.json')):
        meta = read_json(meta_path)
        timing = ', '.join(f'{k} {v:.2f} s' for k, v in meta['timings_s'].items())
        check = {
            k: v['max_abs_diff_m']
            for k, v in meta.get('slow_check', {}).items()
            if isinstance(v, dict)
        }
        parts.append(
            f'<h3>{html.escape(meta["terrain_id"])}, heading {meta["heading_deg"]}'
            f' deg</h3><p>{timing}; fast vs slow max |diff| {check}</p>'
        )
        parts.append(_image(meta_path.with_suffix('.png'), alt=meta_path.stem))
        parts.append(
            _image(meta_path.with_name(f'{meta_path.stem}_zoom.png'), alt=f'{meta_path.stem} zoom')
        )
    return ''.join(parts) if len(parts) > 1 else ''


def write_report(
    inputs: ReportInputs,
    out_path: str | Path,
    overwrite: bool = True,
    boundary_m: float = SLIP_BOUNDARY_M,
) -> Path:
    """Assemble the page from whatever inputs exist and write it atomically."""
    sections = [
        (
            f'<h1>Foothold learning report</h1><p>Generated '
            f'{time.strftime("%Y-%m-%d %H:%M:%S")}.</p>'
        )
    ]
    if inputs.dataset is not None:
        sections.append(_dataset_section(Path(inputs.dataset), boundary_m))
    if inputs.models is not None:
        sections.append(_models_section(Path(inputs.models)))
    if inputs.evaluation is not None:
        sections.append(_evaluation_section(Path(inputs.evaluation)))
        sections.append(_crossval_section(Path(inputs.evaluation)))
    if inputs.scoremaps is not None:
        sections.append(_scoremap_section(Path(inputs.scoremaps)))
    if inputs.walk_eval is not None:
        sections.append(walk_eval_section(Path(inputs.walk_eval), _image))
    if inputs.improve is not None:
        sections.append(improve_section(Path(inputs.improve), _image))
    page = (
        f'<!DOCTYPE html><html><head><meta charset="utf-8"><title>Foothold report'
        f'</title><style>{STYLE}</style></head><body>{"".join(sections)}</body></html>'
    )
    with atomic_path(out_path, overwrite) as tmp:
        tmp.write_text(page)
    return Path(out_path)
