"""walk-eval outputs: results JSON, markdown table, one figure per metric, a paired top view."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from foothold_learning.artifacts import write_json
from foothold_learning.closed_loop.walk_eval_paired import (
    HEURISTIC_ARM,
    learned_vs_heuristic,
    paired_markdown,
    paired_table,
)

FIGURE_METRICS = (
    ('heavy_slips_per_100', 'heavy slips per 100 footholds'),
    ('mean_slip_m', 'mean slip [m]'),
    ('falls_per_100_m', 'falls per 100 m'),
    ('distance_m', 'distance walked [m]'),
    ('speed_mps', 'speed [m/s]'),
    ('crossing_share', 'share of runs crossing'),
)
TOP_VIEW_HALF_M = 1.0  # the zoomed window: 2 m square, step edges of 1 cm are visible
TOP_VIEW_CELL_M = 0.02
SCORE_COLOUR_MAX_M = 0.04  # the OccupancyGrid's full scale


def _fmt(value: float, ci: list[float] | None = None, digits: int = 2) -> str:
    """'v [lo, hi]' with NaN as '-'."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return '-'
    text = f'{value:.{digits}f}'
    if ci and all(isinstance(c, float) and math.isfinite(c) for c in ci):
        text += f' [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]'
    return text


def markdown_table(table: dict) -> str:
    """The per-level, per-arm table with 95 % intervals."""
    lines = [
        '| level | arm | runs | footholds | heavy slips / 100 | mean slip [cm] | '
        'falls / 100 m | distance [m] | speed [cm/s] | crossing | '
        'latency median / p99 [ms] |',
        '|' + '---|' * 11,
    ]
    for level, arms in table.items():
        for arm, m in arms.items():
            cm = [100.0 * v for v in m['mean_slip_m_ci']]
            speed_ci = [100.0 * v for v in m['speed_mps_ci']]
            latency = (
                '-'
                if math.isnan(m['latency_ms_median'])
                else f'{m["latency_ms_median"]:.2f} / {m["latency_ms_p99"]:.2f}'
            )
            lines.append(
                f'| {level} | {arm} | {m["runs"]} | {m["footholds"]} | '
                f'{_fmt(m["heavy_slips_per_100"], m["heavy_slips_per_100_ci"], 1)} | '
                f'{_fmt(100.0 * m["mean_slip_m"], cm)} | '
                f'{_fmt(m["falls_per_100_m"], m["falls_per_100_m_ci"], 1)} | '
                f'{_fmt(m["distance_m"], m["distance_m_ci"])} | '
                f'{_fmt(100.0 * m["speed_mps"], speed_ci)} | '
                f'{_fmt(m["crossing_share"], m["crossing_share_ci"])} | {latency} |'
            )
    return '\n'.join(lines) + '\n'


def metric_figures(table: dict, out_dir: Path) -> list[Path]:
    """One bar chart per metric: levels on x, arms side by side, 95 % intervals as bars."""
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.figure import Figure

    paths = []
    levels = list(table)
    arms = list(dict.fromkeys(a for level in table.values() for a in level))
    width = 0.8 / max(len(arms), 1)
    for key, label in FIGURE_METRICS:
        fig = Figure(figsize=(7.0, 3.6), dpi=100)
        ax = fig.add_subplot()
        for k, arm in enumerate(arms):
            values = np.array([table[lv].get(arm, {}).get(key, math.nan) for lv in levels])
            ci = np.array(
                [table[lv].get(arm, {}).get(f'{key}_ci', [math.nan] * 2) for lv in levels],
                dtype=float,
            )
            err = np.abs(np.vstack((values - ci[:, 0], ci[:, 1] - values)))
            x = np.arange(len(levels)) + (k - (len(arms) - 1) / 2) * width
            ax.bar(x, values, width, label=arm, yerr=np.nan_to_num(err), capsize=3)
        ax.set_xticks(
            np.arange(len(levels)), [lv.replace(', ', '\n') for lv in levels], fontsize=8
        )
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out_dir / f'walk_eval_{key}.png'
        fig.savefig(path)
        paths.append(path)
    return paths


