"""Numba kernels of the tile rasteriser: binning, compositing forward and hand-written backward.

Every tile (TILE x TILE pixels) walks its depth-sorted Gaussian list once; the inner loops run
over the tile's pixels with no data-dependent branches, so LLVM vectorises them (SIMD over
pixels). numba cannot vectorise the library exp, hence a polynomial exp (``_exp_neg``,
relative error ~1e-7 on the range that matters). The backward pass writes one gradient row
per (tile, slot) pair, so tiles run in parallel without atomics; the caller sums rows per
Gaussian (``sum_rows``). Kernels are dtype-generic: float constants arrive in ``consts`` (same
dtype as the data) because a Python float literal would promote float32 math to float64.

Fast math without contraction (``FASTMATH``): with LLVM's ``contract`` flag the code numba
compiles in the process fuses multiply-adds into FMAs differently from the object code it
writes to its disk cache, so a process that loaded the cached kernels rendered other images
and trained another field than the one that compiled them (docs/results/splat.md, sessions 14
and 15). Without it the two agree bit for bit, and the kernels are cached again.
"""
from __future__ import annotations

import os

import numba as nb
import numpy as np
from numba.core import registry as _nb_registry

from .projection import ALPHA_MAX, ALPHA_MIN, T_STOP


def _prefer_512_bit_vectors() -> None:
    """Let LLVM use 512-bit vectors on AVX-512 hosts, whose default LLVM tuning prefers 256-bit
    ones: the compositing kernels run 15-25% faster on this machine's cores.

    numba fixes its CPU features when it builds its code generator, i.e. at the first @njit in
    the process; so this acts only if that has not happened yet (else it leaves things as they
    are, which is merely slower) and if nobody chose NUMBA_CPU_NAME / NUMBA_CPU_FEATURES.
    """
    if "NUMBA_CPU_FEATURES" in os.environ or "NUMBA_CPU_NAME" in os.environ:
        return
    if "_toplevel_target_context" in vars(_nb_registry.cpu_target):  # code generator exists
        return
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    if features.get("avx512f", False):
        os.environ["NUMBA_CPU_FEATURES"] = features.flatten() + ",-prefer-256-bit"
        nb.config.reload_config()


_prefer_512_bit_vectors()

FASTMATH = {"nnan", "ninf", "nsz", "arcp", "afn", "reassoc"}
"""numba's fastmath=True less ``contract`` (see the module docstring)."""

TILE = 16  # pixels per tile side
N_GRAD_GEOM = 6  # gradient row layout: d mean_x, d mean_y, d conic a, b, c, d opacity, then C features

# exp(-s) = exp(-s/16)^16 with a degree-7 Taylor polynomial on s/16 in [0, 0.375].
_S_MAX = 6.0  # beyond this sigma, alpha < 1/255 for any opacity <= 1, so exp need not be exact
_TAYLOR = [1.0, -1.0, 1 / 2, -1 / 6, 1 / 24, -1 / 120, 1 / 720, -1 / 5040]


def kernel_constants(dtype) -> np.ndarray:
    """The float constants of the kernels as an array of ``dtype`` (see module docstring)."""
    return np.array([0.5, 1.0, 0.0, ALPHA_MAX, ALPHA_MIN, T_STOP, _S_MAX, 1.0 / 16.0] + _TAYLOR,
                    dtype=dtype)


@nb.njit(inline="always", fastmath=FASTMATH, cache=True)
def _exp_neg(s, k):
    y = min(s, k[6]) * k[7]
    p = k[15]
    p = p * y + k[14]
    p = p * y + k[13]
    p = p * y + k[12]
    p = p * y + k[11]
    p = p * y + k[10]
    p = p * y + k[9]
    p = p * y + k[8]
    p = p * p
    p = p * p
    p = p * p
    return p * p


@nb.njit(inline="always", cache=True)
def _row_span(my, half_y, y0):
    """Pixel index range [j0, j1) of the tile rows (tile origin row y0) whose centres lie
    within half_y of my: rows outside cannot reach alpha 1/255, so both passes skip them."""
    r0 = max(0, int(np.ceil(my - half_y - 0.5)) - y0)
    r1 = min(TILE - 1, int(np.floor(my + half_y - 0.5)) - y0)
    # Unsigned bounds: numba then knows indices are non-negative and emits no wraparound
    # check, which would otherwise stop LLVM from vectorising the pixel loops.
    if r1 < r0:
        return np.uint64(0), np.uint64(0)
    return np.uint64(r0 * TILE), np.uint64((r1 + 1) * TILE)


