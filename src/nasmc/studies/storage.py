"""A study's folder: its definition, one Parquet part per finished batch, and the final table.

Layout of a study folder::

    study.json              the definition, its SHA-256 and the number of runs
    parts/runs-FIRST-LAST-N.parquet   the rows of one finished batch (written atomically)
    results.parquet         every row in run order, written when the study is complete
    results.csv             the same table as CSV
    runs/run-INDEX.npz      each run's result, only with keep_runs

Rows reach the disk as batches finish, so an interrupted study loses at most the batches in
flight; :meth:`StudyFolder.open` with ``resume=True`` finds the runs that are done and refuses a
folder whose definition differs from the one given.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..common.output import atomic_write
from ..errors import OutputExistsError, StudyError

if TYPE_CHECKING:
    import pandas as pd

    from .study_definition import Study

STUDY_FILE = "study.json"
PARTS = "parts"
RUNS = "runs"
TABLE = "results.parquet"
CSV = "results.csv"
#: Version of the folder layout.
FOLDER_VERSION = 1


class StudyFolder:
    """The folder a study writes into (see the module docstring for its layout).

    Attributes:
        path: The folder.
        study: The study written into it.
        done: Indices of the runs whose rows are on disk.
    """

    def __init__(self, path: Path, study: Study, done: set[int]) -> None:
        self.path = path
        self.study = study
        self.done = done

    @classmethod
    def open(cls, path: str | Path, study: Study, *, resume: bool = False, force: bool = False) -> StudyFolder:
        """Check a folder for a study, without writing anything yet.

        Args:
            path: The folder.
            study: The study.
            resume: Continue the study already in the folder (it must be the same study).
            force: Start afresh in a folder that holds an earlier study (its parts are deleted
                when :meth:`start` is called).

        Raises:
            StudyError: ``resume`` and the folder holds no study or another one.
            OutputExistsError: The folder is not empty and neither ``resume`` nor ``force``.
        """
        folder = Path(path)
        if resume:
            return cls(folder, study, _finished(folder, study))
        if folder.exists() and any(folder.iterdir()) and not force:
            raise OutputExistsError([str(folder)])
        if folder.exists() and not folder.is_dir():
            raise StudyError(str(folder), "is a file; give a folder for the study")
        return cls(folder, study, set())

    def start(self) -> None:
        """Write the definition (after removing an earlier study's files when starting afresh)."""
        if not self.done:
            for name in (PARTS, RUNS):
                shutil.rmtree(self.path / name, ignore_errors=True)
            for name in (TABLE, CSV):
                (self.path / name).unlink(missing_ok=True)
        (self.path / PARTS).mkdir(parents=True, exist_ok=True)
        content = {
            "format_version": FOLDER_VERSION,
            "digest": self.study.digest(),
            "runs": self.study.run_count,
            "definition": self.study.to_dict(),
        }
        text = json.dumps(content, indent=2).encode()
        atomic_write(self.path / STUDY_FILE, lambda handle: handle.write(text))

    @property
    def runs_folder(self) -> Path:
        """Where results are kept with ``keep_runs``."""
        return self.path / RUNS

    def write_part(self, rows: Sequence[dict[str, Any]]) -> Path:
        """Write one finished batch's rows as a Parquet part, atomically.

        Returns:
            The part's path.
        """
        import pandas as pd

        indices = [int(row["run"]) for row in rows]
        target = self.path / PARTS / f"runs-{min(indices):06d}-{max(indices):06d}-{len(indices)}.parquet"
        frame = pd.DataFrame(list(rows))
        atomic_write(target, lambda handle: frame.to_parquet(handle, index=False))
        self.done.update(indices)
        return target

    def table(self) -> pd.DataFrame:
        """Every row on disk, in run order."""
        import pandas as pd

        parts = sorted((self.path / PARTS).glob("*.parquet"))
        if not parts:
            return pd.DataFrame()
        frames = [pd.read_parquet(part) for part in parts]
        table = pd.concat(frames, ignore_index=True)
        return table.drop_duplicates("run", keep="first").sort_values("run", ignore_index=True)

    def finish(self) -> tuple[pd.DataFrame, list[Path]]:
        """Write the whole table as ``results.parquet`` and ``results.csv``.

        Returns:
            The table and the two paths.
        """
        table = self.table()
        parquet, csv = self.path / TABLE, self.path / CSV
        atomic_write(parquet, lambda handle: table.to_parquet(handle, index=False))
        atomic_write(csv, lambda handle: handle.write(table.to_csv(index=False).encode()))
        return table, [parquet, csv]


def _finished(folder: Path, study: Study) -> set[int]:
    """The runs already in a folder of the same study."""
    import pandas as pd

    file = folder / STUDY_FILE
    if not file.is_file():
        raise StudyError(
            str(folder), f"holds no nasmc study ({STUDY_FILE} is missing); start one there without --resume"
        )
    try:
        stored = json.loads(file.read_text())
        digest, definition = stored["digest"], stored["definition"]
    except (ValueError, KeyError, TypeError):
        raise StudyError(str(folder), f"{STUDY_FILE} is damaged; start the study in a new folder") from None
    if digest != study.digest():
        new = study.to_dict()
        changed = [key for key in new if key not in ("name", "batch_size") and new[key] != definition.get(key)]
        reason = f"changed: {', '.join(changed)}" if changed else "the robot's URDF file changed"
        raise StudyError(
            str(folder), f"holds another study ({reason}); resume only the same definition, or use a new folder"
        )
    done: set[int] = set()
    for part in sorted((folder / PARTS).glob("*.parquet")):
        done.update(int(run) for run in pd.read_parquet(part, columns=["run"])["run"])
    return done
