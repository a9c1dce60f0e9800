"""numpy's ``einsum`` without its Python wrapper, for the small arrays of a single env's hot loop.

``np.einsum(..., optimize=False)`` (its default) hands its operands straight to
the C function ``c_einsum``; calling that function directly gives the same
result and saves about 2 us a call, a few per cent of a SMAC-lite tick of one
copy.  Where numpy does not expose it, this is ``np.einsum`` itself.
"""

from __future__ import annotations

import numpy as np

try:  # numpy 2
    from numpy._core.multiarray import c_einsum as einsum
except ImportError:  # pragma: no cover - numpy 1.x keeps it under numpy.core
    try:
        from numpy.core.multiarray import c_einsum as einsum
    except ImportError:
        einsum = np.einsum

__all__ = ["einsum"]
