"""Fused element stiffness + scatter into the 6x6 node blocks of a global matrix pattern.

:func:`shell_mitc4_assemble_blocks` computes MITC4 element matrices
(:mod:`hullvib.elements.mitc4`) one at a time in per-thread work arrays and adds each into
its 16 node blocks, so the (ne, 24, 24) array is never formed (4.6 GB at 10^6 elements);
:func:`shell_tria3_assemble_blocks` does the same for the DKT/Allman triangles (9 blocks).
Threads must not add into the same block at once: elements are coloured greedily
(:func:`block_colours`) so that no two elements of one colour share a node, the colours
are processed one after the other and the elements of one colour in parallel.
"""

from __future__ import annotations

import numpy as np
from hullvib import compiled
from hullvib.compiled import njit

from hullvib.elements.flat_shell import (
    ELEMENTS_PER_CHUNK,
    check_element_coordinates,
    check_shell_material,
    flat_element_geometry,
    membrane_plate_dof_maps,
    rigid_link_and_rotate,
)
from hullvib.elements.mitc4 import (checked_directors, dkq_flat_stiffness, dkq_work_arrays, formulation_codes,
                                    local_directors, mitc4_flat_stiffness, mitc4_plus_stiffness,
                                    mitc4_plus_work_arrays, mitc4_work_arrays)
from hullvib.elements.tria import tria3_flat_stiffness, tria3_work_arrays
from hullvib.errors import InputError

#: colour given to elements left over when 62 colours are not enough (added serially)
SERIAL_COLOUR = 62


@njit(cache=True)
def block_colours(inverse):
    """Greedy element colouring: elements of one colour share no node.

    The diagonal block index ``inverse[e, a, a]`` identifies node ``a`` of element ``e``
    (one diagonal block per node), so no connectivity is needed. Each node keeps a bit
    mask of the colours of its elements; an element takes the lowest free colour.
    Elements that find all 62 colours taken get ``SERIAL_COLOUR``.
    """
    ne, k = inverse.shape[0], inverse.shape[1]
    nmax = -1
    for e in range(ne):
        for a in range(k):
            nmax = max(nmax, inverse[e, a, a])
    used = np.zeros(nmax + 1, np.int64)
    colour = np.empty(ne, np.int64)
    for e in range(ne):
        m = 0
        for a in range(k):
            m |= used[inverse[e, a, a]]
        c = 0
        while c < SERIAL_COLOUR and (m >> c) & 1:
            c += 1
        colour[e] = c
        if c < SERIAL_COLOUR:
            for a in range(k):
                used[inverse[e, a, a]] |= 1 << c
    return colour


def colour_order(inverse):
    """Elements sorted by colour, colour pointer (ncolour + 1,), index of the serial colour or -1."""
    colour = block_colours(inverse)
    order = np.argsort(colour, kind="stable")
    counts = np.bincount(colour, minlength=SERIAL_COLOUR + 1)
    present = np.flatnonzero(counts)
    ptr = np.zeros(len(present) + 1, np.int64)
    np.cumsum(counts[present], out=ptr[1:])
    serial = int(np.searchsorted(present, SERIAL_COLOUR)) if counts[SERIAL_COLOUR] else -1
    return order.astype(np.int64), ptr, serial


@njit(cache=True)
def add_element_blocks(Ke, nn, inv_e, data):
    """data[inv_e[a, b]] += 6x6 block (a, b) of the element matrix Ke (6 nn, 6 nn)."""
    for a in range(nn):
        for b in range(nn):
            blk = data[inv_e[a, b]]
            for i in range(6):
                for j in range(6):
                    blk[i, j] += Ke[6 * a + i, 6 * b + j]


@njit(cache=True)
def _colour_chunks(ptr, c, serial):
    """(first position in ``order``, elements, elements per chunk, chunks) of colour ``c``; the serial
    colour is one chunk (its elements may share nodes)."""
    e0 = ptr[c]
    n = ptr[c + 1] - e0
    chunk = n if c == serial else ELEMENTS_PER_CHUNK
    return e0, n, chunk, (n + chunk - 1) // max(chunk, 1)


# One compiled kernel per quad formulation family, so that a model compiles (on its first run) only
# the formulations it uses: a single kernel branching on the code compiled all of them (24 s of
# the 33 s a first modal run of the hull spent compiling).
@njit(cache=True, parallel=True)
def _mitc4_flat_blocks_kernel(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data):
    """``formulation = "mitc4"`` (code 0) elements of ``order`` into their blocks."""
    for c in range(ptr.shape[0] - 1):
        e0, n, chunk, nchunk = _colour_chunks(ptr, c, serial)
        for ic in compiled.prange(nchunk):
            work = mitc4_work_arrays(mmap, pmap)
            Kf = np.empty((24, 24))
            Ke = np.empty((24, 24))
            for i in range(e0 + ic * chunk, e0 + min(n, (ic + 1) * chunk)):
                e = order[i]
                mitc4_flat_stiffness(xl[e], t[e], E[e], nu[e], Kf, work)
                rigid_link_and_rotate(Kf, z[e], R[e], 4, Ke)
                add_element_blocks(Ke, 4, inverse[e], data)


