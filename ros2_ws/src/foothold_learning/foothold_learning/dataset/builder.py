"""Build or extend the HDF5 foothold dataset from recordings, one recording at a time."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import h5py
import numpy as np
from tqdm import tqdm

from foothold_learning import contract
from foothold_learning.dataset.build_config import FILTER_NAMES, DatasetConfig
from foothold_learning.dataset.features import run_rows
from foothold_learning.dataset.filters import flag_counts
from foothold_learning.dataset.h5store import (
    CHUNK_CACHE_BYTES,
    DatasetAppender,
    create_layout,
    stored_config,
)
from foothold_learning.dataset.inputs import (
    INPUT_ERRORS,
    discover_inputs,
    file_sha256,
)
from foothold_learning.dataset.recovery import cut_bag_warning, read_with_recovery
from foothold_learning.dataset.terrain_cache import (
    TerrainCache,
    TerrainLoader,
    check_terrain_binding,
    default_terrain_loader,
)
from foothold_learning.errors import DatasetError, OutputExistsError
from foothold_msgs_py.atomic_file import FinalNameTakenError, atomic_path

# Errors that odd but well-formed data could still raise while labelling one file: that file
# is skipped and reported (with the error type), the build goes on.
DATA_ERRORS = (KeyError, IndexError, TypeError, ArithmeticError)


@dataclass
class BuildReport:
    """What one build or append did; printed at the end and stored in the file."""

    mode: str
    output: str
    inputs_found: int = 0
    inputs_read: int = 0
    inputs_already_present: int = 0
    skipped: list[dict[str, str]] = field(default_factory=list)
    recovered: list[str] = field(default_factory=list)
    footholds_in: int = 0
    filtered: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FILTER_NAMES, 0))
    footholds_flagged: int = 0
    footholds_kept: int = 0
    # Heavy slips (contract.HEAVY_SLIP_BOUNDARY_M) among the kept footholds, per label.
    heavy_contact_label: int = 0
    heavy_foot_label: int = 0
    kept_with_foot_centre: int = 0  # kept footholds whose recording has the ball centre
    footholds_without_foot_centre: int = 0  # all footholds from recordings of format 1
    warnings: list[dict[str, str]] = field(default_factory=list)
    rows_in_file: int = 0
    elapsed_s: float = 0.0
    # per terrain id: its difficulty (Terrain.difficulty_label, e.g. 'stones L3 gap 6 cm'),
    # footholds in, kept, and heavy slips of the kept ones under the ball-centre label
    terrains: dict[str, dict] = field(default_factory=dict)

    def skip(self, path: str | Path, reason: str) -> None:
        """List an input that was not used, with the reason."""
        self.skipped.append({'path': str(path), 'reason': reason})

    def warn(self, path: str | Path, reason: str) -> None:
        """List an input that was used despite a problem, with the problem."""
        self.warnings.append({'path': str(path), 'reason': reason})

    def count(self, columns: dict[str, np.ndarray]) -> None:
        """Add one run's footholds, filter flags and labels to the totals."""
        flags = columns['filter_flags']
        kept = flags == 0
        has_centre = columns['has_foot_centre'].astype(bool)
        self.heavy_contact_label += int(
            np.count_nonzero(contract.is_heavy_slip(columns['slip_m'][kept]))
        )
        self.heavy_foot_label += int(
            np.count_nonzero(contract.is_heavy_slip(columns['foot_slip_m'][kept & has_centre]))
        )
        self.kept_with_foot_centre += int(np.count_nonzero(kept & has_centre))
        self.footholds_without_foot_centre += int(np.count_nonzero(~has_centre))
        self.footholds_in += int(flags.shape[0])
        for name, n in flag_counts(flags).items():
            self.filtered[name] += n
        flagged = int(np.count_nonzero(flags))
        self.footholds_flagged += flagged
        self.footholds_kept += int(flags.shape[0]) - flagged

    def count_terrain(self, terrain_id: str, level: str, columns: dict[str, np.ndarray]) -> None:
        """Add one run's footholds to its terrain's row of the per-terrain table."""
        row = self.terrains.setdefault(
            terrain_id, {'level': level, 'footholds': 0, 'kept': 0, 'heavy_foot_label': 0}
        )
        kept = columns['filter_flags'] == 0
        row['footholds'] += int(kept.shape[0])
        row['kept'] += int(np.count_nonzero(kept))
        row['heavy_foot_label'] += int(
            np.count_nonzero(contract.is_heavy_slip(columns['foot_slip_m'][kept]))
        )

    def level_lines(self) -> list[str]:
        """One line per terrain difficulty (family and level): terrains, footholds, heavy."""
        levels: dict[str, list[dict]] = {}
        for row in self.terrains.values():
            levels.setdefault(row['level'], []).append(row)
        lines = []
        for level, rows in sorted(levels.items()):
            kept = sum(r['kept'] for r in rows)
            heavy = sum(r['heavy_foot_label'] for r in rows)
            share = f'{100 * heavy / kept:.1f} %' if kept else '-'
            lines.append(
                f'  {level}: {len(rows)} terrains, {sum(r["footholds"] for r in rows)} footholds, '
                f'{kept} kept, heavy slip (foot_slip_m) {heavy} ({share})'
            )
        return lines

    def to_dict(self) -> dict:
        """JSON-able form (stored in /build_reports)."""
        return asdict(self)

    def heavy_rates(self) -> tuple[float, float]:
        """Heavy-slip rate of the kept footholds under the contact and the ball-centre label."""
        contact = self.heavy_contact_label / self.footholds_kept if self.footholds_kept else 0.0
        foot = (
            self.heavy_foot_label / self.kept_with_foot_centre
            if self.kept_with_foot_centre
            else float('nan')
        )
        return contact, foot

    def summary(self) -> str:
        """A few lines for the terminal."""
        rate = self.footholds_in / self.elapsed_s if self.elapsed_s > 0 else 0.0
        contact, foot = self.heavy_rates()
        boundary = contract.HEAVY_SLIP_BOUNDARY_M
        lines = [
            f'dataset {self.mode}: {self.output}',
            f'  inputs: {self.inputs_found} found, {self.inputs_read} read, '
            f'{self.inputs_already_present} already present, {len(self.skipped)} skipped, '
            f'{len(self.recovered)} recovered from their bag',
            f'  footholds: {self.footholds_in} in, {self.footholds_kept} kept, '
            f'{self.footholds_flagged} flagged by a filter ({self.rows_in_file} rows in file)',
            '  flagged by filter: ' + ', '.join(f'{k} {v}' for k, v in self.filtered.items()),
            f'  heavy slip (> {boundary} m) of kept footholds: ball-centre label (foot_slip_m) '
            f'{self.heavy_foot_label} of {self.kept_with_foot_centre} ({100 * foot:.1f} %), '
            f'contact-point label (slip_m) {self.heavy_contact_label} of '
            f'{self.footholds_kept} ({100 * contact:.1f} %)',
            f'  time: {self.elapsed_s:.1f} s ({rate:.0f} footholds/s)',
        ]
        if self.terrains:
            lines += ['  by terrain difficulty:', *self.level_lines()]
        if self.footholds_without_foot_centre:
            lines.append(
                f'  warning: {self.footholds_without_foot_centre} footholds come from '
                'recordings without the ball centre (format 1): foot_slip_m is NaN, '
                'patches on the contact point; --target foot drops them'
            )
        lines += [f'  warning {w["path"]}: {w["reason"]}' for w in self.warnings]
        lines += [f'  skipped {s["path"]}: {s["reason"]}' for s in self.skipped]
        lines += [f'  recovered {line}' for line in self.recovered]
        return '\n'.join(lines)


