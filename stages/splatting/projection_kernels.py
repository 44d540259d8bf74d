"""Numba EWA projection with a hand-written backward: the fast rasteriser's projection step.

The same formulas as ``projection.project`` (gsplat classic: clamped Jacobian, EPS2D dilation)
plus ``footprint`` and the tile ranges, fused into one pass over the Gaussians; the backward
maps d means2d, d conics, d depths to d means, d quats (through the normalisation) and
d scales. Torch's autograd of the vectorised version spent most of its time in per-op
overhead on [N, 3, 3] batches; one scalar loop per Gaussian does the same work in a fraction.
``projection.project`` stays the readable definition (the reference renderer and the tests use
it). Kernels are dtype-generic like kernels.py: float constants arrive in arrays of the data's
dtype (a Python float or int literal would promote float32 math to float64).
"""
from __future__ import annotations

import numba as nb
import numpy as np
import torch

from .projection import EPS2D, NEAR

# camera constants, in this order, in ``camera_constants``' array
_FX, _FY, _CX, _CY, _U_LO, _U_HI, _V_LO, _V_HI = range(8)
# scalar constants, in this order, in ``_scalars``' array
_ZERO, _ONE, _TWO, _NEAR, _EPS2D, _A255, _LOGMIN, _TILE, _HALF = range(9)


def camera_constants(K: torch.Tensor, width: int, height: int) -> np.ndarray:
    """[8] fx, fy, cx, cy and the clamp limits of x/z and y/z, computed with torch exactly as
    ``projection.project`` does (so the two agree to the last bit on these)."""
    with torch.no_grad():
        fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
        tan_x, tan_y = 0.5 * width / fx, 0.5 * height / fy
        vals = torch.stack([fx, fy, cx, cy, -(cx / fx + 0.3 * tan_x), (width - cx) / fx + 0.3 * tan_x,
                            -(cy / fy + 0.3 * tan_y), (height - cy) / fy + 0.3 * tan_y])
        return vals.numpy().copy()


def _scalars(dtype, tile: int) -> np.ndarray:
    return np.array([0.0, 1.0, 2.0, NEAR, EPS2D, 255.0, 1e-12, float(tile), 0.5], dtype=dtype)


@nb.njit(inline="always", cache=True)
def _rotmat(q0, q1, q2, q3, k):
    """Rotation matrix entries (row-major, 9 values) of the unit quaternion (w, x, y, z)."""
    one, two = k[_ONE], k[_TWO]
    return (one - two * (q2 * q2 + q3 * q3), two * (q1 * q2 - q0 * q3), two * (q1 * q3 + q0 * q2),
            two * (q1 * q2 + q0 * q3), one - two * (q1 * q1 + q3 * q3), two * (q2 * q3 - q0 * q1),
            two * (q1 * q3 - q0 * q2), two * (q2 * q3 + q0 * q1), one - two * (q1 * q1 + q2 * q2))


