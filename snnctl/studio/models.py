"""Request and response models of the studio's web API (pydantic; they make the OpenAPI schema).

Angles are radians, times seconds on the clip clock (0 at the first frame).
Every value a request sends is checked here, where it enters: requests are strict (a number is not
accepted as a string, nor ``true`` as 1, nor ``"yes"`` as true), numbers are finite (no NaN or
Infinity), angles within :data:`MAX_ANGLE`, lists and strings bounded so that no request can make the
server allocate much. What needs the loaded clip (trigger times within it) is checked by
:meth:`snnctl.studio.state.StudioState.check_triggers` before anything is stored.
"""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["MAX_TRIGGERS", "MAX_ANGLE", "MAX_WORD_CHARS", "MAX_BODY_BYTES", "JointModel", "MotionModel", "DofSummary",
           "StateModel", "DofDetail", "TriggersRequest", "KeysRequest", "KeysResult", "MAX_KEYED_DOFS",
           "WordRequest", "RetrainRequest", "UndoResult",
           "SessionResult", "RevisionModel", "ErrorModel", "WordErrorModel", "HealthModel", "MAX_FF_PATHS",
           "MAX_NEURONS", "MAX_SYNAPSES", "FitAllModel", "FitAllRequest", "SaveAsRequest", "SAVE_AS_NAME",
           "check_save_as_name"]

MAX_TRIGGERS = 2000
"""Most trigger points of one DOF (a request's or an uploaded controller's)."""
MAX_ANGLE = 1000.0
"""Largest trigger value (rad) accepted, either sign: about 160 turns, far beyond any joint's range, and small
enough that the drive and the simulation stay finite."""
MAX_KEYED_DOFS = 1000
"""Most DOFs one key edit changes at once (a character has a few hundred at most)."""
MAX_WORD_CHARS = 20_000
MAX_BODY_BYTES = 2_000_000
"""Largest request body accepted (a controller file upload is the largest legitimate one)."""
MAX_FF_PATHS = 32
"""Most feed-forward paths per bus of a word the studio simulates (the paper's genomes have at most 3)."""
MAX_NEURONS = 2_200
"""Most neurons of a word's network the studio simulates (two pools of 1,000 motor neurons and their paths)."""
MAX_SYNAPSES = 20_000
"""Most motor synapses (feed-forward paths × pool size, summed over both buses) the studio simulates."""

SAVE_AS_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,120}\.json")
"""File names Save as accepts: a plain name ending in ``.json``, written next to the studio's controller file."""