@njit(cache=True, parallel=True)
def _mitc4_plus_blocks_kernel(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data):
    """``formulation = "mitc4+"`` (code 1) elements of ``order`` into their blocks."""
    for c in range(ptr.shape[0] - 1):
        e0, n, chunk, nchunk = _colour_chunks(ptr, c, serial)
        for ic in compiled.prange(nchunk):
            plus = mitc4_plus_work_arrays()
            Kf = np.empty((24, 24))
            Ke = np.empty((24, 24))
            zl = np.empty(4)
            Vl = np.empty((4, 3))
            for i in range(e0 + ic * chunk, e0 + min(n, (ic + 1) * chunk)):
                e = order[i]
                local_directors(R[e], V, e, Vl)
                mitc4_plus_stiffness(xl[e], z[e], Vl, t[e], E[e], nu[e], Kf, zl, plus)
                rigid_link_and_rotate(Kf, zl, R[e], 4, Ke)
                add_element_blocks(Ke, 4, inverse[e], data)


@njit(cache=True, parallel=True)
def _dkq_blocks_kernel(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data):
    """``formulation = "dkq"`` / ``"dkmq"`` (codes 2, 3) elements of ``order`` into their blocks."""
    for c in range(ptr.shape[0] - 1):
        e0, n, chunk, nchunk = _colour_chunks(ptr, c, serial)
        for ic in compiled.prange(nchunk):
            work = mitc4_work_arrays(mmap, pmap)
            dwork = dkq_work_arrays()
            Kf = np.empty((24, 24))
            Ke = np.empty((24, 24))
            for i in range(e0 + ic * chunk, e0 + min(n, (ic + 1) * chunk)):
                e = order[i]
                dkq_flat_stiffness(xl[e], t[e], E[e], nu[e], form[e] == 3, Kf, work, dwork)
                rigid_link_and_rotate(Kf, z[e], R[e], 4, Ke)
                add_element_blocks(Ke, 4, inverse[e], data)


#: the block kernel of each quad formulation code (:data:`hullvib.elements.mitc4.FORMULATIONS`)
QUAD_BLOCK_KERNELS = (_mitc4_flat_blocks_kernel, _mitc4_plus_blocks_kernel, _dkq_blocks_kernel, _dkq_blocks_kernel)


def _quad_blocks_by_formulation(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data):
    """Each formulation's elements through its own kernel, in the colouring given (a colour's
    elements of one formulation are a subset of the colour, so they still share no node)."""
    kernels = {}
    for code in np.unique(form):
        kernels.setdefault(QUAD_BLOCK_KERNELS[int(code)], []).append(int(code))
    if len(kernels) == 1:
        next(iter(kernels))(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data)
        return
    colour_of = np.repeat(np.arange(ptr.size - 1), np.diff(ptr))
    for kernel, codes in kernels.items():
        mask = np.isin(form[order], codes)
        sub_ptr = np.zeros_like(ptr)
        np.cumsum(np.bincount(colour_of[mask], minlength=ptr.size - 1), out=sub_ptr[1:])
        kernel(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, np.ascontiguousarray(order[mask]), sub_ptr,
               serial, data)


def quad_element_matrices(R, xl, z, t, E, nu, form, V, mmap, pmap, out):
    """(ne, 24, 24) element stiffness matrices in ``out`` through the block kernels: each element adds
    into 16 blocks of its own (nothing shared, one colour), which are then laid out as matrices, so
    the stiffness-array path and the fused assembly compile and run the same code."""
    ne = xl.shape[0]
    inverse = np.arange(ne * 16, dtype=np.int64).reshape(ne, 4, 4)
    data = np.zeros((ne * 16, 6, 6))
    order = np.arange(ne, dtype=np.int64)
    _quad_blocks_by_formulation(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order,
                                np.array([0, ne], dtype=np.int64), -1, data)
    out[:] = data.reshape(ne, 4, 4, 6, 6).transpose(0, 1, 3, 2, 4).reshape(ne, 24, 24)