@nb.njit(cache=True)
def bin_tiles(xy_min, xy_max, order, tiles_x, tiles_y):
    """Per-tile Gaussian lists, each in depth order.

    xy_min, xy_max: [N, 2] int64 inclusive tile ranges (x, y), xy_max < xy_min for culled
    Gaussians; order: [N] Gaussian indices sorted front to back. Returns (tile_offsets
    [tiles+1] int64, pair_gauss [pairs] int64): tile t holds pair_gauss[offsets[t]:offsets[t+1]].
    """
    n_tiles = tiles_x * tiles_y
    counts = np.zeros(n_tiles + 1, np.int64)
    for g in order:
        for ty in range(xy_min[g, 1], xy_max[g, 1] + 1):
            for tx in range(xy_min[g, 0], xy_max[g, 0] + 1):
                counts[ty * tiles_x + tx + 1] += 1
    offsets = np.cumsum(counts)
    fill = offsets[:-1].copy()
    pairs = np.empty(offsets[-1], np.int64)
    for g in order:
        for ty in range(xy_min[g, 1], xy_max[g, 1] + 1):
            for tx in range(xy_min[g, 0], xy_max[g, 0] + 1):
                t = ty * tiles_x + tx
                pairs[fill[t]] = g
                fill[t] += 1
    return offsets, pairs


