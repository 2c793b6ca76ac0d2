"""Import order for the ci tests: numba before colour (colour-science + numba
import trap, reference/compare.md); ci.metrics imports colour with its
"matplotlib is missing" warning silenced, so later imports are quiet."""

import numba  # noqa: F401

import ci.metrics  # noqa: F401