@nb.njit(cache=True)
def project_forward(means, quats, scales, view, cam, k, opac, width, height, tiles_x, tiles_y,
                    out_means2d, out_conics, out_depths, out_half, out_lo, out_hi):
    """Project N Gaussians and bound their footprints.

    means [N, 3], quats [N, 4] wxyz (any norm), scales [N, 3], view [3, 4] cam_from_world rows,
    cam [8] (``camera_constants``), k (``_scalars``), opac [N]. Writes out_means2d [N, 2] px,
    out_conics [N, 3], out_depths [N] m, out_half [N, 2] px half-extents (-1 if culled), and
    inclusive tile ranges out_lo, out_hi [N, 2] int64 (x, y); culled: lo = 0, hi = -1.
    """
    zero, one, near, eps, hf = k[_ZERO], k[_ONE], k[_NEAR], k[_EPS2D], k[_HALF]
    fx, fy, cx, cy = cam[_FX], cam[_FY], cam[_CX], cam[_CY]
    w_f = zero
    for _ in range(width):
        w_f += one
    h_f = zero
    for _ in range(height):
        h_f += one
    for g in range(means.shape[0]):
        mx, my, mz = means[g, 0], means[g, 1], means[g, 2]
        x = view[0, 0] * mx + view[0, 1] * my + view[0, 2] * mz + view[0, 3]
        y = view[1, 0] * mx + view[1, 1] * my + view[1, 2] * mz + view[1, 3]
        z = view[2, 0] * mx + view[2, 1] * my + view[2, 2] * mz + view[2, 3]
        valid = z > near
        zs = z if valid else one
        u = min(max(x / zs, cam[_U_LO]), cam[_U_HI])
        v = min(max(y / zs, cam[_V_LO]), cam[_V_HI])
        j00, j02 = fx / zs, -fx * u / zs
        j11, j12 = fy / zs, -fy * v / zs
        # T = J W (2 x 3), W the view rotation
        t00 = j00 * view[0, 0] + j02 * view[2, 0]
        t01 = j00 * view[0, 1] + j02 * view[2, 1]
        t02 = j00 * view[0, 2] + j02 * view[2, 2]
        t10 = j11 * view[1, 0] + j12 * view[2, 0]
        t11 = j11 * view[1, 1] + j12 * view[2, 1]
        t12 = j11 * view[1, 2] + j12 * view[2, 2]
        q0, q1, q2, q3 = quats[g, 0], quats[g, 1], quats[g, 2], quats[g, 3]
        qn = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        qn = max(qn, k[_LOGMIN])  # torch.nn.functional.normalize's eps
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rotmat(q0 / qn, q1 / qn, q2 / qn, q3 / qn, k)
        s0, s1, s2 = scales[g, 0], scales[g, 1], scales[g, 2]
        # A = T M with M = R_q diag(s); cov = A A^T
        a00 = (t00 * r00 + t01 * r10 + t02 * r20) * s0
        a01 = (t00 * r01 + t01 * r11 + t02 * r21) * s1
        a02 = (t00 * r02 + t01 * r12 + t02 * r22) * s2
        a10 = (t10 * r00 + t11 * r10 + t12 * r20) * s0
        a11 = (t10 * r01 + t11 * r11 + t12 * r21) * s1
        a12 = (t10 * r02 + t11 * r12 + t12 * r22) * s2
        cxx = a00 * a00 + a01 * a01 + a02 * a02 + eps
        cxy = a00 * a10 + a01 * a11 + a02 * a12
        cyy = a10 * a10 + a11 * a11 + a12 * a12 + eps
        det = cxx * cyy - cxy * cxy
        valid = valid and det > zero
        det_s = det if valid else one
        out_conics[g, 0] = cyy / det_s
        out_conics[g, 1] = -cxy / det_s
        out_conics[g, 2] = cxx / det_s
        m2x = fx * x / zs + cx
        m2y = fy * y / zs + cy
        out_means2d[g, 0] = m2x
        out_means2d[g, 1] = m2y
        out_depths[g] = z
        # footprint: the box where alpha can reach 1/255 (see projection.footprint)
        level = k[_TWO] * np.log(max(opac[g] * k[_A255], k[_LOGMIN]))
        ext = np.sqrt(max(level, zero))
        hx = ext * np.sqrt(max(cxx, zero)) + one
        hy = ext * np.sqrt(max(cyy, zero)) + one
        onscreen = (m2x + hx > zero) and (m2x - hx < w_f) and (m2y + hy > zero) and (m2y - hy < h_f)
        keep = valid and level > zero and onscreen and np.isfinite(hx) and np.isfinite(hy)
        if keep:
            out_half[g, 0] = hx
            out_half[g, 1] = hy
            tile = k[_TILE]
            lx = min(max(np.floor((m2x - hx) / tile), zero), tiles_x - 1)
            ly = min(max(np.floor((m2y - hy) / tile), zero), tiles_y - 1)
            ux = min(max(np.floor((m2x + hx) / tile), zero), tiles_x - 1)
            uy = min(max(np.floor((m2y + hy) / tile), zero), tiles_y - 1)
            out_lo[g, 0], out_lo[g, 1] = np.int64(lx), np.int64(ly)
            out_hi[g, 0], out_hi[g, 1] = np.int64(ux), np.int64(uy)
        else:
            out_half[g, 0] = -one
            out_half[g, 1] = -one
            out_lo[g, 0], out_lo[g, 1] = 0, 0
            out_hi[g, 0], out_hi[g, 1] = -1, -1