Finite = Annotated[float, Field(allow_inf_nan=False)]
Angle = Annotated[float, Field(allow_inf_nan=False, ge=-MAX_ANGLE, le=MAX_ANGLE)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class ErrorModel(BaseModel):
    detail: str


class WordErrorModel(BaseModel):
    detail: str
    line: int
    column: int
    context: str
    expected: list[str]
    label: str | None = None


class HealthModel(BaseModel):
    ok: bool
    motion: str
    engine: str
    warm: bool = Field(description="the simulator is compiled and a first search has run")
    warm_state: str = Field(default="ready", description="warming (the start-up warm-up runs), ready, or failed "
                                                         "(the warm-up raised: see warm_note)")
    warm_note: str


class RevisionModel(BaseModel):
    """Bumped by every change of the shared state; tabs poll it to notice edits made elsewhere."""

    revision: int


class JointModel(BaseModel):
    name: str
    parent: str | None
    offset: tuple[float, float, float]
    channels: list[str]
    end_site: bool
    dofs: list[str]


class MotionModel(BaseModel):
    """The loaded clip: skeleton and per-frame reference angles (``angles[frame][dof]``)."""

    name: str
    fps: float
    duration: float
    times: list[float]
    dof_names: list[str]
    joints: list[JointModel]
    rotation_orders: dict[str, str]
    angles: list[list[float]]
    root_positions: list[list[float]]


class DofSummary(BaseModel):
    dof: str
    has_controller: bool
    error: float | None
    n_triggers: int
    trigger_times: list[float] = Field(default_factory=list, description="its keys' times (s, clip clock)")
    trigger_values: list[float] = Field(default_factory=list, description="its keys' values (rad)")
    generation: int
    stale: bool


class StateModel(BaseModel):
    """Every DOF's status and the reconstruction (``angles[frame][dof]``).

    A DOF without a controller follows the reference in ``angles``; ``fitted``
    says which DOFs are reconstructed.
    """

    revision: int
    dofs: list[DofSummary]
    fitted: list[str]
    angles: list[list[float]]
    can_undo: bool
    controllers_path: str | None
    started_from: str | None = Field(default=None, description="the controller file the studio started from")
    dt: float = Field(description="the model's time step (s), from the model parameters in use")


class DofDetail(BaseModel):
    """One DOF, for the plot: reference, triggers, the controller's drive (target) and reconstruction."""

    dof: str
    revision: int
    generation: int
    times: list[float]
    reference: list[float]
    trigger_times: list[float]
    trigger_values: list[float]
    target: list[float]
    has_controller: bool
    stale: bool = Field(description="the keys were edited since the controller was fitted: the reconstruction "
                                    "follows them (regenerated by simulation), Retrain refits the controller")
    word: str | None
    genome: list[int] | None
    error: float | None
    n_evaluated: int
    theta: list[float] | None
    plot_t: list[float] | None
    plot_theta: list[float] | None
    seconds: float | None = None
    stopped: str = Field(default="",
                         description="why the last fit ended: eps, limit, exhausted, time (budget), cancelled")
    can_undo: bool
    gain: float = Field(default=1.0, description="the controller's drive gain (a continuous gene)")
    speed: float = Field(default=1.0, description="the controller's pool speed (a continuous gene)")
    scale: float | None = Field(default=None, description="radians per controller unit")
    seed: int | None = Field(default=None, description="the seed of the controller's motor weights")
    drive: str = Field(default="staircase", description="the drive the target is: staircase, ease, pchip or linear")
    lead: float = Field(default=0.0, description="how far ahead (s) the drive reads its interpolant")
    ease: list[float] | None = Field(default=None, description="the ease drive's tangents (leaving a key, "
                                                                "reaching the next) in units of the segment's "
                                                                "mean speed: one pair for every segment, or the "
                                                                "rising segments' pair then the falling ones'; "
                                                                "null for the other drives")
    measures: dict[str, dict[str, float | None]] | None = Field(
        default=None, description="per method (snn, cubic, pchip, linear): per-sample ERR, velocity error, "
                                  "peak-speed timing error and SPARC distance (docs/motion.md, Realism)")


class TriggersRequest(_Strict):
    """New trigger points for a DOF: times (s) and, optionally, values (rad; default: the reference there)."""

    times: list[Finite] = Field(min_length=1, max_length=MAX_TRIGGERS,
                                description="seconds on the clip clock, from 0 to the clip's duration")
    values: list[Angle] | None = Field(default=None, max_length=MAX_TRIGGERS,
                                       description=f"radians, within ±{MAX_ANGLE:g}")

    @field_validator("values")
    @classmethod
    def _same_length(cls, v, info):
        times = info.data.get("times")
        if v is not None and times is not None and len(v) != len(times):
            raise ValueError(f"values has {len(v)} entries but times has {len(times)}; give one value per time")
        return v


class WordRequest(_Strict):
    text: str = Field(min_length=1, max_length=MAX_WORD_CHARS)


class RetrainRequest(_Strict):
    """Options of one retrain (Algorithm 2 for one DOF, with its current triggers)."""

    limit: int = Field(default=270, ge=1, le=270, description="most controllers evaluated (§4.7: 270)")
    eps: float | None = Field(default=None, ge=0.0, le=1.0, allow_inf_nan=False,
                              description="stop at this ERR (default: the session's search's: refine 0, so it "
                                          "uses its budget; paper 0.08)")
    seed: int = Field(default=0, ge=0, le=2**31 - 1)
    seconds: float | None = Field(default=None, gt=0.0, le=60.0, allow_inf_nan=False,
                                  description="time budget (s); default: the server's (0.9 s)")


class KeysRequest(_Strict):
    """New keys (trigger points) for several DOFs at once, e.g. a pose key moved for the whole character."""

    dofs: dict[str, TriggersRequest] = Field(min_length=1, max_length=MAX_KEYED_DOFS,
                                             description="DOF (Joint.axis) -> its new trigger points")
    show: str | None = Field(default=None, max_length=200,
                             description="a DOF whose detail the answer includes (the one the page shows)")


class KeysResult(BaseModel):
    """The state after a key edit of several DOFs, and the detail of the DOF asked for."""

    state: StateModel
    dof: DofDetail | None = None


class UndoResult(BaseModel):
    dof: str = Field(description="the (first) DOF the undone edit changed")
    dofs: list[str] = Field(default_factory=list, description="every DOF the undone edit changed")
    revision: int
    can_undo: bool


class SessionResult(BaseModel):
    path: str | None
    n_controllers: int
    revision: int



class FitAllRequest(_Strict):
    seed: int = Field(default=0, ge=0, le=2**31 - 1)


class FitAllModel(BaseModel):
    """Progress of fitting every DOF (Algorithm 2 per DOF, one after the other)."""

    running: bool
    done: int
    total: int
    current: str | None
    fitted: list[str]
    skipped: dict[str, str]
    stopped: str = Field(description="'' while running; then done, cancelled or error: ...")


def check_save_as_name(name: str) -> str:
    """``name`` if Save as may write it (:data:`SAVE_AS_NAME`, no ``..``), else ``ValueError`` saying what is allowed.

    >>> check_save_as_name("walk.edited.json")
    'walk.edited.json'
    """
    if not SAVE_AS_NAME.fullmatch(name) or ".." in name:
        shown = name if len(name) <= 60 else name[:57] + "..."
        raise ValueError(f"save as {shown!r}: give a plain file name ending in .json, at most 125 characters "
                         "(letters, digits, '.', '_', '-'; no folders)")
    return name


class SaveAsRequest(_Strict):
    """Save the session under a new file name, next to the studio's controller file."""

    name: str = Field(min_length=1, max_length=200, examples=["walk.edited.controllers.json"],
                      json_schema_extra={"pattern": SAVE_AS_NAME.pattern})
    overwrite: bool = False

    @field_validator("name")
    @classmethod
    def _plain_name(cls, v: str) -> str:
        return check_save_as_name(v)
