"""A catalogue of known mistakes in controller words, each with the label its error message carries.

lark's ``match_examples`` matches a syntax error against these examples by parser state, so a new mistake
that fails in the same place gets the same friendly label. ``tests/lang/test_catalogue.py`` loops over the
catalogue and checks each example produces its label.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

__all__ = ["CATALOGUE", "label_for"]

def _net(body: str) -> str:
    return "net theta_d -> theta { " + body + " }"


#: label → malformed words that must get that label.
CATALOGUE = {
    "a word starts with 'net theta_d -> theta {' (rule 1: the Net compares the desired angle theta_d "
    "with the fed-back angle theta)": [
        "bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }",
        "net { bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } }",
        "net theta -> theta_d { bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } }",
    ],
    "a Net has exactly two buses, '+' then '-' (rule 2)": [
        _net("bus + { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] } bus + { ff eN => syn MN[1] }"),
        _net(""),
    ],
    "the first bus is 'bus +' (it increases theta) and the second 'bus -' (rule 2)": [
        _net("bus - { ff eN => syn MN[1] } bus + { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[1] } bus + { ff eN => syn MN[1] }"),
        _net("bus { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }"),
    ],
    "a bus starts with its feed-forward paths 'ff eN => syn ...' (rules 4-5)": [
        _net("bus + { MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { fb dN => syn ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }"),
    ],
    "a feed-forward path is 'ff eN => syn' with optional 'fac' and/or 'adapt' (rules 7, 9, 11, 12)": [
        _net("bus + { ff dN => syn MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN syn MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => fac MN[1] } bus - { ff eN => syn MN[1] }"),
    ],
    "write 'syn fac adapt' in this order (rule 12)": [
        _net("bus + { ff eN => syn adapt fac MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fac fac MN[1] } bus - { ff eN => syn MN[1] }"),
    ],
    "a feedback path is 'fb dN => syn': static only, since dynamic connections (fac, adapt) exist on "
    "feed-forward paths only (rules 8-9)": [
        _net("bus + { ff eN => syn fb dN => syn fac MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fb dN => syn adapt MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fb eN => syn MN[1] } bus - { ff eN => syn MN[1] }"),
    ],
    "a bus has at most one feedback path, after its feed-forward paths (rule 6)": [
        _net("bus + { ff eN => syn fb dN => syn fb dN => syn MN[1] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fb dN => syn ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }"),
    ],
    "a bus ends with its motor pool 'MN[n]', then '}' (rule 3)": [
        _net("bus + { ff eN => syn } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fac } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fac adapt } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn adapt } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn fb dN => syn } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn }"),
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn fac }"),
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn adapt }"),
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn fac adapt }"),
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn fb dN => syn }"),
        _net("bus + { ff eN => syn MN[1] MN[5] } bus - { ff eN => syn MN[1] }"),
    ],
    "a pool size is a whole number from 1 up, e.g. MN[15] (rule 10)": [
        _net("bus + { ff eN => syn MN[0] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[x] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[1.5] } bus - { ff eN => syn MN[1] }"),
        _net("bus + { ff eN => syn MN[-3] } bus - { ff eN => syn MN[1] }"),
    ],
    "the word ends after the Net's closing '}'": [
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }") + " }",
        _net("bus + { ff eN => syn MN[1] } bus - { ff eN => syn MN[1] }") + " net",
    ],
}


@functools.cache
def _parse_fn() -> Callable[[str], Any]:
    from snnctl.lang.parse import parser

    return parser().parse


def label_for(exc: Any, text: str) -> str | None:
    """Return the catalogue label whose examples fail like ``exc`` does, or ``None``.

    Examples
    --------
    >>> import lark
    >>> from snnctl.lang.parse import parser
    >>> text = "net theta_d -> theta { bus - { ff eN => syn MN[1] } bus + { ff eN => syn MN[1] } }"
    >>> try:
    ...     parser().parse(text)
    ... except lark.UnexpectedInput as exc:
    ...     print(label_for(exc, text))
    the first bus is 'bus +' (it increases theta) and the second 'bus -' (rule 2)
    """
    try:
        label: str | None = exc.match_examples(_parse_fn(), CATALOGUE, use_accepts=True)
        return label
    except Exception:  # match_examples must never mask the real error
        return None
