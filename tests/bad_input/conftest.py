"""The bad-input suite's fixtures (defined in ``bad_input_cases``): a per-case time bound, a fitted controller file
and a word file."""

from bad_input_cases import case_timeout, fitted, word_file

__all__ = ["case_timeout", "fitted", "word_file"]