@nb.njit(cache=True)
def project_backward(means, quats, scales, view, cam, k, g_means2d, g_conics, g_depths,
                     out_g_means, out_g_quats, out_g_scales):
    """Gradients of ``project_forward``'s means2d, conics and depths w.r.t. means [N, 3],
    quats [N, 4] and scales [N, 3] (recomputing the forward intermediates per Gaussian)."""
    zero, one, two, near, eps = k[_ZERO], k[_ONE], k[_TWO], k[_NEAR], k[_EPS2D]
    fx, fy = cam[_FX], cam[_FY]
    for g in range(means.shape[0]):
        gmx, gmy = g_means2d[g, 0], g_means2d[g, 1]
        ga, gb, gc = g_conics[g, 0], g_conics[g, 1], g_conics[g, 2]
        gz_direct = g_depths[g]
        mx, my, mz = means[g, 0], means[g, 1], means[g, 2]
        x = view[0, 0] * mx + view[0, 1] * my + view[0, 2] * mz + view[0, 3]
        y = view[1, 0] * mx + view[1, 1] * my + view[1, 2] * mz + view[1, 3]
        z = view[2, 0] * mx + view[2, 1] * my + view[2, 2] * mz + view[2, 3]
        valid = z > near
        zs = z if valid else one
        xz, yz = x / zs, y / zs
        u = min(max(xz, cam[_U_LO]), cam[_U_HI])
        v = min(max(yz, cam[_V_LO]), cam[_V_HI])
        j00, j02 = fx / zs, -fx * u / zs
        j11, j12 = fy / zs, -fy * v / zs
        t00 = j00 * view[0, 0] + j02 * view[2, 0]
        t01 = j00 * view[0, 1] + j02 * view[2, 1]
        t02 = j00 * view[0, 2] + j02 * view[2, 2]
        t10 = j11 * view[1, 0] + j12 * view[2, 0]
        t11 = j11 * view[1, 1] + j12 * view[2, 1]
        t12 = j11 * view[1, 2] + j12 * view[2, 2]
        q0, q1, q2, q3 = quats[g, 0], quats[g, 1], quats[g, 2], quats[g, 3]
        qn = max(np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3), k[_LOGMIN])
        w, qx, qy, qz = q0 / qn, q1 / qn, q2 / qn, q3 / qn
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rotmat(w, qx, qy, qz, k)
        s0, s1, s2 = scales[g, 0], scales[g, 1], scales[g, 2]
        # B = T R_q (2 x 3); A = B diag(s)
        b00 = t00 * r00 + t01 * r10 + t02 * r20
        b01 = t00 * r01 + t01 * r11 + t02 * r21
        b02 = t00 * r02 + t01 * r12 + t02 * r22
        b10 = t10 * r00 + t11 * r10 + t12 * r20
        b11 = t10 * r01 + t11 * r11 + t12 * r21
        b12 = t10 * r02 + t11 * r12 + t12 * r22
        a00, a01, a02 = b00 * s0, b01 * s1, b02 * s2
        a10, a11, a12 = b10 * s0, b11 * s1, b12 * s2
        cxx = a00 * a00 + a01 * a01 + a02 * a02 + eps
        cxy = a00 * a10 + a01 * a11 + a02 * a12
        cyy = a10 * a10 + a11 * a11 + a12 * a12 + eps
        det = cxx * cyy - cxy * cxy
        if not (valid and det > zero):
            # culled: the rasteriser never reads it, torch's where() gives zero gradients
            for i in range(3):
                out_g_means[g, i] = zero
                out_g_scales[g, i] = zero
            for i in range(4):
                out_g_quats[g, i] = zero
            continue
        ca, cb, cc = cyy / det, -cxy / det, cxx / det
        # conic = inverse covariance: d conic / d cov in terms of the conic itself
        g_xx = -(ca * ca * ga + ca * cb * gb + cb * cb * gc)
        g_yy = -(cb * cb * ga + cb * cc * gb + cc * cc * gc)
        g_xy = -(two * ca * cb * ga + (ca * cc + cb * cb) * gb + two * cb * cc * gc)
        # symmetric cotangent of cov: G = [[g_xx, g_xy/2], [g_xy/2, g_yy]]; cov = A A^T
        # d A = 2 G A
        h_xy = g_xy / two
        ga00 = two * (g_xx * a00 + h_xy * a10)
        ga01 = two * (g_xx * a01 + h_xy * a11)
        ga02 = two * (g_xx * a02 + h_xy * a12)
        ga10 = two * (h_xy * a00 + g_yy * a10)
        ga11 = two * (h_xy * a01 + g_yy * a11)
        ga12 = two * (h_xy * a02 + g_yy * a12)
        # scales: A[i, j] = B[i, j] s_j
        out_g_scales[g, 0] = ga00 * b00 + ga10 * b10
        out_g_scales[g, 1] = ga01 * b01 + ga11 * b11
        out_g_scales[g, 2] = ga02 * b02 + ga12 * b12
        gb00, gb01, gb02 = ga00 * s0, ga01 * s1, ga02 * s2
        gb10, gb11, gb12 = ga10 * s0, ga11 * s1, ga12 * s2
        # B = T R_q: d R_q = T^T d B, d T = d B R_q^T
        gr00 = t00 * gb00 + t10 * gb10
        gr01 = t00 * gb01 + t10 * gb11
        gr02 = t00 * gb02 + t10 * gb12
        gr10 = t01 * gb00 + t11 * gb10
        gr11 = t01 * gb01 + t11 * gb11
        gr12 = t01 * gb02 + t11 * gb12
        gr20 = t02 * gb00 + t12 * gb10
        gr21 = t02 * gb01 + t12 * gb11
        gr22 = t02 * gb02 + t12 * gb12
        gt00 = gb00 * r00 + gb01 * r01 + gb02 * r02
        gt01 = gb00 * r10 + gb01 * r11 + gb02 * r12
        gt02 = gb00 * r20 + gb01 * r21 + gb02 * r22
        gt10 = gb10 * r00 + gb11 * r01 + gb12 * r02
        gt11 = gb10 * r10 + gb11 * r11 + gb12 * r12
        gt12 = gb10 * r20 + gb11 * r21 + gb12 * r22
        # rotation matrix of the unit quaternion -> d (w, x, y, z)
        gw = two * (-qz * gr01 + qy * gr02 + qz * gr10 - qx * gr12 - qy * gr20 + qx * gr21)
        gx = two * (qy * gr01 + qz * gr02 + qy * gr10 - two * qx * gr11 - w * gr12 + qz * gr20
                    + w * gr21 - two * qx * gr22)
        gy = two * (-two * qy * gr00 + qx * gr01 + w * gr02 + qx * gr10 + qz * gr12 - w * gr20
                    + qz * gr21 - two * qy * gr22)
        gz = two * (-two * qz * gr00 - w * gr01 + qx * gr02 + w * gr10 - two * qz * gr11
                    + qy * gr12 + qx * gr20 + qy * gr21)
        # through the normalisation q / |q|
        dot = w * gw + qx * gx + qy * gy + qz * gz
        out_g_quats[g, 0] = (gw - w * dot) / qn
        out_g_quats[g, 1] = (gx - qx * dot) / qn
        out_g_quats[g, 2] = (gy - qy * dot) / qn
        out_g_quats[g, 3] = (gz - qz * dot) / qn
        # T = J W -> d J (only the four non-zero entries depend on the mean)
        gj00 = gt00 * view[0, 0] + gt01 * view[0, 1] + gt02 * view[0, 2]
        gj02 = gt00 * view[2, 0] + gt01 * view[2, 1] + gt02 * view[2, 2]
        gj11 = gt10 * view[1, 0] + gt11 * view[1, 1] + gt12 * view[1, 2]
        gj12 = gt10 * view[2, 0] + gt11 * view[2, 1] + gt12 * view[2, 2]
        izs = one / zs
        g_u = -fx * izs * gj02
        g_v = -fy * izs * gj12
        g_zs = -izs * (j00 * gj00 + j02 * gj02 + j11 * gj11 + j12 * gj12)
        g_x = fx * gmx * izs
        g_y = fy * gmy * izs
        g_zs -= (fx * gmx * xz + fy * gmy * yz) * izs
        if cam[_U_LO] < xz < cam[_U_HI]:  # the clamp passes the gradient only inside
            g_x += g_u * izs
            g_zs -= g_u * xz * izs
        if cam[_V_LO] < yz < cam[_V_HI]:
            g_y += g_v * izs
            g_zs -= g_v * yz * izs
        g_z = gz_direct + g_zs
        out_g_means[g, 0] = view[0, 0] * g_x + view[1, 0] * g_y + view[2, 0] * g_z
        out_g_means[g, 1] = view[0, 1] * g_x + view[1, 1] * g_y + view[2, 1] * g_z
        out_g_means[g, 2] = view[0, 2] * g_x + view[1, 2] * g_y + view[2, 2] * g_z