def _read_nothing_message(report: BuildReport) -> str:
    """Why a build that read no recording writes no dataset."""
    first = report.skipped[0] if report.skipped else {'path': '-', 'reason': 'none given'}
    return (
        f'read none of the {report.inputs_found} recordings, so no dataset was written '
        f'({len(report.skipped)} skipped; first: {first["path"]}: {first["reason"]}); '
        'check --terrains and the recordings'
    )


def build_dataset(
    inputs: Sequence[str | os.PathLike[str]],
    terrains_dir: str | os.PathLike[str],
    out: str | os.PathLike[str],
    config: DatasetConfig | None = None,
    append: bool = False,
    progress: bool = False,
    terrain_loader: TerrainLoader | None = None,
) -> BuildReport:
    """Build `out` from recordings (files or folders), or add new ones to it with append=True.

    The output is written under a temporary name and renamed when complete (append works
    on a copy), so an interrupted build never leaves a half-written dataset. Bad inputs are
    skipped and listed in the report. On append, the file's own config is used; passing a
    different one is an error.
    """
    started = time.perf_counter()
    out, terrains = Path(out), Path(terrains_dir)
    report = BuildReport(mode='append' if append else 'build', output=str(out))
    files, bad_args = discover_inputs(inputs)
    for path, reason in bad_args:
        report.skip(path, reason)
    report.inputs_found = len(files)
    if not files and not append:
        reasons = '; '.join(f'{p}: {r}' for p, r in bad_args) or 'no paths given'
        raise DatasetError(f'no recordings found ({reasons}); nothing to build')
    if append and not out.is_file():
        raise DatasetError(f'{out} does not exist; build it first (without --append)')
    if append and not h5py.is_hdf5(out):
        raise DatasetError(
            f'{out} is not an HDF5 file; --append to a dataset `foothold dataset build` '
            'wrote, or build a new one without --append'
        )
    if not append and out.exists():
        raise OutputExistsError(
            f'{out} exists; use --append to add recordings to it, or choose another --out'
        )
    # append works on a copy that replaces the file; a new build never overwrites one
    try:
        with atomic_path(out, replace=append, start_from_final=append) as tmp:
            with h5py.File(tmp, 'r+' if append else 'w', rdcc_nbytes=CHUNK_CACHE_BYTES) as h5:
                if append:
                    file_config = stored_config(h5, shown_as=out)
                    if config is not None and config != file_config:
                        raise DatasetError(
                            f'{out} was built with config {file_config.to_json()}; append with '
                            'the same config (omit it to use the stored one) or rebuild'
                        )
                    config = file_config
                else:
                    config = config or DatasetConfig()
                    create_layout(h5, config, str(terrains.resolve()))
                writer = DatasetAppender(h5, config)
                _add_files(
                    files,
                    writer,
                    terrains,
                    config,
                    report,
                    progress,
                    terrain_loader or default_terrain_loader(),
                )
                if report.inputs_read == 0 and report.inputs_already_present == 0:
                    raise DatasetError(_read_nothing_message(report))
                writer.flush()
                report.rows_in_file = writer.n_rows
                report.elapsed_s = round(time.perf_counter() - started, 3)
                writer.add_report(report.to_dict())
    except FinalNameTakenError as err:
        raise OutputExistsError(
            f'{out} appeared while building (another build?); it was not '
            'overwritten: choose another --out'
        ) from err
    return report


