"""The compiler of the loop kernels: numba, with array arguments declared not to overlap.

Every loop over realisations reads and writes rows of several ``(N, R)`` arrays. LLVM
cannot prove that distinct arguments do not overlap, so it guards each vectorised loop
with run-time overlap checks and, to pay for them, a minimum trip count: on an AMD EPYC
(Zen 5, numba 0.68 / LLVM 22) RK4's first stage ran its loops scalar below 40
realisations, so a block of 32 (``simulate(threads=2)`` at R = 64) took as long as one
of 64. :func:`kernel` compiles with numba's ``noalias`` flag (LLVM's ``noalias`` on every
pointer argument): no checks, the loops vectorised from 8 realisations on.

The flag is a promise: while a kernel runs, memory written through one array argument
is not accessed through another. The kernels here take distinct arrays (or views of
one array that do not overlap, like the planes of ``moments``, indexed inside the
kernel from one argument); rows of the same array (``force[i]`` and ``force[j]``) are
one argument and keep LLVM's own checks. Vectorising does not change a column's
arithmetic (no reduction across realisations, no fastmath): the bits are those of the
scalar loops.
"""

from __future__ import annotations

import numba as nb
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.untyped_passes import TranslateByteCode

__all__: list[str] = []


@register_pass(mutates_CFG=False, analysis_only=False)
class _NoAliasArguments(FunctionPass):
    """Set numba's ``noalias`` flag (LLVM ``noalias`` on pointer arguments)."""

    _name = "gridnoise_noalias_arguments"

    def __init__(self) -> None:
        FunctionPass.__init__(self)

    def run_pass(self, state) -> bool:
        state.flags.noalias = True
        return False


class _NoAliasCompiler(CompilerBase):
    """numba's nopython pipeline with :class:`_NoAliasArguments` first."""

    def define_pipelines(self):
        pm = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pm.add_pass_after(_NoAliasArguments, TranslateByteCode)
        pm.finalize()
        return [pm]


def kernel(fn=None, **options):
    """``numba.njit(cache=True, **options)`` with non-overlapping array arguments.

    Use as ``@kernel`` or ``@kernel(nogil=True)``; see the module docstring for the
    promise a caller makes.
    """
    jit = nb.njit(pipeline_class=_NoAliasCompiler, **{"cache": True, **options})
    return jit if fn is None else jit(fn)
