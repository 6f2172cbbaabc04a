"""The particle lattice: sites at ``origin + (i + 1/2) dp`` on every axis.

Fluid and lattice-cut boundary layers share one lattice, so two particles are either the
same site or at least dp apart; a box whose faces lie on multiples of dp from the origin
gets exact layers at dp/2, 3dp/2, ... from its faces. The staggered lattice shifts every
odd z-layer by dp/2 along x (and y in 3D) at the same number density 1/dp^d.
In 2D the lattice is the x-z plane at y = 0.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from .errors import PreprocessError

#: Site indices are packed into one int64 key, 21 bits per axis.
_BITS = 21
_OFF = 1 << (_BITS - 1)


class Lattice:
    def __init__(self, dp: float, dim: int, origin=(0.0, 0.0, 0.0), staggered: bool = False):
        self.dp = float(dp)
        self.dim = int(dim)
        self.origin = np.asarray(origin, dtype=float)
        self.staggered = bool(staggered)

    def _range(self, lo: float, hi: float, o: float) -> tuple[int, int]:
        # Sites x = o + (i + 1/2) dp with lo <= x <= hi; the staggered shift of dp/2 is
        # covered by widening one index, and the caller's inside test trims the excess.
        i0 = int(np.ceil((lo - o) / self.dp - 0.5 - 1e-9))
        i1 = int(np.floor((hi - o) / self.dp - 0.5 + 1e-9))
        if self.staggered:
            i0 -= 1
        if max(abs(i0), abs(i1)) >= _OFF:
            raise PreprocessError(
                f"the lattice would need more than {_OFF} sites along one axis: dp "
                f"{self.dp} m is too small for a box from {lo} to {hi} m"
            )
        return i0, i1

    def count(self, lo, hi) -> int:
        n = 1
        for ax in (0, 2) if self.dim == 2 else (0, 1, 2):
            i0, i1 = self._range(lo[ax], hi[ax], self.origin[ax])
            n *= max(0, i1 - i0 + 1)
        return n

    def sites(self, lo, hi, chunk: int = 2_000_000) -> Iterator[np.ndarray]:
        """Sites in the box ``[lo, hi]``, as ``(M, 3)`` float64 arrays of at most about
        ``chunk`` rows (whole z-slabs), so that large scenes never hold the full box."""
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        dp, o = self.dp, self.origin
        ix = np.arange(*self._plus1(self._range(lo[0], hi[0], o[0])))
        iz = np.arange(*self._plus1(self._range(lo[2], hi[2], o[2])))
        iy = np.arange(*self._plus1(self._range(lo[1], hi[1], o[1]))) if self.dim == 3 else None
        if len(ix) == 0 or len(iz) == 0 or (iy is not None and len(iy) == 0):
            return
        ny = 1 if iy is None else len(iy)
        per_slab = len(ix) * ny
        step = max(1, chunk // per_slab)
        for s in range(0, len(iz), step):
            ks = iz[s : s + step]
            if iy is None:
                K, Ix = np.meshgrid(ks, ix, indexing="ij")
                J = None
            else:
                K, J, Ix = np.meshgrid(ks, iy, ix, indexing="ij")
            shift = 0.5 * (K % 2) if self.staggered else 0.0
            pts = np.empty((Ix.size, 3))
            pts[:, 0] = (o[0] + (Ix + 0.5 + shift) * dp).ravel()
            pts[:, 1] = 0.0 if J is None else (o[1] + (J + 0.5 + shift) * dp).ravel()
            pts[:, 2] = (o[2] + (K + 0.5) * dp).ravel()
            if self.staggered:
                keep = np.all((pts >= lo - 1e-9 * dp) & (pts <= hi + 1e-9 * dp), axis=1)
                if self.dim == 2:
                    keep = np.all(
                        (pts[:, [0, 2]] >= lo[[0, 2]] - 1e-9 * dp)
                        & (pts[:, [0, 2]] <= hi[[0, 2]] + 1e-9 * dp),
                        axis=1,
                    )
                pts = pts[keep]
            yield pts

    def _positions(self, i, j, k):
        """Sites of index arrays i, j (None in 2D) and k."""
        dp, o = self.dp, self.origin
        shift = 0.5 * (k % 2) if self.staggered else 0.0
        pts = np.empty((i.size, 3))
        pts[:, 0] = o[0] + (i + 0.5 + shift) * dp
        pts[:, 1] = 0.0 if j is None else o[1] + (j + 0.5 + shift) * dp
        pts[:, 2] = o[2] + (k + 0.5) * dp
        return pts

    def select(
        self, lo, hi, value, a: float, b: float, keep, block: int = 8, chunk: int = 2_000_000
    ) -> Iterator[np.ndarray]:
        """Sites in ``[lo, hi]`` with ``keep(value(sites))``, where ``keep`` selects values
        in the interval ``[a, b]`` (ends as ``keep`` decides) and ``value`` is 1-Lipschitz
        (an exact distance field). Blocks of ``block`` sites a side are first judged by
        the value at their centre: a block whose whole range of values
        ``value(centre) +- radius`` lies inside ``(a, b)`` is taken without evaluating its
        sites, one entirely outside ``[a, b]`` is skipped. Deep interiors of big fills and
        the far side of thin layers then cost one evaluation per block."""
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        axes = (0, 2) if self.dim == 2 else (0, 1, 2)
        rng = {ax: self._range(lo[ax], hi[ax], self.origin[ax]) for ax in axes}
        if any(r[1] < r[0] for r in rng.values()):
            return
        starts = [np.arange(rng[ax][0], rng[ax][1] + 1, block) for ax in axes]
        grids = np.meshgrid(*starts, indexing="ij")
        bs = np.stack([g.ravel() for g in grids], axis=1)  # block start indices
        centre = np.zeros((len(bs), 3))
        for k, ax in enumerate(axes):
            centre[:, ax] = self.origin[ax] + (bs[:, k] + 0.5 * block) * self.dp
        # Half-diagonal of a block (plus the staggered shift), with a little slack.
        radius = (
            (0.5 * block * np.sqrt(len(axes)) + (0.5 if self.staggered else 0.0)) * self.dp * 1.01
        )
        vc = value(centre)
        full = (vc - radius > a) & (vc + radius < b)
        part = ~full & (vc + radius >= a) & (vc - radius <= b)
        offs = np.stack(
            [g.ravel() for g in np.meshgrid(*([np.arange(block)] * len(axes)), indexing="ij")],
            axis=1,
        )
        lo_i = np.array([rng[ax][0] for ax in axes])
        hi_i = np.array([rng[ax][1] for ax in axes])
        per = max(1, chunk // len(offs))
        for sel, evaluate in ((np.nonzero(full)[0], False), (np.nonzero(part)[0], True)):
            for s0 in range(0, len(sel), per):
                idx = (bs[sel[s0 : s0 + per], None, :] + offs[None, :, :]).reshape(-1, len(axes))
                idx = idx[np.all((idx >= lo_i) & (idx <= hi_i), axis=1)]
                if self.dim == 2:
                    pts = self._positions(idx[:, 0], None, idx[:, 1])
                else:
                    pts = self._positions(idx[:, 0], idx[:, 1], idx[:, 2])
                if self.staggered:
                    axl = list(axes)
                    inbox = np.all(
                        (pts[:, axl] >= lo[axl] - 1e-9 * self.dp)
                        & (pts[:, axl] <= hi[axl] + 1e-9 * self.dp),
                        axis=1,
                    )
                    pts = pts[inbox]
                if evaluate and len(pts):
                    pts = pts[keep(value(pts))]
                if len(pts):
                    yield pts

    def domain_index(self, lo, hi):
        """A function mapping cubic-lattice points in ``[lo, hi]`` to dense int64 indices
        (-1 outside), and the number of indices: for occupancy tables over the domain."""
        axes = (0, 2) if self.dim == 2 else (0, 1, 2)
        r = [self._range(lo[ax], hi[ax], self.origin[ax]) for ax in axes]
        i0 = np.array([x[0] for x in r])
        n = np.array([x[1] - x[0] + 1 for x in r])

        def index(points):
            # One axis at a time: no (N, 3) temporaries for 50 M-particle scenes. Points
            # outside the box get -1.
            out = np.zeros(len(points), dtype=np.int64)
            bad = np.zeros(len(points), dtype=bool)
            for k, ax in enumerate(axes):
                f = (points[:, ax] - self.origin[ax]) / self.dp - (0.5 + i0[k])
                i = np.rint(f, out=f).astype(np.int64)
                bad |= (i < 0) | (i >= n[k])
                out *= n[k]
                out += i
            out[bad] = -1
            return out

        return index, int(np.prod(n))

    @staticmethod
    def _plus1(r):
        return r[0], r[1] + 1

    def keys(self, points: np.ndarray) -> np.ndarray:
        """One int64 per cubic-lattice site (exact for points generated by ``sites``)."""
        idx = np.rint((points - self.origin) / self.dp - 0.5).astype(np.int64) + _OFF
        return (idx[:, 0] << (2 * _BITS)) | (idx[:, 1] << _BITS) | idx[:, 2]