def _add_files(
    files: list[Path],
    writer: DatasetAppender,
    terrains_dir: Path,
    config: DatasetConfig,
    report: BuildReport,
    progress: bool,
    loader: TerrainLoader,
) -> None:
    """Read, label and queue each file; a bad file is reported and leaves no rows."""
    known = writer.known_checksums()
    added: dict[str, Path] = {}
    cache = TerrainCache(terrains_dir, loader, config.terrain_cache_size)
    bar = tqdm(files, unit='file', disable=not progress, dynamic_ncols=True)
    for path in bar:
        try:
            digest = file_sha256(path)
        except OSError as err:
            report.skip(path, f'cannot read: {err}')
            continue
        if digest in known:
            report.inputs_already_present += 1
            continue
        if digest in added:
            report.skip(path, f'same content (sha256) as {added[digest]}; used once')
            continue
        try:
            recording, recovered = read_with_recovery(path)
            terrain = cache.get(recording.meta.terrain_id)
            unchecked = check_terrain_binding(recording, cache)
            run_id = f'{recording.meta.run_id}@{recording.meta.date}'
            columns, paths = run_rows(recording, terrain, config, run_id)
        except (DatasetError, *INPUT_ERRORS, *DATA_ERRORS) as err:
            report.skip(path, f'{type(err).__name__}: {err}')
            continue
        if unchecked:
            report.warn(path, unchecked)
        added[digest] = path
        if recovered is not None:
            report.recovered.append(recovered.describe())
        elif (bag_problem := cut_bag_warning(path)) is not None:
            report.warn(path, bag_problem)
        writer.add_run(
            columns,
            paths,
            {
                'path': str(path),
                'sha256': digest,
                'recording_key': recording.key,
                'run_id': run_id,
                'terrain_id': recording.meta.terrain_id,
            },
        )
        report.inputs_read += 1
        report.count(columns)
        level = getattr(terrain, 'difficulty_label', 'unknown')  # stand-in loaders lack it
        report.count_terrain(recording.meta.terrain_id, level, columns)
        bar.set_postfix(footholds=report.footholds_in, skipped=len(report.skipped), refresh=False)
