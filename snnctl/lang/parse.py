"""Text → derivation → :class:`~snnctl.lang.word.Word`.

The grammar is ``grammar/snnctl.lark`` (shipped inside the package as ``snnctl/lang/snnctl.lark``). Parsing
is LALR(1), so a syntax error knows exactly which tokens were expected; :func:`parse_word` turns lark's error
into a :class:`~snnctl.errors.WordSyntaxError` with the line, the column, the offending line with a caret, the
expected tokens in words, and — when the mistake is a known one — a friendly label from
:mod:`snnctl.lang.catalogue`.

Examples
--------
>>> w = parse_word("net theta_d -> theta { bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } }")
>>> w.plus.pool, w.minus.ff[0].syn.fac
(1, False)
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import lark

from snnctl.errors import InputFileNotFoundError, ResourceLimitError, WordSyntaxError
from snnctl.lang.word import Bus, FbPath, FfPath, Syn, Word
from snnctl.limits import MAX_WORD_CHARS

__all__ = ["grammar_path", "grammar_text", "parser", "parse_tree", "parse_word", "read_word", "MAX_POOL"]

#: The largest MN pool a word may ask for (a bound on memory, not a rule of the paper).
MAX_POOL = 1000

_GRAMMAR_FILE = "snnctl.lark"

# How the grammar's terminals read in an error message.
_TERMINAL_WORDS = {
    "INP": "'theta_d'", "OUT": "'theta'", "EN": "'eN'", "DN": "'dN'", "SYN": "'syn'", "FAC": "'fac'",
    "ADAPT": "'adapt'", "SIZE": "a pool size (a whole number >= 1)", "$END": "the end of the word",
}


def grammar_path() -> Path:
    """Path of the ``.lark`` file the parser is built from.

    Examples
    --------
    >>> grammar_path().name
    'snnctl.lark'
    """
    return Path(__file__).with_name(_GRAMMAR_FILE)


def grammar_text() -> str:
    """Text of the grammar (the source of truth of the language).

    Examples
    --------
    >>> "theta_d" in grammar_text()
    True
    """
    return grammar_path().read_text(encoding="utf-8")


@functools.cache
def parser() -> lark.Lark:
    """The shared LALR :class:`lark.Lark` parser (built once).

    Examples
    --------
    >>> parser() is parser(), parser().options.parser
    (True, 'lalr')
    """
    return lark.Lark.open(_GRAMMAR_FILE, rel_to=__file__, parser="lalr", propagate_positions=True,
                          maybe_placeholders=False)


def _terminal_words(names: Iterable[str]) -> list[str]:
    out: list[str] = []
    for name in sorted(names):
        if name in _TERMINAL_WORDS:
            out.append(_TERMINAL_WORDS[name])
            continue
        try:
            pattern = parser().get_terminal(name).pattern
        except KeyError:
            out.append(name)
            continue
        out.append(repr(pattern.value) if pattern.type == "str" else name)
    return out


def _syntax_error(exc: lark.UnexpectedInput, text: str, source: str) -> WordSyntaxError:
    from snnctl.lang.catalogue import label_for

    label = label_for(exc, text)
    expected = _terminal_words(getattr(exc, "expected", None) or getattr(exc, "allowed", None) or ())
    line, column = exc.line, exc.column
    if line in (None, -1):  # unexpected end of input
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
    context = exc.get_context(text).rstrip("\n") if text else ""
    if isinstance(exc, lark.UnexpectedEOF) or getattr(getattr(exc, "token", None), "type", None) == "$END":
        found = "the end of the word"
    elif isinstance(exc, lark.UnexpectedCharacters):
        pos = len(text) if exc.pos_in_stream is None else exc.pos_in_stream
        found = repr(text[pos]) if pos < len(text) else "the end of the word"
    else:
        found = repr(str(getattr(exc, "token", "")))
    msg = f"{source}:{line}:{column}: unexpected {found}"
    if label:
        msg += f": {label}"
    if expected:
        msg += f"\n  expected one of: {', '.join(expected)}"
    if context:
        msg += f"\n{context}"
    return WordSyntaxError(msg, line=line, column=column, context=context, expected=expected, label=label,
                           source=source)


def parse_tree(text: str, *, source: str = "<string>") -> lark.Tree[lark.Token]:
    """Parse ``text`` into lark's derivation tree (rule names as in the grammar).

    Examples
    --------
    >>> tree = parse_tree("net theta_d -> theta { bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } }")
    >>> str(tree.data)
    'start'
    >>> parse_tree("net theta_d -> theta }", source="w.snn")
    Traceback (most recent call last):
    ...
    snnctl.errors.WordSyntaxError: w.snn:1:22: unexpected ...
    """
    try:
        return parser().parse(text)
    except lark.UnexpectedInput as exc:
        raise _syntax_error(exc, text, source) from None


def _pos(meta_or_token: Any) -> tuple[int, int | None] | None:
    line = getattr(meta_or_token, "line", None)
    return None if line is None else (line, getattr(meta_or_token, "column", None))


class _ToWord(lark.Transformer[lark.Token, Any]):
    """A derivation → a :class:`Word` (one transformer for one stage)."""

    def __init__(self, text: str, source: str) -> None:
        super().__init__()
        self._text = text
        self._source = source

    def start(self, children: list[Any]) -> Any:
        return children[0]

    def net(self, children: list[Any]) -> Any:
        return children[-1]

    def buses(self, children: list[Any]) -> Any:
        return Word(*children)

    @lark.v_args(meta=True)
    def bus_plus(self, meta: Any, children: list[Any]) -> Any:
        return self._bus("+", meta, children)

    @lark.v_args(meta=True)
    def bus_minus(self, meta: Any, children: list[Any]) -> Any:
        return self._bus("-", meta, children)

    def _bus(self, sign: str, meta: Any, children: list[Any]) -> Bus:
        (ff, fb), (pool, pool_pos) = children
        return Bus(sign, ff, fb, pool, pos=_pos(meta), pool_pos=pool_pos)

    def path_ens(self, children: list[Any]) -> Any:
        ff = children[0]
        fb = children[1] if len(children) > 1 else None
        return ff, fb

    def ff_path_ens(self, children: list[Any]) -> Any:
        return tuple(children)

    def fb_path_ens(self, children: list[Any]) -> Any:
        return children[0]

    @lark.v_args(meta=True)
    def static_ff_path(self, meta: Any, children: list[Any]) -> Any:
        return FfPath(Syn(), pos=_pos(meta))

    @lark.v_args(meta=True)
    def dynamic_ff_path(self, meta: Any, children: list[Any]) -> Any:
        return FfPath(children[1], pos=_pos(meta))

    @lark.v_args(meta=True)
    def fb_path(self, meta: Any, children: list[Any]) -> Any:
        return FbPath(pos=_pos(meta))

    def con(self, children: list[Any]) -> Any:
        return Syn()

    def dyn_con(self, children: list[Any]) -> Any:
        kinds = {t.type for t in children}
        return Syn(fac="FAC" in kinds, adapt="ADAPT" in kinds)

    def ecm(self, children: list[Any]) -> Any:
        return children[0]

    @lark.v_args(meta=True)
    def mn_pool(self, meta: Any, children: list[Any]) -> Any:
        tok = children[0]
        size = int(tok) if len(tok) <= len(str(MAX_POOL)) else MAX_POOL + 1  # no int() of a 5000-digit text
        if size > MAX_POOL:
            lines = self._text.splitlines()
            ctx = lines[tok.line - 1] + "\n" + " " * (tok.column - 1) + "^" if tok.line <= len(lines) else ""
            shown = tok if len(tok) <= 12 else f"{tok[:6]}… ({len(tok)} digits)"
            label = f"pool size {shown} is too large (allowed: 1 to {MAX_POOL} motor neurons)"
            raise WordSyntaxError(f"{self._source}:{tok.line}:{tok.column}: {label}\n{ctx}", line=tok.line,
                                  column=tok.column, context=ctx, expected=[f"1..{MAX_POOL}"], label=label,
                                  source=self._source)
        return size, _pos(meta)


def parse_word(text: str, *, source: str = "<string>") -> Word:
    """Parse the text of one controller word.

    Parameters
    ----------
    text : str
        The word, in the notation of ``grammar/snnctl.lark`` (free layout, ``#`` comments).
    source : str, optional
        A file name for error messages.

    Returns
    -------
    Word

    Raises
    ------
    WordSyntaxError
        With line, column, the offending line with a caret, and what was expected.

    Examples
    --------
    >>> parse_word("net theta_d -> theta { bus + { ff eN => syn MN[1] } }")
    Traceback (most recent call last):
    ...
    snnctl.errors.WordSyntaxError: <string>:1:53: unexpected '}': a Net has exactly two buses, '+' then '-' (rule 2)
    ...
    """
    if not isinstance(text, str):
        raise TypeError(f"a word is text (str), not {type(text).__name__}")
    if len(text) > MAX_WORD_CHARS:
        raise ResourceLimitError(f"{source}: the word has {len(text):,} characters, over the limit of "
                                 f"{MAX_WORD_CHARS:,}; see docs/limits.md")
    tree = parse_tree(text, source=source)
    try:
        word: Word = _ToWord(text, source).transform(tree)
        return word
    except lark.exceptions.VisitError as exc:
        if isinstance(exc.orig_exc, WordSyntaxError):
            raise exc.orig_exc from None
        raise


def read_word(path: str | os.PathLike[str]) -> Word:
    """Read and parse a word file (``.snn``); errors name the file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from snnctl.lang import format_word, genome_to_word
    >>> d = tempfile.TemporaryDirectory()
    >>> p = pathlib.Path(d.name) / "b1.snn"
    >>> _ = p.write_text(format_word(genome_to_word([0, 0, 0, 0, 0, 1, 1])), encoding="utf-8")
    >>> read_word(p) == genome_to_word([0, 0, 0, 0, 0, 1, 1])
    True
    >>> d.cleanup()
    >>> read_word("no-such.snn")
    Traceback (most recent call last):
    ...
    snnctl.errors.InputFileNotFoundError: no-such.snn: no such word file
    """
    p = Path(path)
    if not p.is_file():
        raise InputFileNotFoundError(f"{path}: no such word file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise WordSyntaxError(f"{path}: not UTF-8 text (byte {exc.start}); a word file is plain text",
                              source=str(path)) from None
    return parse_word(text, source=str(path))