@njit(cache=True, parallel=True)
def _tria3_blocks_kernel(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data):
    for c in range(ptr.shape[0] - 1):
        e0, n, chunk, nchunk = _colour_chunks(ptr, c, serial)
        for ic in compiled.prange(nchunk):
            work = tria3_work_arrays()
            Kf = np.empty((18, 18))
            Ke = np.empty((18, 18))
            for i in range(e0 + ic * chunk, e0 + min(n, (ic + 1) * chunk)):
                e = order[i]
                Kf[:, :] = 0.0
                tria3_flat_stiffness(xl[e], t[e], E[e], nu[e], Kf, work, mmap, pmap)
                rigid_link_and_rotate(Kf, z[e], R[e], 3, Ke)
                add_element_blocks(Ke, 3, inverse[e], data)


def check_block_arrays(inverse, data, ne, nn):
    """Checked (ne, nn, nn) int64 block indices into writeable C-contiguous (nb, 6, 6) float64 block data."""
    inverse = np.ascontiguousarray(inverse, dtype=np.int64)
    if inverse.shape != (ne, nn, nn):
        raise InputError(f"block indices must have shape ({ne}, {nn}, {nn}), got {inverse.shape}")
    if not (isinstance(data, np.ndarray) and data.dtype == np.float64 and data.ndim == 3
            and data.shape[1:] == (6, 6) and data.flags.c_contiguous and data.flags.writeable):
        raise InputError("block data must be a writeable C-contiguous float64 array of shape (nb, 6, 6)")
    if ne and (inverse.min() < 0 or inverse.max() >= data.shape[0]):
        raise InputError("block indices out of range of the block data")
    return inverse


def shell_mitc4_assemble_blocks(xyz, thickness, E, nu, offset, inverse, data, formulation=None,
                                directors=None) -> None:
    """Add MITC4 stiffness matrices straight into the 6x6 node blocks of a global pattern.

    Same element matrices as :func:`hullvib.elements.mitc4.shell_mitc4_stiffness`, without materialising the
    (ne, 24, 24) array (4.6 GB at 10^6 elements): each element matrix is computed in
    a per-thread work array and added to its 16 node blocks. Elements are coloured so
    that no two elements of one colour share a node (greedy, from the diagonal block
    indices); the colours are processed one after the other, the elements of a colour
    in parallel (``prange``), so no two threads add into the same block.

    Parameters
    ----------
    xyz : (ne, 4, 3) float
    thickness, E, nu : (ne,) float (or scalars)
    offset : (ne,) float or None
    inverse : (ne, 4, 4) int
        ``inverse[e, a, b]`` = index in ``data`` of the block of global node pair
        (node a of e, node b of e); the diagonal blocks ``inverse[e, a, a]`` must be
        distinct per node (they identify the nodes).
    data : (nb, 6, 6) float64, C-contiguous
        Block values, modified in place (``data[inverse[e, a, b]] += K_e[6a:6a+6, 6b:6b+6]``).
    formulation, directors : as for :func:`hullvib.elements.mitc4.shell_mitc4_stiffness`.
    """
    _assemble_shell_blocks(4, _quad_blocks_by_formulation, xyz, thickness, E, nu, offset, inverse, data, formulation,
                           directors)



def shell_tria3_assemble_blocks(xyz, thickness, E, nu, offset, inverse, data) -> None:
    """Add DKT/Allman triangle stiffness matrices straight into the 6x6 node blocks of a global pattern.

    Same element matrices as :func:`hullvib.elements.tria.shell_tria3_stiffness`, the same colouring
    and block scatter as :func:`shell_mitc4_assemble_blocks` (``inverse`` (ne, 3, 3), ``data``
    (nb, 6, 6) modified in place); no (ne, 18, 18) array is formed.
    """
    _assemble_shell_blocks(3, _tria3_blocks_kernel, xyz, thickness, E, nu, offset, inverse, data)


def _assemble_shell_blocks(nodes, kernel, xyz, thickness, E, nu, offset, inverse, data, formulation=None,
                           directors=None) -> None:
    """Checks, flat-element geometry and colouring shared by the shell block assemblers; the
    compiled ``kernel`` adds the element blocks."""
    xyz = check_element_coordinates(xyz, nodes)
    ne = xyz.shape[0]
    t, E, nu, off = check_shell_material(ne, thickness, E, nu, offset)
    inverse = check_block_arrays(inverse, data, ne, nodes)
    form = formulation_codes(formulation, ne)
    V = checked_directors(directors, ne) if nodes == 4 else np.zeros((0, 4, 3))
    if ne == 0:
        return
    R, xl, z, _ = flat_element_geometry(xyz, off)
    mmap, pmap = membrane_plate_dof_maps(nodes)
    order, ptr, serial = colour_order(inverse)
    kernel(R, xl, z, t, E, nu, form, V, mmap, pmap, inverse, order, ptr, serial, data)