@nb.njit(parallel=True, fastmath=FASTMATH, cache=True)
def composite_forward(means2d, conics, opac, feats, half, tile_offsets, pair_gauss, width, height,
                      tiles_x, k, out_img, out_depth, out_trans, out_last, out_steps):
    """Composite every tile; feats [N, C + 1] carry the depth as their last channel. Fills
    out_img [H, W, C], out_depth [H, W] (the last channel), out_trans [H, W] (final transmittance),
    out_last [H, W] int64 (1 + list slot of the pixel's last contributing Gaussian, 0 if none)
    and out_steps [tiles] int64 (list slots visited before the tile finished)."""
    hf, one, zero, a_max, a_min, t_stop = k[0], k[1], k[2], k[3], k[4], k[5]
    n_tiles = tile_offsets.shape[0] - 1
    n_ch = feats.shape[1]
    npx = TILE * TILE
    for t in nb.prange(n_tiles):
        x0 = (t % tiles_x) * TILE
        y0 = (t // tiles_x) * TILE
        px = np.empty(npx, k.dtype)
        py = np.empty(npx, k.dtype)
        for j in range(npx):
            px[j] = (x0 + j % TILE) + hf
            py[j] = (y0 + j // TILE) + hf
        # All per-pixel state is float so the pixel loop vectorises: a stopped pixel gets
        # live = 0 (and stays there), its last transmittance stays in trans.
        # np.empty (then filled): numba hoists it out of the tile loop, np.ones/zeros it does not
        live = np.empty(npx, k.dtype)
        trans = np.empty(npx, k.dtype)
        last = np.empty(npx, k.dtype)
        weight = np.empty(npx, k.dtype)
        for j in range(npx):
            live[j] = one
            trans[j] = one
            last[j] = zero
        # even and odd channels in two arrays: one pass over the pixels updates a channel pair
        # (LLVM checks at run time that the two do not overlap, which it cannot within one array)
        acc_e = np.empty(((n_ch + 1) // 2, npx), k.dtype)
        acc_o = np.empty(((n_ch + 1) // 2, npx), k.dtype)
        for c2 in range((n_ch + 1) // 2):
            for j in range(npx):
                acc_e[c2, j] = zero
                acc_o[c2, j] = zero
        start, end = tile_offsets[t], tile_offsets[t + 1]
        steps = 0
        slot_f = zero
        n_live = zero
        for j in range(npx):
            n_live += one
        for slot in range(end - start):
            g = pair_gauss[start + slot]
            mx, my = means2d[g, 0], means2d[g, 1]
            ca, cb, cc = conics[g, 0], conics[g, 1], conics[g, 2]
            o = opac[g]
            slot_f += one
            j0, j1 = _row_span(my, half[g, 1], y0)
            n_stop = zero
            for j in range(j0, j1):
                dx = mx - px[j]
                dy = my - py[j]
                s = hf * (ca * dx * dx + cc * dy * dy) + cb * dx * dy
                al = min(a_max, o * _exp_neg(s, k))
                ok = (live[j] > zero) & (s >= zero) & (al >= a_min)
                tj = trans[j]
                t_next = tj * (one - al)
                use = ok & (t_next > t_stop)
                stop = ok & (t_next <= t_stop)
                weight[j] = al * tj if use else zero
                trans[j] = t_next if use else tj
                last[j] = slot_f if use else last[j]
                lv = zero if stop else live[j]
                n_stop += live[j] - lv
                live[j] = lv
            for c2 in range(n_ch // 2):
                f_e = feats[g, 2 * c2]
                f_o = feats[g, 2 * c2 + 1]
                a_e = acc_e[c2]
                a_o = acc_o[c2]
                for j in range(j0, j1):
                    wj = weight[j]
                    a_e[j] += f_e * wj
                    a_o[j] += f_o * wj
            if n_ch % 2 == 1:
                f_e = feats[g, n_ch - 1]
                a_e = acc_e[n_ch // 2]
                for j in range(j0, j1):
                    a_e[j] += f_e * weight[j]
            steps = slot + 1
            n_live -= n_stop
            if n_live == zero:
                break
        out_steps[t] = steps
        for r in range(min(TILE, height - y0)):
            for i in range(min(TILE, width - x0)):
                j = r * TILE + i
                out_trans[y0 + r, x0 + i] = trans[j]
                out_last[y0 + r, x0 + i] = np.int64(last[j])
                d = n_ch - 1
                out_depth[y0 + r, x0 + i] = acc_o[d // 2, j] if d % 2 else acc_e[d // 2, j]
                pix = out_img[y0 + r, x0 + i]
                for c2 in range((n_ch - 1) // 2):
                    pix[2 * c2] = acc_e[c2, j]
                    pix[2 * c2 + 1] = acc_o[c2, j]
                if (n_ch - 1) % 2 == 1:
                    pix[n_ch - 2] = acc_e[(n_ch - 2) // 2, j]


@nb.njit(parallel=True, fastmath=FASTMATH, cache=True)
def composite_backward(means2d, conics, opac, feats, half, tile_offsets, pair_gauss, width, height,
                       tiles_x, k, trans_final, last, grad_img, grad_depth, grad_alpha, out_grad):
    """Gradients per (tile, slot) pair: out_grad [pairs, 6 + C + 1] rows (see N_GRAD_GEOM; the
    depth is the last channel of feats as in composite_forward); rows of slots the tile never
    reached are zeroed here, so out_grad may arrive uninitialised.

    Walks each tile's list back to front, recovering each pixel's transmittance before a
    Gaussian as T / (1 - alpha) (alpha <= 0.99 keeps this stable); the colour behind a Gaussian
    enters only dotted with the pixel's gradient, so one running scalar per pixel carries it.
    grad_img [H, W, C], grad_depth [H, W], grad_alpha [H, W] are the output cotangents.
    """
    hf, one, zero, a_max, a_min = k[0], k[1], k[2], k[3], k[4]
    n_tiles = tile_offsets.shape[0] - 1
    n_ch = feats.shape[1]
    npx = TILE * TILE
    for t in nb.prange(n_tiles):
        x0 = (t % tiles_x) * TILE
        y0 = (t // tiles_x) * TILE
        px = np.empty(npx, k.dtype)
        py = np.empty(npx, k.dtype)
        trans = np.empty(npx, k.dtype)
        t_fin = np.empty(npx, k.dtype)
        g_alpha = np.empty(npx, k.dtype)
        lastj = np.empty(npx, k.dtype)
        g_img = np.empty((n_ch, npx), k.dtype)
        g_behind = np.empty(npx, k.dtype)  # sum_c grad_c x (colour behind the current Gaussian)_c
        for j in range(npx):
            trans[j] = one
            t_fin[j] = one
            g_alpha[j] = zero
            lastj[j] = zero
            g_behind[j] = zero
        for ch in range(n_ch):
            for j in range(npx):
                g_img[ch, j] = zero
        max_last = 0
        for j in range(npx):
            px[j] = (x0 + j % TILE) + hf
            py[j] = (y0 + j // TILE) + hf
            y = y0 + j // TILE
            x = x0 + j % TILE
            if y < height and x < width:
                trans[j] = trans_final[y, x]
                t_fin[j] = trans_final[y, x]
                g_alpha[j] = grad_alpha[y, x]
                lastj[j] = last[y, x]  # exact in float32 up to 2^24 slots
                max_last = max(max_last, last[y, x])
                for ch in range(n_ch - 1):
                    g_img[ch, j] = grad_img[y, x, ch]
                g_img[n_ch - 1, j] = grad_depth[y, x]
        for j in range(npx):
            g_alpha[j] *= t_fin[j]  # d alpha_i carries grad_alpha x T_final / (1 - alpha_i)
        w = np.empty(npx, k.dtype)
        inv_keep = np.empty(npx, k.dtype)
        g_f = np.empty(npx, k.dtype)
        ex = np.empty(npx, k.dtype)
        start = tile_offsets[t]
        for row in range(start + max_last, tile_offsets[t + 1]):
            for col in range(out_grad.shape[1]):
                out_grad[row, col] = zero
        slot_f = zero
        for i in range(max_last):
            slot_f += one
        for slot in range(max_last - 1, -1, -1):
            slot_f -= one
            g = pair_gauss[start + slot]
            mx, my = means2d[g, 0], means2d[g, 1]
            ca, cb, cc = conics[g, 0], conics[g, 1], conics[g, 2]
            o = opac[g]
            j0, j1 = _row_span(my, half[g, 1], y0)
            for j in range(j0, j1):
                dx = mx - px[j]
                dy = my - py[j]
                s = hf * (ca * dx * dx + cc * dy * dy) + cb * dx * dy
                e = _exp_neg(s, k)
                ex[j] = e
                al = min(a_max, o * e)
                use = (slot_f < lastj[j]) & (s >= zero) & (al >= a_min)
                inv = one / (one - al) if use else zero
                tb = trans[j] * inv
                inv_keep[j] = inv
                w[j] = al * tb  # zero where unused (inv = 0)
                trans[j] = tb if use else trans[j]
                g_f[j] = zero
            row = start + slot
            n_oct = n_ch // 8 * 8
            # Unrolled by hand on purpose: the block's scalars f_i / d_f_i stay in registers
            # while LLVM vectorises the pixel loop (quads then octets: -17..30 % and -8 % more
            # backward time, session 5). Octets, then quads, then single channels.
            for ch in range(0, n_oct, 8):  # channel octets: g_f and w loaded once per octet
                f0 = feats[g, ch]
                f1 = feats[g, ch + 1]
                f2 = feats[g, ch + 2]
                f3 = feats[g, ch + 3]
                f4 = feats[g, ch + 4]
                f5 = feats[g, ch + 5]
                f6 = feats[g, ch + 6]
                f7 = feats[g, ch + 7]
                d_f0 = zero
                d_f1 = zero
                d_f2 = zero
                d_f3 = zero
                d_f4 = zero
                d_f5 = zero
                d_f6 = zero
                d_f7 = zero
                for j in range(j0, j1):
                    gi0 = g_img[ch, j]
                    gi1 = g_img[ch + 1, j]
                    gi2 = g_img[ch + 2, j]
                    gi3 = g_img[ch + 3, j]
                    gi4 = g_img[ch + 4, j]
                    gi5 = g_img[ch + 5, j]
                    gi6 = g_img[ch + 6, j]
                    gi7 = g_img[ch + 7, j]
                    wj = w[j]
                    g_f[j] += (((gi0 * f0 + gi1 * f1) + (gi2 * f2 + gi3 * f3))
                               + ((gi4 * f4 + gi5 * f5) + (gi6 * f6 + gi7 * f7)))
                    d_f0 += gi0 * wj
                    d_f1 += gi1 * wj
                    d_f2 += gi2 * wj
                    d_f3 += gi3 * wj
                    d_f4 += gi4 * wj
                    d_f5 += gi5 * wj
                    d_f6 += gi6 * wj
                    d_f7 += gi7 * wj
                out_grad[row, 6 + ch] = d_f0
                out_grad[row, 7 + ch] = d_f1
                out_grad[row, 8 + ch] = d_f2
                out_grad[row, 9 + ch] = d_f3
                out_grad[row, 10 + ch] = d_f4
                out_grad[row, 11 + ch] = d_f5
                out_grad[row, 12 + ch] = d_f6
                out_grad[row, 13 + ch] = d_f7
            n_quad = n_oct + (n_ch - n_oct) // 4 * 4
            for ch in range(n_oct, n_quad, 4):  # channel quads: g_f and w loaded once per quad
                f0 = feats[g, ch]
                f1 = feats[g, ch + 1]
                f2 = feats[g, ch + 2]
                f3 = feats[g, ch + 3]
                d_f0 = zero
                d_f1 = zero
                d_f2 = zero
                d_f3 = zero
                for j in range(j0, j1):
                    gi0 = g_img[ch, j]
                    gi1 = g_img[ch + 1, j]
                    gi2 = g_img[ch + 2, j]
                    gi3 = g_img[ch + 3, j]
                    wj = w[j]
                    g_f[j] += (gi0 * f0 + gi1 * f1) + (gi2 * f2 + gi3 * f3)
                    d_f0 += gi0 * wj
                    d_f1 += gi1 * wj
                    d_f2 += gi2 * wj
                    d_f3 += gi3 * wj
                out_grad[row, 6 + ch] = d_f0
                out_grad[row, 7 + ch] = d_f1
                out_grad[row, 8 + ch] = d_f2
                out_grad[row, 9 + ch] = d_f3
            for ch in range(n_quad, n_ch):
                f = feats[g, ch]
                d_f = zero
                for j in range(j0, j1):
                    gi = g_img[ch, j]
                    g_f[j] += gi * f
                    d_f += gi * w[j]
                out_grad[row, 6 + ch] = d_f
            # sums of d_sigma x (dx, dy, dx dx, dx dy, dy dy); the conic enters after the loop
            s_x = zero
            s_y = zero
            s_xx = zero
            s_xy = zero
            s_yy = zero
            d_o = zero
            for j in range(j0, j1):
                dx = mx - px[j]
                dy = my - py[j]
                e = ex[j]
                inv = inv_keep[j]
                # d image / d alpha_i = f_i T_i - (colour behind i) / (1 - alpha_i), dotted with
                # grad; T_i = trans[j] where used (elsewhere da is masked to zero below)
                d_al = trans[j] * g_f[j] + inv * (g_alpha[j] - g_behind[j])
                g_behind[j] += w[j] * g_f[j]
                free = (inv != zero) & (o * e < a_max)  # clamped alpha has no gradient
                de = d_al * e if free else zero
                d_o += de
                d_s = -o * de
                sdx = d_s * dx
                sdy = d_s * dy
                s_x += sdx
                s_y += sdy
                s_xx += sdx * dx
                s_xy += sdx * dy
                s_yy += sdy * dy
            out_grad[row, 0] = ca * s_x + cb * s_y
            out_grad[row, 1] = cc * s_y + cb * s_x
            out_grad[row, 2] = hf * s_xx
            out_grad[row, 3] = s_xy
            out_grad[row, 4] = hf * s_yy
            out_grad[row, 5] = d_o


@nb.njit(cache=True)
def sum_rows(rows, pair_gauss, out):
    """out[g] += rows[r] for every pair r of Gaussian g = pair_gauss[r] (out [N, K], zeroed)."""
    for r in range(rows.shape[0]):
        g = pair_gauss[r]
        for c in range(rows.shape[1]):
            out[g, c] += rows[r, c]


@nb.njit(cache=True)
def front_to_back(keys, kept):
    """Indices [K] of the kept Gaussians (kept [N] bool) in ascending key order, ties in index
    order (what a stable argsort gives), by an LSD radix sort on 11-bit digits.

    keys [N] uint64: the bit patterns of positive depths, which order like the depths
    themselves (kept Gaussians lie beyond the near plane). Culled Gaussians are in no tile
    list, so leaving them out changes no list; a comparison sort of all N cost ~80 ns each.
    """
    n_kept = 0
    for i in range(keys.shape[0]):
        if kept[i]:
            n_kept += 1
    idx = np.empty(n_kept, np.int64)
    key = np.empty(n_kept, np.uint64)
    m = 0
    for i in range(keys.shape[0]):
        if kept[i]:
            idx[m] = i
            key[m] = keys[i]
            m += 1
    idx_out = np.empty_like(idx)
    key_out = np.empty_like(key)
    mask = np.uint64(2047)
    for shift in range(0, 64, 11):
        sh = np.uint64(shift)
        counts = np.zeros(2049, np.int64)
        for i in range(n_kept):
            counts[np.int64((key[i] >> sh) & mask) + 1] += 1
        if counts.max() == n_kept:  # one digit value for all: this pass would not move anything
            continue
        for d in range(1, 2049):
            counts[d] += counts[d - 1]
        for i in range(n_kept):
            d = np.int64((key[i] >> sh) & mask)
            pos = counts[d]
            idx_out[pos] = idx[i]
            key_out[pos] = key[i]
            counts[d] = pos + 1
        idx, idx_out = idx_out, idx
        key, key_out = key_out, key
    return idx
