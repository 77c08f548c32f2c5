"""The step's arithmetic on the device: RK4's stage states and combination (docs/method.md
§9, M14), the squared speeds and accelerations M14 takes its maxima of, M16's shift
(scaled and clamped, ``physics.shifting.shift_scale``/``clamp_shift``) and M10b's volume
relaxation. One thread per particle; the state is five arrays (x, y, u, v, ln J)."""

from __future__ import annotations

import math

from numba import cuda

from .kernels import device


@cuda.jit
def axpy(n, per, s, k, a, out):
    """out = s + a k for the five arrays of a state (x, y, u, v, ln J: tuples of five) in
    one launch, one of RK4's stage states; ``a[m]`` the coefficient of member m
    (particles i // per = m)."""
    i = cuda.grid(1)
    if i < n:
        c = a[i // per]
        s0, s1, s2, s3, s4 = s
        k0, k1, k2, k3, k4 = k
        o0, o1, o2, o3, o4 = out
        o0[i] = s0[i] + c * k0[i]
        o1[i] = s1[i] + c * k1[i]
        o2[i] = s2[i] + c * k2[i]
        o3[i] = s3[i] + c * k3[i]
        o4[i] = s4[i] + c * k4[i]


@device
def _combined(s, k1, k2, k3, k4, sixth, i):
    return s[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@cuda.jit
def rk4_combine(n, per, s, k1, k2, k3, k4, sixth, out):
    """out = s + dt/6 (k1 + 2 k2 + 2 k3 + k4), in the CPU's order of operations, for the
    five arrays of the state (tuples of five) in one launch; ``sixth[m]`` = dt/6 of member
    m."""
    i = cuda.grid(1)
    if i < n:
        c = sixth[i // per]
        o0, o1, o2, o3, o4 = out
        o0[i] = _combined(s[0], k1[0], k2[0], k3[0], k4[0], c, i)
        o1[i] = _combined(s[1], k1[1], k2[1], k3[1], k4[1], c, i)
        o2[i] = _combined(s[2], k1[2], k2[2], k3[2], k4[2], c, i)
        o3[i] = _combined(s[3], k1[3], k2[3], k3[3], k4[3], c, i)
        o4[i] = _combined(s[4], k1[4], k2[4], k3[4], k4[4], c, i)


@cuda.jit
def squares(n, a, b, out):
    """out = a^2 + b^2 (|u|^2 for M14's max|u|, |a|^2 for its max|a|)."""
    i = cuda.grid(1)
    if i < n:
        out[i] = a[i] * a[i] + b[i] * b[i]


@cuda.jit
def shift(n, per, x, y, direction, scale, limit):
    """M16: (x, y) += scale * direction, each particle's shift at most ``limit`` (m); both
    per member (``scale[m]``, ``limit[m]``)."""
    i = cuda.grid(1)
    if i < n:
        m = i // per
        sx = scale[m] * direction[i, 0]
        sy = scale[m] * direction[i, 1]
        mag = math.sqrt(sx * sx + sy * sy)
        if mag > limit[m]:
            sx *= limit[m] / mag
            sy *= limit[m] / mag
        x[i] = x[i] + sx
        y[i] = y[i] + sy


@cuda.jit
def relax_volumes(n, per, logj, mismatch, factor):
    """M10b: ln J -= (1 - exp(-dt/tau)) <ln(c/c_lattice)> (``factor[m]`` the first, of
    member m)."""
    i = cuda.grid(1)
    if i < n:
        logj[i] = logj[i] - factor[i // per] * mismatch[i]


def _largest(a, b):
    """The larger, NaN winning (as numpy's max), so a non-finite state is seen."""
    if a != a or a > b:
        return a
    return b


larger = device(_largest)


def chunking(per: int) -> tuple[int, int]:
    """(chunk, chunks per member) of a reduction over members of ``per`` particles: chunks
    of about sqrt(per), so both of its launches have a short loop."""
    chunk = max(64, int(math.ceil(math.sqrt(max(per, 1)))))
    return chunk, -(-per // chunk)


@cuda.jit
def member_max_chunks(per, chunk, cpm, values, part):
    """part[m cpm + j] = the largest of member m's values in its chunk j (NaN winning;
    0 for none: the values are squares)."""
    c = cuda.grid(1)
    if c < part.size:
        first = (c // cpm) * per
        j = c % cpm
        best = 0.0
        for k in range(j * chunk, min((j + 1) * chunk, per)):
            best = larger(best, values[first + k])
        part[c] = best


@cuda.jit
def member_max_combine(part, cpm, out):
    """out[m] = the largest of member m's chunk maxima: every member's maximum in one
    launch and one copy back, where a reduction per member would take a copy each."""
    m = cuda.grid(1)
    if m < out.size:
        best = 0.0
        for c in range(m * cpm, (m + 1) * cpm):
            best = larger(best, part[c])
        out[m] = best
