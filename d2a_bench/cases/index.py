"""Which cases a folder belongs to, read from the ``cases.json`` that ``export-cases`` writes.

A model's videos are only meaningful against the scenes they were made for:
the evaluator replays case ``i`` in seed ``base_seed + i`` of ``env_id``. A
copy of ``cases.json`` kept beside the videos ties them to those scenes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from d2a_bench.cases.layout import INDEX_FILE, SCHEMA
from d2a_bench.errors import DatasetError, InvalidArgumentError


@dataclass(frozen=True)
class CaseSet:
    """Cases ``0 .. n_cases-1`` of ``env_id``, case ``i`` replayed with seed ``base_seed + i``."""

    env_id: str
    base_seed: int
    n_cases: int
    suite: str | None = None
    source: str = ""
    """Where this was read (for messages)."""

    def describe(self) -> str:
        suite = f"suite {self.suite}, " if self.suite else ""
        last = self.base_seed + self.n_cases - 1
        return f"{self.env_id}, {suite}{self.n_cases} cases, seeds {self.base_seed}..{last}"

    def check_request(self, env_id: str, episodes: int, seed: int, what: str) -> None:
        """Refuses cases ``0 .. episodes-1`` of seed ``seed`` unless they are among these.

        Args:
            what: What belongs to this case set, for the message ("the videos in V").

        Raises:
            InvalidArgumentError: naming both case sets.
        """
        if env_id == self.env_id and seed == self.base_seed and episodes <= self.n_cases:
            return
        asked = CaseSet(env_id, seed, episodes).describe()
        raise InvalidArgumentError(
            f"{what} were made for {self.describe()} ({self.source}), but the run asks for {asked}; "
            "drop --suite/--episodes/--seed to score them against their own cases"
        )


def read_case_set(folder: Path) -> CaseSet | None:
    """The case set of ``folder/cases.json``, or None when the folder has none.

    Raises:
        DatasetError: if the file is there but is not an export's ``cases.json``.
    """
    path = Path(folder) / INDEX_FILE
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
        if doc.get("schema") != SCHEMA:
            raise ValueError(f"schema {doc.get('schema')!r}, not {SCHEMA}")
        found = CaseSet(
            str(doc["env_id"]),
            int(doc["base_seed"]),
            int(doc["n_cases"]),
            doc.get("suite"),
            str(path),
        )
        for entry in doc["cases"]:
            if int(entry["seed"]) != found.base_seed + int(entry["index"]):
                raise ValueError(f"case {entry['index']} has seed {entry['seed']}, not base_seed + index")
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise DatasetError(
            f"{path} is not the cases.json of d2a-bench export-cases ({exc}); copy the one the export wrote"
        ) from exc
    return found