class ProjectFast(torch.autograd.Function):
    """(means, quats, scales, opacities, cam_from_world, K, width, height, tiles_x, tiles_y) ->
    means2d [N, 2], conics [N, 3], depths [N] (differentiable w.r.t. means, quats, scales),
    half [N, 2] and tile ranges lo, hi [N, 2] int64 (not differentiable).
    Only means, quats and scales get gradients; the camera is fixed."""

    @staticmethod
    def forward(ctx, means, quats, scales, opacities, cam_from_world, K, width, height, tiles_x,
                tiles_y):
        from .kernels import TILE

        arrs = [t.detach().contiguous().numpy() for t in (means, quats, scales)]
        dtype = arrs[0].dtype
        view = cam_from_world.detach()[:3, :4].contiguous().numpy().astype(dtype)
        cam = camera_constants(K.detach(), width, height).astype(dtype)
        k = _scalars(dtype, TILE)
        n = arrs[0].shape[0]
        means2d = np.empty((n, 2), dtype)
        conics = np.empty((n, 3), dtype)
        depths = np.empty(n, dtype)
        half = np.empty((n, 2), dtype)
        lo = np.empty((n, 2), np.int64)
        hi = np.empty((n, 2), np.int64)
        project_forward(*arrs, view, cam, k, opacities.detach().contiguous().numpy(), width,
                        height, tiles_x, tiles_y, means2d, conics, depths, half, lo, hi)
        ctx.saved = (arrs, view, cam, k)
        half_t, lo_t, hi_t = torch.from_numpy(half), torch.from_numpy(lo), torch.from_numpy(hi)
        ctx.mark_non_differentiable(half_t, lo_t, hi_t)
        return torch.from_numpy(means2d), torch.from_numpy(conics), torch.from_numpy(depths), \
            half_t, lo_t, hi_t

    @staticmethod
    def backward(ctx, g_means2d, g_conics, g_depths, _g_half, _g_lo, _g_hi):
        arrs, view, cam, k = ctx.saved
        n, dtype = arrs[0].shape[0], arrs[0].dtype

        def as_np(grad, shape):
            return np.zeros(shape, dtype) if grad is None else grad.numpy()

        g_means = np.empty((n, 3), dtype)
        g_quats = np.empty((n, 4), dtype)
        g_scales = np.empty((n, 3), dtype)
        project_backward(*arrs, view, cam, k, as_np(g_means2d, (n, 2)), as_np(g_conics, (n, 3)),
                         as_np(g_depths, (n,)), g_means, g_quats, g_scales)
        return (torch.from_numpy(g_means), torch.from_numpy(g_quats), torch.from_numpy(g_scales),
                None, None, None, None, None, None, None)
