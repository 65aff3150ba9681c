"""One evaluation run as a typed record: what the runner plans, its workers read and
``evaluation.json`` records."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from d2a_bench.replay import ReplayConfig


@dataclass(frozen=True)
class EvaluationJob:
    """Everything a worker needs to score cases of one run, and the run's identity.

    The identity (:meth:`identity`: method, its config and label, env, seeds, suite, policy,
    replay: the fields that take part in equality, in the order ``evaluation.json`` has always
    had them) is what ``evaluation.json`` holds and ``results.json`` repeats as ``config``; a
    folder holding another identity is refused. The rest (``compare=False``: where the run
    writes, what to regenerate, whether to write pictures) says how this run goes.
    """

    method: str
    method_config: dict[str, Any]
    """The method's :meth:`~d2a_bench.methods.base.VideoGenerator.config` (weights, sampler, dtype ...)."""
    method_label: str
    outputs_depth: bool
    env_id: str
    base_seed: int
    """Case ``i`` replays seed ``base_seed + i``."""
    suite: str | None
    policy: str | None
    """``rgbd``, ``rgb``, a checkpoint path, or None (the method's default judges)."""
    replay: ReplayConfig
    root: str = field(default="", compare=False)
    """The run's folder."""
    method_options: dict[str, Any] = field(default_factory=dict, compare=False)
    """The ``--method-option`` pairs every worker builds its method from."""
    force: bool = field(default=False, compare=False)
    """Generate every video and score every case again."""
    videos: bool = field(default=True, compare=False)
    """Write every case's pictures for ``index.html``."""

    def identity(self) -> dict[str, Any]:
        """JSON-ready: what ``evaluation.json`` holds (with the results schema) and
        ``results.json``'s ``config`` repeats: the compared fields, in their order."""
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.compare}
        data["replay"] = self.replay.to_dict()
        return data

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, for the executors (a worker process rebuilds it with :meth:`from_dict`)."""
        return asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> EvaluationJob:
        known = {f.name for f in fields(EvaluationJob)}
        values = {k: v for k, v in data.items() if k in known}
        values["replay"] = ReplayConfig(**values["replay"])
        return EvaluationJob(**values)