def top_view(nominal, guided, scorer, out_path: Path) -> Path:
    """Nominal-arm touchdowns and the guided arm's nominal vs chosen footholds over the
    guided scorer's map of the zoomed window around the guided arm's middle foothold."""
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.figure import Figure

    from foothold_sim.terrain import load_terrain

    terrain = load_terrain(guided.spec.terrain_file)
    chosen = np.array(guided.chosen_xy).reshape(-1, 2)
    proposed = np.array(guided.nominal_xy).reshape(-1, 2)
    centre = (
        chosen[len(chosen) // 2] if len(chosen) else np.array([guided.spec.x_m, guided.spec.y_m])
    )
    axis = np.arange(-TOP_VIEW_HALF_M, TOP_VIEW_HALF_M + 1e-9, TOP_VIEW_CELL_M)
    gx, gy = np.meshgrid(centre[0] + axis, centre[1] + axis)
    heading = guided.spec.yaw_rad
    slip, valid = scorer('LF', heading, np.column_stack((gx.ravel(), gy.ravel())))
    score = np.where(valid, slip, np.nan).reshape(gx.shape)
    heights = terrain.height_at(gx, gy)
    extent = (gx.min(), gx.max(), gy.min(), gy.max())
    fig = Figure(figsize=(11.0, 5.0), dpi=100)
    for k, (field, label, cmap) in enumerate(
        (
            (heights * 100.0, 'height [cm]', 'terrain'),
            (score * 100.0, f'{guided.arm} score [cm]', 'viridis'),
        )
    ):
        ax = fig.add_subplot(1, 2, k + 1)
        image = ax.imshow(
            field,
            origin='lower',
            extent=extent,
            cmap=cmap,
            vmax=SCORE_COLOUR_MAX_M * 100.0 if k else None,
        )
        fig.colorbar(image, ax=ax, label=label)
        if k:
            ax.contour(gx, gy, heights, levels=8, colors='white', linewidths=0.4)

        def near(p: np.ndarray) -> np.ndarray:
            inside_x = np.abs(p[:, 0] - centre[0]) <= TOP_VIEW_HALF_M
            return p[inside_x & (np.abs(p[:, 1] - centre[1]) <= TOP_VIEW_HALF_M)]

        base = near(np.array(nominal.touchdowns_xy).reshape(-1, 2))
        ax.plot(
            base[:, 0],
            base[:, 1],
            'o',
            mfc='none',
            mec='red',
            ms=5,
            label='nominal arm touchdowns',
        )
        for p, c in zip(proposed, chosen):
            if np.all(np.abs(c - centre) <= TOP_VIEW_HALF_M):
                ax.plot([p[0], c[0]], [p[1], c[1]], '-', color='black', lw=0.8)
        sel = near(chosen)
        ax.plot(
            sel[:, 0],
            sel[:, 1],
            'x',
            color='black',
            ms=5,
            label=f'{guided.arm}: chosen (line from its nominal)',
        )
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        ax.legend(fontsize=7, loc='upper left')
    fig.suptitle(
        f'{guided.spec.terrain_id} run {guided.spec.run_index}: '
        f'{guided.spec.level}, walking {math.degrees(heading):.0f} deg'
    )
    fig.tight_layout()
    fig.savefig(out_path)
    return out_path


def write_outputs(results: list, table: dict, out_dir: Path, meta: dict) -> dict:
    """Write walk_eval.json (with the paired tests), walk_eval.md and the metric figures."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paired = paired_table(results, int(meta.get('seed', 0)))
    against_heuristic = learned_vs_heuristic(results, int(meta.get('seed', 0)))
    markdown = markdown_table(table)
    if paired:
        markdown += '\nPaired trials, each guided arm against nominal:\n\n'
        markdown += paired_markdown(paired)
    if against_heuristic:
        markdown += '\nPaired trials, the learned arms against the heuristic:\n\n'
        markdown += paired_markdown(against_heuristic, HEURISTIC_ARM)
    from foothold_learning.closed_loop.walk_eval_ladder import ladder_markdown, ladder_table

    causes = ladder_table(results, lambda r: r.spec.level)
    markdown += '\nCrossings, failures by cause and where the feet went (walk_eval_feet):\n\n'
    markdown += ladder_markdown(causes)
    (out_dir / 'walk_eval.md').write_text(markdown)
    figures = metric_figures(table, out_dir)
    payload = {
        'meta': meta,
        'table': table,
        'paired': paired,
        'paired_vs_heuristic': against_heuristic,
        'causes': causes,
        'trials': [r.to_json() for r in results],
        'files': ['walk_eval.md', *(p.name for p in figures)],
    }
    write_json(out_dir / 'walk_eval.json', payload, overwrite=True)
    return payload
