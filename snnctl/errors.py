"""One exception hierarchy for everything snnctl raises on bad input.

Every error a user can cause derives from :class:`SnnctlError` and from the
matching builtin (``ValueError``, ``KeyError``, ``FileNotFoundError``) so that
generic handlers still work. Messages name the bad value, where it was found
(file, line, column, DOF, field) and what is allowed. The command line turns
any :class:`SnnctlError` into one message on standard error and exit status 2.

Examples
--------
>>> from snnctl.errors import SnnctlError, GenomeError
>>> issubclass(GenomeError, ValueError) and issubclass(GenomeError, SnnctlError)
True
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "SnnctlError",
    "WordSyntaxError",
    "GenomeError",
    "NotRepresentableError",
    "GraphError",
    "ExportError",
    "ParameterError",
    "BackendError",
    "SimulationInputError",
    "MotionError",
    "MotionFormatError",
    "UnknownDOFError",
    "SearchError",
    "ControllerFileError",
    "SchedulerError",
    "InputFileNotFoundError",
    "SnnctlWarning",
    "MotionWarning",
    "ResourceLimitError",
    "OutputFileError",
]


class SnnctlError(Exception):
    """Base class of every error snnctl raises because of bad input.

    Examples
    --------
    >>> from snnctl.lang import validate_genome
    >>> try:
    ...     validate_genome([0, 0, 0, 0, 0, 1])
    ... except SnnctlError as e:
    ...     print(type(e).__name__)
    GenomeError
    """


class WordSyntaxError(SnnctlError, ValueError):
    """A controller word that the grammar does not accept.

    Attributes
    ----------
    line, column : int
        1-based position of the offending token.
    context : str
        The offending line with a caret under the column.
    expected : list of str
        What the grammar would have accepted there.
    label : str or None
        A friendly description from the catalogue of known mistakes.
    source : str
        File name (or ``"<string>"``).

    Examples
    --------
    >>> from snnctl.lang import parse_word
    >>> try:
    ...     parse_word("net theta_d -> theta {")
    ... except WordSyntaxError as e:
    ...     print(e.line, e.column, e.expected)
    1 22 ["'bus'"]
    """

    def __init__(self, message: str, *, line: int = 0, column: int = 0, context: str = "",
                 expected: Iterable[str] = (), label: str | None = None, source: str = "<string>") -> None:
        self.line = line
        self.column = column
        self.context = context
        self.expected = list(expected)
        self.label = label
        self.source = source
        super().__init__(message)


class GenomeError(SnnctlError, ValueError):
    """A genome vector that is not one of the 1,568 valid ones.

    Examples
    --------
    >>> from snnctl.lang import validate_genome
    >>> validate_genome([2, 0, 0, 0, 0, 1, 1])
    Traceback (most recent call last):
    ...
    snnctl.errors.GenomeError: gene 1 (speed) is 2; allowed values are 0 and 1
    """


class NotRepresentableError(GenomeError):
    """A valid word that the 7-number genome cannot express (the reason says why).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from snnctl.lang import genome_to_word, word_to_genome
    >>> w = genome_to_word([0, 0, 0, 0, 0, 1, 1])
    >>> try:
    ...     word_to_genome(replace(w, plus=replace(w.plus, pool=3)))
    ... except NotRepresentableError as e:
    ...     print(str(e).split(";")[0])
    this word has no genome: bus + has a pool of 3 MN
    """


class GraphError(SnnctlError, ValueError):
    """A network graph that is malformed (e.g. a hand-edited JSON file).

    Examples
    --------
    >>> issubclass(GraphError, ValueError)
    True
    """


class ExportError(SnnctlError, ValueError):
    """A controller that an export format cannot express (e.g. dynamic synapses in plain NIR).

    Examples
    --------
    >>> issubclass(ExportError, ValueError)
    True
    """


class ParameterError(SnnctlError, ValueError):
    """A model or option value out of its allowed range.

    Examples
    --------
    >>> issubclass(ParameterError, ValueError)
    True
    """


class BackendError(SnnctlError, ValueError):
    """An unknown simulator backend name.

    Examples
    --------
    >>> issubclass(BackendError, ValueError)
    True
    """


class SimulationInputError(SnnctlError, ValueError):
    """A desired-angle input that is malformed (NaN, wrong shape, bad spec).

    Examples
    --------
    >>> issubclass(SimulationInputError, ValueError)
    True
    """


class MotionError(SnnctlError, ValueError):
    """Motion data that cannot be used (e.g. a DOF that never moves).

    Examples
    --------
    >>> issubclass(MotionError, ValueError)
    True
    """


class MotionFormatError(MotionError):
    """A motion file that cannot be read; the message names file and line or frame.

    Examples
    --------
    >>> issubclass(MotionFormatError, MotionError), issubclass(MotionFormatError, ValueError)
    (True, True)
    """


class UnknownDOFError(SnnctlError, KeyError):
    """A DOF name that the motion does not have; the message lists close matches.

    Examples
    --------
    >>> str(UnknownDOFError("no DOF 'Knee.q'; close matches: 'Knee.z'"))
    "no DOF 'Knee.q'; close matches: 'Knee.z'"
    >>> issubclass(UnknownDOFError, KeyError)
    True
    """

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class SearchError(SnnctlError, ValueError):
    """Search options out of range, or controllers and motion that do not match.

    Examples
    --------
    >>> issubclass(SearchError, ValueError)
    True
    """


class ControllerFileError(SnnctlError, ValueError):
    """A controller file that is corrupt or from a newer schema.

    Examples
    --------
    >>> issubclass(ControllerFileError, ValueError)
    True
    """


class SchedulerError(SnnctlError, ConnectionError):
    """A Dask scheduler that cannot be reached in the allowed time.

    Examples
    --------
    >>> issubclass(SchedulerError, ConnectionError)
    True
    """


class InputFileNotFoundError(SnnctlError, FileNotFoundError):
    """A file named on the command line or in an API call that does not exist.

    Examples
    --------
    >>> issubclass(InputFileNotFoundError, FileNotFoundError)
    True
    """


class SnnctlWarning(UserWarning):
    """Base class of the warnings snnctl gives when it accepts imperfect input and says what it did.

    The command line prints each as one line ``snnctl CMD: warning: ...``.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as got:
    ...     warnings.simplefilter("always")
    ...     warnings.warn("odd input, read anyway", SnnctlWarning)
    >>> [str(w.message) for w in got], issubclass(SnnctlWarning, UserWarning)
    (['odd input, read anyway'], True)
    """


class MotionWarning(SnnctlWarning):
    """A motion file read leniently: the message says what was unusual and what was done about it.

    Readers given ``strict=True`` raise :class:`MotionFormatError` instead.

    Examples
    --------
    >>> issubclass(MotionWarning, SnnctlWarning)
    True
    """


class ResourceLimitError(SnnctlError, ValueError):
    """A job larger than snnctl's documented limits (``docs/limits.md``); refused before any work starts.

    Examples
    --------
    >>> issubclass(ResourceLimitError, ValueError)
    True
    """


class OutputFileError(SnnctlError, OSError):
    """An output that cannot be written (unwritable place, full disk, same path as an input, locked).

    Examples
    --------
    >>> issubclass(OutputFileError, OSError)
    True
    """
