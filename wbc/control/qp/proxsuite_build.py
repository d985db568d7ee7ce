# SPDX-License-Identifier: Apache-2.0
"""Which of ProxSuite's compiled builds this process loads: the portable (SSE2) one.

ProxSuite's wheel carries three builds of the same solver and, on import, loads the widest
one the CPU runs (``proxsuite_pywrap_avx512``, ``_avx2``, else the portable
``proxsuite_pywrap``). The AVX builds work on 32- and 64-byte packets, while the heap hands
their workspace 16-byte-aligned memory: where a vector starts decides how its sums are split,
so the same QP solved twice, with the heap in another state, differs in the last bits. A closed
loop amplifies those bits into another run (a 200 N ``push-in-place``: its changed step's single
support 387 ms in one run, 394 ms in another; what moved the heap was the live viewer's
start-up). The portable build's results do not depend on where its memory lies; it costs about
7 % more solve time on this controller's QPs (87 against 81 us median, 1200 walking QPs).

:func:`prefer_portable_build` runs when :mod:`wbc.control` is imported: before any ProxSuite
import (qpsolvers imports it too), it has ProxSuite find no AVX support. Set
``WBC_PROXSUITE_SIMD=1`` to keep ProxSuite's own choice (faster, not reproducible).
"""

from __future__ import annotations

import os
import sys
import types

__all__ = ["PORTABLE_BUILD", "loaded_build", "prefer_portable_build"]

PORTABLE_BUILD = "proxsuite.proxsuite_pywrap"
"""The module name of ProxSuite's portable build."""

_INSTRUCTION_SET_MODULE = "proxsuite.instructionset"  # what ProxSuite 0.8 asks for AVX support


def prefer_portable_build() -> bool:
    """Have the first ``import proxsuite`` load its portable build; ``False`` if that is no
    longer possible (ProxSuite already imported, or ``WBC_PROXSUITE_SIMD=1``)."""
    if os.environ.get("WBC_PROXSUITE_SIMD", "") not in ("", "0") or "proxsuite" in sys.modules:
        return False
    no_avx = types.ModuleType(_INSTRUCTION_SET_MODULE)
    no_avx.__doc__ = "ProxSuite's CPU probe as wbc answers it: no AVX (see wbc.control.qp)."
    no_avx.has_AVX512F = no_avx.has_AVX2 = lambda: False
    sys.modules.setdefault(_INSTRUCTION_SET_MODULE, no_avx)
    return True


def loaded_build() -> str | None:
    """The module name of the ProxSuite build this process loaded (``None`` before the
    first ``import proxsuite``)."""
    module = sys.modules.get("proxsuite")
    sub = getattr(module, "_submodule", None) if module is not None else None
    return getattr(sub, "__name__", None)
